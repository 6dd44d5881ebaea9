"""PointNet++ set abstraction (Qi et al. 2017) in plain torch: FPS, ball query, grouping, shared MLPs.

Batched over ``(B, N, 3)`` clouds on any ``device``; no custom CUDA ops. Coordinates are whatever
frame the caller uses (the policy feeds normalized world-frame points, see ``processor.py``); radii
are in the same units.

Farthest-point sampling has two back ends with identical results (start index 0, ties aside):
``torch`` (a vectorized loop over the samples, batched over clouds; the only choice on CUDA) and
``fpsample`` (the PyPI C++ library, one cloud at a time on the CPU), which is much faster at the
small CPU batches of closed-loop control. ``fps_backend="auto"`` takes fpsample for CPU tensors when
it is installed, torch otherwise (figures: ``benchmarks/policy.py``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

try:  # optional, CPU only
    import fpsample as _fpsample
except ImportError:  # pragma: no cover - depends on the environment
    _fpsample = None

FPS_BACKENDS = ("auto", "torch", "fpsample")


def fpsample_available() -> bool:
    """True when the ``fpsample`` package can be imported."""
    return _fpsample is not None


def farthest_point_sample_torch(xyz: torch.Tensor, npoint: int) -> torch.Tensor:
    """Indices ``(B, npoint)`` of farthest-point samples of ``xyz (B, N, 3)``, starting at point 0."""
    b, n, _ = xyz.shape
    idx = torch.empty(b, npoint, dtype=torch.long, device=xyz.device)
    dist = torch.full((b, n), float("inf"), dtype=xyz.dtype, device=xyz.device)
    farthest = torch.zeros(b, 1, dtype=torch.long, device=xyz.device)
    for i in range(npoint):
        idx[:, i : i + 1] = farthest
        centre = torch.gather(xyz, 1, farthest.unsqueeze(-1).expand(b, 1, 3))
        dist = torch.minimum(dist, (xyz - centre).square().sum(-1))
        farthest = dist.argmax(dim=1, keepdim=True)
    return idx


def farthest_point_sample_fpsample(xyz: torch.Tensor, npoint: int) -> torch.Tensor:
    """Same as :func:`farthest_point_sample_torch` via ``fpsample.fps_sampling`` (CPU tensors only)."""
    if _fpsample is None:
        raise RuntimeError("fps_backend='fpsample' needs the fpsample package (pip install fpsample)")
    if xyz.device.type != "cpu":
        raise ValueError(f"fps_backend='fpsample' runs on the CPU; got a tensor on {xyz.device}")
    clouds = xyz.detach().float().numpy()
    out = np.stack([_fpsample.fps_sampling(c, npoint, start_idx=0) for c in clouds]).astype(np.int64)
    return torch.from_numpy(out)


def farthest_point_sample(xyz: torch.Tensor, npoint: int, backend: str = "auto") -> torch.Tensor:
    """Farthest-point sample indices ``(B, npoint)`` of ``xyz (B, N, 3)`` (no gradient)."""
    if xyz.ndim != 3 or xyz.shape[-1] != 3:
        raise ValueError(f"farthest_point_sample: xyz must be (B, N, 3), got {tuple(xyz.shape)}")
    if not 1 <= npoint <= xyz.shape[1]:
        raise ValueError(f"farthest_point_sample: npoint {npoint} must be in [1, N={xyz.shape[1]}]")
    if backend not in FPS_BACKENDS:
        raise ValueError(f"unknown fps backend {backend!r}; use one of {FPS_BACKENDS}")
    if backend == "auto":
        backend = "fpsample" if (_fpsample is not None and xyz.device.type == "cpu") else "torch"
    with torch.no_grad():
        if backend == "fpsample":
            return farthest_point_sample_fpsample(xyz, npoint)
        return farthest_point_sample_torch(xyz.float(), npoint)


def gather_points(values: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """``values (B, N, C)`` at ``idx (B, ...)`` -> ``(B, ..., C)``."""
    b, c = values.shape[0], values.shape[-1]
    flat = idx.reshape(b, -1)
    out = torch.gather(values, 1, flat.unsqueeze(-1).expand(-1, -1, c))
    return out.reshape(*idx.shape, c)


def ball_query(xyz: torch.Tensor, centres: torch.Tensor, radius: float, nsample: int) -> torch.Tensor:
    """Neighbour indices ``(B, S, nsample)`` of each centre ``(B, S, 3)`` among ``xyz (B, N, 3)``.

    The ``nsample`` nearest points within ``radius``; slots beyond the in-radius count repeat the
    nearest point (as PointNet++ repeats its first hit). The centres are points of ``xyz`` (FPS
    output), so the nearest point is in the ball and every group is non-empty.
    """
    k = min(nsample, xyz.shape[1])
    with torch.no_grad():
        c, x = centres.float(), xyz.float()
        c_sq = c.square().sum(-1, keepdim=True)
        # |x|^2 - 2 c.x as ONE batched matmul of augmented coordinates [-2c, 1] . [x, |x|^2]: no (B, S, N) add or
        # copy; |c|^2 is constant along a row, so the ranking is that of the squared distance, added back below
        c_aug = torch.cat([-2.0 * c, torch.ones_like(c_sq)], dim=-1)
        x_aug = torch.cat([x, x.square().sum(-1, keepdim=True)], dim=-1)
        d2_shift = torch.bmm(c_aug, x_aug.transpose(1, 2))
        dist, idx = torch.topk(d2_shift, k, dim=-1, largest=False, sorted=True)
        idx = torch.where(dist + c_sq <= radius * radius, idx, idx[..., :1].expand_as(idx))
        if k < nsample:
            idx = torch.cat([idx, idx[..., :1].expand(*idx.shape[:-1], nsample - k)], dim=-1)
    return idx


class RowLinear(nn.Linear):
    """``nn.Linear`` without bias on channels-last rows, as ``x @ W^T``: autograd then forms the weight gradient
    as ``x^T @ grad`` ((in, rows) @ (rows, out)), which measured ~10x faster on the CPU than nn.Linear's
    ``grad^T @ x`` for 131k rows of 6 channels (same values, same state_dict)."""

    def __init__(self, in_features: int, out_features: int):
        super().__init__(in_features, out_features, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # a contiguous (in, out) copy: mm's backward lays the weight gradient out like that operand, so it takes
        # the fast x^T @ grad form (on a transposed view it would compute (grad^T @ x)^T)
        return torch.matmul(x, self.weight.t().contiguous())


@dataclass
class SetAbstractionConfig:
    """One set-abstraction level: ``npoint`` FPS centres, ball of ``radius``, ``nsample`` neighbours, MLP widths."""

    npoint: int
    radius: float
    nsample: int
    mlp: list[int] = field(default_factory=lambda: [64, 64, 128])


class SetAbstraction(nn.Module):
    """FPS -> ball query -> group (relative xyz / radius + features) -> shared MLP -> max over the group."""

    def __init__(self, cfg: SetAbstractionConfig, in_channels: int, fps_backend: str = "auto"):
        super().__init__()
        if cfg.npoint < 1 or cfg.nsample < 1 or cfg.radius <= 0 or not cfg.mlp:
            raise ValueError(f"bad set-abstraction config {cfg}")
        self.cfg = cfg
        self.fps_backend = fps_backend
        layers: list[nn.Module] = []
        width = in_channels + 3
        for out in cfg.mlp:
            # the shared MLP as Linear on channels-last rows (measured faster on CPU than a 1x1 Conv2d)
            layers += [RowLinear(width, out), nn.BatchNorm1d(out), nn.ReLU(inplace=True)]
            width = out
        self.mlp = nn.Sequential(*layers)
        self.out_channels = width

    def forward(self, xyz: torch.Tensor, features: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        """``xyz (B, N, 3)``, ``features (B, N, C)`` -> centres ``(B, S, 3)``, features ``(B, S, C_out)``."""
        npoint = min(self.cfg.npoint, xyz.shape[1])
        centre_idx = farthest_point_sample(xyz, npoint, self.fps_backend).to(xyz.device)
        centres = gather_points(xyz, centre_idx)
        group_idx = ball_query(xyz, centres, self.cfg.radius, self.cfg.nsample)
        local = (gather_points(xyz, group_idx) - centres.unsqueeze(2)) / self.cfg.radius  # (B, S, K, 3)
        if features is not None:
            local = torch.cat([local, gather_points(features, group_idx)], dim=-1)
        b, s, k, c = local.shape
        out = self.mlp(local.reshape(b * s * k, c)).view(b, s, k, -1)
        # max with indices: its backward scatters into the argmax slots, much cheaper than amax's tie-splitting
        # (eq + sum + mul over the whole group tensor); the weight gradients are the same, since tied slots
        # hold identical rows (a repeated neighbour) or sit behind a ReLU at 0
        return centres, out.max(dim=2).values


class PointNet2Encoder(nn.Module):
    """Stacked set-abstraction levels: ``(B, N, 3)`` points + ``(B, N, C)`` features -> ``(B, S, C_out)`` tokens."""

    def __init__(self, levels: list[SetAbstractionConfig], in_channels: int, fps_backend: str = "auto"):
        super().__init__()
        if not levels:
            raise ValueError("PointNet2Encoder needs at least one set-abstraction level")
        mods = []
        width = in_channels
        for cfg in levels:
            mods.append(SetAbstraction(cfg, width, fps_backend))
            width = mods[-1].out_channels
        self.levels = nn.ModuleList(mods)
        self.out_channels = width

    def forward(self, xyz: torch.Tensor, features: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns the last level's centres ``(B, S, 3)`` and features ``(B, S, out_channels)``."""
        for level in self.levels:
            xyz, features = level(xyz, features)
        return xyz, features
