"""The execution stage of one object: refined grasps -> keyframes -> IK -> phase plans -> rollouts.

For the statically admitted grasps (best G1 first, at most ``max_rollouts``) and the ``ik_yaws``
table yaws of ``yaws`` that an exact closed-form wrist-reachability check ranks first: keyframe (object at its rest pose on the table, hands in the world), one batched IK solve
over every (grasp, yaw) pair, the first yaw with a valid solution kept per grasp; then the
pre-grasp, lift, planned approach and phases of :mod:`.grasp_motion` (the same as the task
trials'), executed in ``SynManDex-Lift-v0`` (:mod:`.rollout`).

Every candidate yields a row for the generator's funnel (``synmandex_data.report``); admitted ones
also yield an episode (frames + metadata).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from synmandex_data.config import known_fields
from synmandex_data.records import FailureReason, RefinedGrasp

from .grasp_motion import GraspMotionPlanner
from .keyframes import Keyframe, make_keyframe
from .phases import PhaseConfig, hand_slices
from .rollout import AdmissionConfig, Rollout, RolloutRunner


class ExecuteError(ValueError):
    """Bad execution configuration."""


@dataclass
class ExecuteConfig:
    """Execution settings; ``ik`` / ``planner`` / ``phases`` / ``admission`` are the plain dicts of
    IKConfig, PlannerConfig, PhaseConfig and AdmissionConfig."""

    object_xy: tuple[float, float] = (0.0, 0.0)
    yaws: tuple[float, ...] = (0.0,)
    ik_yaws: int = 3
    max_rollouts: int | None = None
    num_points: int = 2048
    record: bool = True
    object_points: int = 512
    object_points_from: str = "mesh"
    """where the arm / hand clearance points are sampled: ``mesh`` (the watertight mesh) or ``collision`` (the
    convex parts PhysX collides with, which bridge concavities and can stand mm-cm outside the mesh)"""
    dt: float = 0.05
    ik: dict = field(default_factory=dict)
    planner: dict = field(default_factory=dict)
    phases: dict = field(default_factory=dict)
    admission: dict = field(default_factory=dict)
    appearance: Any = False
    """Table 13 colour / roughness randomization per rollout (bool or a dict of ranges, see
    :class:`synmandex_envs.tasks.appearance.AppearanceRandomization`); visual only"""

    @classmethod
    def from_dict(cls, values: dict | None) -> "ExecuteConfig":
        values = known_fields(cls, values, ExecuteError, "execute config keys")
        cfg = cls(**values)
        cfg.object_xy = tuple(float(v) for v in cfg.object_xy)
        cfg.yaws = tuple(float(v) for v in cfg.yaws) or (0.0,)
        if cfg.object_points_from not in POINT_SOURCES:
            raise ExecuteError(f"execute.object_points_from must be one of {POINT_SOURCES}, got {cfg.object_points_from!r}")
        if int(cfg.ik_yaws) < 1:
            raise ExecuteError(f"execute.ik_yaws must be >= 1, got {cfg.ik_yaws}")
        if cfg.max_rollouts is not None and int(cfg.max_rollouts) < 0:
            raise ExecuteError(f"execute.max_rollouts must be >= 0 or null, got {cfg.max_rollouts}")
        from synmandex_envs.tasks.appearance import AppearanceError, AppearanceRandomization

        try:
            AppearanceRandomization.coerce(cfg.appearance)
        except AppearanceError as err:
            raise ExecuteError(f"execute.appearance: {err}") from err
        return cfg


@dataclass
class ExecutedCandidate:
    """One executed grasp: its keyframe, IK solution, plan and rollout (rollout None when IK or
    planning rejected it; ``failure`` is then that stage's reason)."""

    grasp: RefinedGrasp
    keyframe: Keyframe | None
    ik: Any
    failure: FailureReason | None
    stage: str
    rollout: Rollout | None = None
    plan: Any = None
    timings: dict = field(default_factory=dict)


_POINTS: dict = {}
POINT_SOURCES = ("mesh", "collision")


def _object_points(asset, n: int, seed: int, source: str = "mesh") -> np.ndarray:
    """(n, 3) points spread evenly on the object's surface (``source`` as ``ExecuteConfig.object_points_from``),
    object frame (m); cached per object."""
    key = (asset.object_id, str(asset.mesh_path), n, seed, source)
    if key not in _POINTS:
        if len(_POINTS) > 16:
            _POINTS.clear()
        _POINTS[key] = _sample_surface(_surface(asset, source), n, seed)
    return _POINTS[key]


def _surface(asset, source: str):
    """The mesh whose surface is sampled: the asset's watertight mesh, or its convex parts as one mesh."""
    import trimesh

    if source == "mesh":
        return asset.mesh
    if source != "collision":
        raise ExecuteError(f"object points source must be one of {POINT_SOURCES}, got {source!r}")
    return trimesh.util.concatenate([trimesh.load(p, force="mesh") for p in asset.convex_parts])


def _sample_surface(mesh, n: int, seed: int) -> np.ndarray:
    import trimesh

    if n <= 0:
        return np.zeros((0, 3))
    pts, _ = trimesh.sample.sample_surface_even(mesh, n, seed=seed)
    if len(pts) < n:  # sample_surface_even may return fewer: top up with plain area sampling
        extra, _ = trimesh.sample.sample_surface(mesh, n - len(pts), seed=seed)
        pts = np.concatenate([pts, extra])
    return np.asarray(pts, dtype=np.float64)


def world_points(asset, world_from_object: np.ndarray, n: int, seed: int, source: str = "mesh") -> np.ndarray:
    """(n, 3) object surface points in the world at the keyframe's object pose (m); ``source``: ``mesh`` or
    ``collision`` (see ``ExecuteConfig.object_points_from``)."""
    pts = _object_points(asset, int(n), int(seed), source)
    return pts @ world_from_object[:3, :3].T + world_from_object[:3, 3]


def select_for_execution(grasps: list[RefinedGrasp], max_rollouts: int | None) -> list[int]:
    """Indices of the statically admitted grasps, best G1 (Q1) first, at most ``max_rollouts``."""
    idx = [i for i, g in enumerate(grasps) if g.failure is None]
    idx.sort(key=lambda i: -float(getattr(grasps[i].metrics, "q1", 0.0) if not isinstance(grasps[i].metrics, dict)
                                   else grasps[i].metrics.get("q1", 0.0)))
    return idx if max_rollouts is None else idx[: int(max_rollouts)]


class ObjectExecutor:
    """Executes grasps of ONE object (one env, one IK/collision model); see the module docstring."""

    def __init__(self, asset, cfg: ExecuteConfig, *, object_dir: str | None = None, device: str = "cpu",
                 env_kwargs: dict | None = None):
        from synmandex_envs.robots.bimanual import arm_home_pose, hand_spec

        from .collision import RobotSphereModel
        from .ik import IKConfig
        from .planner import PlannerConfig

        self.asset, self.cfg, self.device = asset, cfg, device
        self.ik_cfg = IKConfig.from_dict(dict(cfg.ik))
        self.planner_cfg = PlannerConfig.from_dict(dict(cfg.planner))
        self.phase_cfg = PhaseConfig.from_dict(dict(cfg.phases))
        self.home = arm_home_pose()
        self.open_hands = {s: hand_spec(s).open_pose_vector() for s in ("left", "right")}
        self.collision = RobotSphereModel(device=device)
        self._geometry: dict = {}
        self.last_reachable_yaws = 0
        """yaws of the last :meth:`yaw_order` call at which every hand's wrist pose has a
        collision-free closed-form IK branch (a diagnostic for the funnel)"""
        self.limits = torch.stack([self.collision.kin.lower, self.collision.kin.upper], 1).cpu().numpy().astype(np.float64)
        self.motion = GraspMotionPlanner(self.collision, self.home, self.open_hands, self.limits, self.ik_cfg,
                                         self.planner_cfg, self.phase_cfg, cfg.dt, device)
        self._runner_args = (asset.object_id, object_dir, dict(
            record=cfg.record, num_points=cfg.num_points, object_xy=cfg.object_xy,
            admission=AdmissionConfig.from_dict(dict(cfg.admission)),
            env_kwargs={"appearance": cfg.appearance, **(env_kwargs or {})}))
        self._runner: RolloutRunner | None = None

    @property
    def runner(self) -> RolloutRunner:
        """The Lift env's rollout runner, built on first use (reachability checks need no env)."""
        if self._runner is None:
            object_id, object_dir, kw = self._runner_args
            self._runner = RolloutRunner(object_id, object_dir, **kw)
        return self._runner

    def close(self) -> None:
        if self._runner is not None:
            self._runner.close()
            self._runner = None

    def __enter__(self) -> "ObjectExecutor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ IK over grasps x yaws
    def solve_keyframes(self, grasps: list[RefinedGrasp], seed: int,
                        orders: list[list[float]] | None = None) -> list[tuple[Keyframe, Any]]:
        """Per grasp: (keyframe, IK solution) at the first of its ``ik_yaws`` most promising table
        yaws (:func:`.keyframes.yaw_order` over ``yaws``, or the given per-grasp ``orders`` (rad))
        with a valid solution, else the last tried. Round k solves, in one batch, the k-th yaw of
        every grasp still unsolved."""
        from .ik import HandTarget, solve_ik_batch

        rest = self.asset.rest_pose
        reachable = [None] * len(grasps)
        if orders is None:
            orders = []
            for i, g in enumerate(grasps):
                orders.append(self.yaw_order(g, seed))
                reachable[i] = self.last_reachable_yaws
        orders = [list(o)[: self.cfg.ik_yaws] for o in orders]
        out: list[tuple[Keyframe, Any] | None] = [None] * len(grasps)
        todo = list(range(len(grasps)))
        for k in range(int(self.cfg.ik_yaws)):
            todo = [i for i in todo if k < len(orders[i])]
            if not todo:
                break
            kfs = [make_keyframe(grasps[i], rest.position, rest.quaternion, self.cfg.object_xy, orders[i][k])
                   for i in todo]
            targets = [[HandTarget(s, h.world_from_root, h.joints) for s, h in kf.hands.items()] for kf in kfs]
            points = [world_points(self.asset, kf.world_from_object, self.cfg.object_points, seed,
                                   self.cfg.object_points_from) for kf in kfs]
            seeds = [int(seed) + 7919 * int(grasps[i].provenance.seed_index) + k for i in todo]
            sols = solve_ik_batch(targets, object_points=points, cfg=self.ik_cfg, device=self.device,
                                  home_q=self.home, seed=seeds)
            for i, kf, sol in zip(todo, kfs, sols):
                if out[i] is not None:
                    sol.seconds += out[i][1].seconds  # IK time of this grasp over all yaws tried
                if reachable[i] is not None:
                    kf.extras["wrist_reachable_yaws"] = reachable[i]
                out[i] = (kf, sol)
            todo = [i for i, sol in zip(todo, sols) if sol.failure is not None]
        return out

    def wrist_branches(self, grasp: RefinedGrasp, seed: int) -> tuple[list[Keyframe], dict[str, tuple]]:
        """The grasp's keyframes at every yaw of ``cfg.yaws`` and, per hand side, its closed-form UR5e
        branches (:mod:`.ur5e_analytic`): ``q`` (Y, 8, 6) rad and ``ok`` (Y, 8), True where the branch
        is inside the joint limits and its configuration (hand at the grasp, other arm home) passes
        the sphere collision check against the object at that yaw (IK margins)."""
        from . import ur5e_analytic

        rest = self.asset.rest_pose
        kfs = [make_keyframe(grasp, rest.position, rest.quaternion, self.cfg.object_xy, y) for y in self.cfg.yaws]
        out = {}
        for side in kfs[0].hands:
            if side not in self._geometry:
                self._geometry[side] = ur5e_analytic.UR5eGeometry.from_spec(side)
            q, valid = ur5e_analytic.solve(self._geometry[side], np.stack([kf.hands[side].world_from_root for kf in kfs]))
            arm, hand = hand_slices(side)
            full = np.repeat(self.home[None, None], len(kfs), 0).repeat(8, 1)
            full[:, :, arm] = q
            full[:, :, hand] = np.stack([kf.hands[side].joints for kf in kfs])[:, None]
            ok = valid.copy()
            for k, kf in enumerate(kfs):  # the object moves with the yaw: one collision batch per yaw
                if ok[k].any():
                    ok[k] &= self.collision.is_collision_free(full[k], self.check_points(kf, seed), self.ik_cfg.margins)
            out[side] = (q, ok)
        return kfs, out

    def check_points(self, kf: Keyframe, seed: int) -> np.ndarray:
        """The (<= 128, 3) world object points of the closed-form prefilters' collision checks."""
        return world_points(self.asset, kf.world_from_object, min(self.cfg.object_points, 128), seed,
                            self.cfg.object_points_from)

    def yaw_order(self, grasp: RefinedGrasp, seed: int) -> list[float]:
        """The table yaws of ``cfg.yaws`` ordered by an exact wrist-reachability prefilter
        (:meth:`wrist_branches`): yaws where every hand has a collision-free closed-form branch come
        first, then by how far (rad, max over joints) the nearest such branch is from home. IK then
        decides on the first ``ik_yaws``. (Ranking a two-hand grasp's yaws where both arms' branches
        also pass the collision check together first was measured to change no yaw and no outcome
        of 93 executed bimanual candidates, docs/generate_heldout_summary.md run J5, and was removed.)"""
        kfs, branches = self.wrist_branches(grasp, seed)
        worst = np.zeros(len(kfs))
        for side, (q, ok) in branches.items():
            dist = np.where(ok, np.abs(q - self.home[hand_slices(side)[0]]).max(-1), np.inf).min(1)
            worst = np.maximum(worst, dist)
        order = sorted(range(len(kfs)), key=lambda k: (worst[k], k))
        self.last_reachable_yaws = int(np.isfinite(worst).sum())
        return [float(self.cfg.yaws[k]) for k in order]

    # ------------------------------------------------------------------ one candidate
    def execute(self, grasp: RefinedGrasp, keyframe: Keyframe, sol, seed: int) -> ExecutedCandidate:
        """Plan (:class:`.grasp_motion.GraspMotionPlanner`) and roll out one solved keyframe."""
        if sol.failure is not None:
            return ExecutedCandidate(grasp, keyframe, sol, sol.failure, "ik")
        pts = world_points(self.asset, keyframe.world_from_object, self.cfg.object_points, seed,
                           self.cfg.object_points_from)
        t0 = time.perf_counter()
        plan, failure, stage = self.motion.plan(keyframe, np.asarray(sol.q, dtype=np.float64), pts)
        timings = {"plan_s": time.perf_counter() - t0}
        if plan is None:
            return ExecutedCandidate(grasp, keyframe, sol, failure, stage, timings=timings)
        t0 = time.perf_counter()
        rollout = self.runner.run(plan, seed=seed, object_yaw=keyframe.object_yaw)
        timings["rollout_s"] = time.perf_counter() - t0
        return ExecutedCandidate(grasp, keyframe, sol, rollout.failure, "rollout", rollout, plan, timings)
