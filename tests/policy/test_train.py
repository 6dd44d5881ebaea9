"""The trainer on toy datasets: it learns, checkpoints, resumes, plots; DDP on two CPU processes (slow)."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from synmandex_policy.checkpoint import load_policy, read_checkpoint
from synmandex_policy.config import make_config
from synmandex_policy.data import DatasetMismatchError, InMemoryChunks, collate, open_dataset
from synmandex_policy.trainer import TrainConfig, TrainingError, lr_factor, train

REPO = Path(__file__).resolve().parents[2]


def run_cfg(root, out, **kw) -> TrainConfig:
    base = dict(dataset_root=str(root), out_dir=str(out), epochs=2, batch_size=16, lr=1e-3, progress=False,
                num_threads=1)
    base.update(kw)
    return TrainConfig(**base)


def eval_l2(policy, root) -> float:
    ds, _ = open_dataset(root, 16)
    batch = collate([InMemoryChunks(ds, 16)[i] for i in range(0, len(ds), 3)])
    policy.eval()
    with torch.no_grad():
        return policy.loss(batch)[1]["l2_rad"]


def test_training_learns_checkpoints_and_plots(toy_dataset, tmp_path, tiny_policy):
    torch.manual_seed(0)
    result = train(make_config("pointnet", **tiny_policy), run_cfg(toy_dataset, tmp_path / "run", epochs=12, lr=3e-3))
    assert result.epochs_done == 12 and result.steps == 12 * 6 and result.world_size == 1
    losses = [h["loss"] for h in result.history]
    assert losses[-1] < losses[0] - 50  # NLL of 576 numbers per sample: a clear drop
    assert (tmp_path / "run" / "loss_curve.png").stat().st_size > 1000
    summary = json.loads((tmp_path / "run" / "train_summary.json").read_text())
    assert summary["steps"] == 72
    policy, info, trainer = load_policy(result.checkpoint)
    assert trainer["epoch"] == 12 and info.num_points == 128
    # better than the untrained policy (which predicts the mean action everywhere)
    fresh = load_policy(result.checkpoint)[0]
    torch.nn.init.zeros_(fresh.head.weight)
    torch.nn.init.zeros_(fresh.head.bias)
    assert eval_l2(policy, toy_dataset) < 0.95 * eval_l2(fresh, toy_dataset)


def test_resume_continues_where_it_stopped(toy_dataset, tmp_path, tiny_policy):
    cfg = make_config("pooled", **tiny_policy)
    first = train(cfg, run_cfg(toy_dataset, tmp_path / "run", epochs=1))
    with pytest.raises(TrainingError, match="resume"):
        train(cfg, run_cfg(toy_dataset, tmp_path / "run", epochs=2))
    second = train(cfg, run_cfg(toy_dataset, tmp_path / "run", epochs=3, resume=True))
    assert first.steps == 6 and second.steps == 18 and second.epochs_done == 3
    assert [h["epoch"] for h in second.history] == [1, 2, 3]
    assert len(read_checkpoint(second.checkpoint)["trainer"]["step_losses"]) == 18
    with pytest.raises(TrainingError, match="policy config differs"):
        train(make_config("pooled", **{**tiny_policy, "d_model": 16}),
              run_cfg(toy_dataset, tmp_path / "run", epochs=4, resume=True))


def test_max_steps_and_lerobot_loader(toy_dataset, tmp_path, tiny_policy):
    result = train(make_config("scene_only", **tiny_policy),
                   run_cfg(toy_dataset, tmp_path / "run", epochs=5, max_steps=3, loader="lerobot"))
    assert result.steps == 3 and result.epochs_done == 1


def test_train_seed_sets_init_order_and_points(toy_dataset, tmp_path, tiny_policy):
    """``train.seed`` alone decides the run: equal seeds give the same step losses (within float noise,
    whatever the global RNG held before), different seeds a different init / batch order / point subset."""
    def step_losses(name: str, seed: int) -> list[float]:
        torch.manual_seed(1000 + len(name))  # global RNG state before the run must not matter
        result = train(make_config("pointnet", **tiny_policy),
                       run_cfg(toy_dataset, tmp_path / name, epochs=1, max_steps=3, seed=seed))
        return read_checkpoint(result.checkpoint)["trainer"]["step_losses"]

    a, a_again, b = step_losses("a", 3), step_losses("a_again", 3), step_losses("b", 4)
    assert len(a) == len(a_again) == len(b) == 3
    tol = [1e-4 * max(abs(x), 1.0) for x in a]
    assert all(abs(x - y) <= t for x, y, t in zip(a, a_again, tol)), (a, a_again)
    assert abs(a[0] - b[0]) > 100 * tol[0], (a, b)  # first batch already differs
    assert all(abs(x - y) > t for x, y, t in zip(a, b, tol)), (a, b)


def test_lr_factor_warmup_cosine_and_constant():
    assert [lr_factor(s, 10, "constant") for s in (0, 5, 9)] == [1.0, 1.0, 1.0]
    assert lr_factor(0, 10, "constant", warmup=4) == pytest.approx(0.25)
    assert lr_factor(3, 10, "constant", warmup=4) == pytest.approx(1.0)
    # cosine over steps 2..9 after a 2-step warm-up: 1 at the first decayed step, min_frac at the last
    assert lr_factor(1, 10, "cosine", warmup=2, min_frac=0.1) == pytest.approx(1.0)
    assert lr_factor(2, 10, "cosine", warmup=2, min_frac=0.1) == pytest.approx(1.0)
    assert lr_factor(9, 10, "cosine", warmup=2, min_frac=0.1) == pytest.approx(0.1)
    mid = lr_factor(5, 10, "cosine", warmup=2, min_frac=0.1)  # p = 3/7
    assert mid == pytest.approx(0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * 3 / 7)))
    decay = [lr_factor(s, 10, "cosine", warmup=2) for s in range(2, 10)]
    assert all(a > b for a, b in zip(decay, decay[1:]))
    with pytest.raises(TrainingError, match="lr_schedule"):
        lr_factor(0, 10, "linear")


def test_cosine_schedule_ends_at_min_lr(toy_dataset, tmp_path, tiny_policy):
    result = train(make_config("pooled", **tiny_policy),
                   run_cfg(toy_dataset, tmp_path / "run", epochs=5, max_steps=7, lr=2e-3, lr_schedule="cosine",
                           warmup_steps=2, min_lr_frac=0.25))
    groups = read_checkpoint(result.checkpoint)["optimizer"]["param_groups"]
    assert result.steps == 7 and groups[0]["lr"] == pytest.approx(2e-3 * 0.25)


def test_wrong_dataset_is_refused(dataset_factory, tmp_path, tiny_policy):
    root = dataset_factory("v0", episodes=1, frames=4, info_overrides={"schema_version": "synmandex-dataset/0"})
    with pytest.raises(DatasetMismatchError, match="schema"):
        train(make_config("pointnet", **tiny_policy), run_cfg(root, tmp_path / "run"))


def tiny_overrides(tiny_policy) -> list[str]:
    out = [f"policy.{k}={v}" for k, v in tiny_policy.items() if k != "levels"]
    levels = ",".join("{" + ",".join(f"{k}:{json.dumps(v)}" for k, v in lv.items()) + "}" for lv in tiny_policy["levels"])
    return out + [f"policy.levels=[{levels}]"]


def subprocess_env(tmp_path) -> dict:
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled", OMP_NUM_THREADS="1")
    env.setdefault("HF_HOME", str(tmp_path / "hf"))
    return env


def free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.mark.slow
def test_hydra_entry_point(toy_dataset, tmp_path, tiny_policy):
    out = tmp_path / "hydra_run"
    cmd = [sys.executable, str(REPO / "train.py"), "policy=scene_only", f"dataset.root={toy_dataset}",
           f"out_dir={out}", "train.epochs=1", "train.batch_size=32", "train.progress=false",
           *tiny_overrides(tiny_policy)]
    proc = subprocess.run(cmd, cwd=tmp_path, env=subprocess_env(tmp_path), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    policy, _, trainer = load_policy(out / "checkpoints" / "last.pt")
    assert policy.config.type == "scene_only" and policy.config.use_robot_points is False and trainer["step"] == 3
    assert (out / ".hydra" / "config.yaml").is_file() and (out / "loss_curve.png").is_file()


@pytest.mark.slow
def test_ddp_two_cpu_processes(toy_dataset, tmp_path, tiny_policy):
    out = tmp_path / "ddp_run"
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node=2", f"--master_port={free_port()}",
           str(REPO / "train.py"), "policy=pointnet", f"dataset.root={toy_dataset}", f"out_dir={out}",
           "train.epochs=2", "train.batch_size=16", "train.progress=false", "train.device=cpu",
           *tiny_overrides(tiny_policy)]
    proc = subprocess.run(cmd, cwd=tmp_path, env=subprocess_env(tmp_path), capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((out / "train_summary.json").read_text())
    # 96 frames split over 2 ranks -> 48 per rank -> 3 steps of 16 per epoch
    assert summary["world_size"] == 2 and summary["steps"] == 6 and summary["ranks_in_sync"] is True
    assert read_checkpoint(out / "checkpoints" / "last.pt")["trainer"]["world_size"] == 2


@pytest.mark.slow
def test_wandb_offline_run(toy_dataset, tmp_path, tiny_policy, monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    result = train(make_config("pointnet", **tiny_policy),
                   run_cfg(toy_dataset, tmp_path / "run", epochs=1, max_steps=2, wandb_mode="offline"))
    assert result.steps == 2
    runs = list((tmp_path / "run" / "wandb").glob("offline-run-*"))
    assert len(runs) == 1 and any(runs[0].glob("*.wandb"))
