"""``HumanPreGrasp``: one human pre-grasp (pre-contact hand pose) in an object's frame, and npz I/O for lists of them.

Frames and units: everything is in the object frame (origin at the object centre, z up), metres and
radians. ``wrist_rot`` maps hand-frame vectors (see :mod:`hand_model`: +z distal, +y radial for a right
hand, +x palmar) to the object frame; ``wrist_pos`` is the wrist keypoint. ``approach_dir`` is the unit
direction the hand moves along toward the object (from the pre-grasp to contact).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from synmandex_envs.runtime import atomic_write

__all__ = [
    "SIDES",
    "GRASP_TYPES",
    "HAND_ROLES",
    "SOURCES",
    "RecordError",
    "HumanPreGrasp",
    "save_records",
    "load_records",
]

SIDES: tuple[str, ...] = ("left", "right")
# Taxonomy grasp types of the corpus synthesizer (Feix et al. GRASP taxonomy, coarse classes).
GRASP_TYPES: tuple[str, ...] = ("power_wrap", "precision_pinch", "tripod", "lateral", "hook")
# Role of this hand: a one-hand grasp, or one hand of a bimanual pair (both support; support + pinch;
# cage from opposite sides).
HAND_ROLES: tuple[str, ...] = ("single", "support", "pinch", "cage")
SOURCES: tuple[str, ...] = ("taxonomy", "grab", "contactpose", "keypoints", "diffusion", "other")


class RecordError(ValueError):
    """A HumanPreGrasp with bad fields."""


def _arr(x, shape: tuple[int, ...], name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != shape:
        raise RecordError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise RecordError(f"{name} contains NaN or inf")
    return a


@dataclass
class HumanPreGrasp:
    """A human pre-grasp in the object frame (metres, radians).

    object_id: library id of the object; side: "left" | "right"; grasp_type: one of GRASP_TYPES;
    hand_role: one of HAND_ROLES; approach_dir (3,) unit vector; wrist_pos (3,); wrist_rot (3,3)
    rotation, hand frame -> object frame; theta (20,) joint angles (hand_model.THETA_NAMES);
    keypoints (21,3) MediaPipe order; source: where it came from (SOURCES); scale: hand-model scale;
    pair_id: shared by the two hands of one bimanual grasp (-1 for none); meta: free-form JSON-able.
    """

    object_id: str
    side: str
    grasp_type: str
    hand_role: str
    approach_dir: np.ndarray
    wrist_pos: np.ndarray
    wrist_rot: np.ndarray
    theta: np.ndarray
    keypoints: np.ndarray
    source: str = "taxonomy"
    scale: float = 1.0
    pair_id: int = -1
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.side not in SIDES:
            raise RecordError(f"side must be one of {SIDES}, got {self.side!r}")
        if self.grasp_type not in GRASP_TYPES:
            raise RecordError(f"grasp_type must be one of {GRASP_TYPES}, got {self.grasp_type!r}")
        if self.hand_role not in HAND_ROLES:
            raise RecordError(f"hand_role must be one of {HAND_ROLES}, got {self.hand_role!r}")
        if self.source not in SOURCES:
            raise RecordError(f"source must be one of {SOURCES}, got {self.source!r}")
        self.approach_dir = _arr(self.approach_dir, (3,), "approach_dir")
        n = np.linalg.norm(self.approach_dir)
        if n < 1e-9:
            raise RecordError("approach_dir must be non-zero")
        self.approach_dir = self.approach_dir / n
        self.wrist_pos = _arr(self.wrist_pos, (3,), "wrist_pos")
        self.wrist_rot = _arr(self.wrist_rot, (3, 3), "wrist_rot")
        if not np.allclose(self.wrist_rot @ self.wrist_rot.T, np.eye(3), atol=1e-4) or np.linalg.det(self.wrist_rot) < 0:
            raise RecordError("wrist_rot must be a proper rotation matrix")
        self.theta = _arr(self.theta, (20,), "theta")
        self.keypoints = _arr(self.keypoints, (21, 3), "keypoints")
        self.scale = float(self.scale)

    def to_dict(self) -> dict:
        """JSON-safe dict (arrays as nested lists); :meth:`from_dict` rebuilds the record."""
        d = {f: getattr(self, f) for f in _STR_FIELDS}
        d.update({f: getattr(self, f).tolist() for f in _ARRAY_FIELDS})
        d.update(scale=self.scale, pair_id=int(self.pair_id), meta=dict(self.meta))
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "HumanPreGrasp":
        unknown = set(d) - set(cls.__dataclass_fields__)
        if unknown:
            raise RecordError(f"unknown HumanPreGrasp keys {sorted(unknown)}")
        return cls(**d)


_ARRAY_FIELDS = ("approach_dir", "wrist_pos", "wrist_rot", "theta", "keypoints")
_STR_FIELDS = ("object_id", "side", "grasp_type", "hand_role", "source")


def save_records(path: str | Path, records: Sequence[HumanPreGrasp]) -> Path:
    """Write records as one npz of stacked arrays (no pickles; ``meta`` is stored as JSON strings)."""
    import json

    path = Path(path)
    if not records:
        raise RecordError("no records to save")
    data: dict[str, np.ndarray] = {}
    for f in _ARRAY_FIELDS:
        data[f] = np.stack([getattr(r, f) for r in records]).astype(np.float32)
    for f in _STR_FIELDS:
        data[f] = np.array([getattr(r, f) for r in records], dtype=str)
    data["scale"] = np.array([r.scale for r in records], dtype=np.float32)
    data["pair_id"] = np.array([r.pair_id for r in records], dtype=np.int64)
    data["meta"] = np.array([json.dumps(r.meta, sort_keys=True) for r in records], dtype=str)
    # atomic: a crash never leaves a half-written corpus file
    return atomic_write(path, lambda fh: np.savez_compressed(fh, **data))


def load_records(path: str | Path) -> list[HumanPreGrasp]:
    """Read records written by :func:`save_records`."""
    import json

    with np.load(Path(path), allow_pickle=False) as z:
        n = len(z["object_id"])
        cols = {k: z[k] for k in z.files}
    out = []
    for i in range(n):
        out.append(
            HumanPreGrasp(
                **{f: str(cols[f][i]) for f in _STR_FIELDS},
                **{f: cols[f][i].astype(np.float64) for f in _ARRAY_FIELDS},
                scale=float(cols["scale"][i]),
                pair_id=int(cols["pair_id"][i]),
                meta=json.loads(str(cols["meta"][i])),
            )
        )
    return out


def iter_object_ids(records: Iterable[HumanPreGrasp]) -> list[str]:
    """Distinct object ids in first-seen order."""
    seen: dict[str, None] = {}
    for r in records:
        seen.setdefault(r.object_id, None)
    return list(seen)
