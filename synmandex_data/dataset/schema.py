"""The SynManDex dataset schema (fixed: the policy reads exactly these names).

A SynManDex dataset is a LeRobot v3 dataset (written by the ``ledataset`` library) plus side tables
under ``meta/synmandex/``. Per frame:

- ``observation.state``: float32 (36,), robot joint positions, rad, in the 36-D bimanual order
  (left arm 6, left hand 12, right arm 6, right hand 12).
- ``action``: float32 (36,), absolute joint position targets, rad, same order.
- ``observation.pointcloud``: (N, 3) float32 world-frame points, metres. (float16 would halve the
  disk, but ledataset 0.4.4's per-episode quantile statistics build their histogram edges with
  ``np.linspace`` in the data's dtype, which for float16 is not monotonic for some value ranges and
  ``save_episode`` raises; so float32.)
- ``observation.pointcloud_segment``: (N,) uint8 segment id per point
  (``synmandex_envs.observations.Segment``: TABLE=0, OBJECT=1, ROBOT=2), handed out as int64.
- ``phase``: int64 (1,) :class:`Phase` id per frame (the loader hands it out as a 0-d tensor).
- the task string (LeRobot's ``task`` / ``task_index``).

This module imports only the standard library and numpy, so readers stay light.
"""
from __future__ import annotations

import enum

SCHEMA_VERSION = "synmandex-dataset/1"
DEFAULT_FPS = 20
DEFAULT_NUM_POINTS = 2048
NUM_JOINTS = 36
ROBOT_TYPE = "ur5e_xhand_bimanual"

STATE = "observation.state"
ACTION = "action"
POINTS = "observation.pointcloud"
SEGMENTS = "observation.pointcloud_segment"
PHASE = "phase"

POINTS_DTYPE = "float32"
SEGMENT_DTYPE = "uint8"

# Side tables, relative to the dataset root.
SIDE_DIR = "meta/synmandex"
INFO_FILE = f"{SIDE_DIR}/info.json"
EPISODES_FILE = f"{SIDE_DIR}/episodes.jsonl"
REJECTED_FILE = f"{SIDE_DIR}/rejected.jsonl"
LEROBOT_INFO_FILE = "meta/info.json"

# Mirrors synmandex_envs.observations.Segment (checked against it by the writer and a test) so a
# reader needs no robot/env package.
SEGMENT_NAMES: tuple[str, ...] = ("table", "object", "robot")


class Phase(enum.IntEnum):
    """Phase of a demonstration frame, in time order."""

    APPROACH = 0
    PREGRASP = 1
    CLOSE = 2
    SQUEEZE = 3
    LIFT = 4
    HOLD = 5


PHASE_NAMES: tuple[str, ...] = tuple(p.name.lower() for p in Phase)


class DatasetError(ValueError):
    """A dataset, shard or record that does not match the SynManDex schema (the message names it)."""


def lerobot_features(num_points: int = DEFAULT_NUM_POINTS) -> dict[str, dict]:
    """The ``features`` dict given to ``LeRobotDataset.create`` for ``num_points`` points per frame."""
    if int(num_points) < 1:
        raise DatasetError(f"num_points must be >= 1, got {num_points}")
    n = int(num_points)
    return {
        STATE: {"dtype": "float32", "shape": (NUM_JOINTS,), "names": None},
        ACTION: {"dtype": "float32", "shape": (NUM_JOINTS,), "names": None},
        POINTS: {"dtype": POINTS_DTYPE, "shape": (n, 3), "names": ["point", "xyz"]},
        SEGMENTS: {"dtype": SEGMENT_DTYPE, "shape": (n,), "names": None},
        PHASE: {"dtype": "int64", "shape": (1,), "names": None},
    }


def action_delta_timestamps(horizon: int, fps: int) -> dict[str, list[float]]:
    """``delta_timestamps`` giving ``horizon``-step action chunks starting at the current frame."""
    if int(horizon) < 1:
        raise DatasetError(f"horizon must be >= 1, got {horizon}")
    return {ACTION: [k / fps for k in range(int(horizon))]}
