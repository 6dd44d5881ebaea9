"""Batched arm-hand IK of the bimanual UR5e + XHand robot (GeoRT-IK: paper Eq. 6-7, 20-21, App. B.3).

Frames and units: the env's world (z up, table top z = 0), metres, radians; 36-D joint vectors in
``BIMANUAL_JOINT_NAMES`` order. A target is a hand ROOT link (``{side}_hand_link``) pose in the world
plus the grasp's 12 hand joints. Objective per keyframe (Eq. 6):

    L_SE3   = sum_sides |p - p*|^2 + lambda_rot |Log(R R*^T)|^2      (Eq. 20, hand root link)
    L_kpt   = w_kpt sum_i rho(|x_i(q) - y_i*|), rho Huber | Cauchy, scale robust_delta   (Eq. 7)
    L_pinch = w_pinch sum_(i,j) (|x_i - x_j| - |y_i* - y_j*|)^2 over target fingertip pairs closer
              than pinch_threshold                                    (Eq. 21)
    L_coll  = w_coll RobotSphereModel.penalty(margins, collision_buffer) (table, left-right, self, object)
    L_reg   = w_reg_arm |q_arm - q_home|^2 + w_reg_hand |q_hand - q_grasp|^2
    L_drift = w_drift sum ((|dp| - max_wrist_pos_drift)_+ / max_wrist_pos_drift)^2 (+ same for rotation)

Joint limits hold by construction: every iterate is clamped into the spec limits. Variants: ``full``
moves the hand joints (initialized at the grasp) with all terms; ``wrist_only`` locks the hand to
the grasp joints and drops L_kpt / L_pinch (the Table 12 ablation). An untargeted side (unimanual
keyframe) stays exactly at ``home_q`` and is still collision-checked.

Solver (all seeds of all keyframes in one tensor):
1. Wrist stage: ``num_seeds`` seeds per keyframe (home, the closed-form UR5e branches of
   :mod:`.ur5e_analytic`, random arm configurations in limits) run Levenberg-Marquardt on L_SE3 over
   the arm joints (arm-only FK, analytic geometric Jacobian). A 6-DoF arm lands on one of its <= 8
   IK branches, or the closest pose the limits allow.
2. Refine stage: up to ``candidate_pool`` distinct wrist-stage solutions per keyframe (max joint
   difference > dedupe_tol, best L_SE3 first) that reach the wrist within the rejection thresholds
   (or the best one when none does) are scored by L_SE3 + L_coll (hands at the grasp); the
   ``refine_top_k`` best run LM on the full objective, with the collision pairs restricted to those
   within ``refine_within`` at the start (the final check uses all pairs). Gradients come from
   point-level derivatives chained with analytic point Jacobians (no backward through FK); the
   Gauss-Newton matrix is exact for the least-squares terms and rank-one for collision / drift.
LM is per configuration (accept / reject, own damping); converged configurations stop being
evaluated, so the cost falls as seeds converge.
The solution is the valid candidate with the least objective; with none valid, the least-objective
one with its failure. Rejection (thresholds in IKConfig): wrist error > reject_wrist_pos (1 cm) or
reject_wrist_rot (5 deg) -- about the paper's Table 12 mean residual (0.9 cm / 3.4 deg) plus margin --,
mean keypoint error > reject_keypoint (3 cm), or a limit slack < -limit_tol: ``ik_unreachable``; a
clearance below its margin: ``arm_collision``. A wrist target that the wrist stage reaches
(collisions ignored) but the refined solution cannot hold without collision is ``arm_collision``.
"""
from __future__ import annotations

import functools
import itertools
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields

import numpy as np
import torch

from synmandex_data.records import FailureReason, HandPose
from synmandex_envs.robots.bimanual import SIDES, arm_home_pose, bimanual_spec, hand_spec
from synmandex_envs.robots.kinematics import HandKinematics
from synmandex_envs.robots.transforms import matrix_to_quat, quat_to_matrix_np

from . import ur5e_analytic
from .collision import KINDS, CollisionMargins, RobotSphereModel

VARIANTS = ("full", "wrist_only")
ROBUST = ("huber", "cauchy")
ARM = {"left": slice(0, 6), "right": slice(18, 24)}
HAND = {"left": slice(6, 18), "right": slice(24, 36)}
TIP_PAIRS = tuple(itertools.combinations((4, 8, 12, 16, 20), 2))


class IKError(ValueError):
    """Bad IK input or config (the message names it)."""


