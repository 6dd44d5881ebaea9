"""Training loop for SynManDex-Human (the pre-grasp DDPM of :mod:`diffusion`).

``train_prior(vectors, labels, bps, cfg, train_cfg)`` fits the normalisers on the training data and
minimises Eq. 14 with AdamW and an exponential moving average (EMA) of the weights, whose copy is
returned (EMA weights sample better than the raw ones). ``train_from_records`` builds the arrays from
``HumanPreGrasp`` records and a BPS encoder, one BPS code per object, and writes a checkpoint.
"""
from __future__ import annotations

import copy
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch

from .diffusion import DiffusionConfig, DiffusionError, PreGraspDiffusion, records_to_vectors, save_checkpoint
from .records import HumanPreGrasp

__all__ = ["TrainConfig", "TrainResult", "train_prior", "train_from_records"]


@dataclass
class TrainConfig:
    steps: int = 20000
    batch_size: int = 256
    lr: float = 1e-3
    weight_decay: float = 1e-4
    ema_decay: float = 0.995
    warmup: int = 200
    seed: int = 0
    log_every: int = 500


@dataclass
class TrainResult:
    model: PreGraspDiffusion  # EMA weights, eval mode
    losses: list[float]  # mean loss per log interval
    seconds: float


def train_prior(
    vectors: np.ndarray | torch.Tensor,
    labels: np.ndarray | torch.Tensor,
    bps: np.ndarray | torch.Tensor,
    cfg: DiffusionConfig | None = None,
    train_cfg: TrainConfig | None = None,
    device: torch.device | str = "cpu",
    log: Callable[[str], None] | None = None,
) -> TrainResult:
    """Train on N examples: vectors (N,29) SI units, labels (N,11), bps (N,bps_dim) (one code per example)."""
    tc = train_cfg or TrainConfig()
    x = torch.as_tensor(np.asarray(vectors), dtype=torch.float32, device=device)
    lab = torch.as_tensor(np.asarray(labels), dtype=torch.float32, device=device)
    code = torch.as_tensor(np.asarray(bps), dtype=torch.float32, device=device)
    if not (x.shape[0] == lab.shape[0] == code.shape[0]) or x.shape[0] < 2:
        raise DiffusionError(f"need matching N>=2 rows, got {x.shape[0]}, {lab.shape[0]}, {code.shape[0]}")
    # One code per object, not per record: the object MLP runs on the K distinct codes each step.
    table, obj_of = torch.unique(code, dim=0, return_inverse=True)
    cfg = cfg or DiffusionConfig(bps_dim=code.shape[1])
    if cfg.bps_dim != code.shape[1]:
        raise DiffusionError(f"cfg.bps_dim={cfg.bps_dim} but bps codes have {code.shape[1]} dims")
    torch.manual_seed(tc.seed)
    gen = torch.Generator(device=device).manual_seed(tc.seed)
    model = PreGraspDiffusion(cfg).to(device)
    model.fit_normalizers(x, code)
    ema = copy.deepcopy(model).eval()
    # fused: one pass over all parameters (the default per-tensor AdamW took ~0.05 s of a ~0.4 s CPU step).
    opt = torch.optim.AdamW(model.net.parameters(), lr=tc.lr, weight_decay=tc.weight_decay, fused=True)
    ema_params, model_params = list(ema.net.parameters()), list(model.net.parameters())
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt,
        lambda s: min(1.0, (s + 1) / max(1, tc.warmup)) * 0.5 * (1 + np.cos(np.pi * min(s, tc.steps) / tc.steps)),
    )
    n = x.shape[0]
    losses, running = [], []
    t0 = time.perf_counter()
    model.train()
    for step in range(tc.steps):
        idx = torch.randint(0, n, (tc.batch_size,), device=device, generator=gen)
        # The object MLP runs on the batch's distinct codes only (yaw-augmented table-frame training
        # has more codes than a batch has rows).
        used, inv = torch.unique(obj_of[idx], return_inverse=True)
        loss = model.loss(x[idx], table[used], lab[idx], generator=gen, obj_index=inv)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.net.parameters(), 1.0)
        opt.step()
        sched.step()
        with torch.no_grad():
            d = min(tc.ema_decay, (1 + step) / (10 + step))  # short EMA early so the copy tracks the start
            torch._foreach_lerp_(ema_params, model_params, 1 - d)
        running.append(loss.item())
        if (step + 1) % tc.log_every == 0 or step + 1 == tc.steps:
            losses.append(float(np.mean(running)))
            running = []
            if log:
                log(f"step {step + 1}/{tc.steps} loss {losses[-1]:.4f}")
    ema.normalizer.load_state_dict(model.normalizer.state_dict())
    ema.bps_norm.load_state_dict(model.bps_norm.state_dict())
    return TrainResult(model=ema.eval(), losses=losses, seconds=time.perf_counter() - t0)


def train_from_records(
    records: Sequence[HumanPreGrasp],
    bps_codes: dict[str, np.ndarray],
    out_path: str | Path | None = None,
    cfg: DiffusionConfig | None = None,
    train_cfg: TrainConfig | None = None,
    device: torch.device | str = "cpu",
    log: Callable[[str], None] | None = None,
    code_keys: Sequence[str] | None = None,
    extra: dict | None = None,
) -> TrainResult:
    """Train on corpus records; ``bps_codes`` maps a key -> BPS code, record i uses
    ``bps_codes[code_keys[i]]`` (default: its object_id). Writes a checkpoint if asked, its ``extra``
    updated with ``extra`` (e.g. the frame the records and codes are in)."""
    keys = [r.object_id for r in records] if code_keys is None else list(code_keys)
    if len(keys) != len(records):
        raise DiffusionError(f"{len(keys)} code keys for {len(records)} records")
    missing = sorted(set(keys) - set(bps_codes))
    if missing:
        raise DiffusionError(f"no BPS code for objects {missing[:5]}{'...' if len(missing) > 5 else ''}")
    h, lab = records_to_vectors(records)
    code = np.stack([np.asarray(bps_codes[k], dtype=np.float32) for k in keys])
    cfg = cfg or DiffusionConfig(bps_dim=code.shape[1])
    res = train_prior(h, lab, code, cfg, train_cfg, device=device, log=log)
    if out_path is not None:
        save_checkpoint(
            out_path,
            res.model,
            extra={
                "train_config": asdict(train_cfg or TrainConfig()),
                "n_records": len(records),
                "object_ids": sorted(bps_codes),
                "final_loss": res.losses[-1] if res.losses else float("nan"),
                # (side, grasp type, role, count) seen in training: sample_prior draws unspecified labels from it.
                "label_combos": [[*k, v] for k, v in sorted(
                    Counter((r.side, r.grasp_type, r.hand_role) for r in records).items())],
            } | dict(extra or {}),
        )
    return res
