"""The policy's processor: normalization from training-set statistics, and point selection.

:class:`NormalizationStats` is computed once over the training frames (:func:`compute_stats`) and
lives in the policy as buffers of :class:`Normalizer`, so it is saved inside every checkpoint and a
loaded policy normalizes exactly as in training. Normalized quantities:

- state, action: per joint ``(x - mean) / std`` (std floored, rad); the joint limits map through the
  same affine map, so the truncated-normal head is bounded by the limits in normalized units; joints
  that never move in the training actions are marked fixed (``action_active`` False);
- points (world frame, m): centred on the training clouds' mean point and divided by one isotropic
  scale (m) for the token position embedding; the set-abstraction geometry stays metric (centred).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

SEGMENT_IDS = {"TABLE": 0, "OBJECT": 1, "ROBOT": 2}
"""Per-point segment ids of the dataset (the values of ``synmandex_envs.observations.Segment``, mirrored
here so training needs no simulator import; a test checks they agree)."""
ROBOT = SEGMENT_IDS["ROBOT"]
NUM_SEGMENTS = len(SEGMENT_IDS)


@dataclass
class NormalizationStats:
    """Training-set statistics (float32 arrays). Units: rad for state/action/limits, m for points."""

    state_mean: np.ndarray
    state_std: np.ndarray
    action_mean: np.ndarray
    action_std: np.ndarray
    point_center: np.ndarray
    point_scale: float
    joint_low: np.ndarray
    joint_high: np.ndarray
    action_active: np.ndarray | None = None
    """bool per joint: False where every training action is the same (e.g. the idle arm of one-hand demos);
    such joints are predicted at their training value and left out of the likelihood"""

    def __post_init__(self):
        for name in ("state_mean", "state_std", "action_mean", "action_std", "point_center", "joint_low", "joint_high"):
            setattr(self, name, np.asarray(getattr(self, name), dtype=np.float32))
        if self.action_active is None:
            self.action_active = np.ones(self.action_mean.shape, dtype=bool)
        self.action_active = np.asarray(self.action_active, dtype=bool)
        self.point_scale = float(self.point_scale)
        dim = self.action_mean.shape
        for name in ("action_std", "joint_low", "joint_high"):
            if getattr(self, name).shape != dim:
                raise ValueError(f"NormalizationStats.{name} has shape {getattr(self, name).shape}, expected {dim}")
        if not np.all(self.joint_low < self.joint_high):
            bad = np.nonzero(~(self.joint_low < self.joint_high))[0].tolist()
            raise ValueError(f"joint limits need low < high; violated at joint(s) {bad}")
        if self.point_center.shape != (3,) or not self.point_scale > 0:
            raise ValueError(f"point_center must be (3,) and point_scale > 0, got {self.point_center.shape}, "
                             f"{self.point_scale}")


FIXED_JOINT_RANGE = 1e-6
"""rad: a joint whose training actions span less than this is fixed (not modelled)"""


def compute_stats(states: np.ndarray, actions: np.ndarray, point_clouds: np.ndarray, joint_limits: np.ndarray,
                  std_floor: float = 0.05) -> NormalizationStats:
    """Stats of training frames: ``states``/``actions (F, D)`` rad, ``point_clouds (F', N, 3)`` m (any subset
    of the frames), ``joint_limits (D, 2)`` rad. Stds are floored at ``std_floor`` (rad)."""
    states = np.asarray(states, dtype=np.float64)
    actions = np.asarray(actions, dtype=np.float64)
    pts = np.asarray(point_clouds, dtype=np.float64).reshape(-1, 3)
    limits = np.asarray(joint_limits, dtype=np.float64)
    if len(states) == 0 or len(pts) == 0:
        raise ValueError("compute_stats: no training frames")
    if limits.shape != (actions.shape[1], 2):
        raise ValueError(f"compute_stats: joint_limits {limits.shape} must be ({actions.shape[1]}, 2)")
    return NormalizationStats(
        state_mean=states.mean(0), state_std=np.maximum(states.std(0), std_floor),
        action_mean=actions.mean(0), action_std=np.maximum(actions.std(0), std_floor),
        point_center=pts.mean(0), point_scale=max(float(pts.std(0).mean()), 1e-3),
        joint_low=limits[:, 0], joint_high=limits[:, 1],
        action_active=(actions.max(0) - actions.min(0)) > FIXED_JOINT_RANGE)


class Normalizer(nn.Module):
    """The stats as buffers (saved in the policy's state_dict) and the normalization maps."""

    def __init__(self, action_dim: int = 36, state_dim: int = 36):
        super().__init__()
        for name, dim in (("state_mean", state_dim), ("state_std", state_dim), ("action_mean", action_dim),
                          ("action_std", action_dim), ("joint_low", action_dim), ("joint_high", action_dim)):
            self.register_buffer(name, torch.zeros(dim) if "mean" in name or "low" in name else torch.ones(dim))
        self.register_buffer("action_active", torch.ones(action_dim, dtype=torch.bool))
        self.register_buffer("point_center", torch.zeros(3))
        self.register_buffer("point_scale", torch.ones(()))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    def fit(self, stats: NormalizationStats) -> "Normalizer":
        """Copy ``stats`` into the buffers (shapes must match the policy's dims)."""
        for name in ("state_mean", "state_std", "action_mean", "action_std", "joint_low", "joint_high", "point_center"):
            value = torch.as_tensor(getattr(stats, name))
            buf = getattr(self, name)
            if value.shape != buf.shape:
                raise ValueError(f"stats {name} has shape {tuple(value.shape)}, the policy expects {tuple(buf.shape)}")
            buf.copy_(value)
        self.point_scale.fill_(stats.point_scale)
        active = torch.as_tensor(stats.action_active, dtype=torch.bool)
        if active.shape != self.action_active.shape:
            raise ValueError(f"stats action_active has shape {tuple(active.shape)}, expected {tuple(self.action_active.shape)}")
        self.action_active.copy_(active)
        self.fitted.fill_(True)
        return self

    def stats(self) -> NormalizationStats:
        """The buffers back as :class:`NormalizationStats`."""
        get = lambda n: getattr(self, n).detach().cpu().numpy()  # noqa: E731
        return NormalizationStats(get("state_mean"), get("state_std"), get("action_mean"), get("action_std"),
                                  get("point_center"), float(self.point_scale), get("joint_low"), get("joint_high"),
                                  get("action_active"))

    def norm_state(self, q: torch.Tensor) -> torch.Tensor:
        return (q - self.state_mean) / self.state_std

    def norm_action(self, a: torch.Tensor) -> torch.Tensor:
        return (a - self.action_mean) / self.action_std

    def unnorm_action(self, a: torch.Tensor) -> torch.Tensor:
        return a * self.action_std + self.action_mean

    def action_bounds(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Joint limits in normalized action units, ``(D,)`` each."""
        return self.norm_action(self.joint_low), self.norm_action(self.joint_high)

    def centre_points(self, xyz: torch.Tensor) -> torch.Tensor:
        """World points (m) -> centred points (m)."""
        return xyz - self.point_center

    def scale_points(self, centred: torch.Tensor) -> torch.Tensor:
        """Centred points (m) -> unitless normalized points."""
        return centred / self.point_scale


def select_points(xyz: torch.Tensor, segment: torch.Tensor, keep_robot: bool, n_out: int,
                  generator: torch.Generator | None = None, shuffle: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
    """Fixed-size point sets from clouds ``xyz (B, N, 3)`` with ``segment (B, N)`` ids.

    Drops ROBOT points unless ``keep_robot``; of the kept points takes ``n_out``: evenly strided when
    more are kept (a random subset when ``shuffle``), each kept point repeated cyclically when fewer
    (a repeated point changes neither FPS coverage nor a max-pool). Raises when a cloud keeps none.
    """
    b, n, _ = xyz.shape
    keep = torch.ones(b, n, dtype=torch.bool, device=xyz.device) if keep_robot else segment != ROBOT
    count = keep.sum(dim=1)
    if bool((count == 0).any()):
        bad = torch.nonzero(count == 0).flatten().tolist()
        raise ValueError(f"select_points: cloud(s) {bad} have no points left (keep_robot={keep_robot})")
    if keep_robot and n == n_out and not shuffle:
        return xyz, segment
    if shuffle:
        key = torch.rand(b, n, device=xyz.device, generator=generator)
    else:
        key = torch.arange(n, device=xyz.device, dtype=torch.float32).expand(b, n) / n
    key = torch.where(keep, key, key + 2.0)  # kept points first, in key order
    order = torch.argsort(key, dim=1)
    j = torch.arange(n_out, device=xyz.device).expand(b, n_out)
    c = count.unsqueeze(1)
    pos = torch.where(c >= n_out, (j * c) // n_out, j % c)
    idx = torch.gather(order, 1, pos)
    return torch.gather(xyz, 1, idx.unsqueeze(-1).expand(-1, -1, 3)), torch.gather(segment, 1, idx)
