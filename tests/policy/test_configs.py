"""configs/train.yaml, configs/eval.yaml and configs/policy/*.yaml compose into the library's dataclasses."""
from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from synmandex_policy.config import make_config
from synmandex_policy.evaluate import EvalConfig
from synmandex_policy.trainer import TrainConfig

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def composed(name: str, overrides: list[str]):
    with initialize_config_dir(config_dir=str(CONFIGS), version_base=None):
        return compose(config_name=name, overrides=overrides)


@pytest.mark.parametrize("variant,robot,readout", [("pointnet", True, "queries"), ("scene_only", False, "queries"),
                                                   ("pooled", True, "pooled")])
def test_train_config_builds_each_variant(variant, robot, readout):
    cfg = composed("train", [f"policy={variant}", "dataset.root=/data/ds", "policy.num_points=1024"])
    policy = OmegaConf.to_container(cfg.policy, resolve=True)
    pc = make_config(policy.pop("type"), **policy)
    assert pc.type == variant and pc.use_robot_points is robot and pc.readout == readout and pc.num_points == 1024
    assert pc.horizon == 16 and pc.action_dim == 36 and pc.levels[0].npoint == 256
    tc = TrainConfig(dataset_root="/data/ds", out_dir=cfg.out_dir, **OmegaConf.to_container(cfg.train, resolve=True))
    # Table 14
    assert (tc.lr, tc.weight_decay, tc.grad_clip, tc.epochs, tc.amp) == (1e-4, 1e-4, 1.0, 50, True)
    assert cfg.out_dir == f"outputs/train/{variant}" and cfg.wandb.mode == "disabled"


def test_eval_config_builds():
    cfg = composed("eval", ["checkpoint=c.pt", "split=seen", "num_objects=3"])
    values = OmegaConf.to_container(cfg, resolve=True)
    values["object_dir"] = values.pop("objects")
    ec = EvalConfig(**values)
    assert ec.split == "seen" and ec.num_objects == 3 and ec.execute_steps == 8 and ec.out_dir == "outputs/eval/seen"
