"""A 21-keypoint articulated human hand (MediaPipe order) with published segment lengths and joint ranges.

This replaces MANO (whose model file is licensed) for the human prior. The model is a kinematic
skeleton: a rigid palm carrying five finger bases (thumb CMC, index..pinky MCP), and per finger three
segments driven by four joint angles, 20 finger DoF in all, plus a wrist pose and one global scale.

Hand frame (right hand)
-----------------------
Origin at the wrist keypoint; +z points from the wrist toward the middle-finger MCP (distal),
+y toward the thumb side (radial), +x out of the palm (palmar; fingers flex toward +x).
The frame is right-handed. The left hand is the mirror image through the hand-frame x-z plane
(y -> -y) *before* the wrist rotation is applied, so a left hand with the same angles is the
anatomical mirror of the right one; its hand frame is still right-handed, thumb on -y.
This is the canonical frame of the MediaPipe keypoint file in ../shared/data (wrist at the
origin, middle MCP on +z, index MCP in the y-z plane).

Keypoints (MediaPipe order, ``KEYPOINT_NAMES``)
-----------------------------------------------
0 wrist; 1-4 thumb CMC, MCP, IP, TIP; 5-8 index MCP, PIP, DIP, TIP; 9-12 middle; 13-16 ring; 17-20 pinky.

Joint vector ``theta`` (20, radians, ``THETA_NAMES``)
----------------------------------------------------
Per finger in MediaPipe order, four angles each:
thumb: CMC flexion, CMC abduction, MCP flexion, IP flexion;
index..pinky: MCP flexion, MCP abduction, PIP flexion, DIP flexion.
Flexion is a rotation about the segment's local y axis that moves the finger toward the palm
(+x); abduction is a rotation about the finger base's local x axis, positive toward the radial
side (+y, the thumb). All zeros is the flat hand: fingers straight along their metacarpal lines,
thumb along its rest direction in the palm plane.

Segment lengths (published)
---------------------------
Kinematic (joint-centre to joint-centre) segment lengths are the regression coefficients on hand
length of Buchholz, Armstrong & Goldstein (1992), "Anthropometric data for describing the
kinematics of the human hand", Ergonomics 35(3):261-273 (segment length = coefficient x hand
length), as commonly transcribed:

    thumb   metacarpal 0.251  proximal 0.196  distal 0.158
    index   proximal   0.265  middle   0.143  distal 0.097
    middle  proximal   0.277  middle   0.170  distal 0.108
    ring    proximal   0.259  middle   0.165  distal 0.107
    little  proximal   0.206  middle   0.117  distal 0.093

with a hand length of 0.19 m (wrist crease to middle fingertip; an adult male value: Binvignat
et al., Int. J. Morphol., report 184.9 mm for men, 167.6 mm for women). Only the proportions
matter for fitting: one global scale absorbs the size. The finger metacarpals are not separate
segments: the palm is rigid and the finger bases sit at fixed palm positions (``HandShape.bases``).

The palm layout is NOT a published table: ``DEFAULT_BASES`` are the mean thumb-CMC and finger-MCP
positions of the reference MediaPipe sequence (../shared/data, 621 frames), rounded to a mm, and
the thumb rest direction / twist are hand-set estimates. They are placement parameters, not bone
lengths, and :mod:`synmandex_data.human_prior.fit` can calibrate them per sequence (see there).

Joint ranges
------------
Normal active ranges of motion from the American Academy of Orthopaedic Surgeons (Greene &
Heckman 1994, "The Clinical Measurement of Joint Motion"): finger MCP flexion 0..90 deg with up
to 45 deg hyperextension, MCP abduction about +-20 deg (little finger wider), PIP 0..100 deg,
DIP 0..90 deg; thumb CMC palmar abduction 0..70 deg, thumb MCP 0..50 deg, thumb IP 0..80 deg
with about 20 deg hyperextension. Ranges are widened by 10 deg where keypoint trackers report
small hyperextension (``JOINT_LOWER`` / ``JOINT_UPPER``). The thumb CMC angles are in this
model's thumb frame (``HandShape.thumb_twist``), not clinical goniometer angles.

Everything is batched torch, differentiable in theta, wrist pose and scale (and the shape
parameters when passed as tensors), and runs on any ``device``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch

from synmandex_envs.robots.transforms import rotation_vector_to_matrix

__all__ = [
    "FINGER_NAMES",
    "KEYPOINT_NAMES",
    "THETA_NAMES",
    "N_KEYPOINTS",
    "N_THETA",
    "JOINT_LOWER",
    "JOINT_UPPER",
    "BONES",
    "HandModelError",
    "HandShape",
    "HandModel",
    "axis_angle_to_matrix",
    "matrix_to_axis_angle",
    "rot6d_to_matrix",
    "matrix_to_rot6d",
]

FINGER_NAMES: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")
KEYPOINT_NAMES: tuple[str, ...] = (
    "wrist",
    "thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip",
    "index_mcp", "index_pip", "index_dip", "index_tip",
    "middle_mcp", "middle_pip", "middle_dip", "middle_tip",
    "ring_mcp", "ring_pip", "ring_dip", "ring_tip",
    "pinky_mcp", "pinky_pip", "pinky_dip", "pinky_tip",
)
THETA_NAMES: tuple[str, ...] = (
    "thumb_cmc_flex", "thumb_cmc_abd", "thumb_mcp_flex", "thumb_ip_flex",
    "index_mcp_flex", "index_mcp_abd", "index_pip_flex", "index_dip_flex",
    "middle_mcp_flex", "middle_mcp_abd", "middle_pip_flex", "middle_dip_flex",
    "ring_mcp_flex", "ring_mcp_abd", "ring_pip_flex", "ring_dip_flex",
    "pinky_mcp_flex", "pinky_mcp_abd", "pinky_pip_flex", "pinky_dip_flex",
)
N_KEYPOINTS = 21
N_THETA = 20
# (parent, child) keypoint pairs of the skeleton, for drawing and bone-length checks.
BONES: tuple[tuple[int, int], ...] = tuple(
    pair
    for f in range(5)
    for pair in ((0, 1 + 4 * f), (1 + 4 * f, 2 + 4 * f), (2 + 4 * f, 3 + 4 * f), (3 + 4 * f, 4 + 4 * f))
)

_D = math.pi / 180.0
# Per finger: (flex1, abd, flex2, flex3) for index..pinky; (cmc_flex, cmc_abd, mcp, ip) for thumb. Radians.
_LOWER_DEG = (
    (-30.0, -20.0, -20.0, -30.0),  # thumb: CMC flex (model frame), CMC abd, MCP (0..50 +hyperext), IP (-20..80)
    (-45.0, -25.0, -10.0, -20.0),  # index
    (-45.0, -25.0, -10.0, -20.0),  # middle
    (-45.0, -25.0, -10.0, -20.0),  # ring
    (-45.0, -35.0, -10.0, -20.0),  # pinky (wider abduction)
)
_UPPER_DEG = (
    (60.0, 80.0, 60.0, 90.0),
    (100.0, 25.0, 110.0, 100.0),
    (100.0, 25.0, 110.0, 100.0),
    (100.0, 25.0, 110.0, 100.0),
    (100.0, 35.0, 110.0, 100.0),
)
JOINT_LOWER: torch.Tensor = torch.tensor([v * _D for row in _LOWER_DEG for v in row], dtype=torch.float32)
JOINT_UPPER: torch.Tensor = torch.tensor([v * _D for row in _UPPER_DEG for v in row], dtype=torch.float32)

HAND_LENGTH_M = 0.19
# Buchholz et al. 1992 coefficients (fraction of hand length) of the three segments distal to each base.
SEGMENT_COEFFS: tuple[tuple[float, float, float], ...] = (
    (0.251, 0.196, 0.158),  # thumb: CMC->MCP, MCP->IP, IP->tip
    (0.265, 0.143, 0.097),  # index: MCP->PIP, PIP->DIP, DIP->tip
    (0.277, 0.170, 0.108),  # middle
    (0.259, 0.165, 0.107),  # ring
    (0.206, 0.117, 0.093),  # pinky
)
# Default palm layout: finger-base keypoints in the hand frame (m), rounded from the mean palm of the
# reference MediaPipe sequence (not a published table). The MCP row is arched (ring and little MCPs
# sit palmar of the index/middle ones) and fans out radially/ulnarly.
DEFAULT_BASES: tuple[tuple[float, float, float], ...] = (
    (0.010, 0.030, 0.028),  # thumb CMC
    (0.000, 0.026, 0.096),  # index MCP
    (0.000, 0.000, 0.097),  # middle MCP
    (0.008, -0.020, 0.091),  # ring MCP
    (0.016, -0.035, 0.076),  # pinky MCP
)
# Rest direction of the thumb metacarpal (hand frame, unnormalised; a hand-set estimate): distal and
# radial, slightly palmar.
DEFAULT_THUMB_DIR: tuple[float, float, float] = (0.25, 0.55, 0.80)
# Rotation (rad) of the thumb's flexion direction about its own long axis, from palmar toward ulnar:
# the thumb is pronated relative to the fingers, so its MCP/IP flexion curls across the palm.
DEFAULT_THUMB_TWIST = 50.0 * _D


class HandModelError(ValueError):
    """Bad input to the hand model (shapes, side, rotation format)."""


@dataclass
class HandShape:
    """Shape constants of one hand (hand frame of a right hand, metres, before the global scale).

    ``segments`` (5,3): the three segment lengths distal to each finger base (see module docstring).
    ``bases`` (5,3): thumb CMC and index..pinky MCP keypoints. ``thumb_dir`` (3,): rest direction of
    the thumb metacarpal. ``thumb_twist``: pronation of the thumb flexion plane (rad).
    ``tip_pad``: distance (m) from the end of the distal kinematic segment to the TIP keypoint,
    the same for all five digits. 0 for the published skeleton; keypoint trackers such as MediaPipe
    annotate the skin fingertip, which lies beyond the segment end (see ``fit``).
    Values may be tensors with ``requires_grad`` to calibrate placement parameters.
    """

    segments: torch.Tensor = field(
        default_factory=lambda: torch.tensor(SEGMENT_COEFFS, dtype=torch.float32) * HAND_LENGTH_M
    )
    bases: torch.Tensor = field(default_factory=lambda: torch.tensor(DEFAULT_BASES, dtype=torch.float32))
    thumb_dir: torch.Tensor = field(default_factory=lambda: torch.tensor(DEFAULT_THUMB_DIR, dtype=torch.float32))
    thumb_twist: torch.Tensor = field(default_factory=lambda: torch.tensor(DEFAULT_THUMB_TWIST))
    tip_pad: torch.Tensor = field(default_factory=lambda: torch.tensor(0.0))

    def to(self, device: torch.device | str, dtype: torch.dtype = torch.float32) -> "HandShape":
        return HandShape(
            segments=self.segments.to(device, dtype),
            bases=self.bases.to(device, dtype),
            thumb_dir=self.thumb_dir.to(device, dtype),
            thumb_twist=torch.as_tensor(self.thumb_twist).to(device, dtype),
            tip_pad=torch.as_tensor(self.tip_pad).to(device, dtype),
        )

    def detach(self) -> "HandShape":
        return HandShape(
            segments=self.segments.detach().clone(),
            bases=self.bases.detach().clone(),
            thumb_dir=self.thumb_dir.detach().clone(),
            thumb_twist=torch.as_tensor(self.thumb_twist).detach().clone(),
            tip_pad=torch.as_tensor(self.tip_pad).detach().clone(),
        )

    def as_dict(self) -> dict[str, list]:
        """Plain lists, for JSON / checkpoints."""
        return {
            "segments": self.segments.detach().cpu().tolist(),
            "bases": self.bases.detach().cpu().tolist(),
            "thumb_dir": self.thumb_dir.detach().cpu().tolist(),
            "thumb_twist": float(torch.as_tensor(self.thumb_twist).detach()),
            "tip_pad": float(torch.as_tensor(self.tip_pad).detach()),
        }

    @classmethod
    def from_dict(cls, d: dict) -> "HandShape":
        return cls(
            segments=torch.tensor(d["segments"], dtype=torch.float32),
            bases=torch.tensor(d["bases"], dtype=torch.float32),
            thumb_dir=torch.tensor(d["thumb_dir"], dtype=torch.float32),
            thumb_twist=torch.tensor(float(d["thumb_twist"])),
            tip_pad=torch.tensor(float(d.get("tip_pad", 0.0))),
        )


# ----------------------------------------------------------------------------- rotations


def _rot_x(a: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(a), torch.sin(a)
    o, z = torch.ones_like(a), torch.zeros_like(a)
    return torch.stack([o, z, z, z, c, -s, z, s, c], -1).reshape(*a.shape, 3, 3)


def _rot_y(a: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(a), torch.sin(a)
    o, z = torch.ones_like(a), torch.zeros_like(a)
    return torch.stack([c, z, s, z, o, z, -s, z, c], -1).reshape(*a.shape, 3, 3)


def axis_angle_to_matrix(aa: torch.Tensor) -> torch.Tensor:
    """Rodrigues: (...,3) axis-angle (rad) -> (...,3,3); smooth at zero (the robots package's exponential)."""
    return rotation_vector_to_matrix(aa)


def matrix_to_axis_angle(r: torch.Tensor) -> torch.Tensor:
    """(...,3,3) rotation -> (...,3) axis-angle. Not for angles within ~1e-3 of pi (fine for init)."""
    cos = ((r.diagonal(dim1=-2, dim2=-1).sum(-1) - 1.0) / 2.0).clamp(-1.0, 1.0)
    angle = torch.acos(cos)
    w = torch.stack([r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]], -1)
    s = torch.sin(angle)
    scale = torch.where(s.abs() < 1e-6, 0.5 * torch.ones_like(s), angle / (2.0 * s.clamp_min(1e-12)))
    return w * scale[..., None]


