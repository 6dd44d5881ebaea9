"""Phase trajectories: home -> approach -> pre-grasp -> close -> squeeze -> lift -> hold, at the control rate.

Every row of an :class:`ArmHandPlan` is one control step's ``pd_joint_pos`` target, 36-D in the
SynManDex order (left arm 6, left hand 12, right arm 6, right hand 12), radians. The phase lengths
follow UltraDexGrasp's protocol on the same robot (20 Hz control: grasp 32 steps, squeeze 12, lift 32
steps to +0.15 m); the approach comes from the motion planner, retimed by its trapezoidal time law.

Per phase (``synmandex_data.dataset.Phase`` ids, stored per frame in the dataset):

- ``approach``: the planned, collision-checked arm path from the home pose to the pre-grasp
  configuration (hand ``pregrasp_offset`` m back along its approach direction, fingers open);
- ``pregrasp``: onto the grasp wrist pose, fingers still open, by a straight joint-space move;
- ``close``: fingers from open to the refined grasp joints;
- ``squeeze``: fingers driven ``squeeze_delta`` rad past the grasp along each joint's closing
  direction (grasp minus open), clipped to the joint limits;
- ``lift``: arms from the grasp to the raised configuration (``lift_height`` m up), fingers squeezed;
- ``hold``: the raised configuration held, so the env's ``hold_steps`` success streak can complete.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from synmandex_data.config import known_fields

from synmandex_data.dataset.schema import Phase  # the per-frame phase ids stored in the dataset


HAND_SHAPE_CHECKS = ("approach", "inward")


class PhaseError(ValueError):
    """Bad phase configuration or inconsistent plan inputs."""


@dataclass
class PhaseConfig:
    """Phase lengths (control steps at 20 Hz) and offsets (m, rad); see the module docstring."""

    pregrasp_offset: float = 0.06
    pregrasp_open_fraction: float = 1.0
    pregrasp_steps: int = 16
    close_steps: int = 32
    squeeze_steps: int = 12
    squeeze_delta: float = 0.2
    lift_steps: int = 32
    lift_height: float = 0.15
    hold_steps: int = 16
    approach_min_steps: int = 8
    approach_hand_clearance: float | None = None
    """m: least clearance of the moving hands' spheres from the object along the planned approach
    (None: the arm-only object check of the collision model, the generator's default)"""
    pregrasp_offset_max: float | None = None
    """m: when the approach to the ``pregrasp_offset`` pose cannot be planned, retry farther back in
    ``pregrasp_offset_step`` increments up to this (None: no retries)"""
    pregrasp_offset_step: float = 0.03
    pregrasp_open_fractions: list[float] | None = None
    """further pre-grasp finger openings (each in [0, 1], like ``pregrasp_open_fraction``) tried per keyframe:
    the one whose inward move keeps the moving hands' spheres farthest from the object is used (None: only
    ``pregrasp_open_fraction``)"""
    inward_hand_clearance: float | None = None
    """m: least clearance of the moving hands' spheres from the object points along the commanded inward move
    (back-off pose -> grasp wrist pose, fingers at the pre-grasp opening); a keyframe below it at every opening
    is not executed (None: no check, the generator's default)"""
    approach_hand_hand_clearance: float | None = None
    """m: least clearance between the two moving hands' spheres along a two-hand approach, checked in the planner and
    on the executed rows (the sphere model leaves hand-hand pairs out; traced, the thumbs collided on the way in and
    one was pushed into the object) (None: no check, the generator's default)"""
    hand_shape_checks: list[str] | None = None
    """which hand clearances (``approach``: ``approach_hand_clearance``; ``inward``: ``inward_hand_clearance`` and
    the choice among ``pregrasp_open_fractions``) are measured on the hands' collision primitives (the shapes PhysX
    collides with; the sphere model under-covers the palm box by up to 18 mm, ``benchmarks/collision_coverage.py``)
    instead of the sphere model (None: spheres for both, the generator's default)"""

    def open_fractions(self) -> list[float]:
        """The pre-grasp finger openings to try, ``pregrasp_open_fraction`` first, no repeats."""
        out = [float(self.pregrasp_open_fraction)]
        for f in self.pregrasp_open_fractions or []:
            if all(abs(float(f) - g) > 1e-9 for g in out):
                out.append(float(f))
        return out

    def pregrasp_offsets(self) -> list[float]:
        """The back-off distances (m) to try, nearest first."""
        out = [float(self.pregrasp_offset)]
        if self.pregrasp_offset_max is not None:
            while out[-1] + self.pregrasp_offset_step <= float(self.pregrasp_offset_max) + 1e-9:
                out.append(out[-1] + float(self.pregrasp_offset_step))
        return out

    def pregrasp_steps_for(self, offset: float) -> int:
        """Steps of the pregrasp move for a back-off of ``offset`` m: the configured speed kept."""
        if self.pregrasp_offset <= 0:
            return int(self.pregrasp_steps)
        return max(int(self.pregrasp_steps), int(np.ceil(self.pregrasp_steps * offset / self.pregrasp_offset - 1e-9)))

    @classmethod
    def from_dict(cls, values: dict | None) -> "PhaseConfig":
        values = known_fields(cls, values, PhaseError, "phase config keys")
        cfg = cls(**values)
        for name in ("pregrasp_steps", "close_steps", "squeeze_steps", "lift_steps", "hold_steps", "approach_min_steps"):
            if int(getattr(cfg, name)) < 1:
                raise PhaseError(f"phases.{name} must be >= 1, got {getattr(cfg, name)}")
        for f in [cfg.pregrasp_open_fraction, *(cfg.pregrasp_open_fractions or [])]:
            if not 0.0 <= float(f) <= 1.0:
                raise PhaseError(f"phases.pregrasp_open_fraction(s) must be in [0, 1], got {f}")
        if cfg.lift_height <= 0 or cfg.pregrasp_offset < 0:
            raise PhaseError("phases.lift_height must be > 0 and pregrasp_offset >= 0")
        if cfg.pregrasp_offset_max is not None and (cfg.pregrasp_offset_max < cfg.pregrasp_offset
                                                    or cfg.pregrasp_offset_step <= 0):
            raise PhaseError(f"phases.pregrasp_offset_max ({cfg.pregrasp_offset_max}) must be >= pregrasp_offset "
                             f"({cfg.pregrasp_offset}) and pregrasp_offset_step > 0 ({cfg.pregrasp_offset_step})")
        bad = sorted(set(cfg.hand_shape_checks or []) - set(HAND_SHAPE_CHECKS))
        if bad:
            raise PhaseError(f"phases.hand_shape_checks entries must be in {HAND_SHAPE_CHECKS}, got {bad}")
        for name in ("approach_hand_clearance", "inward_hand_clearance", "approach_hand_hand_clearance"):
            if getattr(cfg, name) is not None and not np.isfinite(getattr(cfg, name)):
                raise PhaseError(f"phases.{name} must be finite or null, got {getattr(cfg, name)}")
        return cfg


@dataclass
class ArmHandPlan:
    """Joint targets ``actions`` (T, 36) rad, ``phase`` (T,) Phase ids, ``boundaries`` (phase name ->
    first step), and the configurations it was built from (``waypoints``: name -> (36,))."""

    actions: np.ndarray
    phase: np.ndarray
    boundaries: dict[str, int]
    waypoints: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.actions)


