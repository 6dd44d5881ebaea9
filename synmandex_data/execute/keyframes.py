"""Keyframes: a refined grasp carried from the object frame into the world where the task puts it.

Frames: a :class:`~synmandex_data.records.RefinedGrasp` holds each hand's root (palm) link pose in the
**object frame**. The Lift env places the object at its rest pose translated to ``object_xy`` on the
table (world z up, table top z = 0) and optionally turned by ``yaw`` about the world z axis through
the object origin (``reset(options={"object_yaw": yaw})``). A :class:`Keyframe` holds the same hand
poses in the **world frame** (4x4, metres) plus the object's world pose, so IK and execution never
see object-frame quantities.

Roles: a unimanual keyframe has one hand (role ``grasp``); the other arm stays at home. A bimanual
keyframe holds the left and right hands refined together (inter-hand term on); both are ``grasp``
hands unless the grasp's provenance says otherwise (``extras["roles"]``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from synmandex_data.records import RefinedGrasp


class KeyframeError(ValueError):
    """A grasp that cannot be turned into a keyframe (no hands, non-finite pose)."""


def pose_matrix(position, quaternion_wxyz) -> np.ndarray:
    """(4, 4) homogeneous transform from a position (3,) m and a wxyz quaternion."""
    w, x, y, z = np.asarray(quaternion_wxyz, dtype=np.float64)
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat([x, y, z, w]).as_matrix()
    out[:3, 3] = np.asarray(position, dtype=np.float64)
    return out


def matrix_to_pq(tf: np.ndarray) -> np.ndarray:
    """(7,) position + wxyz quaternion of a (4, 4) transform."""
    x, y, z, w = Rotation.from_matrix(np.asarray(tf)[:3, :3]).as_quat()
    return np.array([*np.asarray(tf)[:3, 3], w, x, y, z])


def object_world_pose(rest_position, rest_quaternion, object_xy=(0.0, 0.0), yaw: float = 0.0) -> np.ndarray:
    """World-from-object (4, 4) exactly as the Lift env places it: position = rest position + (x, y, 0),
    rotation = Rz(yaw) @ R_rest (the yaw turns the object about its own origin)."""
    tf = pose_matrix(rest_position, rest_quaternion)
    rz = Rotation.from_euler("z", float(yaw)).as_matrix()
    tf[:3, :3] = rz @ tf[:3, :3]
    tf[:2, 3] += np.asarray(object_xy, dtype=np.float64)
    return tf


@lru_cache(maxsize=4)
def _palm_frame(hand: str) -> tuple[np.ndarray, np.ndarray]:
    """Palm centre (3,) and outward palm normal (3,) in the hand root frame, from the spec's palm pads."""
    from synmandex_envs.robots.spec import load_builtin

    pads = [p for p in load_builtin(hand).contact_pads if p.region == "palm"]
    if not pads:
        raise KeyframeError(f"hand spec {hand!r} has no palm contact pads")
    centre = np.mean([p.position for p in pads], axis=0)
    normal = np.mean([p.normal for p in pads], axis=0)
    return centre, normal / np.linalg.norm(normal)


@dataclass
class HandKeyframe:
    """One hand of a keyframe: ``world_from_root`` (4, 4) pose of the hand root (palm) link in the
    world, ``joints`` (12,) rad in the hand spec's order, ``hand`` spec name, ``role``."""

    side: str
    hand: str
    world_from_root: np.ndarray
    joints: np.ndarray
    role: str = "grasp"

    def approach_direction(self) -> np.ndarray:
        """Unit world vector the palm moves along onto the object (the outward palm normal)."""
        _, normal = _palm_frame(self.hand)
        return self.world_from_root[:3, :3] @ normal

    def palm_centre(self) -> np.ndarray:
        """Palm centre in the world (m)."""
        centre, _ = _palm_frame(self.hand)
        return self.world_from_root[:3, :3] @ centre + self.world_from_root[:3, 3]

    def backed_off(self, distance: float) -> np.ndarray:
        """World-from-root of the pre-grasp: this pose moved ``distance`` m back along the approach."""
        out = self.world_from_root.copy()
        out[:3, 3] -= float(distance) * self.approach_direction()
        return out

    def raised(self, height: float) -> np.ndarray:
        """World-from-root moved ``height`` m up the world z axis (the lift target)."""
        out = self.world_from_root.copy()
        out[2, 3] += float(height)
        return out


@dataclass
class Keyframe:
    """A grasp placed in the world: the object's world pose (4, 4), its hands, and where it came from."""

    object_id: str
    world_from_object: np.ndarray
    object_yaw: float
    hands: dict[str, HandKeyframe]
    grasp: RefinedGrasp
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def side(self) -> str:
        """``left`` / ``right`` for one hand, ``both`` for a bimanual keyframe."""
        return next(iter(self.hands)) if len(self.hands) == 1 else "both"

    @property
    def roles(self) -> dict[str, str]:
        return {s: h.role for s, h in self.hands.items()}

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe record: object world pose (7,), yaw, per-hand world poses (7,) + joints, the grasp."""
        return {"object_id": self.object_id, "object_pose": matrix_to_pq(self.world_from_object).tolist(),
                "object_yaw": float(self.object_yaw),
                "hands": {s: {"hand": h.hand, "role": h.role, "pose": matrix_to_pq(h.world_from_root).tolist(),
                              "joints": np.asarray(h.joints).tolist()} for s, h in self.hands.items()},
                "grasp": self.grasp.to_dict()}


def make_keyframe(grasp: RefinedGrasp, rest_position, rest_quaternion, object_xy=(0.0, 0.0),
                  yaw: float = 0.0) -> Keyframe:
    """Carry ``grasp`` (object frame) into the world with the object at its rest pose on the table."""
    if not grasp.poses:
        raise KeyframeError(f"grasp of {grasp.provenance.object_id} has no hands")
    world_from_object = object_world_pose(rest_position, rest_quaternion, object_xy, yaw)
    roles = dict(grasp.extras.get("roles", {})) if isinstance(grasp.extras, dict) else {}
    hands = {}
    for pose in grasp.poses:
        tf = world_from_object @ pose_matrix(pose.position, pose.quaternion)
        if not np.isfinite(tf).all():
            raise KeyframeError(f"non-finite {pose.side} hand pose in a grasp of {grasp.provenance.object_id}")
        hand = pose.hand or f"xhand_{pose.side}"
        hands[pose.side] = HandKeyframe(pose.side, hand, tf, np.asarray(pose.joints, dtype=np.float64),
                                        roles.get(pose.side, "grasp"))
    return Keyframe(grasp.provenance.object_id, world_from_object, float(yaw), dict(sorted(hands.items())), grasp)

