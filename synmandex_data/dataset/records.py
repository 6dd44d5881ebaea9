"""Episode records written to a SynManDex dataset: frames (arrays) and per-episode metadata.

Frames: world frame, metres, radians, 36-D bimanual joint order (see :mod:`.schema`). Metadata:
keyframe hand poses in the **object frame** (as :meth:`synmandex_data.records.HandPose.to_dict`),
the object's world pose (position m, quaternion wxyz), lift height in metres.
"""
from __future__ import annotations

import enum
import math
import os
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from synmandex_data.dataset.schema import NUM_JOINTS, PHASE_NAMES, SEGMENT_NAMES, DatasetError, Phase
from synmandex_data.records import SEED_SOURCES, SIDES, FailureReason, Provenance

HANDS = ("left", "right", "both")
PROVENANCE_KEYS = ("object_id", "source", "seed_index", "rng_seed")
REJECTED_REQUIRED = ("object_id", "failure", "stage", "provenance")
# Keys a dataset's episodes.jsonl row adds around EpisodeMeta.to_dict().
ROW_KEYS = ("episode_index", "num_frames", "task", "dataset_from_index", "dataset_to_index")


def jsonable(obj: Any) -> Any:
    """numpy arrays / scalars, enums, tuples and dataclass-like records -> JSON-safe Python values;
    raises :class:`DatasetError` on non-finite floats (JSON cannot hold them portably)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, np.generic):
        obj = obj.item()
    if hasattr(obj, "to_dict"):
        return jsonable(obj.to_dict())
    if hasattr(obj, "__dataclass_fields__"):
        return jsonable({f.name: getattr(obj, f.name) for f in fields(obj)})
    if isinstance(obj, float) and not math.isfinite(obj):
        raise DatasetError(f"non-finite number {obj} cannot be stored in JSON metadata")
    return obj


@dataclass
class EpisodeFrames:
    """One admitted demonstration, T frames at the dataset fps.

    state (T, 36) joint positions rad; action (T, 36) absolute joint targets rad; points (T, N, 3)
    world-frame metres; segments (T, N) segment ids; phase (T,) :class:`Phase` ids, non-decreasing;
    task: the instruction string (e.g. ``"lift the mug"``). Arrays are cast to float32 / uint8 /
    int64 on construction; bad shapes or non-finite values raise :class:`DatasetError` naming the
    field and the first bad frame."""

    state: np.ndarray
    action: np.ndarray
    points: np.ndarray
    segments: np.ndarray
    phase: np.ndarray
    task: str

    def __post_init__(self):
        self.state = _float_frames("state", self.state, (NUM_JOINTS,))
        T = self.state.shape[0]
        if T < 1:
            raise DatasetError("EpisodeFrames.state: an episode needs at least one frame")
        self.action = _float_frames("action", self.action, (NUM_JOINTS,), T)
        pts = np.asarray(self.points)
        if pts.ndim != 3 or pts.shape[2] != 3:
            raise DatasetError(f"EpisodeFrames.points: expected shape (T, N, 3), got {pts.shape}")
        self.points = _float_frames("points", pts, pts.shape[1:], T)
        self.segments = _int_frames("segments", self.segments, (self.num_points,), T, len(SEGMENT_NAMES), np.uint8)
        self.phase = _int_frames("phase", self.phase, (), T, len(Phase), np.int64)
        drops = np.flatnonzero(np.diff(self.phase) < 0)
        if drops.size:
            f = int(drops[0]) + 1
            raise DatasetError(f"EpisodeFrames.phase: phases must not go back in time; frame {f} has phase "
                               f"{int(self.phase[f])} after {int(self.phase[f - 1])}")
        if not isinstance(self.task, str) or not self.task.strip():
            raise DatasetError(f"EpisodeFrames.task must be a non-empty string, got {self.task!r}")

    @property
    def num_frames(self) -> int:
        return int(self.state.shape[0])

    @property
    def num_points(self) -> int:
        return int(self.points.shape[1])

    def phase_boundaries(self) -> dict[str, int]:
        """Frame index where each phase present in the episode starts, e.g. ``{"approach": 0, ...}``."""
        out = {}
        for p in np.unique(self.phase):
            out[PHASE_NAMES[int(p)]] = int(np.flatnonzero(self.phase == p)[0])
        return out


def _float_frames(name: str, value, frame_shape: tuple, T: int | None = None) -> np.ndarray:
    arr = np.asarray(value)
    if arr.ndim < 1 or arr.shape[1:] != tuple(frame_shape) or (T is not None and arr.shape[0] != T):
        want = ("T" if T is None else str(T),) + tuple(str(s) for s in frame_shape)
        raise DatasetError(f"EpisodeFrames.{name}: expected shape ({', '.join(want)}), got {arr.shape}")
    if not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr):
        raise DatasetError(f"EpisodeFrames.{name}: expected real numbers, got dtype {arr.dtype}")
    arr = arr.astype(np.float32)
    bad = ~np.isfinite(arr.reshape(arr.shape[0], -1)).all(axis=1)
    if bad.any():
        raise DatasetError(f"EpisodeFrames.{name}: non-finite value at frame {int(np.flatnonzero(bad)[0])}")
    return arr


def _int_frames(name: str, value, frame_shape: tuple, T: int, n_ids: int, dtype) -> np.ndarray:
    arr = np.asarray(value)
    if arr.shape != (T, *frame_shape):
        want = ", ".join(str(s) for s in (T, *frame_shape))
        raise DatasetError(f"EpisodeFrames.{name}: expected shape ({want}), got {arr.shape}")
    if arr.dtype.kind == "f":
        if not np.isfinite(arr).all() or not np.all(arr == np.round(arr)):
            raise DatasetError(f"EpisodeFrames.{name}: ids must be integers, got non-integer floats")
    elif arr.dtype.kind not in "iub":
        raise DatasetError(f"EpisodeFrames.{name}: expected integer ids, got dtype {arr.dtype}")
    bad = ((arr < 0) | (arr >= n_ids)).reshape(T, -1).any(axis=1)
    if bad.any():
        f = int(np.flatnonzero(bad)[0])
        raise DatasetError(f"EpisodeFrames.{name}: id outside [0, {n_ids - 1}] at frame {f}")
    return arr.astype(dtype)


def make_keyframe(hand_poses: list, object_position, object_quaternion) -> dict[str, Any]:
    """The ``keyframe`` dict of :class:`EpisodeMeta`: hand poses (``HandPose`` records or their
    ``to_dict()``; object frame) and the object's world pose (position (3,) m, quaternion (4,) wxyz)."""
    hands = [jsonable(h) for h in hand_poses]
    return {"hands": hands, "object_pose": {"position": jsonable(np.asarray(object_position, float).reshape(3)),
                                            "quaternion": jsonable(np.asarray(object_quaternion, float).reshape(4))}}


