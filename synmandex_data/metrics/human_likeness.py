"""Offline human-likeness proxy: how far a robot grasp's keypoints are from the nearest human
pre-grasp of the same object and side, after the retargeting alignment.

The human pre-grasps (:class:`~synmandex_data.human_prior.records.HumanPreGrasp`, 21 MediaPipe
keypoints in the object frame) are resized to the robot's palm length the way retargeting does it
(:func:`synmandex_data.retarget.align.scaled_human_targets`, ``scale_anchor``); the robot's 21
keypoints (its spec's MediaPipe correspondence) come from forward kinematics of the grasp in the
object frame. The distance of a grasp to one human pre-grasp is the mean over the 21 keypoints of
the point distance (m); the proxy is its minimum over the object's pre-grasps of that side.
No rigid re-fit is done: where the hand is on the object is part of what is compared.
"""
from __future__ import annotations

import functools

import numpy as np
import torch

__all__ = ["HumanLikenessError", "nearest_human_distance", "robot_palm_scale", "scaled_human_keypoints"]


class HumanLikenessError(ValueError):
    """Keypoint arrays of the wrong shape, or no human pre-grasp to compare with."""


@functools.lru_cache(maxsize=8)
def robot_palm_scale(hand: str) -> float:
    """The robot's palm length (m, wrist -> middle MCP at its reference pose) used to resize humans."""
    from synmandex_data.retarget.frames import RobotPalmFrame
    from synmandex_envs.robots.kinematics import HandKinematics
    from synmandex_envs.robots.spec import load_builtin

    return RobotPalmFrame.from_kinematics(HandKinematics(load_builtin(hand), dtype=torch.float64)).scale


def scaled_human_keypoints(human_kp: np.ndarray, robot_scale: float, anchor: str = "palm") -> np.ndarray:
    """(M, 21, 3) human keypoints (object frame, m) resized to a robot palm length ``robot_scale``."""
    from synmandex_data.retarget.align import scaled_human_targets

    kp = np.asarray(human_kp, dtype=np.float64)
    if kp.ndim != 3 or kp.shape[1:] != (21, 3):
        raise HumanLikenessError(f"human keypoints must be (M, 21, 3), got {kp.shape}")
    out, _ = scaled_human_targets(torch.as_tensor(kp), float(robot_scale), anchor)
    return out.numpy()


def nearest_human_distance(robot_kp: np.ndarray, human_kp: np.ndarray, chunk: int = 256) -> np.ndarray:
    """(B,) min over the M human hands of the mean keypoint distance (m) to each of B robot hands.

    ``robot_kp`` (B, 21, 3) and ``human_kp`` (M, 21, 3), both object frame, the human hands already
    resized (:func:`scaled_human_keypoints`)."""
    r = np.asarray(robot_kp, dtype=np.float64)
    h = np.asarray(human_kp, dtype=np.float64)
    if r.ndim != 3 or r.shape[1:] != (21, 3) or h.ndim != 3 or h.shape[1:] != (21, 3):
        raise HumanLikenessError(f"keypoints must be (B, 21, 3) and (M, 21, 3), got {r.shape} and {h.shape}")
    if len(h) == 0:
        raise HumanLikenessError("no human pre-grasp to compare with")
    out = np.empty(len(r))
    for s in range(0, len(r), chunk):
        d = np.linalg.norm(r[s:s + chunk, None] - h[None], axis=-1).mean(-1)  # (b, M)
        out[s:s + chunk] = d.min(axis=1)
    return out