@dataclass
class IKConfig:
    """All IK settings; weights are per the module docstring (units m^2, rad^2 or m^-2 as noted)."""

    variant: str = "full"
    num_seeds: int = 240            # per keyframe (paper: 240 parallel seeds)
    analytic_seeds: bool = True     # add the closed-form UR5e branches as seeds
    refine_top_k: int = 8           # distinct seeds per keyframe refined on the full objective
    candidate_pool: int = 32        # distinct wrist-stage solutions per keyframe scored for collisions
    refine_within: float = 0.05     # m: the refine stage's penalty checks pairs closer than this at its start
    dedupe_tol: float = 0.05        # rad, max joint difference under which two seeds count as one
    wrist_iters: int = 20
    refine_iters: int = 25
    lm_damping: float = 1e-2        # initial Marquardt damping (relative to diag of the GN matrix)
    lambda_rot: float = 0.02        # m^2 / rad^2: 1 deg of rotation weighs like 2.5 mm
    w_kpt: float = 0.1
    w_pinch: float = 1.0
    w_coll: float = 100.0           # per m^2 of summed squared margin violation
    w_reg_arm: float = 1e-6         # per rad^2 (a 6-DoF arm has no null space: only conditioning)
    w_reg_hand: float = 1e-5        # per rad^2 (weaker than the keypoint pull beyond robust_delta)
    w_drift: float = 1.0
    robust: str = "huber"
    robust_delta: float = 0.01      # m
    pinch_threshold: float = 0.03   # m, target fingertip pairs closer than this are preserved
    max_wrist_pos_drift: float = 0.008   # m, the drift barrier starts here
    max_wrist_rot_drift: float = float(np.deg2rad(4.0))
    reject_wrist_pos: float = 0.01
    reject_wrist_rot: float = float(np.deg2rad(5.0))
    reject_keypoint: float = 0.03   # m, mean over the 21 keypoints of each targeted hand
    limit_tol: float = 1e-6
    margins: CollisionMargins = field(default_factory=CollisionMargins)
    # m beyond each margin where the penalty already acts, so the optimum lands inside the margin;
    # the refined wrist drifts by about this much (in sphere motion) where a target sits on a margin
    collision_buffer: float = 0.001
    object_hand_root: bool = False   # also keep the palm spheres off the object (margin hand_object)
    max_object_points: int = 512     # object points used (evenly strided subset)
    dtype: str = "float64"

    def __post_init__(self):
        if isinstance(self.margins, Mapping):  # also an OmegaConf DictConfig
            self.margins = CollisionMargins.from_dict(dict(self.margins))
        elif not isinstance(self.margins, CollisionMargins):
            raise IKError(f"IKConfig: margins must be a CollisionMargins or a mapping, got {type(self.margins).__name__}")
        positive = ("robust_delta", "max_wrist_pos_drift", "max_wrist_rot_drift", "reject_wrist_pos", "reject_wrist_rot",
                    "reject_keypoint", "lambda_rot", "lm_damping")
        for name in positive:
            if not float(getattr(self, name)) > 0:
                raise IKError(f"IKConfig: {name} must be > 0, got {getattr(self, name)!r}")
        checks = [(self.variant in VARIANTS, f"variant must be one of {VARIANTS}, got {self.variant!r}"),
                  (self.robust in ROBUST, f"robust must be one of {ROBUST}, got {self.robust!r}"),
                  (self.dtype in ("float32", "float64"), f"dtype must be float32 or float64, got {self.dtype!r}"),
                  (self.num_seeds >= 1 and self.refine_top_k >= 1, "num_seeds and refine_top_k must be >= 1"),
                  (self.wrist_iters >= 0 and self.refine_iters >= 0, "iteration counts must be >= 0")]
        for ok, msg in checks:
            if not ok:
                raise IKError(f"IKConfig: {msg}")

    @classmethod
    def from_dict(cls, d: dict) -> "IKConfig":
        known = {f.name for f in fields(cls)}
        bad = sorted(set(d) - known)
        if bad:
            raise IKError(f"IKConfig: unknown key(s) {bad}; known keys: {sorted(known)}")
        return cls(**dict(d))

    def to_dict(self) -> dict:
        out = asdict(self)
        out["margins"] = self.margins.as_dict()
        return out


@dataclass
class HandTarget:
    """One hand's goal: ``world_from_root`` (4, 4) pose of ``{side}_hand_link`` in the world,
    ``joints`` (12,) rad (hand spec order), optional ``keypoints`` (21, 3) world (m); when None they
    are the hand spec's keypoints at the target pose and joints."""

    side: str
    world_from_root: np.ndarray
    joints: np.ndarray
    keypoints: np.ndarray | None = None

    def __post_init__(self):
        if self.side not in SIDES:
            raise IKError(f"HandTarget side must be one of {SIDES}, got {self.side!r}")
        self.world_from_root = np.asarray(self.world_from_root, dtype=np.float64)
        self.joints = np.asarray(self.joints, dtype=np.float64).reshape(-1)
        rot = self.world_from_root[:3, :3] if self.world_from_root.shape == (4, 4) else None
        if rot is None or not np.all(np.isfinite(self.world_from_root)) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6):
            raise IKError(f"HandTarget {self.side}: world_from_root must be a finite rigid (4, 4) pose")
        if self.joints.shape != (12,) or not np.all(np.isfinite(self.joints)):
            raise IKError(f"HandTarget {self.side}: joints must be 12 finite values, got shape {self.joints.shape}")
        if self.keypoints is not None:
            self.keypoints = np.asarray(self.keypoints, dtype=np.float64)
            if self.keypoints.shape != (21, 3):
                raise IKError(f"HandTarget {self.side}: keypoints must be (21, 3), got {self.keypoints.shape}")

    @classmethod
    def from_hand_pose(cls, pose: HandPose, world_from_object: np.ndarray,
                       keypoints: np.ndarray | None = None) -> "HandTarget":
        """The target of a record's :class:`HandPose` (root link pose in the object frame) for an
        object placed at ``world_from_object`` (4, 4)."""
        object_from_root = np.eye(4)
        object_from_root[:3, :3] = quat_to_matrix_np(pose.quaternion)
        object_from_root[:3, 3] = pose.position
        return cls(pose.side, np.asarray(world_from_object, dtype=np.float64) @ object_from_root, pose.joints, keypoints)


@dataclass
class IKSolution:
    """The chosen configuration of one keyframe and its residuals. Errors are per targeted side
    (m / rad); ``keypoint_err`` mean keypoint distance (m) over targeted hands; ``pinch_err`` mean
    |Eq. 21 residual| (m, 0 without pinch pairs); ``clearances`` least clearance per collision kind
    (m, inf when not checked); ``joint_limit_slack`` least distance inside the limits (rad);
    ``seconds`` this keyframe's share of the batch's wall time; ``seed_kind`` home | analytic | random."""

    q: np.ndarray
    failure: FailureReason | None
    wrist_pos_err: dict[str, float]
    wrist_rot_err: dict[str, float]
    keypoint_err: float
    pinch_err: float
    clearances: dict[str, float]
    joint_limit_slack: float
    seconds: float
    seed_kind: str
    valid_candidates: int
    objective: float

    @property
    def valid(self) -> bool:
        return self.failure is None

    def to_dict(self) -> dict:
        out = asdict(self)
        out["q"] = self.q.tolist()
        out["failure"] = None if self.failure is None else self.failure.value
        return out