@dataclass
class EpisodeMeta:
    """Per-episode metadata (one row of ``meta/synmandex/episodes.jsonl``).

    hands: ``left`` | ``right`` | ``both``; roles: side -> role name; phase_boundaries: phase name
    -> first frame index (must match the frames' phase ids); keyframe: see :func:`make_keyframe`;
    grasp_metrics / ik_residuals: JSON-safe dicts (SI units); lift_height: max object lift over the
    lift phase, m; held_at_end: object still held at the last frame; seed_source: one of
    ``SEED_SOURCES`` (equal to ``provenance["source"]``); provenance: object_id, source,
    seed_index, rng_seed; extras: anything else JSON-safe (e.g. domain-randomisation draws)."""

    object_id: str
    class_name: str
    split: str
    hands: str
    roles: dict[str, str]
    phase_boundaries: dict[str, int]
    keyframe: dict[str, Any]
    grasp_metrics: dict[str, Any]
    ik_residuals: dict[str, Any]
    lift_height: float
    held_at_end: bool
    seed_source: str
    provenance: dict[str, Any]
    extras: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if isinstance(self.provenance, Provenance):
            self.provenance = {k: getattr(self.provenance, k) for k in PROVENANCE_KEYS}
        self.provenance = check_provenance(self.provenance, "EpisodeMeta.provenance")
        for name in ("object_id", "class_name", "split"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise DatasetError(f"EpisodeMeta.{name} must be a non-empty string, got {getattr(self, name)!r}")
        if self.provenance["object_id"] != self.object_id:
            raise DatasetError(f"EpisodeMeta: provenance object_id {self.provenance['object_id']!r} != "
                               f"object_id {self.object_id!r}")
        if self.hands not in HANDS:
            raise DatasetError(f"EpisodeMeta.hands must be one of {HANDS}, got {self.hands!r}")
        if self.seed_source != self.provenance["source"]:
            raise DatasetError(f"EpisodeMeta.seed_source {self.seed_source!r} != provenance source "
                               f"{self.provenance['source']!r}")
        self._check_roles_and_phases()
        self._check_keyframe()
        self.grasp_metrics = jsonable(dict(self.grasp_metrics))
        self.ik_residuals = jsonable(dict(self.ik_residuals))
        self.extras = jsonable(dict(self.extras))
        self.lift_height = float(self.lift_height)
        if not math.isfinite(self.lift_height):
            raise DatasetError(f"EpisodeMeta.lift_height must be finite, got {self.lift_height}")
        self.held_at_end = bool(self.held_at_end)

    @property
    def sides(self) -> tuple[str, ...]:
        return SIDES if self.hands == "both" else (self.hands,)

    def _check_roles_and_phases(self) -> None:
        self.roles = {str(k): str(v) for k, v in dict(self.roles).items()}
        if not set(self.roles) <= set(self.sides):
            raise DatasetError(f"EpisodeMeta.roles: sides {sorted(self.roles)} not among hands {self.sides}")
        pb = {str(k): int(v) for k, v in dict(self.phase_boundaries).items()}
        unknown = set(pb) - set(PHASE_NAMES)
        if unknown:
            raise DatasetError(f"EpisodeMeta.phase_boundaries: unknown phases {sorted(unknown)}; known {PHASE_NAMES}")
        self.phase_boundaries = pb

    def _check_keyframe(self) -> None:
        kf = self.keyframe
        if not isinstance(kf, dict) or "hands" not in kf or "object_pose" not in kf:
            raise DatasetError("EpisodeMeta.keyframe must be a dict with 'hands' and 'object_pose' "
                               "(see make_keyframe)")
        kf = jsonable(kf)
        sides = sorted(h.get("side") for h in kf["hands"])
        if sides != sorted(self.sides):
            raise DatasetError(f"EpisodeMeta.keyframe: hand sides {sides} do not match hands={self.hands!r}")
        for h in kf["hands"]:
            _check_vec(h, "position", 3, f"keyframe {h['side']} hand")
            _check_vec(h, "quaternion", 4, f"keyframe {h['side']} hand")
            if "joints" not in h:
                raise DatasetError(f"EpisodeMeta.keyframe {h['side']} hand has no 'joints'")
        _check_vec(kf["object_pose"], "position", 3, "keyframe object_pose")
        _check_vec(kf["object_pose"], "quaternion", 4, "keyframe object_pose")
        self.keyframe = kf

    def check_frames(self, frames: EpisodeFrames) -> None:
        """Raise :class:`DatasetError` when ``phase_boundaries`` disagree with the frames' phase ids."""
        got = frames.phase_boundaries()
        if got != self.phase_boundaries:
            raise DatasetError(f"episode of {self.object_id!r} (seed {self.provenance['seed_index']}): "
                               f"phase_boundaries {self.phase_boundaries} != frames' phases {got}")

    def to_dict(self) -> dict[str, Any]:
        return {f.name: jsonable(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "EpisodeMeta":
        """From :meth:`to_dict` output or an ``episodes.jsonl`` row (its index/count keys are ignored)."""
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names - set(ROW_KEYS)
        if unknown:
            raise DatasetError(f"EpisodeMeta.from_dict: unknown keys {sorted(unknown)}")
        return cls(**{k: v for k, v in d.items() if k in names})


def _check_vec(d: dict, key: str, n: int, where: str) -> None:
    v = np.asarray(d.get(key, []), dtype=float).reshape(-1)
    if v.shape != (n,) or not np.isfinite(v).all():
        raise DatasetError(f"EpisodeMeta.{where}: {key} must be {n} finite numbers, got {d.get(key)!r}")


def check_provenance(p: Any, where: str) -> dict[str, Any]:
    """A provenance dict (object_id, source, seed_index, rng_seed) with its types checked."""
    if isinstance(p, Provenance):
        p = {k: getattr(p, k) for k in PROVENANCE_KEYS}
    if not isinstance(p, dict) or set(PROVENANCE_KEYS) - set(p):
        raise DatasetError(f"{where}: needs keys {PROVENANCE_KEYS}, got {p!r}")
    if p["source"] not in SEED_SOURCES:
        raise DatasetError(f"{where}: source must be one of {SEED_SOURCES}, got {p['source']!r}")
    out = jsonable(dict(p))
    out["seed_index"], out["rng_seed"] = int(out["seed_index"]), int(out["rng_seed"])
    return out


def check_rejected_row(row: dict[str, Any]) -> dict[str, Any]:
    """A rejected-candidate row: object_id, failure (a ``FailureReason`` value), stage (where it left
    the chain, e.g. ``"ik"``), provenance, plus any JSON-safe numbers (e.g. ``lift_height``)."""
    if not isinstance(row, dict):
        raise DatasetError(f"rejected row must be a dict, got {type(row).__name__}")
    missing = [k for k in REJECTED_REQUIRED if k not in row]
    if missing:
        raise DatasetError(f"rejected row misses {missing}: {row!r}")
    out = jsonable(dict(row))
    valid = {f.value for f in FailureReason}
    if out["failure"] not in valid:
        raise DatasetError(f"rejected row: failure {out['failure']!r} is not a FailureReason ({sorted(valid)})")
    out["provenance"] = check_provenance(row["provenance"], "rejected row provenance")
    if out["provenance"]["object_id"] != out["object_id"]:
        raise DatasetError(f"rejected row: provenance object_id {out['provenance']['object_id']!r} != "
                           f"{out['object_id']!r}")
    return out
