"""Collision-free joint-space paths on OMPL 2.0.1, and their time law at the control rate.

The planner works in whatever joint subspace it is given (one arm's 6 joints, both arms' 12, ...):
states are (n,) vectors in rad between ``lower`` and ``upper``; the caller holds every other joint
fixed inside its ``is_valid``. ``is_valid`` is *batched*: it takes (K, n) states and returns (K,)
bools, because the real checker (sphere model on the 36-joint robot, torch) costs far less per state
in a batch. OMPL's per-state validity callback still calls it one state at a time (sampled states),
but every edge OMPL checks goes through :class:`_BatchedMotionValidator`, which densifies the edge
and checks all its states in one call, and the straight segment start -> goal is tried first in one
batched call and returned as it is when valid (no planner run).

Edges are checked at ``check_step_rad``: no joint moves more than that between two checked states
(an L-infinity step, so the bound means the same thing for every joint). :func:`densify` and
:func:`path_is_valid` use the same rule, and every planned path is re-checked with them before it
is returned.

Determinism: ``seed`` resets OMPL's global seed generator before each plan (``ompl.util.RNG.setSeed``;
OMPL 2.0.1 logs an error when random numbers were already drawn in the process but still resets the
generator -- measured: the same seed gives the same path in one process and across processes; the
log line is silenced). Not reproducible: a plan that ends on the time limit, and a simplification
cut by ``simplify_time_s`` (both depend on the machine's speed).
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

# Planners that stop at their first solution and were checked to run with the Python motion
# validator; RRTstar is asymptotically optimal and uses the whole time limit.
PLANNERS = ("RRTConnect", "RRT", "KPIECE1", "BKPIECE1", "LBKPIECE1", "RRTstar")
SIMPLIFY_MODES = ("full", "reduce", "none")

IsValidFn = Callable[[np.ndarray], np.ndarray]


class PlannerError(ValueError):
    """Bad planner input or configuration; the message names it."""


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of :func:`plan_joint_path` and of :func:`retime` (its speed limits).

    planner: an OMPL geometric planner name from ``PLANNERS``.
    time_limit_s: wall-clock budget of the OMPL solve (s).
    check_step_rad: largest per-joint change between two checked states on an edge (rad).
    range_rad: the planner's extension length (OMPL ``range``, L2 in rad); 0 = OMPL's default
        (0.2 x the space's maximum extent).
    simplify: OMPL's path simplifier on a planned path: "full" (``PathSimplifier.simplify``:
        vertex reduction, shortcuts, perturbation, until the path stops improving), "reduce"
        (``reduceVertices`` + ``collapseCloseVertices`` only: cheaper, longer paths) or "none".
    simplify_time_s: None = "full" runs to convergence (reproducible for a seed); a number bounds it
        (s), which makes the path depend on the machine's speed when the bound bites (measured on
        the UR5e benchmark: a 0.5 s bound cut 1 of 3 seeds short).
    straight_line_first: check the straight segment start -> goal first and return it when valid.
    batch_edges: check each OMPL edge in one batched ``is_valid`` call (default); False uses OMPL's
        own discrete motion validator (one callback per state, L2 step ``check_step_rad``, which
        bounds every joint's step too) -- kept to measure what batching saves.
    max_joint_vel: joint speed limit of the time law (rad/s, every joint).
    max_joint_acc: joint acceleration limit of the time law (rad/s^2, every joint).
    seed: OMPL RNG seed (>= 1), or None to leave OMPL's seed alone (not reproducible).
    """

    planner: str = "RRTConnect"
    time_limit_s: float = 2.0
    check_step_rad: float = 0.01
    range_rad: float = 0.0
    simplify: str = "full"
    simplify_time_s: float | None = None
    straight_line_first: bool = True
    batch_edges: bool = True
    max_joint_vel: float = 1.0
    max_joint_acc: float = 2.0
    seed: int | None = 1

    def __post_init__(self):
        if self.planner not in PLANNERS:
            raise PlannerError(f"planner={self.planner!r} is not one of {PLANNERS}")
        for name in ("time_limit_s", "check_step_rad", "max_joint_vel", "max_joint_acc"):
            if not float(getattr(self, name)) > 0:
                raise PlannerError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not float(self.range_rad) >= 0:
            raise PlannerError(f"range_rad must be >= 0, got {self.range_rad!r}")
        if self.simplify not in SIMPLIFY_MODES:
            raise PlannerError(f"simplify={self.simplify!r} is not one of {SIMPLIFY_MODES}")
        if self.simplify_time_s is not None and not float(self.simplify_time_s) > 0:
            raise PlannerError(f"simplify_time_s must be > 0 or None, got {self.simplify_time_s!r}")
        if self.seed is not None and (int(self.seed) != self.seed or self.seed < 1):
            raise PlannerError(f"seed must be an integer >= 1 (OMPL rejects 0) or None, got {self.seed!r}")

    @classmethod
    def from_dict(cls, d: dict) -> "PlannerConfig":
        """Build from a plain dict; unknown keys raise :class:`PlannerError` naming them."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise PlannerError(f"unknown PlannerConfig key(s) {unknown}; known: {sorted(known)}")
        return cls(**d)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class PlanResult:
    """Outcome of :func:`plan_joint_path`.

    path: (W, n) waypoints in rad, ``path[0]`` = start and ``path[-1]`` = goal exactly as given;
        (0, n) when not solved. Consecutive waypoints are joined by straight segments, all checked
        at ``check_step_rad``.
    solved: whether ``path`` is a valid collision-free path.
    reason: "straight_line" or "planned" when solved; otherwise "start_out_of_bounds",
        "goal_out_of_bounds", "start_invalid", "goal_invalid", "timeout" (no exact solution in the
        time limit), "path_check_failed" (the final dense re-check failed), or OMPL's status in
        snake case.
    planner: the OMPL planner name ("" when none ran).
    plan_time_s: wall time of the whole call (s), checks included.
    n_validity_calls: number of (batched) ``is_valid`` calls.
    n_states_checked: states passed to ``is_valid`` in total.
    """

    path: np.ndarray
    solved: bool
    reason: str
    planner: str
    plan_time_s: float
    n_validity_calls: int
    n_states_checked: int

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["path"] = self.path.tolist()
        return d


@dataclass
class _Counter:
    """Wraps the user's ``is_valid``: checks its output and counts calls and states."""

    fn: IsValidFn
    n: int
    calls: int = 0
    states: int = 0
    _name: str = field(default="is_valid", repr=False)

    def __call__(self, q: np.ndarray) -> np.ndarray:
        self.calls += 1
        self.states += len(q)
        out = np.asarray(self.fn(q))
        if out.shape != (len(q),):
            raise PlannerError(f"{self._name} must return shape ({len(q)},) for ({len(q)}, {self.n}) states, "
                               f"got {out.shape}")
        return out.astype(bool)