class _Robot:
    """Kinematic models and constant tensors shared by all solves on one device / dtype."""

    def __init__(self, device: torch.device, dtype: torch.dtype, object_hand_root: bool):
        spec = bimanual_spec()
        t = self.t = lambda x: torch.as_tensor(np.asarray(x, dtype=float), dtype=dtype, device=device)  # noqa: E731
        self.kin = HandKinematics(spec, device, dtype, surface_points_per_link=0)
        self.model = RobotSphereModel(kin=self.kin, object_hand_root=object_hand_root)
        self.lo, self.hi = self.kin.lower, self.kin.upper
        joints = {j.name: j for j in spec.joints}
        by_child = {j.child: j for j in spec.joints}
        names = self.kin.joint_names
        self.child = torch.tensor([self.kin.link_index(joints[n].child) for n in names], device=device)
        self.axis = t(np.array([np.asarray(joints[n].axis) / np.linalg.norm(joints[n].axis) for n in names]))
        if any(joints[n].type != "revolute" for n in names):
            raise IKError("the IK's geometric Jacobian assumes revolute joints only")
        anc = np.zeros((len(self.kin.link_names), len(names)))
        for li, link in enumerate(self.kin.link_names):
            while link in by_child:  # walk to the root, marking actuated joints
                j = by_child[link]
                if j.name in names:
                    anc[li, names.index(j.name)] = 1.0
                link = j.parent
        self.anc = t(anc)
        self.root_idx = torch.tensor([self.kin.link_index(hand_spec(s).root_link) for s in SIDES], device=device)
        kp_links, kp_off = [], []
        for s in SIDES:
            for k in sorted(hand_spec(s).keypoints, key=lambda k: k.human_index):
                kp_links.append(self.kin.link_index(k.link))
                kp_off.append(k.offset)
        self.kp_links = torch.tensor(kp_links, device=device)
        self.kp_layout = self.kin.point_set(self.kp_links, t(np.array(kp_off, float)))
        self.hand_kin = {s: HandKinematics(hand_spec(s), device, dtype, surface_points_per_link=0) for s in SIDES}
        # the wrist stage's arm-only FK: the spec chain in DH form (equal to the spec FK, tested)
        self.geom = {s: ur5e_analytic.UR5eGeometry.from_spec(s) for s in SIDES}
        self.arm_fk = {s: ur5e_analytic.TorchUR5e(self.geom[s], device, dtype) for s in SIDES}


@functools.lru_cache(maxsize=4)
def _robot(device: str, dtype: torch.dtype, object_hand_root: bool) -> _Robot:
    return _Robot(torch.device(device), dtype, object_hand_root)


def so3_log(rot: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) rotations -> (..., 3) rotation vectors (rad), stable at 0 and pi (no gradient)."""
    quat = matrix_to_quat(rot)  # w >= 0
    w, v = quat[..., :1], quat[..., 1:]
    n = v.norm(dim=-1, keepdim=True)
    scale = torch.where(n < 1e-9, 2.0 / w.clamp_min(1e-12), 2.0 * torch.atan2(n, w) / n.clamp_min(1e-12))
    return scale * v


def so3_left_jacobian_inv(phi: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) inverse left Jacobian of SO(3) at rotation vectors phi (..., 3): for
    e = Log(R R*^T), a world-frame rotation d(omega) of R changes e by J_l^-1(e) d(omega)."""
    theta = phi.norm(dim=-1)[..., None, None]
    x, y, z = phi.unbind(-1)
    zero = torch.zeros_like(x)
    k = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).reshape(*phi.shape[:-1], 3, 3)
    t = theta.clamp(1e-6, np.pi - 1e-3)
    coef = torch.where(theta < 1e-4, torch.full_like(theta, 1.0 / 12.0),
                       1.0 / t.square() - (1 + torch.cos(t)) / (2 * t * torch.sin(t)))
    return torch.eye(3, dtype=phi.dtype, device=phi.device) - 0.5 * k + coef * (k @ k)


def _joint_frames(poses: torch.Tensor, child: torch.Tensor, axis: torch.Tensor):
    """World joint axes and origins (B, n, 3) of revolute joints from child link poses."""
    sel = poses[:, child]
    return torch.einsum("bnij,nj->bni", sel[..., :3, :3], axis), sel[..., :3, 3]


def _point_jac(axes: torch.Tensor, origins: torch.Tensor, x: torch.Tensor, anc: torch.Tensor) -> torch.Tensor:
    """(B, P, n, 3) d x_p / d q_j = anc[p, j] * a_j x (x_p - o_j) for points x (B, P, 3)."""
    return torch.cross(axes[:, None], x[:, :, None] - origins[:, None], dim=-1) * anc[None, :, :, None]


def _torque_grad(axes, origins, x, f, anc) -> torch.Tensor:
    """(B, n) sum_p f_p . d x_p / d q without forming the Jacobian: a_j . (sum c_p x f_p - o_j x sum f_p)."""
    m = torch.einsum("pj,bpk->bjk", anc, torch.cross(x, f, dim=-1))
    force = torch.einsum("pj,bpk->bjk", anc, f)
    return (axes * (m - torch.cross(origins, force, dim=-1))).sum(-1)


