"""Human motion for g_psi: the real keypoint file (found, loaded, mirrored) and the v1 synthesizer."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch

REAL_MOTION_ENV = "SYNMANDEX_HUMAN_MOTION"
REAL_MOTION_NAME = "human_hand_keypoints_mediapipe_right.npy"


class MotionError(ValueError):
    """A motion file that is not (T, 21, 3) keypoints."""


def find_real_motion() -> Path | None:
    """The real human keypoint motion file: ``$SYNMANDEX_HUMAN_MOTION``, else ``../shared/data/...``
    beside the checkout; ``None`` when neither exists (training then uses synthesized motion only)."""
    env = os.environ.get(REAL_MOTION_ENV)
    if env:
        return Path(env) if Path(env).is_file() else None
    shared = os.environ.get("SYNMANDEX_SHARED_DIR")
    root = Path(shared) if shared else Path(__file__).resolve().parents[3] / "shared"
    cand = root / "data" / REAL_MOTION_NAME
    return cand if cand.is_file() else None


def load_motion(path: str | Path, side: str = "right", source_side: str = "right") -> np.ndarray:
    """Read a (T, 21, 3) keypoint array (m); mirror it (x -> -x) when ``side`` differs from ``source_side``."""
    arr = np.load(path).astype(np.float32)
    if arr.ndim != 3 or arr.shape[1:] != (21, 3):
        raise MotionError(f"{path}: expected (T, 21, 3) keypoints, got {arr.shape}")
    if side != source_side:
        arr = arr * np.array([-1.0, 1.0, 1.0], dtype=np.float32)
    return arr


def synthesize_human_motion(n: int, side: str = "right", synergy_fraction: float = 0.5, seed: int = 0,
                            device: str | torch.device = "cpu") -> torch.Tensor:
    """(n, 21, 3) human keypoints (m, hand frame) from the human hand model with joint angles sampled
    over its ranges: a ``1 - synergy_fraction`` share independently uniform, the rest along a shared
    flexion level plus noise (fists, pinches, half-open hands), with hand scales in [0.85, 1.15]."""
    from synmandex_data.human_prior.hand_model import JOINT_LOWER, JOINT_UPPER, HandModel

    gen = torch.Generator(device="cpu").manual_seed(seed)
    lo, hi = JOINT_LOWER, JOINT_UPPER
    u = torch.rand(n, lo.numel(), generator=gen)
    n_syn = int(round(n * synergy_fraction))
    level = torch.rand(n_syn, 1, generator=gen)
    noise = 0.15 * torch.randn(n_syn, lo.numel(), generator=gen)
    # Flexion level maps the hand from flat (angle 0) to the upper flexion limit; abduction stays mid.
    zero_frac = (0.0 - lo) / (hi - lo)
    syn = zero_frac + level * (1.0 - zero_frac) + noise
    abd = torch.arange(lo.numel()) % 4 == 1
    syn[:, abd] = 0.5 + 0.2 * torch.randn(n_syn, int(abd.sum()), generator=gen)
    u[:n_syn] = syn.clamp(0.0, 1.0)
    theta = lo + (hi - lo) * u
    scale = 0.85 + 0.3 * torch.rand(n, generator=gen)
    model = HandModel(device=device)
    with torch.no_grad():
        return model.keypoints(theta.to(device), scale=scale.to(device), side=side)


