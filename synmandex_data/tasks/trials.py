"""Task trials of one object: refined grasps -> keyframes -> IK -> grasp-and-lift -> possession -> transition.

A trial is one keyframe candidate (a refined grasp of the protocol's hands) executed in the protocol's
env (paper Sec. 3.3 "Manipulation", 4.5, App. H.1):

1. keyframe + batched arm-hand IK (:func:`~synmandex_data.execute.ik.solve_ik_batch`) over the table
   yaws, pre-grasp / lift by straight wrist moves, OMPL approach against the object (and, for the
   cluttered protocol, the clutter) points, phases (:func:`~synmandex_data.execute.phases.build_plan`);
2. the plan runs in the task env from the table; **keyframe valid** = IK and planning succeeded, Eq. 8
   admitted the lift (:func:`~synmandex_data.execute.rollout.classify`) and, for two-hand keyframes,
   both hands touch the lifted object at the end of the hold (two-hand possession);
3. the possession state at that moment (robot joints, drive targets, object pose) is the start of the
   transition: the protocol's scripted rows (:mod:`.protocols`) run from ``reset(options={"possession":
   ...})`` of the protocol's env, so one lift serves every protocol that shares its keyframe;
4. **end-to-end success** = the env's ``evaluate()["success"]`` at the last step; otherwise the first
   violated condition (``failure_names``) or the keyframe stage that rejected it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from synmandex_data.dataset.schema import Phase
from synmandex_data.execute.grasp_motion import GraspMotionPlanner
from synmandex_data.execute.keyframes import Keyframe, make_keyframe
from synmandex_data.execute.phases import ArmHandPlan, PhaseConfig
from synmandex_data.execute.rollout import (AdmissionConfig, classify, first_disturbance, new_frames, object_pose,
                                            record_frame, still_track)
from synmandex_data.execute.stage import ExecuteConfig, world_points
from synmandex_data.records import RefinedGrasp

from .motions import MotionBuilder, MotionError
from .protocols import Context, Protocol, TransitionConfig

MAX_FC_CONTACTS = 16
"""strongest simulated contact points used in the final force-closure check"""
ENV_DEFAULTS = dict(obs_mode="state", control_mode="pd_joint_pos", sim_backend="physx_cpu",
                    max_episode_steps=100_000)


@dataclass
class Solved:
    """A grasp (index into the object's list) placed at one table yaw with a valid IK solution."""

    grasp_index: int
    keyframe: Keyframe
    sol: Any


def _q1(grasp: RefinedGrasp) -> float:
    m = grasp.metrics
    return float(getattr(m, "q1", 0.0) if m is not None else 0.0)


@dataclass
class LiftOutcome:
    """Stage 1-2 of a trial. ``failure``: None when the keyframe is valid, else the stage's reason
    (``ik_unreachable``, ``arm_collision``, Eq. 8 ``lift_failed`` / ``slip`` / ..., ``single_hand``)."""

    keyframe: Keyframe | None
    valid: bool
    failure: str | None
    stage: str
    max_lift: float = 0.0
    possession: Any = None
    plan: ArmHandPlan | None = None
    frames: dict | None = None
    timings: dict = field(default_factory=dict)


@dataclass
class TransitionOutcome:
    success: bool
    failure: str
    info: dict
    actions: np.ndarray
    bounds: dict
    frames: dict | None = None


def _to_float(v) -> float | bool | int:
    arr = np.asarray(v.detach().cpu() if torch.is_tensor(v) else v).reshape(-1)
    x = arr[0].item()
    return x


class TaskEnvs:
    """Lazily built envs of one object, one per (env id, kwargs); closed together."""

    def __init__(self, object_id: str, object_dir: str | None, common: dict):
        self.object_id, self.object_dir, self.common = object_id, object_dir, dict(common)
        self._envs: dict[str, Any] = {}

    def get(self, env_id: str, kwargs: dict):
        import gymnasium as gym

        import synmandex_envs  # noqa: F401  (registers the envs)

        key = f"{env_id}|{sorted(kwargs.items())}"
        if key not in self._envs:
            self._envs[key] = gym.make(env_id, object_id=self.object_id, object_dir=self.object_dir,
                                       **{**ENV_DEFAULTS, **self.common, **kwargs})
        return self._envs[key]

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()


class ObjectTrials:
    """Runs the trials of ONE object (see the module docstring)."""

    def __init__(self, asset, ecfg: ExecuteConfig, tcfg: TransitionConfig, *, object_dir: str | None = None,
                 device: str = "cpu", env_kwargs: dict | None = None, record: bool = False):
        from synmandex_data.execute.collision import RobotSphereModel
        from synmandex_data.execute.ik import IKConfig
        from synmandex_data.execute.planner import PlannerConfig
        from synmandex_envs.robots.bimanual import arm_home_pose

        self.asset, self.ecfg, self.tcfg, self.device = asset, ecfg, tcfg, device
        self.ik_cfg = IKConfig.from_dict(dict(ecfg.ik))
        self.planner_cfg = PlannerConfig.from_dict(dict(ecfg.planner))
        self.phase_cfg = PhaseConfig.from_dict(dict(ecfg.phases))
        self.admission = AdmissionConfig.from_dict(dict(ecfg.admission))
        self.home = arm_home_pose()
        self.motions = MotionBuilder(device=device)
        self.collision = RobotSphereModel(device=device)
        self.limits = np.stack([self.motions.lower, self.motions.upper], 1)
        self.grasp_motion = GraspMotionPlanner(self.collision, self.home, self.motions.open_hands, self.limits,
                                               self.ik_cfg, self.planner_cfg, self.phase_cfg, ecfg.dt, device)
        self.record = bool(record)
        common = dict(env_kwargs or {}, object_xy=tuple(ecfg.object_xy))
        if record:
            common.update(obs_mode="pointcloud", num_points=int(ecfg.num_points))
        self.envs = TaskEnvs(asset.object_id, object_dir, common)

    def close(self) -> None:
        self.envs.close()

    # ------------------------------------------------------------------ keyframes + IK
    def solve(self, grasps: list[RefinedGrasp], seed: int, extra_points: np.ndarray | None = None
              ) -> tuple[list[Solved], dict[str, int]]:
        """Every (grasp, yaw of ``execute.yaws``) with a valid IK solution (one batched solve per yaw),
        best Q1 first; and the count of each IK failure over the grasps that no yaw solved."""
        from synmandex_data.execute.ik import HandTarget, IKConfig, solve_ik_batch

        rest = self.asset.rest_pose
        cfg = self.ik_cfg
        if extra_points is not None and len(extra_points):
            cfg = IKConfig.from_dict({**cfg.to_dict(), "max_object_points": self.ecfg.object_points + len(extra_points)})
        valid, last = [], {}
        for yaw in self.ecfg.yaws:
            kfs = [make_keyframe(g, rest.position, rest.quaternion, self.ecfg.object_xy, yaw) for g in grasps]
            targets = [[HandTarget(s, h.world_from_root, h.joints) for s, h in kf.hands.items()] for kf in kfs]
            points = [self._points(kf, seed, extra_points) for kf in kfs]
            sols = solve_ik_batch(targets, object_points=points, cfg=cfg, device=self.device, home_q=self.home,
                                  seed=seed) if kfs else []
            for i, (kf, sol) in enumerate(zip(kfs, sols)):
                if sol.failure is None:
                    valid.append(Solved(i, kf, sol))
                else:
                    last[i] = sol.failure.value
        solved = {v.grasp_index for v in valid}
        failures: dict[str, int] = {}
        for i, why in last.items():
            if i not in solved:
                failures[why] = failures.get(why, 0) + 1
        valid.sort(key=lambda v: -_q1(grasps[v.grasp_index]))
        return valid, failures

    def _points(self, kf: Keyframe, seed: int, extra: np.ndarray | None) -> np.ndarray:
        pts = world_points(self.asset, kf.world_from_object, self.ecfg.object_points, seed, self.ecfg.object_points_from)
        return pts if extra is None or not len(extra) else np.concatenate([pts, extra])

    def lift_plan(self, kf: Keyframe, sol, seed: int, extra_points=None) -> tuple[ArmHandPlan | None, str | None, str]:
        """(plan, failure, stage): pre-grasp / lift moves, planned approach against the object (and
        clutter) points, phases; the generator's :class:`~synmandex_data.execute.grasp_motion.GraspMotionPlanner`."""
        if sol.failure is not None:
            return None, sol.failure.value, "ik"
        plan, failure, stage = self.grasp_motion.plan(kf, np.asarray(sol.q, dtype=np.float64),
                                                      self._points(kf, seed, extra_points))
        return plan, None if failure is None else failure.value, stage

    # ------------------------------------------------------------------ simulation
    def scene_points(self, protocol: Protocol, seed: int, n_per_actor: int = 96) -> np.ndarray:
        """World surface points of the protocol env's clutter after ``reset(seed)`` (empty without clutter)."""
        env = self.envs.get(protocol.env_id, protocol.env_kwargs)
        env.reset(seed=int(seed))
        u = env.unwrapped
        pts = []
        for actor, assets in zip(getattr(u, "clutter", []), getattr(u, "clutter_assets", [])):
            local, _ = _surface(assets[0], n_per_actor, seed)
            tf = actor.pose.to_transformation_matrix()[0].cpu().numpy().astype(np.float64)
            pts.append(local @ tf[:3, :3].T + tf[:3, 3])
        return np.concatenate(pts) if pts else np.zeros((0, 3))

    def run_lift(self, protocol: Protocol, kf: Keyframe, plan: ArmHandPlan, seed: int) -> LiftOutcome:
        """Execute ``plan`` from the table in the protocol's env; Eq. 8 (+ two-hand possession)."""
        from synmandex_envs.tasks import Possession, SimulationError, replayable_reset_options

        env = self.envs.get(protocol.env_id, protocol.env_kwargs)
        options = {"object_yaw": float(kf.object_yaw)}
        if self.record:  # a recorded lift must replay in a fresh env (possession_from_episode)
            options = replayable_reset_options(options)
        obs, _ = env.reset(seed=int(seed), options=options)
        u = env.unwrapped
        track = [object_pose(u)]
        frames = new_frames() if self.record else None
        info = {}
        try:
            for t, a in enumerate(plan.actions):
                if frames is not None:
                    record_frame(frames, obs, a, int(plan.phase[t]))
                obs, _, _, _, info = env.step(torch.as_tensor(a[None], dtype=torch.float32))
                track.append(object_pose(u))
        except SimulationError:
            return LiftOutcome(kf, False, "sim_unstable", "lift_rollout")
        qpos_end = u.agent.get_qpos_ordered()[0].cpu().numpy()  # read before a reference run resets the env
        # each hand's own simulated contacts in the possession state (the holder check), read before it too
        closure = {s: self.final_force_closure(u, s) for s in ("left", "right")} if protocol.bimanual else None
        if closure is not None:
            from .holder import executed_hand_pose

            for s in closure:
                closure[s]["hand_pose"] = executed_hand_pose(u, s).to_dict()
        failure, max_lift = classify(np.array(track), plan.phase, self.admission)
        if failure is not None and failure.value == "disturbed_before_grasp":
            # an object that rolls or settles by itself (measured: ball_006 1.3 cm / 11 deg in 60 steps with
            # the robot still) is not disturbed by the approach: measure from its own robot-free track
            still = still_track(env, plan, seed=seed, options={"object_yaw": float(kf.object_yaw)})
            failure, max_lift = classify(np.array(track), plan.phase, self.admission, still)
        if failure is not None:
            out = LiftOutcome(kf, False, failure.value, "lift_rollout", max_lift, plan=plan, frames=frames)
            if failure.value == "disturbed_before_grasp":  # where and how far (reference = robot-free track)
                out.timings["disturbance"] = first_disturbance(np.array(track), plan.phase, self.admission, still)
            return out
        if protocol.bimanual and not (bool(_to_float(info["left_touching"])) and bool(_to_float(info["right_touching"]))):
            return LiftOutcome(kf, False, "single_hand", "two_hand_possession", max_lift, plan=plan, frames=frames)
        state = Possession(qpos=qpos_end, object_pose=track[-1],
                           targets=plan.actions[-1], object_id=self.asset.object_id,
                           extras={"object_yaw": float(kf.object_yaw), "seed": int(seed)})
        out = LiftOutcome(kf, True, None, "valid", max_lift, state, plan, frames)
        if closure is not None:
            out.timings["possession_closure"] = closure
        return out

    def run_transition(self, protocol: Protocol, lift: LiftOutcome, target_xy, seed: int) -> TransitionOutcome:
        """The protocol's scripted transition from ``lift.possession`` in its env; the env's verdict."""
        from synmandex_envs.tasks import SimulationError

        ctx = Context(lift.keyframe, tuple(target_xy), self.phase_cfg.lift_height)
        try:
            seq = protocol.build(self.motions, lift.plan.actions[-1].astype(np.float64), ctx, self.tcfg)
        except MotionError as err:
            return TransitionOutcome(False, "transition_unreachable", {"error": str(err)}, np.zeros((0, 36)), {})
        env = self.envs.get(protocol.env_id, protocol.env_kwargs)
        obs, _ = env.reset(seed=int(seed), options={"possession": lift.possession})
        u = env.unwrapped
        actions = seq.actions
        frames = new_frames() if self.record else None
        info = {}
        try:
            for a in actions:
                if frames is not None:
                    record_frame(frames, obs, a, int(Phase.HOLD))  # the schema's last phase id
                obs, _, _, _, info = env.step(torch.as_tensor(a[None], dtype=torch.float32))
        except SimulationError as err:
            return TransitionOutcome(False, "sim_unstable", {"error": str(err)}, actions, seq.bounds, frames)
        summary = {k: _to_float(v) for k, v in info.items() if torch.is_tensor(v) and v.numel() == u.num_envs}
        if protocol.holder is not None:
            summary.update(self.final_force_closure(u, protocol.holder))
        success = bool(summary.get("success", False))
        return TransitionOutcome(success, "none" if success else u.failure_names(info)[0], summary, actions,
                                 seq.bounds, frames)


    def final_force_closure(self, u, side: str) -> dict:
        """Ferrari-Canny Q1 (the refinement's metric settings) of ``side``'s simulated contacts with the
        object now (object frame, torques about its centre of mass): ``final_q1``, ``final_fc``,
        ``final_contacts``, ``final_impulse`` (N s, summed contact impulse of the last step)."""
        from synmandex_data.grasp.metrics import ferrari_canny_q1
        from synmandex_data.grasp.refine import RefineConfig

        pts, nrm, imp = u._contact.contact_points(side)
        keep = np.argsort(-imp)[:MAX_FC_CONTACTS]  # the hull of K points x 8 cone edges grows fast with K
        pts, nrm = pts[keep], nrm[keep]
        out = {"final_contacts": int(len(imp)), "final_q1": 0.0, "final_fc": False, "final_impulse": float(imp.sum())}
        if len(pts) < 2:
            return out
        tf = np.linalg.inv(u.obj.pose.to_transformation_matrix()[0].cpu().numpy().astype(np.float64))
        local, normals = pts @ tf[:3, :3].T + tf[:3, 3], nrm @ tf[:3, :3].T
        mcfg = RefineConfig().metrics
        radius = float(np.linalg.norm(self.asset.mesh.vertices - self.asset.com, axis=1).max())
        q1 = ferrari_canny_q1(local, normals, mu=float(mcfg.mu), n_edges=int(mcfg.n_edges), torque_scale=radius,
                              center=np.asarray(self.asset.com, dtype=np.float64))
        out.update(final_q1=float(q1.q1), final_fc=bool(q1.force_closure))
        return out


def _surface(asset, n: int, seed: int):
    import trimesh

    return trimesh.sample.sample_surface(asset.mesh, n, seed=seed)


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0