@dataclass
class _Batch:
    """Per-configuration targets (row = keyframe, or keyframe x seed after :meth:`repeat`)."""

    side_mask: torch.Tensor   # (B, 2) bool, side targeted
    tgt: torch.Tensor         # (B, 2, 4, 4) world <- hand root target (identity when untargeted)
    kp: torch.Tensor          # (B, 2, 21, 3) keypoint targets
    pinch_mask: torch.Tensor  # (B, 2, 10) fingertip pair preserved
    pinch_d: torch.Tensor     # (B, 2, 10) target fingertip distance (m)
    q_fixed: torch.Tensor     # (B, 36) home arms + grasp hands of targeted sides
    free: torch.Tensor        # (B, 36) bool, joint optimized
    obj: torch.Tensor | None  # (B, M, 3) object points

    def repeat(self, k: int) -> "_Batch":
        return _Batch(**{f.name: None if getattr(self, f.name) is None else getattr(self, f.name).repeat_interleave(k, 0)
                         for f in fields(self)})

    def rows(self, sl) -> "_Batch":
        return _Batch(**{f.name: None if getattr(self, f.name) is None else getattr(self, f.name)[sl] for f in fields(self)})


def _object_tensor(object_points, n: int, cfg: IKConfig, robot: _Robot) -> torch.Tensor | None:
    """(n, M, 3): one cloud for all keyframes or one per keyframe (None / empty: no object check);
    evenly strided to at most max_object_points, shorter clouds padded by repeating points."""
    if object_points is None:
        return None
    clouds = list(object_points) if isinstance(object_points, (list, tuple)) else [object_points] * n
    if len(clouds) != n:
        raise IKError(f"object_points: got {len(clouds)} clouds for {n} keyframes")
    arrs = []
    for i, c in enumerate(clouds):
        a = np.zeros((0, 3)) if c is None else np.asarray(c, dtype=float).reshape(-1, 3)
        if not np.all(np.isfinite(a)):
            raise IKError(f"object_points[{i}] has non-finite values")
        if len(a) > cfg.max_object_points:
            a = a[np.linspace(0, len(a) - 1, cfg.max_object_points).astype(int)]
        arrs.append(a)
    m = max(len(a) for a in arrs)
    if m == 0:
        return None
    far = np.array([[0.0, 0.0, 1e3]])  # keyframes without an object get one far-away point
    return robot.t(np.stack([np.resize(a if len(a) else far, (m, 3)) for a in arrs]))


def _build_batch(robot: _Robot, keyframes: list[list[HandTarget]], home: torch.Tensor, obj, cfg: IKConfig) -> _Batch:
    n = len(keyframes)
    t = robot.t
    side_mask = torch.zeros(n, 2, dtype=torch.bool, device=home.device)
    tgt = torch.eye(4, dtype=home.dtype, device=home.device).repeat(n, 2, 1, 1)
    kp = home.new_zeros(n, 2, 21, 3)
    q_fixed, free = home.repeat(n, 1), torch.zeros(n, 36, dtype=torch.bool, device=home.device)
    for i, targets in enumerate(keyframes):
        sides = [tg.side for tg in targets]
        if not 1 <= len(sides) <= 2 or len(set(sides)) != len(sides):
            raise IKError(f"keyframe {i}: needs one target or one left + one right, got sides {sides}")
        for tg in targets:
            si = SIDES.index(tg.side)
            side_mask[i, si] = True
            tgt[i, si] = t(tg.world_from_root)
            q_fixed[i, HAND[tg.side]] = t(tg.joints)
            free[i, ARM[tg.side]] = True
            free[i, HAND[tg.side]] = cfg.variant == "full"
            if tg.keypoints is not None:
                kp[i, si] = t(tg.keypoints)
            else:
                kp[i, si] = robot.hand_kin[tg.side].keypoints(t(tg.joints)[None], t(tg.world_from_root)[None])[0]
    q_fixed = torch.where(free, q_fixed.clamp(robot.lo, robot.hi), q_fixed)
    i_idx, j_idx = zip(*TIP_PAIRS)
    pinch_d = (kp[:, :, list(i_idx)] - kp[:, :, list(j_idx)]).norm(dim=-1)
    pinch_mask = (pinch_d < cfg.pinch_threshold) & side_mask[:, :, None]
    return _Batch(side_mask, tgt, kp, pinch_mask, pinch_d, q_fixed, free, obj)


def _seeds(robot: _Robot, b: _Batch, cfg: IKConfig, seeds: list[int]) -> tuple[torch.Tensor, np.ndarray]:
    """(N, S, 36) seeds and (N, S) kinds: 0 home, 1 analytic, 2 random (arms of targeted sides);
    keyframe i draws its random seeds from its own generator seeded with ``seeds[i]``."""
    n, s = len(b.q_fixed), cfg.num_seeds
    u = torch.stack([torch.rand(s, 36, generator=torch.Generator().manual_seed(int(x)), dtype=torch.float64)
                     for x in seeds]).to(b.q_fixed)
    arm = torch.zeros(n, 36, dtype=torch.bool, device=u.device)
    for si, side in enumerate(SIDES):
        arm[:, ARM[side]] = b.side_mask[:, si:si + 1]
    q = torch.where(arm[:, None], robot.lo + (robot.hi - robot.lo) * u, b.q_fixed[:, None])
    q[:, 0] = b.q_fixed
    kinds = np.full((n, s), 2)
    kinds[:, 0] = 0
    if not cfg.analytic_seeds:
        return q, kinds
    tgt, mask = b.tgt.cpu().double().numpy(), b.side_mask.cpu().numpy()
    closed = {side: ur5e_analytic.solve(robot.geom[side], tgt[:, si]) for si, side in enumerate(SIDES)}  # all at once
    q_np, fixed = q.cpu().double().numpy(), b.q_fixed.cpu().double().numpy()
    for i in range(n):
        per_side = [[(side, x) for x in closed[side][0][i][closed[side][1][i]]] or [(side, None)]
                    for si, side in enumerate(SIDES) if mask[i, si]]
        combos = [c for c in itertools.product(*per_side) if any(x is not None for _, x in c)][:s - 1]
        for k, combo in enumerate(combos, start=1):
            q_np[i, k] = fixed[i]
            for side, x in combo:
                if x is not None:
                    q_np[i, k, ARM[side]] = x
            kinds[i, k] = 1
    return robot.t(q_np), kinds


