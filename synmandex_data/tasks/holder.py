"""Per-hand closure of the hand that must hold a two-hand keyframe's object alone (issue 12).

Every two-hand protocol with a :attr:`~.protocols.Protocol.holder` (the handover receiver, the in-grasp
stabilizer) ends with that ONE hand holding the object. A jointly refined keyframe was admitted on the
force closure of both hands' contacts together, which says nothing about either hand alone (measured:
the holder of most valid joint keyframes dropped the object at release, ``release_drop`` / ``contact_lost``).
Four stages (1-2 on the keyframe before execution, 3-4 on the possession state after the grasp-and-lift):

1. **static** -- the L1 Ferrari-Canny Q1 of the holder's OWN active pads, computed exactly as the refinement
   scores a one-hand grasp (:func:`synmandex_data.grasp.optimizer.candidate_metrics` with that hand's model
   only, the refine config's SDF and metric settings, object frame, torques about the centre of mass scaled
   by the object radius), must be > 0 (force closure); else ``holder_no_force_closure``;
2. **simulated** (optional, ``simulate``) -- the SAPIEN floating-hand check
   (:func:`synmandex_data.grasp.stability.floating_stability`) of the holder alone at its keyframe pose:
   the object, gravity off, pushed at ``accel`` m/s^2 along +-x, +-y, +-z of the object frame, must move
   less than ``slip_threshold`` m in the palm frame; else ``holder_floating_unstable``;
3. **possession** (``possession``, after the grasp-and-lift, before the transition) -- the Q1 of the
   holder's OWN simulated PhysX contacts with the lifted object in the possession state
   (:meth:`.trials.ObjectTrials.final_force_closure`, the 16 strongest contacts) must be > 0; else
   ``holder_no_possession_closure``. It judges the grasp the fingers actually formed (closing, squeeze and
   lift move them past the keyframe's joints), not the keyframe's pads;
4. **executed floating** (``possession_simulate``) -- the SAPIEN floating-hand check of check 2 on the
   holder's EXECUTED grasp: its palm pose relative to the object and its joint angles in the possession
   state (:func:`executed_hand_pose`), the other hand and the arm absent; else
   ``holder_executed_unstable``.

A paired keyframe's hands were each refined as one-hand grasps, so its holder's Q1 here is that one-hand
grasp's own Q1; a jointly refined one gets its first per-hand verdict here.

Default: stage 3 only (the others are recorded in ``record`` mode). Measured on 24 held-out objects (Table 7
handover + in-grasp, docs/tasks_summary.md section 7): valid trials whose holder passed stage 3 succeeded 12 of
19 times, those failing it 3 of 31; stage 1 (11 of 38 vs 4 of 12) and stage 2 (2 of 11 vs 4 of 16) did not
separate them, stage 4 weakly (7 of 15 vs 8 of 36).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from synmandex_data.records import RefinedGrasp, RobotSeed

NO_FORCE_CLOSURE = "holder_no_force_closure"
FLOATING_UNSTABLE = "holder_floating_unstable"
NO_POSSESSION_CLOSURE = "holder_no_possession_closure"
EXECUTED_UNSTABLE = "holder_executed_unstable"
MODES = ("off", "record", "enforce")


class HolderCheckError(ValueError):
    """Bad holder-check config, or a keyframe without the holding hand."""


@dataclass
class HolderCheckConfig:
    """Config ``holder_check``. ``mode``: ``enforce`` skips failing keyframes (stages 1-2 before, 3-4 after
    the lift), ``record`` only writes the verdict into each trial row, ``off`` skips the check. ``static``: the
    keyframe's per-hand Q1 (check 1); ``simulate``: also the SAPIEN floating-hand check (2);
    ``stability``: :class:`~synmandex_data.grasp.stability.StabilityConfig` overrides (SI units);
    ``possession``: the holder's simulated contacts after the lift (3); ``possession_simulate``: the
    floating-hand check of the holder's executed grasp (4)."""

    mode: str = "enforce"
    static: bool = False
    simulate: bool = False
    possession: bool = True
    possession_simulate: bool = False
    stability: dict = field(default_factory=dict)

    @classmethod
    def from_dict(cls, values: dict | None) -> "HolderCheckConfig":
        values = dict(values or {})
        unknown = set(values) - {f.name for f in fields(cls)}
        if unknown:
            raise HolderCheckError(f"unknown holder_check keys {sorted(unknown)}")
        cfg = cls(**values)
        if cfg.mode not in MODES:
            raise HolderCheckError(f"holder_check.mode must be one of {MODES}, got {cfg.mode!r}")
        return cfg


@dataclass
class HolderVerdict:
    """The holding hand's own closure: Q1 (dimensionless, the refinement's torque scale), force closure,
    active contact regions, and (simulated check only) stability and the per-direction slips (m).
    ``static_checked``: False when the static verdict is recorded but not a failure (config ``static``)."""

    side: str
    q1: float
    force_closure: bool
    n_contact_regions: int
    stable: bool | None = None
    slips: list[float] | None = None
    static_checked: bool = True

    @property
    def failure(self) -> str | None:
        """The first failed check's name, None when the hand holds the object alone."""
        if self.static_checked and not self.force_closure:
            return NO_FORCE_CLOSURE
        if self.stable is False:
            return FLOATING_UNSTABLE
        return None

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "failure": self.failure}


