"""Frames SynManDex-Human is trained and sampled in: the object frame, or the table (rest) frame.

``object``: the mesh and the pre-grasps in the object frame (metres, the object's own axes). The
prior never sees the table: an object resting in another orientation than its training look-alikes
gets proposals under the table.

``table``: the object placed at its stable rest pose (``asset.rest_pose``: object frame -> table
frame, table top at z = 0, object-frame origin above the table origin), then lowered by
``-table_z`` so the table top is the plane z = ``table_z`` (:data:`TABLE_Z`, the same for every
object) and the BPS ball (centred at the origin) covers the object and the space above the table
rather than far under it. z is the table's up axis. The table is invariant under yaw about z, so
training adds yaw copies (:func:`yaw`) of every object with its records.

A transform here is a 4x4 matrix ``T`` (object frame -> prior frame: ``x' = R x + t``). Records
and 29-D pre-grasp vectors carry over as rigid bodies: wrist position and keypoints as points, the
wrist rotation (hand -> frame) and approach direction as directions (``R @``); joint angles do
not change.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np

from .diffusion import LAYOUT
from .records import HumanPreGrasp

__all__ = ["PRIOR_FRAMES", "TABLE_Z", "FrameError", "check_frame", "table_from_object", "yaw", "inverse",
           "transform_mesh", "transform_vectors", "transform_records"]

PRIOR_FRAMES: tuple[str, ...] = ("object", "table")
# Table top height (m) in the table frame. The training objects' origins rest 8-144 mm above the
# table (median 38 mm) and their tops reach 15-289 mm (median 77 mm): with the table at -5 cm the
# BPS ball of radius 0.2 m keeps every object's lower part and most of the space above it.
TABLE_Z: float = -0.05


class FrameError(ValueError):
    """An unknown prior frame, or a table frame asked for an object without a rest pose."""


def check_frame(frame: str) -> str:
    """``frame`` if it is one of :data:`PRIOR_FRAMES`, else :class:`FrameError`."""
    if frame not in PRIOR_FRAMES:
        raise FrameError(f"prior frame must be one of {PRIOR_FRAMES}, got {frame!r}")
    return frame


def table_from_object(asset, table_z: float = TABLE_Z) -> np.ndarray:
    """4x4 object frame -> table frame of ``asset`` (its rest pose, table top at z = ``table_z`` m)."""
    rest = getattr(asset, "rest_pose", None)
    if rest is None:
        raise FrameError(f"object {getattr(asset, 'object_id', '?')!r} has no rest pose: no table frame")
    T = np.asarray(rest.matrix(), dtype=np.float64).copy()
    T[2, 3] += float(table_z)
    return T


def yaw(angle: float) -> np.ndarray:
    """4x4 rotation by ``angle`` rad about the table frame's z axis (through the origin)."""
    c, s = np.cos(angle), np.sin(angle)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of a 4x4 rigid transform."""
    T = np.asarray(T, dtype=np.float64)
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def transform_mesh(mesh, T: np.ndarray):
    """A copy of ``mesh`` (trimesh) with vertices carried by ``T`` (same faces, no processing)."""
    import trimesh

    T = np.asarray(T, dtype=np.float64)
    return trimesh.Trimesh(np.asarray(mesh.vertices) @ T[:3, :3].T + T[:3, 3], mesh.faces, process=False)


def transform_vectors(h: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Pre-grasp vectors (N, 29) carried by ``T``: wrist position as a point, both 6D rotation
    columns (hand axes in the frame) as directions, joint angles unchanged. Same dtype as ``h``."""
    T = np.asarray(T, dtype=np.float64)
    R = T[:3, :3]
    out = np.asarray(h, dtype=np.float64).copy()
    out[:, LAYOUT.wrist_pos] = out[:, LAYOUT.wrist_pos] @ R.T + T[:3, 3]
    a = LAYOUT.wrist_rot6d.start
    for sl in (slice(a, a + 3), slice(a + 3, a + 6)):
        out[:, sl] = out[:, sl] @ R.T
    return out.astype(np.asarray(h).dtype)


def transform_records(records: Sequence[HumanPreGrasp], T: np.ndarray) -> list[HumanPreGrasp]:
    """Copies of ``records`` carried by ``T`` (labels, joints, object id and meta kept)."""
    T = np.asarray(T, dtype=np.float64)
    R, t = T[:3, :3], T[:3, 3]
    return [replace(r, approach_dir=R @ r.approach_dir, wrist_pos=R @ r.wrist_pos + t, wrist_rot=R @ r.wrist_rot,
                    keypoints=r.keypoints @ R.T + t, theta=r.theta.copy(), meta=dict(r.meta)) for r in records]