def _lm(q, free, evaluate, iters: int, cfg: IKConfig, lo, hi, done_energy: float = 0.0):
    """Projected Levenberg-Marquardt, per configuration accept / reject. ``evaluate(q, rows)`` ->
    (E, g, H) of configurations q (R, n) that are rows ``rows`` (R,) of the batch, g and H zero on
    non-free joints. A configuration is done below ``done_energy`` or after 6 tries in a row
    without a relative gain of 1e-6; done ones are no longer evaluated nor moved (so a result does
    not depend on its batch); all done ends the loop."""
    idx = torch.arange(len(q), device=q.device)
    e, g, h = evaluate(q, idx)
    q, lam = q.clone(), torch.full_like(e, cfg.lm_damping)
    stall = torch.zeros_like(e, dtype=torch.long)
    for _ in range(iters):
        rows = torch.nonzero((e > done_energy) & (stall < 6)).squeeze(-1)
        if len(rows) == 0:
            break
        fr, hr, gr, lr = free[rows], h[rows], g[rows], lam[rows]
        diag = torch.diagonal(hr, dim1=-2, dim2=-1)
        a = hr + torch.diag_embed(lr[:, None] * (diag + 1e-3) + 1e-12 + (~fr).to(q.dtype))
        sol, info = torch.linalg.solve_ex(a, gr[..., None])
        step = torch.where((info == 0)[:, None], -sol[..., 0], torch.zeros_like(gr))  # singular: reject, damp more
        q_try = torch.where(fr, (q[rows] + step).clamp(lo, hi), q[rows])
        e2, g2, h2 = evaluate(q_try, rows)
        ok = (e2 < e[rows]) & torch.isfinite(e2)
        stall[rows] = torch.where(ok & (e2 < e[rows] * (1 - 1e-6)), 0, stall[rows] + 1)
        q[rows] = torch.where(ok[:, None], q_try, q[rows])
        e[rows], g[rows] = torch.where(ok, e2, e[rows]), torch.where(ok[:, None], g2, gr)
        h[rows] = torch.where(ok[:, None, None], h2, hr)
        lam[rows] = torch.where(ok, lr * 0.3, lr * 4.0).clamp(1e-9, 1e9)
    return q, e


def _arm_residual(robot: _Robot, side: str, qa: torch.Tensor, tgt: torch.Tensor):
    """Arm-only FK (B, 6) -> joint axes and origins (B, 6, 3), hand root pose (B, 4, 4), position
    and rotation-vector errors (B, 3)."""
    axes, origins, root = robot.arm_fk[side].frames(qa)
    return axes, origins, root, root[:, :3, 3] - tgt[:, :3, 3], so3_log(root[:, :3, :3] @ tgt[:, :3, :3].transpose(-1, -2))


def _arm_eval(robot: _Robot, side: str, tgt: torch.Tensor, cfg: IKConfig):
    """Wrist-stage evaluate for one arm (B, 6): L_SE3 with its analytic GN derivatives."""
    def evaluate(qa, rows):
        axes, origins, root, dp, e = _arm_residual(robot, side, qa, tgt[rows])
        jp = torch.cross(axes, root[:, None, :3, 3] - origins, dim=-1)  # (B, 6, 3)
        energy = dp.square().sum(-1) + cfg.lambda_rot * e.square().sum(-1)
        jr = axes @ so3_left_jacobian_inv(e).transpose(-1, -2)  # (B, 6, 3): d e / d q_j
        g = 2 * (torch.einsum("bjk,bk->bj", jp, dp) + cfg.lambda_rot * torch.einsum("bjk,bk->bj", jr, e))
        h = 2 * (jp @ jp.transpose(1, 2) + cfg.lambda_rot * jr @ jr.transpose(1, 2))
        return energy, g, h
    return evaluate


def _wrist_stage(robot: _Robot, b: _Batch, q: torch.Tensor, cfg: IKConfig):
    """LM on L_SE3 over the targeted arms of every seed (B, 36). Returns the solved seeds, their
    L_SE3 (B,) and whether every targeted wrist is within the rejection thresholds (B,)."""
    q = q.clone()
    energy, reach = q.new_zeros(len(q)), torch.ones(len(q), dtype=torch.bool, device=q.device)
    for si, side in enumerate(SIDES):
        rows = torch.nonzero(b.side_mask[:, si]).squeeze(-1)
        if len(rows) == 0:
            continue
        tgt, qa = b.tgt[rows, si], q[rows][:, ARM[side]]
        qa, e = _lm(qa, torch.ones_like(qa, dtype=torch.bool), _arm_eval(robot, side, tgt, cfg), cfg.wrist_iters,
                    cfg, robot.lo[ARM[side]], robot.hi[ARM[side]], done_energy=1e-12)
        *_, dp, rot = _arm_residual(robot, side, qa, tgt)
        q[rows, ARM[side]] = qa
        energy[rows] += dp.square().sum(-1) + cfg.lambda_rot * rot.square().sum(-1)
        reach[rows] &= (dp.norm(dim=-1) <= cfg.reject_wrist_pos) & (rot.norm(dim=-1) <= cfg.reject_wrist_rot)
    return q, energy, reach


def _wrist_residual(robot: _Robot, b: _Batch, poses: torch.Tensor):
    root = poses[:, robot.root_idx]
    dp = root[..., :3, 3] - b.tgt[..., :3, 3]
    return dp, so3_log(root[..., :3, :3] @ b.tgt[..., :3, :3].transpose(-1, -2))


