"""Scripted task transitions as ``pd_joint_pos`` target sequences (20 Hz rows, 36-D, rad).

A transition starts from the hold configuration of an admitted grasp-and-lift plan (its last action
row: arms at the lifted pose, fingers at the squeezed targets) and chains primitives:

- :meth:`MotionBuilder.move` / :meth:`translate`: straight-line wrist moves of some hands (rotation
  held), solved on the grasp's IK branch by :func:`synmandex_data.execute.cartesian.straight_move`
  and resampled to the control rate with a smoothstep time law (zero end speeds);
- :meth:`MotionBuilder.set_fingers`: one hand's fingers from their targets to other targets (open);
- :meth:`MotionBuilder.hold`: the current targets held.

:class:`Sequence` concatenates primitives and remembers where each named segment starts.
Frames: world (z up), metres; joint order ``BIMANUAL_JOINT_NAMES``.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import torch

from synmandex_data.execute.cartesian import straight_move
from synmandex_data.execute.phases import hand_slices, resample


class MotionError(ValueError):
    """A transition that cannot be built (bad steps, unreachable wrist move)."""


@functools.lru_cache(maxsize=2)
def _kinematics(device: str):
    from synmandex_envs.robots.bimanual import bimanual_spec
    from synmandex_envs.robots.kinematics import HandKinematics

    return HandKinematics(bimanual_spec(), device=device, dtype=torch.float64, surface_points_per_link=0)


def smooth_resample(q0: np.ndarray, waypoints: np.ndarray, steps: int) -> np.ndarray:
    """``steps`` rows along the polyline ``q0 -> waypoints[0] -> ... -> waypoints[-1]`` (uniform in
    waypoint index), timed by smoothstep; the last row is exactly ``waypoints[-1]``."""
    if steps < 1:
        raise MotionError(f"steps must be >= 1, got {steps}")
    return resample(q0, waypoints, steps)


@dataclass
class MotionBuilder:
    """Builds transition primitives. Wrist moves use at least ``waypoints`` IK waypoints, at most
    ``waypoint_spacing`` m apart; ``max_wrist_err`` (m): a move that ends farther than this from its
    goal raises :class:`MotionError` (outside the arm's reach or limits)."""

    device: str = "cpu"
    waypoints: int = 8
    waypoint_spacing: float = 0.02
    max_wrist_err: float = 0.01

    def __post_init__(self):
        from synmandex_envs.robots.bimanual import hand_spec

        self.kin = _kinematics(self.device)
        self.open_hands = {s: hand_spec(s).open_pose_vector() for s in ("left", "right")}
        self.lower = self.kin.lower.cpu().numpy().astype(np.float64)
        self.upper = self.kin.upper.cpu().numpy().astype(np.float64)

    def hand_root(self, q: np.ndarray, side: str) -> np.ndarray:
        """World-from-root (4, 4) of ``side``'s hand root link at ``q`` (36,)."""
        poses = self.kin.link_poses(torch.as_tensor(np.asarray(q, dtype=np.float64), device=self.device)[None])[0]
        return poses[self.kin.link_index(f"{side}_hand_link")].cpu().numpy()

    def move(self, q: np.ndarray, goals: dict[str, np.ndarray], steps: int) -> np.ndarray:
        """(steps, 36) rows moving each side's hand root to ``goals[side]`` (4, 4) in a straight line;
        fingers keep their targets of ``q``."""
        dist = max(float(np.linalg.norm(np.asarray(g)[:3, 3] - self.hand_root(q, s)[:3, 3])) for s, g in goals.items())
        n = max(self.waypoints, int(np.ceil(dist / self.waypoint_spacing)))  # long carries: more, closer waypoints
        res = straight_move(np.asarray(q, dtype=np.float64), goals, steps=n, device=self.device)
        worst = max(res.pos_err.values())
        if worst > self.max_wrist_err:
            raise MotionError(f"wrist move ends {worst * 100:.1f} cm from its goal (sides {sorted(goals)})")
        path = res.path.copy()
        for side in ("left", "right"):
            path[:, hand_slices(side)[1]] = np.asarray(q)[hand_slices(side)[1]]
        return smooth_resample(q, path, steps)

    def translate(self, q: np.ndarray, sides, delta, steps: int) -> np.ndarray:
        """(steps, 36): the hand roots of ``sides`` moved by ``delta`` (3,) m in the world."""
        goals = {}
        for s in sides:
            tf = self.hand_root(q, s)
            tf[:3, 3] += np.asarray(delta, dtype=np.float64)
            goals[s] = tf
        return self.move(q, goals, steps)

    def set_fingers(self, q: np.ndarray, side: str, fingers: np.ndarray, steps: int) -> np.ndarray:
        """(steps, 36): ``side``'s 12 finger targets from those of ``q`` to ``fingers`` (rad)."""
        goal = np.asarray(q, dtype=np.float64).copy()
        goal[hand_slices(side)[1]] = np.clip(fingers, self.lower[hand_slices(side)[1]], self.upper[hand_slices(side)[1]])
        return smooth_resample(q, goal[None], steps)

    def open_hand(self, q: np.ndarray, side: str, steps: int) -> np.ndarray:
        """(steps, 36): ``side``'s fingers to the hand's open pre-grasp pose."""
        return self.set_fingers(q, side, self.open_hands[side], steps)

    @staticmethod
    def hold(q: np.ndarray, steps: int) -> np.ndarray:
        return np.repeat(np.asarray(q, dtype=np.float64)[None], int(steps), 0)


@dataclass
class Sequence:
    """Concatenated primitives: ``rows`` (T, 36), ``bounds`` (segment name -> first row)."""

    q: np.ndarray
    rows: list[np.ndarray] = field(default_factory=list)
    bounds: dict[str, int] = field(default_factory=dict)

    def add(self, name: str, rows: np.ndarray) -> "Sequence":
        if len(rows) == 0:
            return self
        start = sum(len(r) for r in self.rows)
        self.bounds.setdefault(name, start)
        self.rows.append(np.asarray(rows, dtype=np.float64))
        self.q = self.rows[-1][-1].copy()
        return self

    @property
    def actions(self) -> np.ndarray:
        return np.concatenate(self.rows).astype(np.float32) if self.rows else np.zeros((0, 36), np.float32)
