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

The hand clearances of steps 3-4 (``phases.approach_hand_clearance``, ``phases.inward_hand_clearance`` and the
choice among ``phases.pregrasp_open_fractions``) are the sphere model's by default; with ``phases.hand_shape_checks``
they are measured on the hands' collision primitives instead (:class:`HandShapes`: the boxes / capsules the robot
URDF gives PhysX). The spheres under-cover the palm box: its edges and corners stand up to 18 mm outside them
(``benchmarks/collision_coverage.py``). With ``phases.approach_hand_hand_clearance`` the two moving hands' spheres are
also kept that far apart along the approach (the sphere model leaves hand-hand pairs to the grasp stage): traced, the
approach-phase disturbances were the two thumbs colliding on the way in, the soft finger drives deflecting a thumb
0.5 rad into the object (docs/tasks_summary.md section 10).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from synmandex_data.records import FailureReason

from .cartesian import straight_move
from .keyframes import Keyframe
from .phases import ArmHandPlan, PhaseConfig, build_plan, hand_slices, inward_rows


class HandShapes:
    """The hands' collision primitives of a :class:`~.collision.RobotSphereModel`'s spec (link frame: the
    boxes / capsules / spheres the robot URDF gives PhysX), for exact hand-object clearances.

    The hand links are the model's non-arm links (palm + fingers) of each side, as in
    :func:`.planner.hand_object_clearance`."""

    CHUNK = 128

    def __init__(self, model):
        from synmandex_envs.robots.bimanual import SIDES
        from synmandex_envs.robots.geometry import primitive_pose

        self.model = model
        kin = model.kin
        link_of = kin.sphere_link_ids.cpu().numpy()
        hand = (~model.sphere_is_arm).cpu().numpy()
        side_of = model.sphere_side.cpu().numpy()
        self.prims: dict[str, dict[str, torch.Tensor]] = {}
        for i, side in enumerate(SIDES):
            links = sorted(set(link_of[hand & (side_of == i)].tolist()))
            rows = [(li, p) for li in links for p in kin.spec.link(kin.link_names[li]).collision]
            if not rows:
                raise ValueError(f"no hand collision primitives on the {side} side")
            t = lambda x: torch.as_tensor(np.asarray(x, np.float64), dtype=model.dtype, device=model.device)  # noqa: E731
            size = np.zeros((len(rows), 3))
            for k, (_, p) in enumerate(rows):
                size[k, :len(p.size)] = p.size
            self.prims[side] = {"link": torch.as_tensor([li for li, _ in rows], dtype=torch.long, device=model.device),
                                "pose": t([primitive_pose(p) for _, p in rows]),
                                "kind": np.array([p.kind for _, p in rows]),
                                "size": t(size)}

    def clearance(self, q: np.ndarray, points: np.ndarray, sides) -> np.ndarray:
        """(K,) least signed distance (m, negative = the point inside the shape) between the hand primitives
        of ``sides`` and world points (M, 3) m, for 36-D configurations ``q`` (K, 36) rad; +inf without points."""
        q = np.asarray(q, dtype=np.float64)
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if q.ndim != 2 or q.shape[1] != 36:
            raise ValueError(f"q must be (K, 36), got shape {q.shape}")
        if not len(pts):
            return np.full(len(q), np.inf)
        m = self.model
        p = torch.as_tensor(pts, dtype=m.dtype, device=m.device)
        out = []
        with torch.no_grad():
            for start in range(0, len(q), self.CHUNK):
                poses = m.kin.link_poses(torch.as_tensor(q[start:start + self.CHUNK], dtype=m.dtype, device=m.device))
                out.append(torch.stack([self._side(poses, p, s) for s in sides]).amin(0))
        return torch.cat(out).cpu().numpy().astype(np.float64) if out else np.zeros(0)

    def _side(self, poses: torch.Tensor, p: torch.Tensor, side: str) -> torch.Tensor:
        """(B,) least signed distance of one side's hand primitives to the points (M, 3)."""
        prim = self.prims[side]
        world = poses[:, prim["link"]] @ prim["pose"]  # (B, J, 4, 4) world-from-primitive
        rot, trans = world[..., :3, :3], world[..., :3, 3]
        local = (p[None, None] - trans[:, :, None]) @ rot  # (B, J, M, 3): R^T (p - t)
        size = prim["size"]
        dist = torch.empty(local.shape[:3], dtype=local.dtype, device=local.device)
        kind = prim["kind"]
        for name in ("sphere", "capsule", "box"):
            sel = np.nonzero(kind == name)[0]
            if not len(sel):
                continue
            x, sz = local[:, sel], size[sel][None, :, None]
            if name == "box":
                over = x.abs() - sz / 2
                d = over.clamp(min=0).norm(dim=-1) + over.amax(-1).clamp(max=0)
            else:
                half = sz[..., 1] / 2 if name == "capsule" else torch.zeros_like(sz[..., 1])
                axis = torch.zeros_like(x)
                axis[..., 2] = torch.maximum(torch.minimum(x[..., 2], half), -half)
                d = (x - axis).norm(dim=-1) - sz[..., 0]
            dist[:, sel] = d
        return dist.amin(-1).amin(-1)