def rot6d_to_matrix(d6: torch.Tensor) -> torch.Tensor:
    """Zhou et al. 2019 continuous 6D rotation (first two columns) -> (...,3,3) via Gram-Schmidt.

    Computed in float64 and returned in the input dtype: in float32, two nearly parallel columns
    (an undertrained prior's samples) leave b1 . b2 well above 1e-4 after one Gram-Schmidt pass. A
    second column parallel to the first (or zero) is replaced by the unit vector perpendicular to b1
    in the plane of b1 and the world axis least aligned with it, so the result is always a rotation."""
    dtype = d6.dtype
    d = d6.double()
    a1, a2 = d[..., 0:3], d[..., 3:6]
    b1 = torch.nn.functional.normalize(a1, dim=-1)
    r = a2 - (b1 * a2).sum(-1, keepdim=True) * b1
    eye = torch.eye(3, dtype=d.dtype, device=d.device)
    axis = eye[b1.abs().argmin(-1)]
    fallback = axis - (b1 * axis).sum(-1, keepdim=True) * b1
    degenerate = r.norm(dim=-1, keepdim=True) <= 1e-9 * a2.norm(dim=-1, keepdim=True).clamp(min=1e-30)
    b2 = torch.nn.functional.normalize(torch.where(degenerate, fallback, r), dim=-1)
    b3 = torch.cross(b1, b2, dim=-1)
    return torch.stack([b1, b2, b3], dim=-1).to(dtype)


