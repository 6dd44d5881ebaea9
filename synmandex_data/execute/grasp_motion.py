"""From a solved keyframe to an executable plan: pre-grasp back-off, lift move, planned approach, phases.

One function for the generator (:mod:`.stage`) and the task trials (:mod:`synmandex_data.tasks.trials`),
so both execute a grasp the same way. All configurations are 36-D (``BIMANUAL_JOINT_NAMES`` order, rad);
object points are world-frame (m).

1. pre-grasp fingers: ``phases.pregrasp_open_fraction`` of the way from the grasp to the open hand;
2. lift: a straight wrist move ``phases.lift_height`` m up from the grasp (:func:`.cartesian.straight_move`);
3. pre-grasp: a straight move ``offset`` m back along each hand's approach direction, for each offset of
   :meth:`.phases.PhaseConfig.pregrasp_offsets` (nearest first) until the approach can be planned;
4. approach: OMPL from home to the pre-grasp in the moving arms' joints, checked by the sphere model
   under the IK margins and, with ``phases.approach_hand_clearance``, the moving hands kept that far
   from the object points (the model's object check covers arm links only; hands that brush the
   object on the way in knock it over);
5. a joint-linear inward move to the grasp at the configured speed, then close / squeeze / lift / hold
   (:func:`.phases.build_plan`). (Following the reversed straight back-off path instead was measured
   by the task trials to change single lifts either way, e.g. apple_005 14.7 -> -0.7 cm, with no gain.)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synmandex_data.records import FailureReason

from .cartesian import straight_move
from .keyframes import Keyframe
from .phases import ArmHandPlan, PhaseConfig, build_plan, hand_slices, inward_rows


@dataclass
class GraspMotionPlanner:
    """What planning needs, built once per object: the sphere model, the home pose, open hands (side ->
    (12,)), joint limits (36, 2), the IK / planner / phase configs and the control period ``dt`` (s)."""

    collision: object
    home: np.ndarray
    open_hands: dict
    limits: np.ndarray
    ik_cfg: object
    planner_cfg: object
    phase_cfg: PhaseConfig
    dt: float
    device: str = "cpu"

    def plan(self, kf: Keyframe, q_grasp: np.ndarray, points: np.ndarray
             ) -> tuple[ArmHandPlan | None, FailureReason | None, str]:
        """(plan, failure, stage) for the IK solution ``q_grasp`` (36,) of keyframe ``kf``; stage is
        ``"pregrasp_or_lift_ik"``, ``"inward_plan"`` (every inward move closer to the object than
        ``phases.inward_hand_clearance``) or ``"approach_plan"`` on failure, ``"plan"`` otherwise."""
        cfg = self.phase_cfg
        sides = list(kf.hands)
        q_grasp = np.asarray(q_grasp, dtype=np.float64)
        up = straight_move(q_grasp, {s: kf.hands[s].raised(cfg.lift_height) for s in sides}, device=self.device)
        if max(up.pos_err.values()) > self.ik_cfg.reject_wrist_pos:
            return None, FailureReason.ik_unreachable, "pregrasp_or_lift_ik"
        failure = (FailureReason.ik_unreachable, "pregrasp_or_lift_ik")
        for offset in cfg.pregrasp_offsets():
            back = self.inward_start(kf, q_grasp, offset, points)
            if back is None:
                continue
            q_back, opening, clearance = back
            if cfg.inward_hand_clearance is not None and clearance < cfg.inward_hand_clearance:
                failure = (FailureReason.arm_collision, "inward_plan")
                continue
            approach = self.approach(q_back, sides, points)
            if approach is None:
                failure = (FailureReason.arm_collision, "approach_plan")
                continue
            plan = build_plan(home=self.home, approach_path=approach, pregrasp=q_back, grasp=q_grasp, lift=up.q,
                              sides=sides, open_hands=self.open_hands, limits=self.limits, cfg=cfg,
                              pregrasp_steps=cfg.pregrasp_steps_for(offset))
            plan.waypoints["pregrasp_offset"] = np.array([offset])
            plan.waypoints["pregrasp_open_fraction"] = np.array([opening])
            plan.waypoints["inward_hand_clearance"] = np.array([clearance])
            return plan, None, "plan"
        return None, failure[0], failure[1]

    def inward_start(self, kf: Keyframe, q_grasp: np.ndarray, offset: float, points: np.ndarray
                     ) -> tuple[np.ndarray, float, float] | None:
        """(pre-grasp configuration (36,), finger opening, least hand clearance m of its inward move) for a
        back-off of ``offset`` m: the hands ``offset`` back along their approach by a straight wrist move, the
        fingers at each opening of ``phases.open_fractions()`` (of the way from the grasp to the open hand);
        with several openings, or with ``phases.inward_hand_clearance`` set, the one whose commanded inward
        move keeps the moving hands' spheres farthest from the object points (world, m), first on ties;
        without either the clearance is not computed (inf). None when no back-off is reachable."""
        from .planner import hand_object_clearance

        cfg = self.phase_cfg
        sides = list(kf.hands)
        measure = cfg.inward_hand_clearance is not None or len(cfg.open_fractions()) > 1
        best = None
        for f in cfg.open_fractions():
            pre = q_grasp.copy()
            for s in sides:
                pre[hand_slices(s)[1]] = (1 - f) * np.asarray(kf.hands[s].joints) + f * self.open_hands[s]
            back = straight_move(pre, {s: kf.hands[s].backed_off(offset) for s in sides}, device=self.device)
            if max(back.pos_err.values()) > self.ik_cfg.reject_wrist_pos:
                continue
            clearance = np.inf
            if measure:
                rows = inward_rows(back.q, q_grasp, sides, cfg.pregrasp_steps_for(offset))
                clearance = float(hand_object_clearance(self.collision, rows, points, sides).min())
            if best is None or clearance > best[2]:
                best = (back.q, float(f), clearance)
        return best

    def approach(self, q_pre: np.ndarray, sides: list[str], points: np.ndarray) -> np.ndarray | None:
        """Retimed home -> ``q_pre`` targets (T, 36) at ``dt``: arms planned, hands interpolated from
        home to the pre-grasp fingers along the path; None when the planner finds no path."""
        from .planner import approach_checker, plan_joint_path, retime

        arm_idx = np.concatenate([np.arange(36)[hand_slices(s)[0]] for s in sides])
        is_valid = approach_checker(self.collision, q_pre, arm_idx, points, self.ik_cfg.margins, sides,
                                    self.phase_cfg.approach_hand_clearance)
        res = plan_joint_path(self.home[arm_idx], q_pre[arm_idx], self.limits[arm_idx, 0], self.limits[arm_idx, 1],
                              is_valid, self.planner_cfg)
        if not res.solved:
            return None
        path = np.repeat(np.asarray(q_pre, dtype=np.float64)[None], len(res.path), 0)
        path[:, arm_idx] = res.path
        frac = np.linspace(0.0, 1.0, len(path))[:, None]
        for s in sides:
            h = hand_slices(s)[1]
            path[:, h] = (1 - frac) * self.home[h] + frac * q_pre[h]
        path[0] = self.home
        return retime(path, self.dt, self.planner_cfg.max_joint_vel, self.planner_cfg.max_joint_acc)