def hand_hand_clearance(model, q: np.ndarray) -> np.ndarray:
    """(K,) least clearance (m, negative = overlap) between the left and the right hand's spheres (palm + fingers)
    of a :class:`~.collision.RobotSphereModel` at 36-D configurations ``q`` (K, 36) rad."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 36:
        raise ValueError(f"q must be (K, 36), got shape {q.shape}")
    hand = ~model.sphere_is_arm
    left = torch.nonzero(hand & (model.sphere_side == 0)).flatten()
    right = torch.nonzero(hand & (model.sphere_side == 1)).flatten()
    with torch.no_grad():
        c = model.spheres(torch.as_tensor(q, dtype=model.dtype, device=model.device))
        d = torch.cdist(c[:, left], c[:, right]) - model.radii[left][:, None] - model.radii[right][None, :]
    return d.flatten(1).amin(1).cpu().numpy().astype(np.float64)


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
    _shapes: HandShapes | None = field(default=None, init=False, repr=False)

    def hand_clearance(self, q: np.ndarray, points: np.ndarray, sides, check: str) -> np.ndarray:
        """(K,) least hand-object clearance (m) of ``sides``' hands at configurations (K, 36) for ``check``
        (``approach`` / ``inward``): on the collision primitives when ``phases.hand_shape_checks`` names it,
        else on the sphere model."""
        from .planner import hand_object_clearance

        if check in (self.phase_cfg.hand_shape_checks or []):
            if self._shapes is None:
                self._shapes = HandShapes(self.collision)
            return self._shapes.clearance(q, points, sides)
        return hand_object_clearance(self.collision, q, points, sides)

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
        move keeps the moving hands (spheres, or primitives with ``hand_shape_checks: [inward]``) farthest from
        the object points (world, m), first on ties;
        without either the clearance is not computed (inf). None when no back-off is reachable."""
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
                clearance = float(self.hand_clearance(rows, points, sides, "inward").min())
            if best is None or clearance > best[2]:
                best = (back.q, float(f), clearance)
        return best

    def approach(self, q_pre: np.ndarray, sides: list[str], points: np.ndarray) -> np.ndarray | None:
        """Retimed home -> ``q_pre`` targets (T, 36) at ``dt``: arms planned, hands interpolated from
        home to the pre-grasp fingers along the path; None when the planner finds no path."""
        from .planner import approach_checker, plan_joint_path, retime

        arm_idx = np.concatenate([np.arange(36)[hand_slices(s)[0]] for s in sides])
        limit = self.phase_cfg.approach_hand_clearance
        on_shapes = limit is not None and "approach" in (self.phase_cfg.hand_shape_checks or [])
        is_valid = approach_checker(self.collision, q_pre, arm_idx, points, self.ik_cfg.margins, sides,
                                    None if on_shapes else limit)
        if on_shapes:
            is_valid = self._also(is_valid, q_pre, arm_idx,
                                  lambda q: self.hand_clearance(q, points, sides, "approach"), limit)
        apart = self.phase_cfg.approach_hand_hand_clearance if len(sides) == 2 else None
        if apart is not None:
            is_valid = self._also(is_valid, q_pre, arm_idx, lambda q: hand_hand_clearance(self.collision, q), apart)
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
        rows = retime(path, self.dt, self.planner_cfg.max_joint_vel, self.planner_cfg.max_joint_acc)
        if apart is not None and hand_hand_clearance(self.collision, rows).min() < apart:
            return None  # the executed rows move the fingers from home to the pre-grasp shape: checked too
        return rows

    @staticmethod
    def _also(is_valid, q_fixed: np.ndarray, arm_idx: np.ndarray, clearance, limit: float):
        """``is_valid`` over the joints ``arm_idx`` (others at ``q_fixed`` (36,)) and ``clearance((K, 36)) -> (K,)``
        (m) at least ``limit``, computed only for the states ``is_valid`` passes."""

        def checked(arms: np.ndarray) -> np.ndarray:
            ok = is_valid(arms)
            if ok.any():
                full = np.repeat(np.asarray(q_fixed, dtype=np.float64)[None], int(ok.sum()), 0)
                full[:, arm_idx] = np.asarray(arms)[ok]
                ok[ok] = clearance(full) >= limit
            return ok

        return checked
