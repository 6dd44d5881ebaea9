"""Arm-aware two-hand keyframes for the generator: hands paired where BOTH UR5e arms reach them.

A bimanual grasp refined from arbitrary seeds knows nothing of the two arms: at the table yaws where each
wrist alone is reachable the two arms usually overlap or dip into the table (docs/generate_heldout_summary.md,
runs B / E / I / J1 / P1). The shared pre-pairing check, per table yaw of ``execute.yaws``:

1. per hand: the closed-form UR5e branches of its own arm that pass the sphere collision check with the
   other arm at home (:meth:`.stage.ObjectExecutor.wrist_branches`), the ``branches`` nearest home kept;
2. per (left, right) combination of those branches: the merged configuration
   (:func:`synmandex_data.tasks.pairing.merge_configurations`) must pass the full collision check (arms
   left-right, self, table, arm-object under the IK margins) and keep the two hands ``hand_margin`` m apart
   (:func:`synmandex_data.tasks.pairing.hand_clearance`) -- :func:`compatible`;
3. greedy matching (:func:`match`), each hand in at most one pair.

Used two ways (``pairing`` config of ``generate``):

- :func:`pair_seeds` (``pairing.seeds=arm_aware``, the default for prior seeds): one-hand prior seeds of
  each side paired BEFORE the joint refinement (inter-hand term on, the paper's protocol);
- :func:`pair_and_solve` (``pairing.mode=arm_aware``): one-hand grasps refined per side, paired AFTER
  refinement (best summed Q1 first, a pair's yaws cheapest first), then the generator's two-hand IK
  (:meth:`.stage.ObjectExecutor.solve_keyframes`) on their first ``execute.ik_yaws`` compatible yaws plus
  the hand-clearance check on the solution; the hands of pairs that IK rejects are matched again
  (``rounds`` times). Hands without any pair are ``ik_unreachable`` (no yaw where its own arm reaches it)
  or ``arm_collision`` (reachable alone, but no partner fits beside it). On small objects two one-hand
  grasps overlap (measured: 3 of 368 arm-compatible combinations keep the hands apart), so this mode
  suits large objects.

:func:`arm_reach_points` gives the shoulders that ``pairing.arm_seeds`` turns random seeds toward.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from synmandex_data.config import known_fields
from synmandex_data.records import FailureReason, RefinedGrasp
from synmandex_data.tasks.pairing import HAND_MARGIN, hand_clearance, pair_grasp

from .phases import hand_slices

MODES = ("joint", "arm_aware")


class PairingError(ValueError):
    """Bad pairing configuration."""


@dataclass
class PairingConfig:
    """``mode``: ``joint`` (bimanual seeds refined together, the paper's protocol) or ``arm_aware``
    (see the module docstring); ``branches``: closed-form branches per grasp and yaw kept for the
    pre-pairing (nearest home first); ``rounds``: matching rounds; ``hand_margin``: m, least
    clearance between the two hands' collision spheres; ``arm_seeds``: a two-hand run's random seeds
    drawn toward their own arm (:func:`arm_reach_points` as ``init_random.reach_from``, one-hand side
    seeds on their side's y half), in either mode. Defaults: the measured best two-hand setting
    (docs/generate_heldout_summary.md, runs J / P)."""

    mode: str = "joint"
    branches: int = 2
    rounds: int = 2
    hand_margin: float = HAND_MARGIN
    arm_seeds: bool = True
    seeds: str = "arm_aware"
    """joint mode, prior seeds (``human_prior`` / ``retarget_only``): ``index`` (i-th left + i-th right
    sample) or ``arm_aware`` (``seed_oversample`` x ``n_seeds`` samples per side retargeted, paired by
    :func:`pair_seeds`)"""
    seed_oversample: int = 8
    reach_seeds: bool = True
    """one-hand runs, prior seeds: ``seed_oversample`` x ``n_seeds`` retargeted and the ``n_seeds`` kept
    whose own arm reaches them first (:func:`reachable_seeds`); False: the seed filter's own choice"""
    reach_random: bool = True
    """one-hand runs, random seeds: ``seed_oversample`` x ``n_seeds`` drawn (``refine.init_random``), the
    ``n_seeds`` their arm reaches kept first, refined unprepared as random seeds are (False: the paper's
    Optimization-only baseline, ``n_seeds`` drawn and refined)"""

    @classmethod
    def from_dict(cls, values: dict | None) -> "PairingConfig":
        cfg = cls(**known_fields(cls, values, PairingError, "pairing config keys"))
        if cfg.mode not in MODES:
            raise PairingError(f"pairing.mode must be one of {MODES}, got {cfg.mode!r}")
        if cfg.seeds not in ("index", "arm_aware"):
            raise PairingError(f"pairing.seeds must be index or arm_aware, got {cfg.seeds!r}")
        if int(cfg.branches) < 1 or int(cfg.rounds) < 1 or int(cfg.seed_oversample) < 1:
            raise PairingError(f"pairing.branches, rounds and seed_oversample must be >= 1, got {cfg.branches}, "
                               f"{cfg.rounds}, {cfg.seed_oversample}")
        return cfg


def arm_reach_points(object_xy=(0.0, 0.0)) -> dict[str, list[float]]:
    """Side -> the UR5e shoulder (on the base's pan axis, ``d1`` above the base; m) in the frame of the
    object's rest pose (the Lift env's world shifted by ``-object_xy``): the ``reach_from`` points of
    arm-aware random seeds (:class:`synmandex_data.grasp.init.RandomInitConfig`)."""
    from . import ur5e_analytic

    out = {}
    for side in ("left", "right"):
        g = ur5e_analytic.UR5eGeometry.from_spec(side)
        p = g.world_from_dh0 @ np.array([0.0, 0.0, g.d1, 1.0])
        out[side] = [float(p[0] - object_xy[0]), float(p[1] - object_xy[1]), float(p[2])]
    return out


@dataclass
class Branches:
    """Per grasp of one side: ``q`` (Y, K, 6) rad of the ``K`` nearest-home collision-free closed-form
    branches per yaw, ``ok`` (Y, K), ``cost`` (Y, K) max |q - home| (rad, inf where not ok), and the
    grasp's 12 hand joints."""

    q: np.ndarray
    ok: np.ndarray
    cost: np.ndarray
    joints: np.ndarray

    @property
    def reachable(self) -> bool:
        return bool(self.ok.any())

    @classmethod
    def nearest(cls, q: np.ndarray, ok: np.ndarray, home_arm: np.ndarray, joints: np.ndarray, k: int) -> "Branches":
        """The ``k`` nearest-home branches per yaw of a closed-form table ``q`` (Y, 8, 6) / ``ok`` (Y, 8)."""
        cost = np.where(ok, np.abs(q - home_arm).max(-1), np.inf)
        order = np.argsort(cost, axis=1, kind="stable")[:, :k]
        take = lambda a: np.take_along_axis(a, order[..., None] if a.ndim == 3 else order, axis=1)  # noqa: E731
        return cls(take(q), take(ok), take(cost), np.asarray(joints, dtype=np.float64))


@dataclass
class PairResult:
    """A chosen pair: left / right grasp indices, its two-hand grasp, keyframe and IK solution."""

    left: int
    right: int
    grasp: RefinedGrasp
    keyframe: Any
    sol: Any


def side_branches(executor, grasp: RefinedGrasp, side: str, k: int, seed: int) -> Branches:
    """:class:`Branches` of ``grasp`` (one hand, ``side``) over ``executor.cfg.yaws``."""
    kfs, table = executor.wrist_branches(grasp, seed)
    q, ok = table[side]
    return Branches.nearest(q, ok, executor.home[hand_slices(side)[0]], kfs[0].hands[side].joints, k)


def compatible(executor, left: list[Branches], right: list[Branches], grasp_for_points: RefinedGrasp, seed: int,
               hand_margin: float) -> np.ndarray:
    """(Y, L, R) cost (rad) of the best compatible branch combination of each (left, right) pair per
    yaw (max over both arms of max |q - home|), inf where no combination passes the merged check."""
    from .keyframes import make_keyframe

    rest = executor.asset.rest_pose
    ny = len(executor.cfg.yaws)
    out = np.full((ny, len(left), len(right)), np.inf)
    (la, lh), (ra, rh) = hand_slices("left"), hand_slices("right")
    for y, yaw in enumerate(executor.cfg.yaws):
        combos = [(i, j, a, b) for i, bl in enumerate(left) for a in np.nonzero(bl.ok[y])[0]
                  for j, br in enumerate(right) for b in np.nonzero(br.ok[y])[0]]
        if not combos:
            continue
        q = np.repeat(executor.home[None], len(combos), 0)
        for n, (i, j, a, b) in enumerate(combos):
            q[n, la], q[n, lh] = left[i].q[y, a], left[i].joints
            q[n, ra], q[n, rh] = right[j].q[y, b], right[j].joints
        kf = make_keyframe(grasp_for_points, rest.position, rest.quaternion, executor.cfg.object_xy, yaw)
        ok = executor.collision.is_collision_free(q, executor.check_points(kf, seed), executor.ik_cfg.margins)
        ok &= hand_clearance(executor.collision, q) >= hand_margin
        for n in np.nonzero(ok)[0]:
            i, j, a, b = combos[n]
            out[y, i, j] = min(out[y, i, j], max(left[i].cost[y, a], right[j].cost[y, b]))
    return out


def match(cost: np.ndarray, score: np.ndarray, banned: set, used_l: set, used_r: set) -> list[tuple[int, int, list[int]]]:
    """Greedy matching over ``cost`` (Y, L, R) (finite = compatible at that yaw), best ``score`` (L, R)
    first, each index at most once and not already in ``used_l`` / ``used_r``, pairs in ``banned``
    skipped; per pair its compatible yaw indices, cheapest first."""
    feasible = np.isfinite(cost).any(0)
    cand = sorted(((float(score[i, j]), i, j) for i, j in zip(*np.nonzero(feasible))), key=lambda c: (-c[0], c[1], c[2]))
    out, ul, ur = [], set(used_l), set(used_r)
    for _, i, j in cand:
        if i in ul or j in ur or (i, j) in banned:
            continue
        ul.add(i)
        ur.add(j)
        ys = [int(y) for y in np.argsort(cost[:, i, j], kind="stable") if np.isfinite(cost[y, i, j])]
        out.append((int(i), int(j), ys))
    return out


def pair_and_solve(executor, left: list[RefinedGrasp], right: list[RefinedGrasp], cfg: PairingConfig, seed: int
                   ) -> tuple[list[PairResult], dict[tuple[str, int], tuple[FailureReason, PairResult | None]]]:
    """The pairs of the module docstring for the statically admitted ``left`` / ``right`` one-hand
    grasps of one object. Returns the IK-valid pairs and, per unpaired hand ``(side, index)``, its
    failure and the last rejected pair it was in (None when it never had a compatible partner)."""
    bl = [side_branches(executor, g, "left", cfg.branches, seed) for g in left]
    br = [side_branches(executor, g, "right", cfg.branches, seed) for g in right]
    cost = compatible(executor, bl, br, (left or right)[0], seed, cfg.hand_margin) if left and right else None
    q1 = lambda g: float(getattr(g.metrics, "q1", 0.0) if g.metrics is not None else 0.0)  # noqa: E731
    score = np.array([[q1(a) + q1(b) for b in right] for a in left]).reshape(len(left), len(right))
    done: list[PairResult] = []
    last: dict[tuple[str, int], PairResult] = {}
    banned: set = set()
    for _ in range(int(cfg.rounds) if cost is not None else 0):
        chosen = match(cost, score, banned, {p.left for p in done}, {p.right for p in done})
        if not chosen:
            break
        grasps = [pair_grasp(left[i], right[j], i, j) for i, j, _ in chosen]
        orders = [[float(executor.cfg.yaws[y]) for y in ys] for _, _, ys in chosen]
        for (i, j, _), g, (kf, sol) in zip(chosen, grasps, executor.solve_keyframes(grasps, seed, orders)):
            if sol.failure is None and hand_clearance(executor.collision, np.asarray(sol.q)[None])[0] < cfg.hand_margin:
                sol = dataclasses.replace(sol, failure=FailureReason.arm_collision)
            res = PairResult(i, j, g, kf, sol)
            if sol.failure is None:
                done.append(res)
            else:
                banned.add((i, j))
                last[("left", i)] = last[("right", j)] = res
    paired = {("left", p.left) for p in done} | {("right", p.right) for p in done}
    unpaired = {}
    for side, branches in (("left", bl), ("right", br)):
        for i, b in enumerate(branches):
            if (side, i) in paired:
                continue
            res = last.get((side, i))
            why = (res.sol.failure if res is not None else
                   FailureReason.arm_collision if b.reachable else FailureReason.ik_unreachable)
            unpaired[(side, i)] = (why, res)
    return done, unpaired


def _seed_grasp(seed_record) -> RefinedGrasp:
    """A RobotSeed's poses as an unscored RefinedGrasp, for the keyframe / branch checks of a seed."""
    return RefinedGrasp(list(seed_record.poses), None, None, seed_record.provenance, {})


def pair_seeds(executor, left: list, right: list, n: int, cfg: PairingConfig, seed: int) -> tuple[list, int]:
    """Up to ``n`` two-hand :class:`~synmandex_data.records.RobotSeed` s from one-hand seeds of each side
    (e.g. retargeted human-prior samples), BEFORE refinement: the pre-pairing of the module docstring
    (steps 1-3) on the seed poses, cheapest pair first (its best yaw's farthest joint from home),
    each seed at most once; topped up with the unused seeds in index order when fewer pairs fit.
    Returns (seeds, how many were arm-compatible). The i-th seed gets ``seed_index = i``."""
    from synmandex_data.records import RobotSeed

    bl = [side_branches(executor, _seed_grasp(s), "left", cfg.branches, seed) for s in left]
    br = [side_branches(executor, _seed_grasp(s), "right", cfg.branches, seed) for s in right]
    chosen: list[tuple[int, int]] = []
    if left and right:
        cost = compatible(executor, bl, br, _seed_grasp(left[0]), seed, cfg.hand_margin)
        best = cost.min(0)
        chosen = [(i, j) for i, j, _ in match(cost, -best, set(), set(), set())][:n]
    n_fit = len(chosen)
    rest_l = [i for i in range(len(left)) if i not in {a for a, _ in chosen}]
    rest_r = [j for j in range(len(right)) if j not in {b for _, b in chosen}]
    chosen += list(zip(rest_l, rest_r))[: max(0, n - n_fit)]
    out = [RobotSeed([left[i].poses[0], right[j].poses[0]], dataclasses.replace(right[j].provenance, seed_index=k))
           for k, (i, j) in enumerate(chosen)]
    return out, n_fit


def reachable_seeds(executor, seeds: list, n: int, branches: int, seed: int) -> tuple[list, int]:
    """Up to ``n`` one-hand :class:`~synmandex_data.records.RobotSeed` s, BEFORE refinement: those with a
    collision-free closed-form branch of their own arm at some yaw of ``executor.cfg.yaws`` (step 1 of
    the module docstring, the other arm at home) first, each group in its given order (the seed
    filter's: passing seeds first), topped up with unreachable ones. Returns (seeds, how many of the
    given seeds are reachable); the i-th seed gets ``seed_index = i``."""
    ok = [side_branches(executor, _seed_grasp(s), s.side, branches, seed).reachable for s in seeds]
    order = sorted(range(len(seeds)), key=lambda i: not ok[i])[:n]
    out = [dataclasses.replace(seeds[i], provenance=dataclasses.replace(seeds[i].provenance, seed_index=k))
           for k, i in enumerate(order)]
    return out, int(sum(ok))