def _segment(a: np.ndarray, b: np.ndarray, max_step: float) -> np.ndarray:
    """(m+1, n) states from a to b (both exact), no joint moving more than max_step between two."""
    m = max(1, math.ceil(float(np.abs(b - a).max(initial=0.0)) / max_step - 1e-9))
    pts = a + (b - a) * (np.arange(m + 1) / m)[:, None]
    pts[0], pts[-1] = a, b
    return pts


def densify(path: np.ndarray, max_step: float) -> np.ndarray:
    """(W, n) waypoints -> (M, n) states along the straight segments with every waypoint kept exactly
    and no joint changing by more than ``max_step`` (rad) between consecutive states."""
    path = np.asarray(path, float)
    if path.ndim != 2 or len(path) == 0:
        raise PlannerError(f"path must be (W, n) with W >= 1, got shape {path.shape}")
    if not max_step > 0:
        raise PlannerError(f"max_step must be > 0, got {max_step!r}")
    parts = [path[:1]] + [_segment(a, b, max_step)[1:] for a, b in zip(path[:-1], path[1:])]
    return np.concatenate(parts, axis=0)


def path_is_valid(path: np.ndarray, is_valid: IsValidFn, max_step: float) -> bool:
    """Whether every state of ``densify(path, max_step)`` is valid (one batched ``is_valid`` call)."""
    states = densify(path, max_step)
    out = np.asarray(is_valid(states))
    if out.shape != (len(states),):
        raise PlannerError(f"is_valid must return shape ({len(states)},), got {out.shape}")
    return bool(out.all())