def _rho(d: torch.Tensor, cfg: IKConfig):
    """Robust penalty of distances d and its IRLS weight psi = rho'(d) / d."""
    delta = cfg.robust_delta
    if cfg.robust == "huber":
        return torch.where(d <= delta, 0.5 * d * d, delta * (d - 0.5 * delta)), delta / d.clamp_min(delta)
    ratio = (d / delta).square()
    return 0.5 * delta ** 2 * torch.log1p(ratio), 1.0 / (1.0 + ratio)


def _objective(robot: _Robot, model: RobotSphereModel, batch: _Batch, home: torch.Tensor, cfg: IKConfig):
    """Refine-stage evaluate: Eq. 6 energy (R,), gradient (R, 36), GN matrix (R, 36, 36)."""
    full = cfg.variant == "full"
    mask = batch.side_mask.to(home.dtype)
    is_arm = torch.zeros(36, dtype=home.dtype, device=home.device)
    for side in SIDES:
        is_arm[ARM[side]] = 1.0
    free_all = batch.free.to(home.dtype)
    tp, tr = cfg.max_wrist_pos_drift, cfg.max_wrist_rot_drift

    def evaluate(q, rows):
        b, m, freef = batch.rows(rows), mask[rows], free_all[rows]
        poses = robot.kin.link_poses(q)
        dp, e = _wrist_residual(robot, b, poses)
        dn, en = dp.norm(dim=-1, keepdim=True), e.norm(dim=-1, keepdim=True)
        hp, hr = torch.relu(dn - tp) / tp, torch.relu(en - tr) / tr
        e_drift = cfg.w_drift * (m * (hp.square() + hr.square())[..., 0]).sum(1)
        f_dp_d = 2 * cfg.w_drift * m[..., None] * hp / tp * dp / dn.clamp_min(1e-12)
        f_e_d = 2 * cfg.w_drift * m[..., None] * hr / tr * e / en.clamp_min(1e-12)
        energy = (m * (dp.square().sum(-1) + cfg.lambda_rot * e.square().sum(-1))).sum(1) + e_drift
        c = model.centres_from_poses(poses).detach().requires_grad_(True)
        with torch.enable_grad():
            pen = cfg.w_coll * model.penalty(c, b.obj, cfg.margins, cfg.collision_buffer)
            f_c, = torch.autograd.grad(pen.sum(), c)
        pen = pen.detach()
        reg_w = (cfg.w_reg_arm * is_arm + cfg.w_reg_hand * (1 - is_arm)) * freef
        dq = torch.where(is_arm.bool(), q - home, q - b.q_fixed)
        energy = energy + pen + (reg_w * dq.square()).sum(1)
        axes, origins = _joint_frames(poses, robot.child, robot.axis)
        root_p = poses[:, robot.root_idx, :3, 3]
        anc_root = robot.anc[robot.root_idx]
        jp = _point_jac(axes, origins, root_p, anc_root)  # (B, 2, 36, 3)
        jr = (axes[:, None] * anc_root[None, :, :, None]) @ so3_left_jacobian_inv(e).transpose(-1, -2)
        f_dp, f_e = 2 * m[..., None] * dp + f_dp_d, 2 * cfg.lambda_rot * m[..., None] * e + f_e_d
        g = torch.einsum("bsjk,bsk->bj", jp, f_dp) + torch.einsum("bsjk,bsk->bj", jr, f_e)
        g_drift = torch.einsum("bsjk,bsk->bj", jp, f_dp_d) + torch.einsum("bsjk,bsk->bj", jr, f_e_d)
        h = 2 * (torch.einsum("bs,bsik,bsjk->bij", m, jp, jp) + cfg.lambda_rot * torch.einsum("bs,bsik,bsjk->bij", m, jr, jr))
        if full:
            x = robot.kp_layout.apply(poses, translate=True)  # (B, 42, 3)
            jk = _point_jac(axes, origins, x, robot.anc[robot.kp_links])  # (B, 42, 36, 3)
            e_hand, g_hand, h_hand = _hand_terms(b, m, x, jk, cfg)
            energy, g, h = energy + e_hand, g + g_hand, h + h_hand
        g_c = _torque_grad(axes, origins, c.detach(), f_c, robot.anc[robot.kin.sphere_link_ids])
        g = g + g_c + 2 * reg_w * dq
        h = (h + g_c[:, :, None] * g_c[:, None] / (2 * pen + 1e-12)[:, None, None]
             + g_drift[:, :, None] * g_drift[:, None] / (2 * e_drift + 1e-12)[:, None, None]
             + torch.diag_embed(2 * reg_w))
        return energy, g * freef, h * freef[:, :, None] * freef[:, None]
    return evaluate


