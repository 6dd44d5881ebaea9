"""The five geometric losses of g_psi's training (paper Eq. 15-18; the self-collision term is
:meth:`.selfcollision.SelfCollisionModel.loss`), as pure functions on batched tensors."""
from __future__ import annotations

import torch

from .frames import PINCH_PAIRS


def direction_loss(dx: torch.Tensor, delta: torch.Tensor, eps: float = 1e-6) -> torch.Tensor:
    """Eq. 15: ``sum_i E[1 - dx_i . delta_i / (|dx_i| |delta_i| + eps)]`` for (B, K, 3) robot
    displacements ``dx`` and human nudges ``delta``: 0 when every direction agrees, 2 when opposite."""
    cos = (dx * delta).sum(-1) / (dx.norm(dim=-1) * delta.norm(dim=-1) + eps)
    return (1.0 - cos).sum(-1).mean()


def chamfer_distance(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Symmetric Chamfer distance of point sets (N, D) and (M, D): mean squared distance from each
    point to the nearest point of the other set, summed over both directions."""
    d2 = torch.cdist(a, b).square()
    return d2.min(dim=1).values.mean() + d2.min(dim=0).values.mean()


def coverage_loss(robot_kp: torch.Tensor, clouds: torch.Tensor) -> torch.Tensor:
    """Eq. 16: ``sum_i CD({x_i^R(g(X_m))}_m, P_i^R)`` for robot keypoints (B, K, 3) over a batch and
    reachable clouds (K, M, 3)."""
    return sum(chamfer_distance(robot_kp[:, i], clouds[i]) for i in range(robot_kp.shape[1]))


def flatness_loss(x_plus: torch.Tensor, x0: torch.Tensor, x_minus: torch.Tensor) -> torch.Tensor:
    """Eq. 17: ``sum_i E ||x_i(X+d) - 2 x_i(X) + x_i(X-d)||^2`` for (B, K, 3) robot keypoints."""
    return (x_plus - 2.0 * x0 + x_minus).square().sum(-1).sum(-1).mean()


def pinch_loss(human_kp: torch.Tensor, robot_kp: torch.Tensor, tau_h: float, tau_r: float,
               pairs: tuple[tuple[int, int], ...] = PINCH_PAIRS) -> torch.Tensor:
    """Eq. 18: ``sum_(i,j) 1[|x_i^H - x_j^H| < tau_h] max(0, |x_i^R - x_j^R| - tau_r)^2``, batch mean.

    ``human_kp``, ``robot_kp``: (B, 21, 3) in metres (any frames: only in-hand distances are used).
    """
    ia = torch.tensor([p[0] for p in pairs], device=human_kp.device)
    ib = torch.tensor([p[1] for p in pairs], device=human_kp.device)
    dh = (human_kp[:, ia] - human_kp[:, ib]).norm(dim=-1)
    dr = (robot_kp[:, ia] - robot_kp[:, ib]).norm(dim=-1)
    active = (dh < tau_h).to(dr.dtype)
    return (active * (dr - tau_r).clamp_min(0.0).square()).sum(-1).mean()