def matrix_to_rot6d(r: torch.Tensor) -> torch.Tensor:
    """(...,3,3) -> (...,6): the first two columns, concatenated."""
    return torch.cat([r[..., :, 0], r[..., :, 1]], dim=-1)


def _finger_rest_frame(z: torch.Tensor) -> torch.Tensor:
    """Rest frame of a finger whose long axis is ``z`` (hand frame): y = z x e_x (radial), x = y x z (palmar)."""
    z = torch.nn.functional.normalize(z, dim=-1)
    ex = torch.zeros_like(z)
    ex[..., 0] = 1.0
    y = torch.nn.functional.normalize(torch.cross(z, ex, dim=-1), dim=-1)
    x = torch.cross(y, z, dim=-1)
    return torch.stack([x, y, z], dim=-1)


def _thumb_rest_frame(direction: torch.Tensor, twist: torch.Tensor) -> torch.Tensor:
    """Thumb rest frame: z along the metacarpal, x (flexion direction) turned by ``twist`` from palmar toward ulnar."""
    base = _finger_rest_frame(direction)
    return base @ _rot_z(-torch.as_tensor(twist, dtype=direction.dtype, device=direction.device))


def _rot_z(a: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(a), torch.sin(a)
    o, z = torch.ones_like(a), torch.zeros_like(a)
    return torch.stack([c, -s, z, s, c, z, z, z, o], -1).reshape(*a.shape, 3, 3)


# ----------------------------------------------------------------------------- model


class HandModel:
    """Batched forward kinematics of the 21-keypoint hand.

    ``HandModel(shape=None, device="cpu")``; ``keypoints(theta, wrist_pos, wrist_rot, scale, side)``.
    """

    def __init__(self, shape: HandShape | None = None, device: torch.device | str = "cpu") -> None:
        self.device = torch.device(device)
        self.shape = (shape or HandShape()).to(self.device)
        self.lower = JOINT_LOWER.to(self.device)
        self.upper = JOINT_UPPER.to(self.device)

    def clamp(self, theta: torch.Tensor) -> torch.Tensor:
        """Clamp joint angles (B,20) into the joint ranges."""
        return torch.maximum(torch.minimum(theta, self.upper.to(theta)), self.lower.to(theta))

    def local_keypoints(self, theta: torch.Tensor, shape: HandShape | None = None) -> torch.Tensor:
        """Keypoints (B,21,3) of a right hand in its hand frame at unit scale, for joint angles (B,20)."""
        shape = shape or self.shape
        if theta.ndim != 2 or theta.shape[-1] != N_THETA:
            raise HandModelError(f"theta must be (B,{N_THETA}), got {tuple(theta.shape)}")
        b = theta.shape[0]
        dt, dev = theta.dtype, theta.device
        seg = shape.segments.to(dev, dt)
        bases = shape.bases.to(dev, dt)
        th = theta.reshape(b, 5, 4)
        frames0 = torch.stack(
            [_thumb_rest_frame(shape.thumb_dir.to(dev, dt), shape.thumb_twist)]
            + [_finger_rest_frame(bases[f]) for f in range(1, 5)]
        )  # (5,3,3)
        # All five fingers at once. Base joint: abduction about the base x axis (fixed to the palm),
        # then flexion about the rotated y axis; the two distal joints flex about their local y.
        r = frames0 @ _rot_x(-th[..., 1]) @ _rot_y(th[..., 0])  # (B,5,3,3)
        p = bases.expand(b, 5, 3)
        chain = [p]
        for k in range(3):
            if k > 0:
                r = r @ _rot_y(th[..., k + 1])
            length = seg[:, k, None] if k < 2 else seg[:, k, None] + torch.as_tensor(shape.tip_pad).to(dev, dt)
            p = p + r[..., :, 2] * length
            chain.append(p)
        fingers = torch.stack(chain, dim=2).reshape(b, 20, 3)  # (B,5 fingers x 4 keypoints,3)
        return torch.cat([torch.zeros(b, 1, 3, dtype=dt, device=dev), fingers], dim=1)

    def keypoints(
        self,
        theta: torch.Tensor,
        wrist_pos: torch.Tensor | None = None,
        wrist_rot: torch.Tensor | None = None,
        scale: torch.Tensor | float | None = None,
        side: str = "right",
        shape: HandShape | None = None,
    ) -> torch.Tensor:
        """World keypoints (B,21,3), metres.

        theta (B,20) rad; wrist_pos (B,3) m (default 0); wrist_rot (B,3,3) rotation matrix or (B,3)
        axis-angle, hand frame -> world (default identity); scale (B,) or scalar multiplies all
        lengths (default 1); side "right" or "left" (left = mirror y -> -y in the hand frame).
        """
        if side not in ("right", "left"):
            raise HandModelError(f"side must be 'right' or 'left', got {side!r}")
        kp = self.local_keypoints(theta, shape)
        b = kp.shape[0]
        if scale is not None:
            s = torch.as_tensor(scale, dtype=kp.dtype, device=kp.device)
            if s.ndim == 0:
                s = s.expand(b)
            if s.shape != (b,):
                raise HandModelError(f"scale must be scalar or (B,)=({b},), got {tuple(s.shape)}")
            kp = kp * s[:, None, None]
        if side == "left":
            kp = kp * torch.tensor([1.0, -1.0, 1.0], dtype=kp.dtype, device=kp.device)
        if wrist_rot is not None:
            if wrist_rot.shape == (b, 3):
                wrist_rot = axis_angle_to_matrix(wrist_rot)
            if wrist_rot.shape != (b, 3, 3):
                raise HandModelError(f"wrist_rot must be (B,3,3) or (B,3) axis-angle, got {tuple(wrist_rot.shape)}")
            kp = kp @ wrist_rot.transpose(-1, -2)
        if wrist_pos is not None:
            if wrist_pos.shape != (b, 3):
                raise HandModelError(f"wrist_pos must be (B,3), got {tuple(wrist_pos.shape)}")
            kp = kp + wrist_pos[:, None, :]
        return kp

    def flat_theta(self, batch: int = 1) -> torch.Tensor:
        """All-zero joint angles (flat hand), (batch,20)."""
        return torch.zeros(batch, N_THETA, device=self.device)
