"""The wrist-fixed fingertip convention: human keypoints as robot-root-frame targets, and its metric.

This is the convention dex-retargeting uses (and that a new user measures with): the human hand is
expressed in its *MCP wrist frame*, rotated into the robot's root frame by a fixed rotation, scaled
by a fixed factor and placed with its wrist on the robot's wrist (the wrist is not optimised). The
robot fingertips are then compared with those targets.

MCP wrist frame (:func:`mcp_frame`), from three MediaPipe keypoints only:

- origin: the wrist (0);
- ``z``: unit vector wrist -> middle-finger MCP (9) (distal);
- ``x``: unit normal of the plane (wrist, index MCP (5), middle MCP (9)), ``(p5 - p0) x (p9 - p0)``:
  palmar for a right hand, dorsal for a left one (the same rule on both sides, as :mod:`.frames`);
- ``y = z x x``: radial (toward the thumb) on both sides.

The shared MediaPipe file (``../shared/data/human_hand_keypoints_mediapipe_right.npy``) is stored in
exactly this frame (wrist at the origin, middle MCP on +z, index MCP in the y-z plane).

Human -> robot (:class:`TipTargetMap`): ``target = s * R @ c + w_R`` for a keypoint ``c`` in MCP
frame coordinates (m), ``R`` (3,3) the robot's MCP frame axes at its reference pose snapped to the
nearest signed permutation of the root axes (for the XHand right hand exactly
``[[0,1,0],[1,0,0],[0,0,-1]]``, dex-retargeting's ``operator2mano`` rotation), ``s`` a fixed scale
(1.2 for the XHand, as in the issue's measurement) and ``w_R`` the robot's wrist keypoint in the root
frame (the root origin for the XHand). Residuals are in metres in the robot root frame.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import torch

from synmandex_envs.robots.kinematics import HandKinematics

from .frames import FINGERTIPS, FrameError, RobotPalmFrame

WRIST, INDEX_MCP, MIDDLE_MCP = 0, 5, 9


def mcp_frame(kp: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """MCP wrist frame of (B, 21, 3) keypoints (m): ``(R (B,3,3) with columns x, y, z in the
    keypoints' frame, origin (B,3) the wrist keypoint)``; see the module docstring."""
    if kp.ndim != 3 or kp.shape[-2:] != (21, 3):
        raise FrameError(f"keypoints must be (B, 21, 3), got {tuple(kp.shape)}")
    wrist = kp[:, WRIST]
    a, b = kp[:, INDEX_MCP] - wrist, kp[:, MIDDLE_MCP] - wrist
    bn = b.norm(dim=-1, keepdim=True)
    n = torch.cross(a, b, dim=-1)
    nn_ = n.norm(dim=-1, keepdim=True)
    if bool((bn < 1e-6).any()) or bool((nn_ < 1e-9).any()):
        raise FrameError("degenerate palm: wrist, index MCP and middle MCP are (nearly) collinear")
    z, x = b / bn, n / nn_
    y = torch.cross(z, x, dim=-1)
    return torch.stack([x, y, z], dim=-1), wrist


def to_mcp(kp: torch.Tensor) -> torch.Tensor:
    """(B, 21, 3) keypoints (any frame, m) -> the same keypoints in their MCP wrist frame (m)."""
    rot, origin = mcp_frame(kp)
    return (kp - origin[:, None]) @ rot


def snap_to_axes(rot: np.ndarray) -> np.ndarray:
    """The signed permutation matrix (det +1) nearest to ``rot`` (3,3) in the Frobenius norm."""
    best, best_score = None, -np.inf
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            m = np.zeros((3, 3))
            m[list(perm), range(3)] = signs
            if np.linalg.det(m) < 0:
                continue
            score = float((m * rot).sum())
            if score > best_score:
                best, best_score = m, score
    return best


@dataclass
class TipTargetMap:
    """``target = scale * rot @ c + origin``: MCP-frame human keypoints ``c`` (m) -> robot root
    frame (m). ``rot`` (3,3), ``origin`` (3,) the robot wrist keypoint, ``scale`` (unitless)."""

    rot: torch.Tensor
    origin: torch.Tensor
    scale: float

    @classmethod
    def for_robot(cls, kin: HandKinematics, scale: float = 1.2, rot: np.ndarray | None = None) -> "TipTargetMap":
        """The map for a hand: ``rot`` (default: the robot's MCP frame at its reference pose snapped
        to the root axes), origin the robot's wrist keypoint at the reference pose."""
        if not scale > 0:
            raise ValueError(f"tip target scale must be > 0, got {scale}")
        palm = RobotPalmFrame.from_kinematics(kin)
        with torch.no_grad():
            ref = kin.keypoints(palm.q_ref[None])
            r_ref, w_ref = mcp_frame(ref)
        r = snap_to_axes(r_ref[0].cpu().double().numpy()) if rot is None else np.asarray(rot, dtype=np.float64)
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-6):
            raise ValueError(f"tip target rotation must be a 3x3 rotation, got {r.tolist()}")
        return cls(rot=torch.as_tensor(r, dtype=kin.dtype, device=kin.device), origin=w_ref[0], scale=float(scale))

    def targets(self, human_kp: torch.Tensor, in_mcp_frame: bool = False) -> torch.Tensor:
        """(B, 21, 3) human keypoints (any frame, m; or already MCP-frame with ``in_mcp_frame``)
        -> (B, 21, 3) robot-root-frame targets (m)."""
        kp = human_kp.to(self.rot)
        c = kp - kp[:, :1] if in_mcp_frame else to_mcp(kp)
        return self.scale * c @ self.rot.T + self.origin


@dataclass
class TipScore:
    """Fingertip metric of one method on one set of frames (distances in mm, robot root frame).

    ``mean_mm``/``max_mm``: over every (frame, fingertip) residual; ``frames_over``: frames whose worst
    fingertip exceeds ``limit_mm``; ``self_collision``: frames with a self-penetration deeper than the
    tolerance; ``frames_per_s``: batched throughput of the method on these frames."""

    method: str
    frames: int
    mean_mm: float
    max_mm: float
    frames_over: int
    limit_mm: float
    self_collision: int
    frames_per_s: float


def tip_residuals(kin: HandKinematics, q: torch.Tensor, targets: torch.Tensor,
                  tips: tuple[int, ...] = FINGERTIPS) -> torch.Tensor:
    """(B, len(tips)) distances (m) between the robot fingertips at joints ``q`` (B, n) and ``targets``
    (B, 21, 3) root frame."""
    with torch.no_grad():
        kp = kin.keypoints(torch.as_tensor(q, dtype=kin.dtype, device=kin.device))
    return (kp[:, list(tips)] - targets[:, list(tips)].to(kp)).norm(dim=-1)


def heldout_split(n_frames: int, block: int = 30, every: int = 4, offset: int = 2, gap: int = 5
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic (train, held-out) frame indices of a motion sequence: contiguous blocks of
    ``block`` frames, every ``every``-th block (from block ``offset``) held out, and ``gap`` frames on
    each side of a held-out block dropped from training so that no training frame is a near copy
    of a scored one (consecutive frames of a video differ by millimetres)."""
    if block < 1 or every < 2 or gap < 0:
        raise ValueError(f"bad split: block={block}, every={every}, gap={gap}")
    idx = np.arange(n_frames)
    held = (idx // block) % every == offset % every
    near = np.zeros(n_frames, dtype=bool)
    for i in np.flatnonzero(held):
        near[max(0, i - gap):i + gap + 1] = True
    return idx[~near], idx[held]
