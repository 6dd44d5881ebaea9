"""Hand model: published segment lengths, joint conventions, mirroring, pose equivariance, differentiability."""
from __future__ import annotations

import math

import pytest
import torch

from synmandex_data.human_prior.hand_model import (
    BONES,
    JOINT_LOWER,
    JOINT_UPPER,
    KEYPOINT_NAMES,
    SEGMENT_COEFFS,
    HAND_LENGTH_M,
    HandModel,
    HandModelError,
    HandShape,
    axis_angle_to_matrix,
    matrix_to_axis_angle,
    matrix_to_rot6d,
    rot6d_to_matrix,
)


def _random_theta(n: int, gen: torch.Generator) -> torch.Tensor:
    u = torch.rand(n, 20, generator=gen)
    return JOINT_LOWER + u * (JOINT_UPPER - JOINT_LOWER)


def test_keypoint_order_and_shapes() -> None:
    assert KEYPOINT_NAMES[0] == "wrist" and KEYPOINT_NAMES[4] == "thumb_tip" and KEYPOINT_NAMES[20] == "pinky_tip"
    kp = HandModel().keypoints(torch.zeros(3, 20))
    assert kp.shape == (3, 21, 3)
    assert torch.allclose(kp[:, 0], torch.zeros(3, 3))


def test_bone_lengths_are_published_values_times_scale_for_any_pose() -> None:
    gen = torch.Generator().manual_seed(1)
    theta = _random_theta(16, gen)
    scale = torch.linspace(0.8, 1.2, 16)
    kp = HandModel().keypoints(theta, scale=scale)
    seg = torch.tensor(SEGMENT_COEFFS) * HAND_LENGTH_M
    for f in range(5):
        for k in range(3):
            a, b = 1 + 4 * f + k, 2 + 4 * f + k
            length = (kp[:, b] - kp[:, a]).norm(dim=-1)
            assert torch.allclose(length, seg[f, k] * scale, atol=1e-6), (f, k)
    # The palm is rigid: wrist -> finger base distances do not depend on the pose.
    base = (kp[:, [1, 5, 9, 13, 17]] - kp[:, :1]).norm(dim=-1) / scale[:, None]
    assert torch.allclose(base, base[:1].expand_as(base), atol=1e-6)


def test_flat_hand_points_fingers_distally_and_flexion_curls_toward_palm() -> None:
    m = HandModel()
    flat = m.keypoints(torch.zeros(1, 20))[0]
    # Fingers extend distally (+z) beyond their MCPs; the thumb is on the radial (+y) side.
    for f in range(1, 5):
        assert flat[4 + 4 * f, 2] > flat[1 + 4 * f, 2]
    assert flat[4, 1] > 0.03 and flat[20, 1] < -0.02
    theta = torch.zeros(1, 20)
    theta[0, 4] = math.radians(60)  # index MCP flexion
    bent = m.keypoints(theta)[0]
    assert bent[8, 0] > flat[8, 0] + 0.02  # index tip moved palmar (+x)
    assert torch.allclose(bent[9:], flat[9:])  # other fingers untouched
    theta = torch.zeros(1, 20)
    theta[0, 5] = math.radians(20)  # index MCP abduction: toward the thumb
    abd = m.keypoints(theta)[0]
    assert abd[8, 1] > flat[8, 1] + 0.01


def test_left_hand_is_mirror_of_right() -> None:
    gen = torch.Generator().manual_seed(2)
    theta = _random_theta(4, gen)
    m = HandModel()
    right = m.keypoints(theta, side="right")
    left = m.keypoints(theta, side="left")
    assert torch.allclose(left, right * torch.tensor([1.0, -1.0, 1.0]), atol=1e-7)
    assert (left[:, 1, 1] < 0).all() and (right[:, 1, 1] > 0).all()  # thumb CMC: radial side, mirrored


def test_wrist_pose_is_applied_rigidly_and_axis_angle_matches_matrix() -> None:
    gen = torch.Generator().manual_seed(3)
    theta = _random_theta(5, gen)
    aa = torch.randn(5, 3, generator=gen)
    pos = torch.randn(5, 3, generator=gen) * 0.1
    m = HandModel()
    local = m.keypoints(theta)
    rmat = axis_angle_to_matrix(aa)
    world = m.keypoints(theta, pos, rmat)
    assert torch.allclose(world, local @ rmat.transpose(1, 2) + pos[:, None], atol=1e-6)
    assert torch.allclose(m.keypoints(theta, pos, aa), world, atol=1e-6)
    # Rotation helpers round-trip.
    assert torch.allclose(rot6d_to_matrix(matrix_to_rot6d(rmat)), rmat, atol=1e-5)
    small = aa / aa.norm(dim=-1, keepdim=True) * torch.rand(5, 1, generator=gen) * 3.0
    assert torch.allclose(matrix_to_axis_angle(axis_angle_to_matrix(small)), small, atol=1e-4)


def test_differentiable_everywhere_including_identity_rotation() -> None:
    theta = torch.zeros(2, 20, requires_grad=True)
    aa = torch.zeros(2, 3, requires_grad=True)
    scale = torch.ones(2, requires_grad=True)
    kp = HandModel().keypoints(theta, torch.zeros(2, 3), aa, scale)
    kp[:, [4, 8, 12, 16, 20]].sum().backward()
    for g in (theta.grad, aa.grad, scale.grad):
        assert g is not None and torch.isfinite(g).all() and g.abs().sum() > 0


def test_clamp_and_bad_input() -> None:
    m = HandModel()
    th = m.clamp(torch.full((1, 20), 10.0))
    assert torch.allclose(th[0], JOINT_UPPER)
    with pytest.raises(HandModelError):
        m.keypoints(torch.zeros(2, 19))
    with pytest.raises(HandModelError):
        m.keypoints(torch.zeros(2, 20), side="both")
    with pytest.raises(HandModelError):
        m.keypoints(torch.zeros(2, 20), wrist_rot=torch.eye(3))


def test_shape_dict_round_trip_and_bones_cover_all_keypoints() -> None:
    shape = HandShape()
    shape2 = HandShape.from_dict(shape.as_dict())
    theta = torch.full((1, 20), 0.3)
    m = HandModel()
    assert torch.allclose(m.keypoints(theta, shape=shape), m.keypoints(theta, shape=shape2))
    assert sorted({b for pair in BONES for b in pair}) == list(range(21))


def test_rot6d_gives_proper_rotations_for_nearly_parallel_and_parallel_columns() -> None:
    gen = torch.Generator().manual_seed(3)
    a1 = torch.randn(200, 3, generator=gen)
    near = a1 * torch.rand(200, 1, generator=gen) * 5 + 1e-5 * torch.randn(200, 3, generator=gen)
    d6 = torch.cat([torch.cat([a1, near], -1), torch.cat([a1, 2 * a1], -1), torch.cat([a1, torch.zeros_like(a1)], -1)])
    r = rot6d_to_matrix(d6.float())
    assert r.dtype == torch.float32
    eye = torch.eye(3).expand(len(d6), 3, 3)
    assert (r @ r.transpose(1, 2) - eye).abs().max() < 1e-5
    assert torch.allclose(torch.linalg.det(r), torch.ones(len(d6)), atol=1e-5)
    assert torch.allclose(r[:, :, 0], torch.nn.functional.normalize(d6[:, :3], dim=-1), atol=1e-6)