class _BatchedMotionValidator(ob.MotionValidator):
    """OMPL motion check of an edge s1 -> s2 in one batched call: s1 is valid (OMPL's contract),
    the states after it up to s2 are checked at ``step``."""

    def __init__(self, si: ob.SpaceInformation, check: _Counter, n: int, step: float):
        super().__init__(si)
        self._check, self._n, self._step = check, n, step

    def checkMotion(self, s1, s2) -> bool:  # noqa: N802 (OMPL's name)
        a = np.asarray(s1[0:self._n], float)
        b = np.asarray(s2[0:self._n], float)
        return bool(self._check(_segment(a, b, self._step)[1:]).all())


def _as_vec(name: str, x, n: int | None) -> np.ndarray:
    v = np.asarray(x, float)
    if v.ndim != 1 or (n is not None and v.shape != (n,)):
        raise PlannerError(f"{name} must be a 1-D vector of length {n}, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise PlannerError(f"{name} has non-finite entries: {v}")
    return v


def _seed_ompl(seed: int) -> None:
    """Reset OMPL's seed generator; silence its 'already started' error (it resets anyway)."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(level)


def _to_array(path: og.PathGeometric, n: int) -> np.ndarray:
    return np.array([path.getState(i)[0:n] for i in range(path.getStateCount())], float)


def _solve_ompl(start: np.ndarray, goal: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                check: _Counter, cfg: PlannerConfig) -> tuple[np.ndarray | None, str]:
    """Run the OMPL planner; (path (W, n), "planned") or (None, reason)."""
    n = len(start)
    if cfg.seed is not None:
        _seed_ompl(cfg.seed)  # before any sampler exists, so every RNG of this plan is seeded
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: bool(check(np.asarray(s[0:n], float)[None])[0]))
    if cfg.batch_edges:
        motion = _BatchedMotionValidator(si, check, n, cfg.check_step_rad)  # a local: alive until the solve ends
        si.setMotionValidator(motion)
    else:  # OMPL's resolution is a fraction of the space's maximum extent (L2)
        si.setStateValidityCheckingResolution(cfg.check_step_rad / si.getMaximumExtent())
    si.setup()
    ss = og.SimpleSetup(si)
    s, g = space.allocState(), space.allocState()
    s[0:n], g[0:n] = start.tolist(), goal.tolist()
    ss.setStartAndGoalStates(s, g)
    planner = getattr(og, cfg.planner)(si)
    if cfg.range_rad > 0:
        planner.setRange(float(cfg.range_rad))
    ss.setPlanner(planner)
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_WARN)  # OMPL logs every solve at INFO
    try:
        status = ss.solve(float(cfg.time_limit_s))
        if not ss.haveExactSolutionPath():
            text = status.asString().lower().replace(" ", "_")
            return None, "timeout" if text in ("timeout", "approximate_solution") else text
        path = ss.getSolutionPath()  # simplified in place
        simplifier = ss.getPathSimplifier()
        if cfg.simplify == "full" and cfg.simplify_time_s is None:
            simplifier.simplifyMax(path)
        elif cfg.simplify == "full":
            simplifier.simplify(path, float(cfg.simplify_time_s))
        elif cfg.simplify == "reduce":
            simplifier.reduceVertices(path)
            simplifier.collapseCloseVertices(path)
        return _to_array(path, n), "planned"
    finally:
        ou.setLogLevel(level)


def plan_joint_path(start, goal, lower, upper, is_valid: IsValidFn,
                    cfg: PlannerConfig | None = None) -> PlanResult:
    """A collision-free joint-space path start -> goal (rad, (n,) each) inside [lower, upper].

    ``is_valid((K, n) float64) -> (K,) bool`` says which states are collision-free (it must be
    deterministic for the seed to make the plan reproducible). Bounds are inclusive. The straight
    segment is returned when valid (``cfg.straight_line_first``); otherwise the OMPL planner runs.
    """
    cfg = cfg or PlannerConfig()
    t0 = time.perf_counter()
    start = _as_vec("start", start, None)
    n = len(start)
    goal, lower, upper = (_as_vec(k, v, n) for k, v in (("goal", goal), ("lower", lower), ("upper", upper)))
    if not np.all(lower < upper):
        raise PlannerError(f"lower must be < upper in every joint, got lower={lower} upper={upper}")
    check = _Counter(is_valid, n)

    def result(path: np.ndarray | None, reason: str, planner: str = "") -> PlanResult:
        solved = path is not None
        return PlanResult(path if solved else np.zeros((0, n)), solved, reason, planner,
                          time.perf_counter() - t0, check.calls, check.states)

    for name, q in (("start", start), ("goal", goal)):
        if np.any(q < lower) or np.any(q > upper):
            return result(None, f"{name}_out_of_bounds")
    ends_ok = check(np.stack([start, goal]))
    if not ends_ok[0]:
        return result(None, "start_invalid")
    if not ends_ok[1]:
        return result(None, "goal_invalid")
    straight = np.stack([start, goal])
    if cfg.straight_line_first and check(_segment(start, goal, cfg.check_step_rad)).all():
        return result(straight, "straight_line")
    path, reason = _solve_ompl(start, goal, lower, upper, check, cfg)
    if path is None:
        return result(None, reason, cfg.planner)
    tol = 1e-9 * max(1.0, float(np.abs(upper - lower).max()))
    if np.abs(path[0] - start).max() > tol or np.abs(path[-1] - goal).max() > tol:
        raise RuntimeError(f"OMPL path endpoints moved: {path[0]} vs {start}, {path[-1]} vs {goal}")
    path[0], path[-1] = start, goal  # exactly as given
    if not path_is_valid(path, check, cfg.check_step_rad):
        return result(None, "path_check_failed", cfg.planner)
    return result(path, reason, cfg.planner)


def _limits(name: str, x, n: int, allow_inf: bool) -> np.ndarray:
    v = np.broadcast_to(np.asarray(x, float), (n,)).copy()
    if not np.all(v > 0) or np.any(np.isnan(v)) or (not allow_inf and not np.all(np.isfinite(v))):
        raise PlannerError(f"{name} must be > 0{'' if allow_inf else ' and finite'} per joint, got {x!r}")
    return v


def _trapezoid(vmax: float, amax: float) -> tuple[float, float, float]:
    """Rest-to-rest time law of u in [0, 1] under |du/dt| <= vmax, |d2u/dt2| <= amax:
    (accel time t_a, peak speed v_p, total time T)."""
    if math.isinf(amax):
        return 0.0, vmax, 1.0 / vmax
    if vmax * vmax / amax >= 1.0:  # never reaches vmax: triangular profile
        t_a = math.sqrt(1.0 / amax)
        return t_a, amax * t_a, 2.0 * t_a
    t_a = vmax / amax
    return t_a, vmax, t_a + 1.0 / vmax


def _progress(tau: np.ndarray, t_a: float, v_p: float, total: float) -> np.ndarray:
    """u(tau) of the trapezoid, tau in [0, total]."""
    if t_a == 0.0:
        return np.clip(v_p * tau, 0.0, 1.0)
    a = v_p / t_a
    u = np.where(tau < t_a, 0.5 * a * tau ** 2,
                 np.where(tau <= total - t_a, 0.5 * a * t_a ** 2 + v_p * (tau - t_a),
                          1.0 - 0.5 * a * (total - tau) ** 2))
    return np.clip(u, 0.0, 1.0)


def retime(path, dt: float, max_vel, max_acc=None) -> np.ndarray:
    """Sample the piecewise-linear joint path (W, n) rad at the control period ``dt`` (s): (T, n).

    Each segment gets a rest-to-rest trapezoidal time law under ``max_vel`` (rad/s) and ``max_acc``
    (rad/s^2; None = unbounded), each a scalar or (n,). Stopping at every waypoint is what an
    acceleration bound implies at a corner of a polyline, and it keeps the executed states on the
    checked segments (a corner blend would leave them). Sample k is at time k*dt; the first sample is
    ``path[0]``, the last is ``path[-1]`` exactly, and no joint moves more than ``max_vel * dt``
    between two samples.
    """
    path = np.asarray(path, float)
    if path.ndim != 2 or len(path) == 0 or not np.all(np.isfinite(path)):
        raise PlannerError(f"path must be a finite (W, n) array with W >= 1, got shape {path.shape}")
    if not dt > 0:
        raise PlannerError(f"dt must be > 0 s, got {dt!r}")
    n = path.shape[1]
    vmax = _limits("max_vel", max_vel, n, allow_inf=False)
    amax = _limits("max_acc", np.inf if max_acc is None else max_acc, n, allow_inf=True)
    keep = np.concatenate([[True], np.abs(np.diff(path, axis=0)).max(axis=1) > 0])
    path = path[keep]  # repeated waypoints carry no motion
    if len(path) == 1:
        return path.copy()
    laws = []
    for a, b in zip(path[:-1], path[1:]):
        d = np.abs(b - a)
        moving = d > 0
        laws.append(_trapezoid(float(np.min(vmax[moving] / d[moving])), float(np.min(amax[moving] / d[moving]))))
    ends = np.cumsum([law[2] for law in laws])
    n_steps = max(1, math.ceil(ends[-1] / dt - 1e-9))
    t = np.minimum(np.arange(n_steps + 1) * dt, ends[-1])
    seg = np.minimum(np.searchsorted(ends, t, side="right"), len(laws) - 1)
    out = np.empty((len(t), n))
    for i, (t_a, v_p, total) in enumerate(laws):
        sel = seg == i
        if sel.any():
            u = _progress(t[sel] - (ends[i] - total), t_a, v_p, total)
            out[sel] = path[i] + u[:, None] * (path[i + 1] - path[i])
    out[0], out[-1] = path[0], path[-1]
    return out


# ------------------------------------------------------------------------------------------------
# robot approach validity: the sphere model's checks AND the moving hands kept off the object
# ------------------------------------------------------------------------------------------------
def hand_object_clearance(model, q: np.ndarray, points: np.ndarray, sides) -> np.ndarray:
    """(K,) least clearance (m, negative = penetration) between the hand spheres (palm + fingers) of
    ``sides`` ("left" / "right") and world points (M, 3) m, for 36-D configurations ``q`` (K, 36) rad.

    ``model`` is a :class:`~synmandex_data.execute.collision.RobotSphereModel`. Its ``arm_object``
    check covers the arm links only (a grasping hand must reach the object), so a path planned
    against it alone may sweep the open hand through the object on its way to the pre-grasp."""
    import torch

    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 36:
        raise PlannerError(f"q must be (K, 36), got shape {q.shape}")
    if not len(pts):
        return np.full(len(q), np.inf)
    side_ids = [{"left": 0, "right": 1}[s] for s in sides]
    with torch.no_grad():
        centres = model.spheres(torch.as_tensor(q, dtype=model.dtype, device=model.device))
        hand = ~model.sphere_is_arm
        sel = torch.nonzero(hand & torch.isin(model.sphere_side, torch.as_tensor(side_ids, device=model.device))).flatten()
        p = torch.as_tensor(pts, dtype=model.dtype, device=model.device)
        near = torch.cdist(centres[:, sel], p[None].expand(len(q), -1, -1)).amin(-1) - model.radii[sel]
    return near.amin(1).cpu().numpy().astype(np.float64)


def approach_checker(model, q_fixed: np.ndarray, arm_idx: np.ndarray, points: np.ndarray, margins, sides,
                     hand_clearance: float | None) -> IsValidFn:
    """Batched ``is_valid`` over the joints ``arm_idx`` (every other joint fixed at ``q_fixed`` (36,)):
    the sphere model's checks under ``margins`` and, unless ``hand_clearance`` is None, every hand
    sphere of ``sides`` at least ``hand_clearance`` m from the object points (M, 3)."""
    q_fixed = np.asarray(q_fixed, dtype=np.float64)
    arm_idx = np.asarray(arm_idx)

    def is_valid(arms: np.ndarray) -> np.ndarray:
        full = np.repeat(q_fixed[None], len(arms), 0)
        full[:, arm_idx] = np.asarray(arms)
        ok = model.is_collision_free(full, points, margins)
        if hand_clearance is not None:
            ok &= hand_object_clearance(model, full, points, sides) >= hand_clearance
        return ok

    return is_valid