def one_hand(grasp: RefinedGrasp, side: str) -> RefinedGrasp:
    """The ``side`` hand of ``grasp`` alone (object frame), as a one-hand RefinedGrasp."""
    poses = [p for p in grasp.poses if p.side == side]
    if not poses:
        raise HolderCheckError(f"the keyframe has no {side} hand (sides: {[p.side for p in grasp.poses]})")
    return RefinedGrasp(poses, None, None, grasp.provenance, {})


def executed_hand_pose(u, side: str):
    """The ``side`` hand of the task env ``u`` (one env) as it grasps now: its root (palm) link pose in the
    object frame (m, wxyz) and its joint angles (rad), a :class:`~synmandex_data.records.HandPose`."""
    from synmandex_data.execute.phases import hand_slices
    from synmandex_data.records import HandPose
    from synmandex_envs.tasks.scene_objects import pose_in_frame

    pos, quat = pose_in_frame(u.obj.pose.raw_pose[:1], u.agent.palm_links[side].pose.raw_pose[:1])
    q = u.agent.get_qpos_ordered()[0].cpu().numpy().astype(float)[hand_slices(side)[1]]
    return HandPose(side, pos[0].cpu().numpy().astype(float), quat[0].cpu().numpy().astype(float), q, f"xhand_{side}")


class HolderCheck:
    """The check of one object (``asset``: an ObjectAsset); ``refine``: the plain refine config the
    keyframes were refined with (its SDF / metric settings are reused)."""

    def __init__(self, asset, refine: dict, cfg: HolderCheckConfig | None = None, device: str = "cpu"):
        from synmandex_data.grasp.refine import RefineConfig

        self.asset, self.device = asset, device
        self.cfg = cfg or HolderCheckConfig()
        self.refine = RefineConfig.from_dict({**dict(refine or {}), "hands": ["xhand_right"]})
        self._geometry = None

    @property
    def geometry(self):
        """The refinement's ObjectGeometry of the asset (SDF, centre, torque scale), built once."""
        if self._geometry is None:
            from synmandex_data.grasp.refine import object_geometry

            self._geometry = object_geometry(self.asset, self.refine, self.device)
        return self._geometry

    def hand_metrics(self, grasps: list[RefinedGrasp], side: str) -> list:
        """``GraspMetrics`` of the ``side`` hand of each grasp ALONE (one batched evaluation)."""
        from synmandex_data.grasp.init import seeds_to_tensors
        from synmandex_data.grasp.optimizer import candidate_metrics
        from synmandex_data.grasp.refine import cached_hand_models

        if not grasps:
            return []
        hands = [one_hand(g, side) for g in grasps]
        name = hands[0].poses[0].hand or f"xhand_{side}"
        models = cached_hand_models((name,), self.device)
        roots_joints = seeds_to_tensors([RobotSeed(h.poses, h.provenance) for h in hands], models)
        roots = {s: rj[0] for s, rj in roots_joints.items()}
        joints = {s: rj[1] for s, rj in roots_joints.items()}
        return candidate_metrics(self.geometry, models, roots, joints, self.refine.metrics)

    def floating(self, grasp: RefinedGrasp, side: str):
        """The SAPIEN floating-hand report of the ``side`` hand of ``grasp`` alone."""
        from synmandex_data.grasp.stability import StabilityConfig, floating_stability

        return floating_stability(one_hand(grasp, side), self.asset, StabilityConfig(**self.cfg.stability))

    def executed_floating(self, pose) -> dict:
        """Check 4 on an executed hand pose (a HandPose or its dict): ``{"stable", "slips" (m), "settle_slip"}``."""
        from synmandex_data.grasp.stability import StabilityConfig, floating_stability
        from synmandex_data.records import HandPose, Provenance

        pose = pose if isinstance(pose, HandPose) else HandPose.from_dict(pose)
        grasp = RefinedGrasp([pose], None, None, Provenance(self.asset.object_id, "random", 0, 0), {})
        return floating_stability(grasp, self.asset, StabilityConfig(**self.cfg.stability)).as_dict()

    def verdict(self, grasp: RefinedGrasp, side: str) -> HolderVerdict:
        """Static closure of the ``side`` hand alone, then (``simulate``) SAPIEN: only when the static
        verdict passed, except in ``record`` mode (every verdict recorded)."""
        m = self.hand_metrics([grasp], side)[0]
        out = HolderVerdict(side, float(m.q1), bool(m.force_closure), int(m.n_contact_regions),
                            static_checked=bool(self.cfg.static))
        if self.cfg.simulate and (out.failure is None or self.cfg.mode == "record"):
            report = self.floating(grasp, side)
            out.stable, out.slips = bool(report.stable), [float(s) for s in report.slips]
        return out