def _hand_terms(b: _Batch, m: torch.Tensor, x: torch.Tensor, jk: torch.Tensor, cfg: IKConfig):
    """Keypoint (Eq. 7) and pinch (Eq. 21) energies (B,), gradients (B, 36) and GN matrices from
    keypoints x (B, 42, 3) (left 21 then right 21) and their Jacobians jk (B, 42, 36, 3)."""
    bsz = len(x)
    r = x - b.kp.reshape(bsz, 42, 3)
    rho, psi = _rho(r.norm(dim=-1), cfg)
    mk = m.repeat_interleave(21, 1)
    energy = cfg.w_kpt * (mk * rho).sum(1)
    f_x = cfg.w_kpt * (mk * psi)[..., None] * r
    h = torch.einsum("bp,bpik,bpjk->bij", cfg.w_kpt * mk * psi, jk, jk)  # IRLS-weighted GN
    ii, jj = (torch.tensor(v, device=x.device) for v in zip(*TIP_PAIRS))
    xs = x.reshape(bsz, 2, 21, 3)
    dv = xs[:, :, ii] - xs[:, :, jj]
    dd = dv.norm(dim=-1)
    res = (dd - b.pinch_d) * b.pinch_mask
    energy = energy + cfg.w_pinch * res.square().sum((1, 2))
    fp = (2 * cfg.w_pinch * res / dd.clamp_min(1e-12))[..., None] * dv  # (B, 2, 10, 3), on tip i; -fp on tip j
    off = torch.arange(2, device=x.device)[:, None] * 21
    fi, fj = (off + ii).reshape(-1), (off + jj).reshape(-1)
    f_x = f_x.index_add(1, fi, fp.reshape(bsz, -1, 3)).index_add(1, fj, -fp.reshape(bsz, -1, 3))
    unit = (dv / dd.clamp_min(1e-12)[..., None]).reshape(bsz, -1, 3)
    jd = torch.einsum("bpk,bpjk->bpj", unit, jk[:, fi] - jk[:, fj])  # d |x_i - x_j| / d q
    h = h + 2 * cfg.w_pinch * torch.einsum("bp,bpi,bpj->bij", b.pinch_mask.reshape(bsz, -1).to(x.dtype), jd, jd)
    return energy, torch.einsum("bpjk,bpk->bj", jk, f_x), h


@torch.no_grad()
def _evaluate_metrics(robot: _Robot, b: _Batch, q: torch.Tensor, cfg: IKConfig) -> dict[str, torch.Tensor]:
    """Residuals, clearances and validity of configurations q (B, 36) (no gradients)."""
    poses = robot.kin.link_poses(q)
    dp, e = _wrist_residual(robot, b, poses)
    m = b.side_mask
    pos_err, rot_err = dp.norm(dim=-1) * m, e.norm(dim=-1) * m
    x = robot.kp_layout.apply(poses, translate=True).reshape(len(q), 2, 21, 3)
    kerr = (x - b.kp).norm(dim=-1).mean(-1) * m  # (B, 2)
    ii, jj = zip(*TIP_PAIRS)
    dd = (x[:, :, list(ii)] - x[:, :, list(jj)]).norm(dim=-1)
    pm = b.pinch_mask.to(q.dtype)
    pinch = ((dd - b.pinch_d).abs() * pm).sum((1, 2)) / pm.sum((1, 2)).clamp_min(1.0)
    clear = robot.model.min_clearances(robot.model.centres_from_poses(poses), b.obj)
    slack = torch.minimum(q - robot.lo, robot.hi - q).amin(1)
    wrist_ok = ((pos_err <= cfg.reject_wrist_pos) & (rot_err <= cfg.reject_wrist_rot)).all(1)
    kpt_ok = (kerr <= cfg.reject_keypoint).all(1)
    margins = cfg.margins.as_dict()
    coll_ok = torch.stack([clear[k] >= margins[k] for k in KINDS]).all(0)
    lim_ok = (slack >= -cfg.limit_tol) & torch.isfinite(q).all(1)
    return dict(pos_err=pos_err, rot_err=rot_err, kerr=(kerr.sum(1) / m.sum(1)), pinch=pinch, clear=clear,
                slack=slack, wrist_ok=wrist_ok, kpt_ok=kpt_ok, coll_ok=coll_ok, lim_ok=lim_ok,
                valid=wrist_ok & kpt_ok & coll_ok & lim_ok)


def _score_seeds(robot: _Robot, b: _Batch, q: torch.Tensor, cfg: IKConfig, chunk: int = 256) -> torch.Tensor:
    """L_SE3 + w_coll * collision penalty (B,) of configurations q (B, 36) (no gradients)."""
    scores = []
    with torch.no_grad():
        for s in range(0, len(q), chunk):
            bc, qc = b.rows(slice(s, s + chunk)), q[s:s + chunk]
            poses = robot.kin.link_poses(qc)
            dp, e = _wrist_residual(robot, bc, poses)
            m = bc.side_mask.to(q.dtype)
            se3 = (m * (dp.square().sum(-1) + cfg.lambda_rot * e.square().sum(-1))).sum(1)
            pen = robot.model.penalty(robot.model.centres_from_poses(poses), bc.obj, cfg.margins, 0.0)
            scores.append(se3 + cfg.w_coll * pen)
    return torch.cat(scores)


def _pick_distinct(score: torch.Tensor, q: torch.Tensor, k: int, tol: float) -> torch.Tensor:
    """(N, k) indices of the k best-scoring seeds per keyframe, each > tol (rad, max joint
    difference) from those picked before, and (N, k) whether each is distinct (fillers repeat the best)."""
    avail = torch.isfinite(score)
    picks, distinct = [], []
    rows = torch.arange(len(score), device=score.device)
    for _ in range(k):
        s = torch.where(avail, score, torch.full_like(score, float("inf")))
        distinct.append(avail.any(1))
        i = torch.where(distinct[-1], s.argmin(1), picks[0] if picks else s.argmin(1))
        picks.append(i)
        near = (q - q[rows, i][:, None]).abs().amax(-1) <= tol
        avail &= ~near
    return torch.stack(picks, 1), torch.stack(distinct, 1)


def _classify(met: dict, i: int, reach: bool) -> FailureReason | None:
    if bool(met["valid"][i]):
        return None
    if not bool(met["lim_ok"][i]) or not reach:
        return FailureReason.ik_unreachable
    if not bool(met["coll_ok"][i]) or not bool(met["wrist_ok"][i]):
        return FailureReason.arm_collision  # the wrist is reachable, but not clear of collisions
    return FailureReason.ik_unreachable


