"""Short straight-line wrist moves from a solved configuration (pre-grasp back-off, lift).

The grasp configuration comes from the global IK (:mod:`.ik`). The pre-grasp (a few cm back along
the approach) and the lift (15 cm up) are small moves of the same arm from there, so they are
solved locally: the hand root's world translation is interpolated in ``steps`` waypoints (rotation
held), and each waypoint runs damped-least-squares iterations on the moving arms' joints starting
from the previous one. Staying on the grasp's IK branch is the point: a fresh global solve may pick
another elbow or wrist branch and the joint-space interpolation between them would sweep the arm
through the object.

Frames: world (z up), metres; configurations 36-D in ``BIMANUAL_JOINT_NAMES`` order (rad).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import torch

from .phases import hand_slices


@dataclass
class CartesianMove:
    """Result of :func:`straight_move`: ``path`` (steps, 36) configurations (last = the goal's),
    final position / rotation error per side (m / rad)."""

    path: np.ndarray
    pos_err: dict[str, float]
    rot_err: dict[str, float]

    @property
    def q(self) -> np.ndarray:
        return self.path[-1]


@functools.lru_cache(maxsize=2)
def _kinematics(device: str):
    from synmandex_envs.robots.bimanual import bimanual_spec
    from synmandex_envs.robots.kinematics import HandKinematics

    return HandKinematics(bimanual_spec(), device=device, dtype=torch.float64, surface_points_per_link=0)


def _rot_err(r: torch.Tensor, r_goal: torch.Tensor) -> torch.Tensor:
    """Rotation error vector (3,) (axis * angle, small-angle form of the log map), world frame."""
    e = r_goal @ r.T
    return 0.5 * torch.stack([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])


def straight_move(q_start: np.ndarray, goals: dict[str, np.ndarray], steps: int = 8, iters: int = 6,
                  damping: float = 1e-3, rot_weight: float = 0.3, device: str = "cpu") -> CartesianMove:
    """Move each side's hand root from its pose at ``q_start`` (36,) to ``goals[side]`` (4, 4) in a
    straight line (``steps`` waypoints), solving only that side's 6 arm joints (clamped to limits)."""
    kin = _kinematics(device)
    links = {s: kin.link_index(f"{s}_hand_link") for s in goals}
    arm_idx = torch.cat([torch.arange(36)[hand_slices(s)[0]] for s in goals])
    q = torch.as_tensor(np.asarray(q_start, dtype=np.float64), device=device).clone()
    start = kin.link_poses(q[None])[0]
    goal_t = {s: torch.as_tensor(np.asarray(g, dtype=np.float64), device=device) for s, g in goals.items()}
    path = []
    for k in range(1, steps + 1):
        frac = k / steps
        wp = {s: start[links[s], :3, 3] + frac * (goal_t[s][:3, 3] - start[links[s], :3, 3]) for s in goals}
        for _ in range(iters):
            q = _dls_step(kin, q, arm_idx, links, wp, {s: goal_t[s][:3, :3] for s in goals}, damping, rot_weight)
        path.append(q.detach().cpu().numpy().copy())
    poses = kin.link_poses(q[None])[0]
    pos_err = {s: float((poses[links[s], :3, 3] - goal_t[s][:3, 3]).norm()) for s in goals}
    rot_err = {s: float(_rot_err(poses[links[s], :3, :3], goal_t[s][:3, :3]).norm()) for s in goals}
    return CartesianMove(np.stack(path), pos_err, rot_err)


def _dls_step(kin, q, arm_idx, links, pos_goal, rot_goal, damping, rot_weight, eps: float = 1e-6):
    """One damped Gauss-Newton step; the Jacobian by central differences in ONE batched FK call."""
    n = len(arm_idx)
    batch = q[None].repeat(2 * n + 1, 1)
    rows = torch.arange(n, device=q.device)
    batch[1 + rows, arm_idx] += eps
    batch[1 + n + rows, arm_idx] -= eps
    poses = kin.link_poses(batch)
    res = []
    for s, li in links.items():
        res.append(poses[:, li, :3, 3] - pos_goal[s])
        res.append(torch.stack([-rot_weight * _rot_err(r, rot_goal[s]) for r in poses[:, li, :3, :3]]))
    res = torch.cat(res, dim=1)  # (2n+1, 6 * sides)
    r = res[0]
    jac = ((res[1:1 + n] - res[1 + n:]) / (2 * eps)).T  # (6 * sides, n)
    h = jac.T @ jac + damping * torch.eye(n, dtype=q.dtype, device=q.device)
    dq = -torch.linalg.solve(h, jac.T @ r)
    out = q.clone()
    out[arm_idx] = torch.minimum(torch.maximum(q[arm_idx] + dq, kin.lower[arm_idx]), kin.upper[arm_idx])
    return out
