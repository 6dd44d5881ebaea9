"""Training loop for the chunk policies (paper App. J.2 / Table 14): AdamW, grad clipping, AMP on CUDA.

Single process by default; under ``torchrun`` (``WORLD_SIZE > 1``) it runs data-parallel (DDP, NCCL on
CUDA, gloo on CPU): each rank reads its shard of every epoch (``DistributedSampler``), rank 0 writes
checkpoints, the loss curve and the summary. Checkpoints: ``<out_dir>/checkpoints/last.pt`` every
``checkpoint_every`` epochs and at the end (optionally ``epoch_XXX.pt`` too); ``resume=True`` continues
from ``last.pt`` (model, optimizer, scaler, EMA, epoch, step, history, RNG). ``ema_decay``: an exponential moving
average of the weights (:mod:`synmandex_policy.ema`) is kept and saved beside them; it consumes no RNG, so the
trained weights are the same with or without it.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch
import torch.distributed as dist
from torch import nn
from torch.utils.data import DataLoader, DistributedSampler, RandomSampler

from synmandex_policy.checkpoint import read_checkpoint, save_checkpoint
from synmandex_policy.config import PolicyConfig
from synmandex_policy.data import (DatasetInfo, InMemoryChunks, check_compatible, collate, open_dataset,
                                   stats_arrays)
from synmandex_policy.ema import WeightEMA
from synmandex_policy.model import ChunkPolicy
from synmandex_policy.processor import compute_stats
from synmandex_policy.tracking import LossLog, RunLogger


class TrainingError(RuntimeError):
    """A run that cannot start or continue (bad resume, diverged loss)."""


@dataclass
class TrainConfig:
    """Trainer settings (Table 14 defaults: AdamW lr 1e-4, weight decay 1e-4, clip 1.0, AMP, 50 epochs)."""

    dataset_root: str
    out_dir: str
    repo_id: str | None = None
    episodes: list[int] | None = None
    epochs: int = 50
    batch_size: int = 64
    lr: float = 1e-4
    weight_decay: float = 1e-4
    grad_clip: float = 1.0
    amp: bool = True
    """autocast on CUDA only (``amp_dtype``); ignored on the CPU"""
    amp_dtype: str = "bfloat16"
    device: str = "auto"
    num_workers: int = 0
    seed: int = 0
    checkpoint_every: int = 1
    keep_epoch_checkpoints: bool = False
    resume: bool = False
    max_steps: int | None = None
    """stop after this many optimizer steps (smoke runs, or a fixed step budget); None = all epochs"""
    lr_schedule: str = "constant"
    """"constant" (Table 14 gives no schedule) or "cosine": linear warm-up over ``warmup_steps``, then a cosine
    decay to ``lr * min_lr_frac`` at the run's last step (``max_steps``, else ``epochs`` x batches per epoch)"""
    warmup_steps: int = 0
    min_lr_frac: float = 0.1
    ema_decay: float | None = None
    """None / 0: off. In (0, 1): keep an EMA of the weights (warm-up ``min(decay, (1+t)/(10+t))``), saved in the
    checkpoint as ``ema`` and used by ``eval.py`` (``weights=auto``)"""
    loader: str = "memory"
    """"memory": the policy's columns read once into RAM (:class:`InMemoryChunks`); "lerobot": per-sample
    ``LeRobotDataset.__getitem__`` (for datasets larger than RAM; ~20 ms per 2048-point sample here)"""
    stats_point_frames: int = 256
    num_threads: int | str | None = "auto"
    """torch CPU threads: an int, None (torch's default) or "auto" (half the cores: on 2 shared cores one
    thread measured 10x faster per step than two, whose OpenMP barriers stall under contention)"""
    progress: bool = True
    wandb_mode: str = "disabled"
    wandb_project: str = "synmandex-policy"


@dataclass
class TrainResult:
    """What a run produced (paths absolute, rates in samples/s over all ranks)."""

    checkpoint: str
    epochs_done: int
    steps: int
    final_loss: float
    samples_per_s: float
    world_size: int
    ranks_in_sync: bool | None
    history: list[dict] = field(default_factory=list)


