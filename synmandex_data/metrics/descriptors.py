"""Grasp descriptors phi_i (paper App. H.2) and robot keypoints of hand poses, in the object frame.

Per hand, in this order (``DescriptorConfig`` documents the scaling):

* ``position``: the wrist keypoint / object radius (the largest vertex distance from the object
  origin, its centre), 3 values;
* ``orientation``: the palm landmark frame's first two axes (palm normal side ``u`` and radial
  ``r``, :func:`synmandex_data.retarget.frames.palm_frame`), 6 values; this frame is built from the
  keypoints alone, so the same posture of two hand models reads the same;
* ``approach``: the palmar normal (``u`` for a right hand, ``-u`` for a left hand), 3 values;
* ``joints``: joint angles mapped to [0, 1] by the spec's limits;
* ``fingertips``: signed distance of the 5 fingertip keypoints to the object surface, clipped to
  +-``tip_distance_clip`` and divided by it;
* ``contacts``: per contact region (thumb, index, middle, ring, pinky, palm), ``exp(-max(d, 0) /
  contact_scale)`` with ``d`` the region's smallest contact-pad distance to the surface.

A bimanual grasp's descriptor is the left hand's followed by the right hand's. Units: m, rad in;
the descriptor is unitless.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch

from synmandex_data.records import HandPose

from .config import DESCRIPTOR_GROUPS, DescriptorConfig

__all__ = ["DescriptorError", "HandBatch", "descriptors", "hand_batch", "object_radius"]

FINGERTIPS = (4, 8, 12, 16, 20)  # MediaPipe indices
N_REGIONS = 6


class DescriptorError(ValueError):
    """Grasps that cannot be described together (different hands, empty batch)."""


@functools.lru_cache(maxsize=8)
def _kinematics(hand: str):
    from synmandex_envs.robots.kinematics import HandKinematics
    from synmandex_envs.robots.spec import load_builtin

    return HandKinematics(load_builtin(hand), dtype=torch.float64)


@dataclass
class HandBatch:
    """FK of B poses of one hand (object frame, m): keypoints (B, 21, 3), contact pads (B, P, 3)
    with their region ids (P,), joints (B, n) rad and the spec's limits (n,), the hand's side."""

    hand: str
    side: str
    keypoints: np.ndarray
    pads: np.ndarray
    pad_regions: np.ndarray
    joints: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


def hand_batch(poses: Sequence[HandPose]) -> HandBatch:
    """Forward kinematics of poses of one built-in hand (``HandPose.hand``, e.g. ``xhand_right``)."""
    from synmandex_envs.robots.transforms import pose_from_pos_quat

    if not poses:
        raise DescriptorError("hand_batch needs at least one pose")
    names = {p.hand for p in poses}
    if len(names) != 1 or not next(iter(names)):
        raise DescriptorError(f"poses of one named hand expected, got hands {sorted(names)}")
    kin = _kinematics(poses[0].hand)
    pos = torch.as_tensor(np.stack([p.position for p in poses]))
    quat = torch.as_tensor(np.stack([p.quaternion for p in poses]))
    q = torch.as_tensor(np.stack([p.joints for p in poses]))
    if q.shape[1] != kin.num_dofs:
        raise DescriptorError(f"{poses[0].hand}: joints have {q.shape[1]} values, the spec {kin.num_dofs}")
    root = pose_from_pos_quat(pos, quat)
    with torch.no_grad():
        kp = kin.keypoints(q, root)
        pads, _, regions = kin.contact_points(q, root)
    return HandBatch(poses[0].hand, poses[0].side, kp.numpy(), pads.numpy(), regions.cpu().numpy(), q.numpy(),
                     kin.lower.cpu().numpy(), kin.upper.cpu().numpy())


def object_radius(mesh) -> float:
    """Largest distance (m) of a mesh vertex from the object frame origin (the object centre)."""
    return float(np.linalg.norm(np.asarray(mesh.vertices), axis=1).max())


def _palm_axes(kp: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Palm frame columns (u, r) (B, 3, 2), palmar normal (B, 3) and wrist (B, 3) of keypoints."""
    from synmandex_data.retarget.frames import palm_frame

    rot, origin, _ = palm_frame(torch.as_tensor(kp))
    rot = rot.numpy()
    palmar = rot[:, :, 0] if side == "right" else -rot[:, :, 0]
    return rot[:, :, :2], palmar, origin.numpy()


def _groups(b: HandBatch, distance, radius: float, cfg: DescriptorConfig) -> dict[str, np.ndarray]:
    axes, palmar, wrist = _palm_axes(b.keypoints, b.side)
    span = np.where(b.upper > b.lower, b.upper - b.lower, 1.0)
    tips = distance(b.keypoints[:, FINGERTIPS].reshape(-1, 3)).reshape(len(wrist), -1)
    pad_d = distance(b.pads.reshape(-1, 3)).reshape(len(wrist), -1)
    contact = np.zeros((len(wrist), N_REGIONS))
    for r in range(N_REGIONS):
        mask = b.pad_regions == r
        if mask.any():
            contact[:, r] = np.exp(-np.maximum(pad_d[:, mask].min(axis=1), 0.0) / cfg.contact_scale)
    clip = cfg.tip_distance_clip
    return {"position": wrist / radius, "orientation": axes.reshape(len(wrist), 6), "approach": palmar,
            "joints": np.clip((b.joints - b.lower) / span, 0.0, 1.0),
            "fingertips": np.clip(tips, -clip, clip) / clip, "contacts": contact}


def descriptors(hands: Sequence[HandBatch], distance, radius: float, cfg: DescriptorConfig | None = None) -> np.ndarray:
    """phi (B, D) of B grasps given per hand (``hands``: one HandBatch per side, same B).

    ``distance``: callable (N, 3) object-frame points (m) -> (N,) signed distance to the object
    surface (m, negative inside), e.g. from an ``ObjectSDF``; ``radius``: the object radius (m).
    """
    cfg = cfg or DescriptorConfig()
    if not hands:
        raise DescriptorError("descriptors need at least one hand")
    if len({len(h.joints) for h in hands}) != 1:
        raise DescriptorError("every hand batch must hold the same number of grasps")
    parts = []
    for b in sorted(hands, key=lambda h: h.side):  # left before right
        groups = _groups(b, distance, radius, cfg)
        for g in DESCRIPTOR_GROUPS:
            x = groups[g]
            parts.append(cfg.group_weights[g] * x / np.sqrt(x.shape[1]))
    return np.concatenate(parts, axis=1)
