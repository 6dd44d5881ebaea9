"""Possession states: where a task episode starts when it does not start from the table.

A possession state is what an admitted grasp-and-lift rollout ends in: the robot's joints (36-D
``BIMANUAL_JOINT_NAMES`` order, rad), the drive targets that hold the grasp (the squeezed fingers:
joint targets past the contact, rad), and the object's world pose (position m + wxyz quaternion).
The generator writes them (from a dataset episode or its own rollout) as JSON keyframe files;
``reset(options={"possession": state})`` takes a :class:`Possession`, its dict, or a file path.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synmandex_envs.tasks.scene_objects import TaskEnvError

POSSESSION_FORMAT = "synmandex-possession-v1"


@dataclass
class Possession:
    """``qpos`` (36,) rad; ``object_pose`` (7,) world xyz (m) + wxyz; ``targets`` (36,) the
    ``pd_joint_pos`` action that holds the grasp (None: ``qpos``); ``object_id`` (checked against
    the env's object when given); ``extras``: provenance (JSON-safe)."""

    qpos: np.ndarray
    object_pose: np.ndarray
    targets: np.ndarray | None = None
    object_id: str | None = None
    extras: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        self.qpos = _vector("qpos", self.qpos, 36)
        self.object_pose = _vector("object_pose", self.object_pose, 7)
        norm = float(np.linalg.norm(self.object_pose[3:]))
        if abs(norm - 1.0) > 1e-3:
            raise TaskEnvError(f"possession object_pose quaternion must be unit (wxyz), has norm {norm:.4f}")
        self.object_pose[3:] /= norm
        self.targets = self.qpos.copy() if self.targets is None else _vector("targets", self.targets, 36)

    def to_dict(self) -> dict[str, Any]:
        return {"format": POSSESSION_FORMAT, "qpos": self.qpos.tolist(), "object_pose": self.object_pose.tolist(),
                "targets": self.targets.tolist(), "object_id": self.object_id, "extras": dict(self.extras)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Possession":
        if not isinstance(d, dict):
            raise TaskEnvError(f"a possession state must be a dict, got {type(d).__name__}")
        fmt = d.get("format", POSSESSION_FORMAT)
        if fmt != POSSESSION_FORMAT:
            raise TaskEnvError(f"possession format {fmt!r}, expected {POSSESSION_FORMAT!r}")
        missing = [k for k in ("qpos", "object_pose") if k not in d]
        if missing:
            raise TaskEnvError(f"possession state misses {missing} (has {sorted(d)})")
        return cls(qpos=d["qpos"], object_pose=d["object_pose"], targets=d.get("targets"),
                   object_id=d.get("object_id"), extras=dict(d.get("extras") or {}))

    @classmethod
    def coerce(cls, value) -> "Possession":
        """A :class:`Possession` from itself, its dict, or a JSON file path."""
        if isinstance(value, Possession):
            return value
        if isinstance(value, (str, Path)):
            return load_possession(value)
        return cls.from_dict(value)


def _vector(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (n,) or not np.isfinite(arr).all():
        raise TaskEnvError(f"possession {name} must be {n} finite numbers, got shape {np.shape(value)}")
    return arr.copy()


def save_possession(state: Possession, path: str | Path) -> Path:
    """Write ``state`` as a JSON keyframe file (atomically); its path."""
    from synmandex_envs.runtime import atomic_write

    return atomic_write(path, json.dumps(state.to_dict(), indent=1))


def load_possession(path: str | Path) -> Possession:
    """Read a JSON keyframe file written by :func:`save_possession`."""
    path = Path(path)
    if not path.is_file():
        raise TaskEnvError(f"possession file {path} does not exist")
    try:
        return Possession.from_dict(json.loads(path.read_text()))
    except json.JSONDecodeError as e:
        raise TaskEnvError(f"possession file {path} is not valid JSON ({e})") from e
