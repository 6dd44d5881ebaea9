"""Records passed between generator stages (see DESIGN.md "Data flow").

Frames and units: every pose here is a hand's root (palm) link in the **object frame** (origin at
the object centre, z up in the object's designed orientation), metres, quaternions wxyz. Joint
vectors are radians in the hand spec's ``actuated_joint_names`` order.
"""
from __future__ import annotations

import enum
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

SEED_SOURCES = ("human_prior", "random", "taxonomy", "retarget_only")
SIDES = ("left", "right")


class RecordError(ValueError):
    """A record built with inconsistent fields (bad shapes, unknown side or source)."""


class FailureReason(str, enum.Enum):
    """Why a candidate left the chain (counted by the generator's summary)."""

    penetration = "penetration"
    no_force_closure = "no_force_closure"
    too_few_contacts = "too_few_contacts"
    table_collision = "table_collision"
    self_collision = "self_collision"
    floating_unstable = "floating_unstable"
    ik_unreachable = "ik_unreachable"
    arm_collision = "arm_collision"
    lift_failed = "lift_failed"
    slip = "slip"
    disturbed_before_grasp = "disturbed_before_grasp"
    sim_unstable = "sim_unstable"


@dataclass(frozen=True)
class Provenance:
    """Where a candidate came from: object, seed source, index among the object's seeds, RNG seed."""

    object_id: str
    source: str
    seed_index: int
    rng_seed: int

    def __post_init__(self):
        if self.source not in SEED_SOURCES:
            raise RecordError(f"provenance source must be one of {SEED_SOURCES}, got {self.source!r}")

    def to_dict(self) -> dict[str, Any]:
        return {"object_id": self.object_id, "source": self.source, "seed_index": int(self.seed_index),
                "rng_seed": int(self.rng_seed)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Provenance":
        return cls(**_fields(cls, d))


@dataclass
class HandPose:
    """One hand: ``side``, wrist (root link) position (3,) m and quaternion (4,) wxyz in the object
    frame, joint vector (n,) rad, and the spec name it refers to (e.g. ``xhand_right``)."""

    side: str
    position: np.ndarray
    quaternion: np.ndarray
    joints: np.ndarray
    hand: str = ""

    def __post_init__(self):
        if self.side not in SIDES:
            raise RecordError(f"side must be one of {SIDES}, got {self.side!r}")
        self.position = np.asarray(self.position, dtype=np.float64).reshape(3)
        q = np.asarray(self.quaternion, dtype=np.float64).reshape(4)
        norm = np.linalg.norm(q)
        if not np.isfinite(norm) or norm < 1e-9:
            raise RecordError(f"quaternion must be a finite non-zero wxyz 4-vector, got {q}")
        self.quaternion = q / norm
        self.joints = np.asarray(self.joints, dtype=np.float64).reshape(-1)

    def to_dict(self) -> dict[str, Any]:
        return {"side": self.side, "position": self.position.tolist(), "quaternion": self.quaternion.tolist(),
                "joints": self.joints.tolist(), "hand": self.hand}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "HandPose":
        return cls(**_fields(cls, d))


@dataclass
class RobotSeed:
    """A robot-native initial configuration for refinement (from retargeting, taxonomy or random).

    ``poses`` holds one :class:`HandPose` (unimanual) or a left and a right one (bimanual)."""

    poses: list[HandPose]
    provenance: Provenance

    def __post_init__(self):
        sides = [p.side for p in self.poses]
        if not 1 <= len(sides) <= 2 or len(set(sides)) != len(sides):
            raise RecordError(f"a seed holds one hand or one left + one right hand, got sides {sides}")

    @property
    def side(self) -> str:
        """``left``/``right`` for one hand, ``both`` for two."""
        return self.poses[0].side if len(self.poses) == 1 else "both"

    def pose(self, side: str) -> HandPose:
        for p in self.poses:
            if p.side == side:
                return p
        raise RecordError(f"seed has no {side!r} hand (sides: {[p.side for p in self.poses]})")

    def to_dict(self) -> dict[str, Any]:
        """``{"poses": [HandPose dicts], "provenance": {...}}``: the layout of the retarget command's
        ``<object_id>.json`` lists, which ``refine init=seeds`` reads back with :meth:`from_dict`."""
        return {"poses": [p.to_dict() for p in self.poses], "provenance": self.provenance.to_dict()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "RobotSeed":
        d = _fields(cls, d)
        return cls([HandPose.from_dict(p) for p in d["poses"]], Provenance.from_dict(d["provenance"]))


@dataclass
class RefinedGrasp:
    """A refined candidate: final hand poses, its grasp metrics (a ``GraspMetrics`` of
    :mod:`synmandex_data.grasp.metrics`), ``failure`` (None when admitted) and provenance.
    ``extras`` carries per-candidate diagnostics (final energy terms, active contact regions)."""

    poses: list[HandPose]
    metrics: Any
    failure: FailureReason | None
    provenance: Provenance
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def admitted(self) -> bool:
        return self.failure is None

    def to_dict(self) -> dict[str, Any]:
        m = self.metrics
        metrics = asdict(m) if hasattr(m, "__dataclass_fields__") else dict(m or {})
        return {"poses": [p.to_dict() for p in self.poses], "metrics": _plain(metrics),
                "failure": None if self.failure is None else self.failure.value,
                "provenance": self.provenance.to_dict(), "extras": _plain(self.extras)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "RefinedGrasp":
        """Inverse of :meth:`to_dict`; ``metrics`` becomes a ``GraspMetrics`` again (None stays None)."""
        d = _fields(cls, d)
        metrics = d.get("metrics")
        if metrics:
            from synmandex_data.grasp.metrics import GraspMetrics

            metrics = GraspMetrics(**_fields(GraspMetrics, metrics))
        failure = d.get("failure")
        return cls([HandPose.from_dict(p) for p in d["poses"]], metrics or None,
                   None if failure is None else FailureReason(failure), Provenance.from_dict(d["provenance"]),
                   dict(d.get("extras") or {}))


def _fields(record_type: type, d: dict[str, Any]) -> dict[str, Any]:
    """``d`` after checking it is a dict whose keys are all fields of ``record_type``."""
    if not isinstance(d, dict):
        raise RecordError(f"{record_type.__name__} needs a dict, got {type(d).__name__}")
    unknown = set(d) - {f.name for f in fields(record_type)}
    if unknown:
        raise RecordError(f"unknown {record_type.__name__} keys {sorted(unknown)}")
    return dict(d)


def _plain(obj):
    """numpy scalars / arrays -> JSON-safe Python values."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, enum.Enum):
        return obj.value
    return obj