@dataclass
class _Dist:
    rank: int = 0
    world: int = 1
    local_rank: int = 0

    @property
    def main(self) -> bool:
        return self.rank == 0


class _LossModule(nn.Module):
    """forward = the policy's loss, so DDP's forward hooks see the whole loss computation."""

    def __init__(self, policy: ChunkPolicy):
        super().__init__()
        self.policy = policy

    def forward(self, batch: dict) -> tuple[torch.Tensor, dict[str, float]]:
        return self.policy.loss(batch)


def _init_distributed(device_name: str) -> tuple[_Dist, torch.device]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    d = _Dist(int(os.environ.get("RANK", "0")), world, int(os.environ.get("LOCAL_RANK", "0")))
    if device_name == "auto":
        device = torch.device(f"cuda:{d.local_rank}" if torch.cuda.is_available() else "cpu")
    else:
        device = torch.device(device_name)
    if device.type == "cuda":
        torch.cuda.set_device(device)
    if world > 1 and not dist.is_initialized():
        dist.init_process_group(backend="nccl" if device.type == "cuda" else "gloo")
    return d, device


def _set_threads(num_threads: int | str | None, device: torch.device) -> None:
    if num_threads is None or device.type != "cpu":
        return
    n = max(1, (os.cpu_count() or 2) // 2) if num_threads == "auto" else int(num_threads)
    torch.set_num_threads(n)


def _param_checksum(model: nn.Module) -> torch.Tensor:
    return torch.stack([p.detach().double().sum() for p in model.parameters()]).sum().reshape(1)


def _ranks_in_sync(model: nn.Module, d: _Dist, device: torch.device) -> bool | None:
    """All ranks hold the same weights (DDP sanity check); None in a single process."""
    if d.world == 1:
        return None
    local = _param_checksum(model).to(device)
    gathered = [torch.zeros_like(local) for _ in range(d.world)]
    dist.all_gather(gathered, local)
    return bool(all(torch.allclose(g, gathered[0], rtol=0, atol=1e-9) for g in gathered))


LR_SCHEDULES = ("constant", "cosine")


def lr_factor(step: int, total: int, schedule: str = "constant", warmup: int = 0, min_frac: float = 0.1) -> float:
    """Multiplier of the base learning rate for optimizer step ``step`` (0-based) of a ``total``-step run.

    ``constant``: 1 after the optional linear warm-up. ``cosine``: warm-up ``(step + 1) / warmup``, then
    ``min_frac + (1 - min_frac) * (1 + cos(pi * p)) / 2`` with ``p`` going from 0 to 1 over the remaining steps
    (reaching ``min_frac`` at the last step). Depends on ``step`` only, so a resumed run continues the curve."""
    if schedule not in LR_SCHEDULES:
        raise TrainingError(f"lr_schedule must be one of {LR_SCHEDULES}, got {schedule!r}")
    if warmup > 0 and step < warmup:
        return (step + 1) / warmup
    if schedule == "constant":
        return 1.0
    span = max(total - 1 - warmup, 1)
    p = min(max(step - warmup, 0) / span, 1.0)
    return min_frac + (1.0 - min_frac) * 0.5 * (1.0 + math.cos(math.pi * p))


def _to_device(batch: dict, device: torch.device) -> dict:
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


def build_policy(policy_cfg: PolicyConfig, ds, info: DatasetInfo, cfg: TrainConfig) -> ChunkPolicy:
    """A fresh policy whose normalizer is fitted on the training frames of ``ds``."""
    if len(info.joint_names) != policy_cfg.action_dim:
        raise TrainingError(f"dataset has {len(info.joint_names)} joints, policy action_dim {policy_cfg.action_dim}")
    states, actions, clouds = stats_arrays(ds, cfg.stats_point_frames, cfg.seed)
    stats = compute_stats(states, actions, clouds, info.joint_limits, std_floor=policy_cfg.action_std_floor)
    return ChunkPolicy(policy_cfg, stats)


def _resume(path: Path, policy: ChunkPolicy, info: DatasetInfo, optimizer, scaler,
            ema: WeightEMA | None = None) -> dict[str, Any]:
    payload = read_checkpoint(path)
    if payload["policy_config"] != policy.config.to_dict():
        diff = sorted(k for k in set(payload["policy_config"]) | set(policy.config.to_dict())
                      if payload["policy_config"].get(k) != policy.config.to_dict().get(k))
        raise TrainingError(f"resume {path}: policy config differs from this run in {diff}")
    check_compatible(DatasetInfo.from_dict(payload["dataset"], source=str(path)), info, what=f"resume {path}")
    policy.load_state_dict(payload["model"], strict=True)
    if "optimizer" in payload:
        optimizer.load_state_dict(payload["optimizer"])
    if scaler is not None and "scaler" in payload:
        scaler.load_state_dict(payload["scaler"])
    if (ema is None) != ("ema" not in payload):
        raise TrainingError(f"resume {path}: the checkpoint {'has' if 'ema' in payload else 'has no'} EMA weights "
                            f"but this run has ema_decay={None if ema is None else ema.decay}")
    if ema is not None:
        ema.load_state_dict(payload["ema"], source=f"resume {path}")
    trainer = dict(payload.get("trainer", {}))
    if "torch_rng" in trainer:
        torch.set_rng_state(trainer["torch_rng"])
    return trainer


def train(policy_cfg: PolicyConfig, cfg: TrainConfig) -> TrainResult:
    """Train ``policy_cfg`` on ``cfg.dataset_root``; returns where the last checkpoint is and the run's figures."""
    d, device = _init_distributed(cfg.device)
    _set_threads(cfg.num_threads, device)
    torch.manual_seed(cfg.seed + d.rank)
    out = Path(cfg.out_dir).resolve()
    ckpt_dir = out / "checkpoints"
    ds, info = open_dataset(cfg.dataset_root, policy_cfg.horizon, cfg.repo_id, cfg.episodes)
    policy = build_policy(policy_cfg, ds, info, cfg).to(device)
    if cfg.loader == "memory":
        ds = InMemoryChunks(ds, policy_cfg.horizon)
    elif cfg.loader != "lerobot":
        raise TrainingError(f"loader must be 'memory' or 'lerobot', got {cfg.loader!r}")
    optimizer = torch.optim.AdamW(policy.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    use_amp = bool(cfg.amp) and device.type == "cuda"
    amp_dtype = {"bfloat16": torch.bfloat16, "float16": torch.float16}[cfg.amp_dtype]
    scaler = torch.amp.GradScaler("cuda") if use_amp and amp_dtype == torch.float16 else None
    ema = WeightEMA(policy, cfg.ema_decay) if cfg.ema_decay else None
    state = {"epoch": 0, "step": 0, "history": [], "step_losses": []}
    last = ckpt_dir / "last.pt"
    if last.is_file() and not cfg.resume:
        raise TrainingError(f"{last} exists: pass resume=True to continue that run, or choose another out_dir")
    if cfg.resume and last.is_file():
        state.update(_resume(last, policy, info, optimizer, scaler, ema))
    model: nn.Module = _LossModule(policy)
    if d.world > 1:
        model = nn.parallel.DistributedDataParallel(model, device_ids=[device.index] if device.type == "cuda" else None)
    sampler = (DistributedSampler(ds, num_replicas=d.world, rank=d.rank, shuffle=True, seed=cfg.seed)
               if d.world > 1 else RandomSampler(ds, generator=torch.Generator().manual_seed(cfg.seed)))
    loader = DataLoader(ds, batch_size=cfg.batch_size, sampler=sampler, num_workers=cfg.num_workers,
                        collate_fn=collate, drop_last=False, persistent_workers=cfg.num_workers > 0)
    logger = RunLogger(out, cfg.wandb_mode, cfg.wandb_project, {"policy": policy_cfg.to_dict(), "train": asdict(cfg)},
                       enabled=d.main)
    losses = LossLog(state["step_losses"], state["history"])
    total_steps = (cfg.max_steps if cfg.max_steps is not None
                   else cfg.epochs * len(loader))  # len(loader): batches per epoch on this rank
    lr_factor(0, total_steps, cfg.lr_schedule, cfg.warmup_steps, cfg.min_lr_frac)  # validates the schedule name
    samples, t_train = 0, 0.0
    step, epoch = int(state["step"]), int(state["epoch"])
    stop = cfg.max_steps is not None and step >= cfg.max_steps
    while epoch < cfg.epochs and not stop:
        if isinstance(sampler, DistributedSampler):
            sampler.set_epoch(epoch)
        elif isinstance(sampler, RandomSampler):
            sampler.generator.manual_seed(cfg.seed + epoch)  # resumable shuffling: epoch e has its own order
        policy.train()
        epoch_sum, epoch_n, epoch_l2 = 0.0, 0, 0.0
        t0 = time.perf_counter()
        for batch in logger.progress(loader, desc=f"epoch {epoch + 1}/{cfg.epochs}", enabled=cfg.progress):
            batch = _to_device(batch, device)
            with torch.autocast(device.type, dtype=amp_dtype, enabled=use_amp):
                loss, figures = model(batch)
            if not torch.isfinite(loss):
                raise TrainingError(f"non-finite loss {float(loss.detach())} at epoch {epoch + 1}, step {step + 1}")
            optimizer.zero_grad(set_to_none=True)
            for group in optimizer.param_groups:
                group["lr"] = cfg.lr * lr_factor(step, total_steps, cfg.lr_schedule, cfg.warmup_steps, cfg.min_lr_frac)
            if scaler is not None:
                scaler.scale(loss).backward()
                scaler.unscale_(optimizer)
                grad_norm = nn.utils.clip_grad_norm_(policy.parameters(), cfg.grad_clip)
                scaler.step(optimizer)
                scaler.update()
            else:
                loss.backward()
                grad_norm = nn.utils.clip_grad_norm_(policy.parameters(), cfg.grad_clip)
                optimizer.step()
            if ema is not None:
                ema.update(policy)
            step += 1
            n = len(batch["action"])
            samples += n * d.world
            epoch_sum += float(loss.detach()) * n
            epoch_n += n
            epoch_l2 += figures["l2_rad"] * n
            losses.add_step(float(loss.detach()))
            logger.log({"loss": float(loss.detach()), "grad_norm": float(grad_norm),
                        "lr": optimizer.param_groups[0]["lr"], **figures}, step)
            if cfg.max_steps is not None and step >= cfg.max_steps:
                stop = True
                break
        t_train += time.perf_counter() - t0
        epoch += 1
        # l2_rad: mean L2 (rad) between the TN mode and the demo chunk on the training batches (train mode)
        losses.add_epoch(epoch, epoch_sum / max(epoch_n, 1), step, l2_rad=epoch_l2 / max(epoch_n, 1))
        if d.main and not cfg.progress:
            h = losses.history[-1]
            print(f"[train] epoch {epoch}/{cfg.epochs}: step {step}, loss {h['loss']:.2f}, train L2 {h['l2_rad']:.3f} "
                  f"rad, {epoch_n / max(time.perf_counter() - t0, 1e-9):.1f} samples/s", flush=True)
        if d.main and (epoch % cfg.checkpoint_every == 0 or epoch >= cfg.epochs or stop):
            trainer_state = {"epoch": epoch, "step": step, "history": losses.history, "step_losses": losses.steps,
                             "torch_rng": torch.get_rng_state(), "world_size": d.world}
            save_checkpoint(last, policy, info, trainer_state, optimizer, scaler, ema)
            if cfg.keep_epoch_checkpoints:
                save_checkpoint(ckpt_dir / f"epoch_{epoch:03d}.pt", policy, info, trainer_state, ema=ema)
            root = Path(cfg.dataset_root).resolve()
            losses.plot(out / "loss_curve.png", title=f"{policy_cfg.type} on {root.parent.name}/{root.name}, "
                                                        f"{len(ds)} frames, batch {cfg.batch_size} x {d.world}")
    in_sync = _ranks_in_sync(policy, d, device)
    rate = samples / t_train if t_train > 0 else 0.0
    result = TrainResult(str(last), epoch, step, losses.history[-1]["loss"] if losses.history else math.nan, rate,
                         d.world, in_sync, losses.history)
    if d.main:
        (out / "train_summary.json").write_text(json.dumps(asdict(result), indent=2))
    logger.close()
    if d.world > 1:
        dist.barrier()
        dist.destroy_process_group()
    return result
