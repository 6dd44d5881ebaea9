"""Closed-form UR5e IK against the spec's own FK (the bimanual tree and the single-arm spec)."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.execute import ur5e_analytic as ua
from synmandex_envs.robots.bimanual import ARM_BASE_RPY, ARM_BASE_XYZ, HAND_MOUNT, SIDES, arm_home_pose, arm_spec, bimanual_spec
from synmandex_envs.robots.kinematics import HandKinematics
from synmandex_envs.robots.transforms import pose_np

ARM = {"left": slice(0, 6), "right": slice(18, 24)}


@pytest.fixture(scope="module")
def bimanual_kin():
    return HandKinematics(bimanual_spec(), dtype=torch.float64, surface_points_per_link=0)


def _spec_tool_poses(kin, side, q_arm):
    """World hand-root poses (N, 4, 4) of the bimanual spec FK with arm joints q_arm (N, 6)."""
    q = np.repeat(arm_home_pose()[None], len(q_arm), 0)
    q[:, ARM[side]] = q_arm
    poses = kin.link_poses(torch.as_tensor(q))
    return poses[:, kin.link_index(f"{side}_hand_link")].numpy()


@pytest.mark.parametrize("side", SIDES)
def test_geometry_read_from_spec_is_the_ur5e(side):
    g = ua.UR5eGeometry.from_spec(side)
    assert np.allclose([g.d1, g.a2, g.a3, g.d4, g.d5, g.d6], [0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996])


@pytest.mark.parametrize("side", SIDES)
def test_forward_matches_spec_fk(side, bimanual_kin):
    g = ua.UR5eGeometry.from_spec(side)
    q = np.random.default_rng(0).uniform(g.lower, g.upper, (64, 6))
    spec_pose = _spec_tool_poses(bimanual_kin, side, q)
    assert np.abs(ua.forward(g, q) - spec_pose).max() < 1e-8
    _, _, tool = ua.TorchUR5e(g).frames(torch.as_tensor(q))
    assert np.abs(tool.numpy() - spec_pose).max() < 1e-8
    # and the single-arm spec with the base / mount transforms composed by hand
    kin = HandKinematics(arm_spec(side), dtype=torch.float64, surface_points_per_link=0)
    base = torch.as_tensor(pose_np(ARM_BASE_XYZ[side], ARM_BASE_RPY[side])).expand(len(q), 4, 4)
    w3 = kin.link_poses(torch.as_tensor(q), base)[:, kin.link_index("wrist_3_link")]
    assert np.abs((w3 @ torch.as_tensor(pose_np(*HAND_MOUNT[side]))).numpy() - spec_pose).max() < 1e-8


@pytest.mark.parametrize("side", SIDES)
def test_solutions_reproduce_pose_and_contain_the_original(side, bimanual_kin):
    g = ua.UR5eGeometry.from_spec(side)
    q_true = np.random.default_rng(1).uniform(g.lower, g.upper, (100, 6))
    target = _spec_tool_poses(bimanual_kin, side, q_true)
    q, valid = ua.solve(g, target)
    assert valid.any(1).all(), "every FK pose of an in-limit configuration has an in-limit solution"
    for i in range(len(target)):
        sols = q[i][valid[i]]
        assert np.all((sols >= g.lower - 1e-9) & (sols <= g.upper + 1e-9))
        reached = _spec_tool_poses(bimanual_kin, side, sols)
        assert np.abs(reached - target[i]).max() < 1e-6
        assert np.abs(sols - q_true[i]).max(1).min() < 1e-6
    # without limits: all 8 branches exist for most poses and each reproduces the pose
    q_all, valid_all = ua.solve(g, target, within_limits=False)
    assert valid_all.sum() > 0.5 * valid_all.size
    flat = q_all[valid_all]
    reached = ua.forward(g, flat)
    assert np.abs(reached - np.repeat(target, 8, 0).reshape(-1, 8, 4, 4)[valid_all]).max() < 1e-6


def test_out_of_reach_has_no_solution():
    g = ua.UR5eGeometry.from_spec("right")
    far = np.eye(4)
    far[:3, 3] = (1.5, -0.3, 0.3)
    _, valid = ua.solve(g, far, within_limits=False)
    assert not valid.any()


def test_wrist_singularity_still_reproduces_pose():
    g = ua.UR5eGeometry.from_spec("right")
    q = np.array([[1.5, -1.2, 1.5, -0.3, 0.0, 0.4]])  # q5 = 0: wrist 1 and 3 axes aligned
    g_free = ua.UR5eGeometry(**{**g.__dict__, "lower": np.full(6, -np.pi), "upper": np.full(6, np.pi)})
    sols, valid = ua.solve(g_free, ua.forward(g_free, q))
    assert valid.any()
    assert np.abs(ua.forward(g_free, sols[0][valid[0]]) - ua.forward(g_free, q)).max() < 1e-6


def test_rejects_a_non_ur_structure(monkeypatch):
    spec = arm_spec("right")
    spec.joint("elbow_joint").origin_xyz = [-0.425, 0.05, 0.0]
    monkeypatch.setattr(ua, "arm_spec", lambda side: spec)
    with pytest.raises(ua.AnalyticIKError, match="elbow_joint"):
        ua.UR5eGeometry.from_spec("right")