def hand_slices(side: str) -> tuple[slice, slice]:
    """(arm, hand) slices of one side in the 36-D vector."""
    if side == "left":
        return slice(0, 6), slice(6, 18)
    if side == "right":
        return slice(18, 24), slice(24, 36)
    raise PhaseError(f"side must be 'left' or 'right', got {side!r}")


def linear(a: np.ndarray, b: np.ndarray, steps: int) -> np.ndarray:
    """``steps`` targets from just after ``a`` to exactly ``b`` (smoothstep timing: zero end speeds)."""
    s = np.arange(1, steps + 1) / steps
    s = s * s * (3 - 2 * s)
    return a[None] + s[:, None] * (b - a)[None]


def squeeze_target(grasp: np.ndarray, open_: np.ndarray, delta: float, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Hand joints ``delta`` rad past ``grasp`` along the closing direction sign(grasp - open)."""
    direction = np.sign(grasp - open_)
    return np.clip(grasp + delta * direction, lower, upper)


def resample(start: np.ndarray, waypoints: np.ndarray, steps: int) -> np.ndarray:
    """``steps`` targets along the polyline ``start -> waypoints[0] -> ... -> waypoints[-1]`` (uniform in
    waypoint index, smoothstep timing); the last is exactly ``waypoints[-1]``."""
    knots = np.concatenate([np.asarray(start, dtype=np.float64)[None], np.asarray(waypoints, dtype=np.float64)])
    s = np.arange(1, steps + 1) / steps
    s = s * s * (3 - 2 * s) * (len(knots) - 1)
    i = np.minimum(np.floor(s).astype(int), len(knots) - 2)
    frac = (s - i)[:, None]
    return (1 - frac) * knots[i] + frac * knots[i + 1]


def pre_close_target(pregrasp: np.ndarray, grasp: np.ndarray, sides: list[str]) -> np.ndarray:
    """The end of the inward move (36,): the grasp arms, the fingers of ``sides`` still at the pre-grasp opening."""
    out = np.array(grasp, dtype=np.float64)
    for side in sides:
        out[hand_slices(side)[1]] = pregrasp[hand_slices(side)[1]]
    return out


def inward_rows(pregrasp: np.ndarray, grasp: np.ndarray, sides: list[str], steps: int) -> np.ndarray:
    """The pregrasp phase's targets (steps, 36): a joint-linear move from ``pregrasp`` (arms backed off, fingers
    at the pre-grasp opening) to :func:`pre_close_target`."""
    return linear(np.asarray(pregrasp, dtype=np.float64), pre_close_target(pregrasp, grasp, sides), int(steps))


def build_plan(*, home: np.ndarray, approach_path: np.ndarray, pregrasp: np.ndarray, grasp: np.ndarray,
               lift: np.ndarray, sides: list[str], open_hands: dict[str, np.ndarray], limits: np.ndarray,
               cfg: PhaseConfig, pregrasp_steps: int | None = None) -> ArmHandPlan:
    """Compose the phases from 36-D configurations.

    ``approach_path`` (T, 36): the retimed approach at the control rate (row 0 = home, last =
    pregrasp; padded to ``approach_min_steps``); ``pregrasp`` has the moving hands' arms at the backed-off pose and their
    fingers open; ``grasp`` the arms at the grasp and the fingers at the refined grasp; ``lift`` the
    arms raised (fingers as in ``grasp``). ``open_hands``: side -> (12,) open finger pose.
    ``limits`` (36, 2). Arms/hands of sides not in ``sides`` stay at ``home`` throughout.
    ``pregrasp_steps``: the pregrasp phase's length (default ``cfg.pregrasp_steps``).
    """
    for name, q in (("home", home), ("pregrasp", pregrasp), ("grasp", grasp), ("lift", lift)):
        if np.shape(q) != (36,) or not np.isfinite(q).all():
            raise PhaseError(f"{name} configuration must be a finite (36,) vector, got shape {np.shape(q)}")
    approach = np.asarray(approach_path, dtype=np.float64)[1:]  # row 0 is the current (home) state
    if len(approach) < cfg.approach_min_steps:
        approach = np.concatenate([approach if len(approach) else home[None],
                                   np.repeat((approach[-1:] if len(approach) else home[None]),
                                             cfg.approach_min_steps - max(len(approach), 1), 0)])
    inward = inward_rows(pregrasp, grasp, sides, int(pregrasp_steps or cfg.pregrasp_steps))
    pre_close = pre_close_target(pregrasp, grasp, sides)
    closed = grasp.copy()
    lifted = lift.copy()
    for side in sides:
        arm, hand = hand_slices(side)
        closed[hand] = squeeze_target(grasp[hand], open_hands[side], cfg.squeeze_delta, limits[hand, 0], limits[hand, 1])
        lifted[hand] = closed[hand]
    segments = [
        (Phase.APPROACH, approach),
        (Phase.PREGRASP, inward),
        (Phase.CLOSE, linear(pre_close, grasp, cfg.close_steps)),
        (Phase.SQUEEZE, linear(grasp, closed, cfg.squeeze_steps)),
        (Phase.LIFT, linear(closed, lifted, cfg.lift_steps)),
        (Phase.HOLD, lifted[None].repeat(cfg.hold_steps, 0)),
    ]
    actions, phase, boundaries, t = [], [], {}, 0
    for ph, rows in segments:
        boundaries[ph.name.lower()] = t
        actions.append(rows)
        phase.append(np.full(len(rows), int(ph)))
        t += len(rows)
    actions = np.clip(np.concatenate(actions), limits[:, 0], limits[:, 1])
    return ArmHandPlan(actions.astype(np.float32), np.concatenate(phase).astype(np.int64), boundaries,
                       {"home": home, "pregrasp": pregrasp, "grasp": grasp, "squeezed": closed, "lift": lifted})

