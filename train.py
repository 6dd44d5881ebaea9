"""Train a SynManDex point-cloud chunk policy: ``python train.py policy=pointnet dataset.root=PATH``.

A thin Hydra entry point over :func:`synmandex_policy.trainer.train` (config: ``configs/train.yaml``,
policy variants: ``configs/policy/``). With no ``dataset.root`` / ``dataset.repo_id`` the small default
dataset at ``dataset.default_root`` is used, generated first when it is not there. Runs data-parallel
under ``torchrun --nproc_per_node=N train.py ...``.
"""
from __future__ import annotations

import os
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf


def dataset_root(cfg: DictConfig) -> Path:
    """The dataset folder to train on (the default one is generated when missing)."""
    from synmandex_policy.data import INFO_RELPATH, resolve_root

    if cfg.dataset.root or cfg.dataset.repo_id:
        return resolve_root(cfg.dataset.root, cfg.dataset.repo_id)
    default = Path(cfg.dataset.default_root)
    for candidate in (default / "dataset", default):  # the generator writes <out_dir>/dataset
        if (candidate / INFO_RELPATH).is_file():
            return candidate
    if int(os.environ.get("WORLD_SIZE", "1")) > 1:
        raise SystemExit(f"train.py: no dataset given and none at {default}; generate it before torchrun")
    try:
        from synmandex_data.pipeline import generate_default_dataset
    except ImportError as err:
        raise SystemExit(f"train.py: no dataset given (dataset.root / dataset.repo_id) and the default-dataset "
                         f"generator synmandex_data.pipeline.generate_default_dataset is not available ({err}); "
                         f"pass dataset.root=PATH") from err
    print(f"[train] no dataset given: generating the small default dataset at {default}", flush=True)
    return Path(generate_default_dataset(default))


@hydra.main(config_path="configs", config_name="train", version_base=None)
def main(cfg: DictConfig) -> None:
    from synmandex_policy.config import make_config
    from synmandex_policy.trainer import TrainConfig, train

    policy = OmegaConf.to_container(cfg.policy, resolve=True)
    policy_cfg = make_config(policy.pop("type"), **policy)
    root = dataset_root(cfg)
    episodes = list(cfg.dataset.episodes) if cfg.dataset.episodes is not None else None
    train_cfg = TrainConfig(dataset_root=str(root), out_dir=str(cfg.out_dir), repo_id=cfg.dataset.repo_id,
                            episodes=episodes, wandb_mode=cfg.wandb.mode, wandb_project=cfg.wandb.project,
                            **OmegaConf.to_container(cfg.train, resolve=True))
    result = train(policy_cfg, train_cfg)
    if int(os.environ.get("RANK", "0")) == 0:
        print(f"[train] {policy_cfg.type}: {result.epochs_done} epochs, {result.steps} steps, final loss "
              f"{result.final_loss:.3f}, {result.samples_per_s:.1f} samples/s x {result.world_size} rank(s) -> "
              f"{result.checkpoint}")


if __name__ == "__main__":
    main()
