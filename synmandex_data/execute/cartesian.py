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


@functools.lru_cache(maxsize=2)
def _arm(side: str):
    from . import ur5e_analytic

    return ur5e_analytic.UR5eGeometry.from_spec(side)


@functools.lru_cache(maxsize=1)
def _joint_limits() -> tuple[np.ndarray, np.ndarray]:
    kin = _kinematics("cpu")
    return kin.lower.cpu().numpy().astype(np.float64), kin.upper.cpu().numpy().astype(np.float64)


def _rot_err(r: np.ndarray, r_goal: np.ndarray) -> np.ndarray:
    """Rotation error vector (3,) (axis * angle, small-angle form of the log map), world frame."""
    e = r_goal @ r.T
    return 0.5 * np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]])


def _fk_jacobian(g, q6: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World hand-root pose (4, 4) and geometric Jacobian (6, 6) [linear; angular] of one UR5e arm."""
    from .ur5e_analytic import _dh, _params

    pose = g.world_from_dh0.copy()
    axes, origins = [], []
    for i, (d, a, alpha) in enumerate(_params(g)):
        axes.append(pose[:3, 2].copy())
        origins.append(pose[:3, 3].copy())
        pose = pose @ _dh(np.array([q6[i]]), d, a, alpha)[0]
    tool = pose @ g.dh6_from_tool
    z, o = np.array(axes), np.array(origins)
    return tool, np.concatenate([np.cross(z, tool[:3, 3] - o).T, z.T])


def straight_move(q_start: np.ndarray, goals: dict[str, np.ndarray], steps: int = 8, iters: int = 6,
                  damping: float = 1e-3, rot_weight: float = 0.3, device: str = "cpu") -> CartesianMove:
    """Move each side's hand root from its pose at ``q_start`` (36,) to ``goals[side]`` (4, 4) in a
    straight line (``steps`` waypoints, ``iters`` damped Gauss-Newton steps each), solving only that
    side's 6 arm joints (clamped to limits). The sides are independent problems (each hand's pose depends
    on its own arm only); they are solved in float64 numpy with the UR5e's closed-form FK and geometric
    Jacobian (:mod:`.ur5e_analytic`: 6 x 6 problems, where batched torch costs far more than it saves).
    ``device`` is accepted for the callers' symmetry and not used."""
    del device
    lower, upper = _joint_limits()
    q = np.asarray(q_start, dtype=np.float64).copy()
    goal = {s: np.asarray(g, dtype=np.float64) for s, g in goals.items()}
    arms = {s: hand_slices(s)[0] for s in goals}
    start = {s: _fk_jacobian(_arm(s), q[arms[s]])[0][:3, 3] for s in goals}
    path = []
    for k in range(1, steps + 1):
        frac = k / steps
        for s, sl in arms.items():
            wp = start[s] + frac * (goal[s][:3, 3] - start[s])
            for _ in range(iters):
                q[sl] = _dls_step(_arm(s), q[sl], wp, goal[s][:3, :3], lower[sl], upper[sl], damping, rot_weight)
        path.append(q.copy())
    pos_err, rot_err = {}, {}
    for s, sl in arms.items():
        tool = _fk_jacobian(_arm(s), q[sl])[0]
        pos_err[s] = float(np.linalg.norm(tool[:3, 3] - goal[s][:3, 3]))
        rot_err[s] = float(np.linalg.norm(_rot_err(tool[:3, :3], goal[s][:3, :3])))
    return CartesianMove(np.stack(path), pos_err, rot_err)


def _dls_step(g, q6, pos_goal, rot_goal, lower, upper, damping, rot_weight) -> np.ndarray:
    """One damped Gauss-Newton step of the residual [p - p_goal; -w log(R_goal R^T)] on one arm."""
    tool, jac = _fk_jacobian(g, q6)
    r = np.concatenate([tool[:3, 3] - pos_goal, -rot_weight * _rot_err(tool[:3, :3], rot_goal)])
    jac = jac.copy()
    jac[3:] *= rot_weight  # d(-w log(R_goal R^T))/dq = w J_angular (small-angle)
    h = jac.T @ jac + damping * np.eye(6)
    dq = -np.linalg.solve(h, jac.T @ r)
    return np.minimum(np.maximum(q6 + dq, lower), upper)
