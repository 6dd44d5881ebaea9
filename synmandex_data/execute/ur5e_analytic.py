"""Closed-form inverse kinematics of the UR5e, expressed in this repo's spec frames.

The UR5e is a 6R arm with three parallel middle axes and a spherical-like wrist offset; its
standard Denavit-Hartenberg chain (``T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, alpha =
(pi/2, 0, 0, pi/2, -pi/2, 0), a = (0, a2, a3, 0, 0, 0), d = (d1, 0, 0, d4, d5, d6)) has up to 8
inverse solutions: 2 shoulder (q1) x 2 wrist (q5) x 2 elbow (q3) branches.

Frames. The spec ``ur5e_{side}`` (vendor URDF numbers) places its joint frames so that the
``base_link_inertia`` frame IS DH frame 0 and ``wrist_3_link`` IS DH frame 6 with the same joint
angles (composing the URDF joint origins gives exactly the DH products: z translations commute with
z rotations). :meth:`UR5eGeometry.from_spec` reads d1..d6 from the spec's joint origins, checks that
structure numerically, and composes the fixed offsets world <- base_link <- base_link_inertia and
wrist_3_link -> hand root link (``bimanual.HAND_MOUNT``), so :func:`solve` takes and returns
world-frame hand root (palm link) poses and spec joint values. Tests verify the result through the
spec's torch FK (:class:`HandKinematics`).

Derivation (notation: z1 = (sin q1, -cos q1, 0), the common axis of joints 2-4 in frame 0):
- the wrist centre p5 = p - d6 z6 has z1 . p5 = d4  ->  q1 = atan2(p5y, p5x) + {asin, pi - asin}(d4 / r);
- z1 . p = d4 + d6 cos q5                           ->  q5 = +- acos((p . z1 - d4) / d6);
- z1 in frame 6 is (s5 c6, -s5 s6, c5)              ->  q6 = atan2(-(z1 . y6) / s5, (z1 . x6) / s5);
- T14 = T01^-1 T06 (T45 T56)^-1 is a planar 3R chain: q3 by the law of cosines, then q2 and
  q4 = angle(T14) - q2 - q3.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from synmandex_envs.robots.bimanual import ARM_BASE_RPY, ARM_BASE_XYZ, HAND_MOUNT, arm_spec
from synmandex_envs.robots.transforms import pose_np

# (joint, expected origin rotation) of the spec chain that makes its frames the DH frames
_EXPECTED_ROT = {"shoulder_pan_joint": (0, 0, 0), "shoulder_lift_joint": (np.pi / 2, 0, 0), "elbow_joint": (0, 0, 0),
                 "wrist_1_joint": (0, 0, 0), "wrist_2_joint": (np.pi / 2, 0, 0), "wrist_3_joint": (-np.pi / 2, 0, 0)}
_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
SINGULAR_EPS = 1e-9


class AnalyticIKError(ValueError):
    """The arm spec does not have the UR DH structure this solver assumes (names the joint)."""


@dataclass(frozen=True)
class UR5eGeometry:
    """DH lengths (m), the fixed offsets to the world and to the hand root link, joint limits (rad).

    ``world_from_dh0``: world <- DH frame 0 (= spec ``base_link_inertia``); ``dh6_from_tool``:
    DH frame 6 (= spec ``wrist_3_link``) <- tool (the hand root link by default)."""

    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float
    world_from_dh0: np.ndarray
    dh6_from_tool: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def from_spec(cls, side: str, world_from_base: np.ndarray | None = None,
                  tool_mount: np.ndarray | None = None) -> "UR5eGeometry":
        """Geometry of ``arm_spec(side)``; base at ``ARM_BASE_XYZ/RPY[side]`` and tool = the XHand
        root link (``HAND_MOUNT[side]``) unless given (4, 4)."""
        spec = arm_spec(side)
        j = {jt.name: jt for jt in spec.joints}
        for name, rpy in _EXPECTED_ROT.items():
            if name not in j or not np.allclose(pose_np((0, 0, 0), j[name].origin_rpy)[:3, :3],
                                                pose_np((0, 0, 0), rpy)[:3, :3], atol=1e-8):
                raise AnalyticIKError(f"{spec.name}: joint {name!r} origin rotation is not the UR DH structure")
            if not np.allclose(j[name].axis, (0, 0, 1)):
                raise AnalyticIKError(f"{spec.name}: joint {name!r} axis {j[name].axis} is not +z")
        xyz = {n: np.asarray(j[n].origin_xyz, float) for n in _EXPECTED_ROT}
        d1, a2, a3, d4 = xyz["shoulder_pan_joint"][2], xyz["elbow_joint"][0], xyz["wrist_1_joint"][0], xyz["wrist_1_joint"][2]
        d5, d6 = -xyz["wrist_2_joint"][1], xyz["wrist_3_joint"][1]
        zeros = {"shoulder_pan_joint": [0, 1], "shoulder_lift_joint": [0, 1, 2], "elbow_joint": [1, 2],
                 "wrist_1_joint": [1], "wrist_2_joint": [0, 2], "wrist_3_joint": [0, 2]}
        for name, idx in zeros.items():
            if np.any(np.abs(xyz[name][idx]) > 1e-8):
                raise AnalyticIKError(f"{spec.name}: joint {name!r} origin {xyz[name]} has an offset the DH chain lacks")
        inertia = j["base_link-base_link_inertia"]
        if inertia.parent != spec.root_link or j["shoulder_pan_joint"].parent != inertia.child:
            raise AnalyticIKError(f"{spec.name}: expected {spec.root_link} -> base_link_inertia -> shoulder_pan_joint")
        base = pose_np(ARM_BASE_XYZ[side], ARM_BASE_RPY[side]) if world_from_base is None else np.asarray(world_from_base, float)
        tool = pose_np(*HAND_MOUNT[side]) if tool_mount is None else np.asarray(tool_mount, float)
        lower, upper = spec.joint_limits()
        return cls(float(d1), float(a2), float(a3), float(d4), float(d5), float(d6),
                   base @ pose_np(inertia.origin_xyz, inertia.origin_rpy), tool, lower, upper)


def _dh(theta: np.ndarray, d: float, a: float, alpha: float) -> np.ndarray:
    """(N, 4, 4) ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` for angles (N,)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    out = np.zeros(theta.shape + (4, 4))
    out[..., 0, :] = np.stack([ct, -st * ca, st * sa, a * ct], -1)
    out[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a * st], -1)
    out[..., 2, 1], out[..., 2, 2], out[..., 2, 3], out[..., 3, 3] = sa, ca, d, 1.0
    return out


def _params(g: UR5eGeometry) -> list[tuple[float, float, float]]:
    return [(g.d1, 0.0, _ALPHA[0]), (0.0, g.a2, _ALPHA[1]), (0.0, g.a3, _ALPHA[2]),
            (g.d4, 0.0, _ALPHA[3]), (g.d5, 0.0, _ALPHA[4]), (g.d6, 0.0, _ALPHA[5])]


def dh_forward(g: UR5eGeometry, q: np.ndarray) -> np.ndarray:
    """(N, 4, 4) DH frame 0 <- frame 6 for joint vectors (N, 6) rad."""
    q = np.atleast_2d(np.asarray(q, float))
    out = np.broadcast_to(np.eye(4), q.shape[:1] + (4, 4)).copy()
    for i, (d, a, alpha) in enumerate(_params(g)):
        out = out @ _dh(q[:, i], d, a, alpha)
    return out


def forward(g: UR5eGeometry, q: np.ndarray) -> np.ndarray:
    """(N, 4, 4) world <- tool (hand root link) for joint vectors (N, 6) rad."""
    return g.world_from_dh0 @ dh_forward(g, q) @ g.dh6_from_tool


def _wrap_into(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shift each angle by a multiple of 2 pi into [lower, upper] (nearest the range centre);
    returns (shifted (..., 6), per-solution in-limit mask (...))."""
    centre = (lower + upper) / 2
    shifted = q + 2 * np.pi * np.round((centre - q) / (2 * np.pi))
    tol = 1e-9
    ok = (shifted >= lower - tol) & (shifted <= upper + tol)
    return np.clip(shifted, lower, upper), ok.all(-1)


def solve(g: UR5eGeometry, world_from_tool: np.ndarray, within_limits: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """All 8 analytic branches for target tool poses (N, 4, 4) (or one (4, 4)), world frame.

    Returns ``q`` (N, 8, 6) rad (branch index = 4 * shoulder + 2 * wrist + elbow) and ``valid``
    (N, 8): the branch exists (target inside the workspace) and, with ``within_limits``, every
    joint fits the spec limits after a 2 pi shift. At the wrist singularity (sin q5 = 0) q6 is set
    to 0 (q4 and q6 are then coupled; the returned pair still reproduces the pose)."""
    tgt = np.asarray(world_from_tool, float)
    tgt = tgt[None] if tgt.ndim == 2 else tgt
    if tgt.shape[-2:] != (4, 4):
        raise ValueError(f"world_from_tool must be (N, 4, 4) or (4, 4), got {tgt.shape}")
    t06 = np.linalg.inv(g.world_from_dh0) @ tgt @ np.linalg.inv(g.dh6_from_tool)
    n = len(t06)
    rot, p = t06[:, :3, :3], t06[:, :3, 3]
    p5 = p - g.d6 * rot[:, :, 2]
    r = np.hypot(p5[:, 0], p5[:, 1])
    ratio = g.d4 / np.maximum(r, 1e-12)
    exists1 = np.abs(ratio) <= 1.0
    base = np.arctan2(p5[:, 1], p5[:, 0])
    asin = np.arcsin(np.clip(ratio, -1, 1))
    q = np.zeros((n, 8, 6))
    valid = np.zeros((n, 8), bool)
    for i1, q1 in enumerate((base + asin, base + np.pi - asin)):
        s1, c1 = np.sin(q1), np.cos(q1)
        c5 = (p[:, 0] * s1 - p[:, 1] * c1 - g.d4) / g.d6
        exists5 = exists1 & (np.abs(c5) <= 1.0 + 1e-12)
        for i5, sign5 in enumerate((1.0, -1.0)):
            q5 = sign5 * np.arccos(np.clip(c5, -1, 1))
            s5 = np.sin(q5)
            zx = s1 * rot[:, 0, 0] - c1 * rot[:, 1, 0]  # z1 . x6
            zy = s1 * rot[:, 0, 1] - c1 * rot[:, 1, 1]  # z1 . y6
            safe = np.where(np.abs(s5) < SINGULAR_EPS, 1.0, s5)
            q6 = np.where(np.abs(s5) < SINGULAR_EPS, 0.0, np.arctan2(-zy / safe, zx / safe))
            t14 = (np.linalg.inv(_dh(q1, g.d1, 0.0, _ALPHA[0])) @ t06
                   @ np.linalg.inv(_dh(q5, g.d5, 0.0, _ALPHA[4]) @ _dh(q6, g.d6, 0.0, _ALPHA[5])))
            x, y = t14[:, 0, 3], t14[:, 1, 3]
            c3 = (x * x + y * y - g.a2 ** 2 - g.a3 ** 2) / (2 * g.a2 * g.a3)
            exists3 = exists5 & (np.abs(c3) <= 1.0 + 1e-12)
            for i3, sign3 in enumerate((1.0, -1.0)):
                q3 = sign3 * np.arccos(np.clip(c3, -1, 1))
                q2 = np.arctan2(y, x) - np.arctan2(g.a3 * np.sin(q3), g.a2 + g.a3 * np.cos(q3))
                q4 = np.arctan2(t14[:, 1, 0], t14[:, 0, 0]) - q2 - q3
                k = 4 * i1 + 2 * i5 + i3
                q[:, k] = np.stack([q1, q2, q3, q4, q5, q6], -1)
                valid[:, k] = exists3
    q = (q + np.pi) % (2 * np.pi) - np.pi
    if within_limits:
        q, in_lim = _wrap_into(q, g.lower, g.upper)
        valid &= in_lim
    return q, valid


class TorchUR5e:
    """Batched torch FK of the same chain (world frame, for the IK's wrist stage): cheaper than
    the generic tree FK and with the joint axes / origins the geometric Jacobian needs."""

    def __init__(self, g: UR5eGeometry, device: str | torch.device = "cpu", dtype: torch.dtype = torch.float64):
        t = lambda x: torch.as_tensor(np.asarray(x, dtype=float), dtype=dtype, device=device)  # noqa: E731
        self.world_from_dh0, self.dh6_from_tool = t(g.world_from_dh0), t(g.dh6_from_tool)
        prm = np.array(_params(g))  # (6, 3): d, a, alpha
        self.d, self.a = t(prm[:, 0]), t(prm[:, 1])
        self.ca, self.sa = t(np.cos(prm[:, 2])), t(np.sin(prm[:, 2]))

    def frames(self, q: torch.Tensor):
        """For joint vectors (B, 6) rad: world joint axes (B, 6, 3), joint origins (B, 6, 3) (the
        z axis and origin of DH frame i-1 for joint i) and the world tool pose (B, 4, 4)."""
        ct, st = torch.cos(q), torch.sin(q)
        zero, one = torch.zeros_like(ct), torch.ones_like(ct)
        ca, sa, a, d = self.ca.expand_as(ct), self.sa.expand_as(ct), self.a.expand_as(ct), self.d.expand_as(ct)
        local = torch.stack([ct, -st * ca, st * sa, a * ct, st, ct * ca, -ct * sa, a * st,
                             zero, sa, ca, d, zero, zero, zero, one], -1).reshape(*q.shape, 4, 4)
        pose = self.world_from_dh0.expand(len(q), 4, 4)
        axes, origins = [], []
        for i in range(6):
            axes.append(pose[:, :3, 2])
            origins.append(pose[:, :3, 3])
            pose = pose @ local[:, i]
        return torch.stack(axes, 1), torch.stack(origins, 1), pose @ self.dh6_from_tool