def solve_ik_batch(keyframes: list[list[HandTarget]], *, object_points=None, cfg: IKConfig | None = None,
                   device: str | torch.device = "cpu", home_q: np.ndarray | None = None,
                   seed: int | list[int] = 0) -> list[IKSolution]:
    """Solve many keyframes at once (all seeds of all keyframes in one tensor).

    ``keyframes``: per keyframe one :class:`HandTarget` (unimanual: the other side stays at
    ``home_q``) or a left and a right one. ``object_points``: None, one (M, 3) world cloud for all
    keyframes, or a list with one cloud (or None) per keyframe. ``home_q`` (36,) rad, default
    ``arm_home_pose()``. ``seed``: an int (keyframe i draws its random arm seeds from ``seed *
    1000003 + i``) or one int per keyframe (then a keyframe's result does not depend on the other
    keyframes in the batch, up to float rounding); same inputs + seed = same output."""
    start = time.perf_counter()
    cfg = cfg or IKConfig()
    if not keyframes:
        return []
    dtype = torch.float64 if cfg.dtype == "float64" else torch.float32
    robot = _robot(str(torch.device(device)), dtype, cfg.object_hand_root)
    home_np = arm_home_pose() if home_q is None else np.asarray(home_q, dtype=float).reshape(-1)
    if home_np.shape != (36,) or not np.all(np.isfinite(home_np)):
        raise IKError(f"home_q must be 36 finite values, got shape {home_np.shape}")
    home = robot.t(home_np)
    n, s, k = len(keyframes), cfg.num_seeds, min(cfg.refine_top_k, cfg.num_seeds)
    batch = _build_batch(robot, keyframes, home, _object_tensor(object_points, len(keyframes), cfg, robot), cfg)
    seed_list = [int(seed) * 1_000_003 + i for i in range(n)] if np.ndim(seed) == 0 else [int(x) for x in seed]
    if len(seed_list) != n:
        raise IKError(f"seed: got {len(seed_list)} seeds for {n} keyframes")
    seeds, kinds = _seeds(robot, batch, cfg, seed_list)
    q_a, e_wrist, reach = _wrist_stage(robot, batch.repeat(s), seeds.reshape(n * s, 36), cfg)
    q_a, rows = q_a.reshape(n, s, 36), torch.arange(n, device=q_a.device)[:, None]
    # distinct wrist-stage solutions first (a 6-DoF arm has few), then collision scoring of those only
    pool, distinct = _pick_distinct(e_wrist.clamp_min(1e-12).reshape(n, s), q_a, min(cfg.candidate_pool, s), cfg.dedupe_tol)
    p = pool.shape[1]
    # refine only wrist-stage solutions that reach the wrist (the refine stage adds terms, it does not
    # get closer), and the best one when none does (for the report); score just those
    keep = distinct & (reach.reshape(n, s).gather(1, pool) | (torch.arange(p, device=pool.device) == 0))
    flat = torch.nonzero(keep.reshape(-1)).squeeze(-1)
    score = torch.full((n * p,), float("inf"), dtype=q_a.dtype, device=q_a.device)
    score[flat] = _score_seeds(robot, batch.repeat(p).rows(flat), q_a[rows, pool].reshape(n * p, 36)[flat], cfg)
    score = score.reshape(n, p)
    k = max(1, min(k, int(keep.sum(1).max())))
    order = score.argsort(dim=1, stable=True)[:, :k]
    pick, kept = pool.gather(1, order), keep.gather(1, order).reshape(-1)
    q0, bk = q_a[rows, pick].reshape(n * k, 36), batch.repeat(k)
    if cfg.refine_iters > 0:
        model = robot.model.restricted(robot.model.spheres(q0), bk.obj, cfg.refine_within)
        q_b, energy = _lm(q0, bk.free, _objective(robot, model, bk, home, cfg), cfg.refine_iters, cfg, robot.lo, robot.hi)
    else:
        q_b, energy = q0, _objective(robot, robot.model, bk, home, cfg)(q0, torch.arange(len(q0), device=q0.device))[0]
    met = _evaluate_metrics(robot, bk, q_b, cfg)
    reach_kf = reach.reshape(n, s).any(1).tolist()
    seconds = (time.perf_counter() - start) / n
    out = []
    for i in range(n):
        rows = slice(i * k, (i + 1) * k)
        valid, e = met["valid"][rows] & kept[rows], energy[rows]  # fillers (not kept) never win
        e = torch.where(torch.isfinite(e) & kept[rows], e, torch.full_like(e, float("inf")))
        j = i * k + int(torch.where(valid, e, e + 1e30).argmin()) if valid.any() else i * k + int(e.argmin())
        out.append(IKSolution(
            q=q_b[j].detach().cpu().double().numpy(), failure=_classify(met, j, reach_kf[i]),
            wrist_pos_err={sd: float(met["pos_err"][j, si]) for si, sd in enumerate(SIDES) if batch.side_mask[i, si]},
            wrist_rot_err={sd: float(met["rot_err"][j, si]) for si, sd in enumerate(SIDES) if batch.side_mask[i, si]},
            keypoint_err=float(met["kerr"][j]), pinch_err=float(met["pinch"][j]),
            clearances={kd: float(met["clear"][kd][j]) for kd in KINDS}, joint_limit_slack=float(met["slack"][j]),
            seconds=seconds, seed_kind=("home", "analytic", "random")[int(kinds[i, int(pick[i, j - i * k])])],
            valid_candidates=int(valid.sum()), objective=float(energy[j])))
    return out


def solve_ik(targets: list[HandTarget], *, object_points=None, cfg: IKConfig | None = None,
             device: str | torch.device = "cpu", home_q: np.ndarray | None = None, seed: int = 0) -> IKSolution:
    """One keyframe (one or two :class:`HandTarget`); see :func:`solve_ik_batch`."""
    return solve_ik_batch([list(targets)], object_points=object_points, cfg=cfg, device=device, home_q=home_q,
                          seed=seed)[0]
