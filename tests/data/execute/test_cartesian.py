"""Straight wrist moves: closed-form FK/Jacobian agree with the spec's tree FK; moves stay on the line."""
import numpy as np
import pytest
import torch

from synmandex_data.execute.cartesian import _arm, _fk_jacobian, _kinematics, straight_move
from synmandex_envs.robots.bimanual import arm_home_pose

ARM = {"left": slice(0, 6), "right": slice(18, 24)}


def _tree_pose(q: np.ndarray, side: str) -> np.ndarray:
    kin = _kinematics("cpu")
    return kin.link_poses(torch.as_tensor(q[None], dtype=torch.float64))[0, kin.link_index(f"{side}_hand_link")].numpy()


@pytest.mark.parametrize("side", ["left", "right"])
def test_closed_form_fk_and_jacobian_match_the_tree_model(side):
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = arm_home_pose().copy()
        q[ARM[side]] += rng.uniform(-0.3, 0.3, 6)
        tool, jac = _fk_jacobian(_arm(side), q[ARM[side]])
        np.testing.assert_allclose(tool, _tree_pose(q, side), atol=1e-9)
        eps = 1e-6
        for i in range(6):  # linear part by central differences of the tree FK
            dq = np.zeros(36)
            dq[ARM[side].start + i] = eps
            num = (_tree_pose(q + dq, side)[:3, 3] - _tree_pose(q - dq, side)[:3, 3]) / (2 * eps)
            np.testing.assert_allclose(jac[:3, i], num, atol=1e-6)


def test_move_reaches_the_goal_along_a_straight_line_with_the_other_arm_still():
    q0 = arm_home_pose().copy()
    start = _tree_pose(q0, "right")
    goal = start.copy()
    goal[:3, 3] += np.array([0.03, 0.0, 0.06])
    move = straight_move(q0, {"right": goal}, steps=8)
    assert move.pos_err["right"] < 1e-3 and move.rot_err["right"] < 1e-2
    pts = np.array([_tree_pose(q, "right")[:3, 3] for q in move.path])
    d = (goal[:3, 3] - start[:3, 3]) / np.linalg.norm(goal[:3, 3] - start[:3, 3])
    off_line = np.linalg.norm((pts - start[:3, 3]) - ((pts - start[:3, 3]) @ d)[:, None] * d, axis=1)
    assert off_line.max() < 2e-3
    np.testing.assert_allclose(move.path[:, :18], np.repeat(q0[None, :18], len(move.path), 0))
    np.testing.assert_allclose(move.path[:, 24:], np.repeat(q0[None, 24:], len(move.path), 0))


def test_move_past_a_joint_limit_reports_its_error():
    q0 = arm_home_pose().copy()
    goal = _tree_pose(q0, "right")
    goal[2, 3] += 0.6  # far above what the restricted shoulder range allows
    move = straight_move(q0, {"right": goal})
    assert move.pos_err["right"] > 0.05
    lower, upper = _kinematics("cpu").lower.numpy(), _kinematics("cpu").upper.numpy()
    assert (move.path >= lower - 1e-9).all() and (move.path <= upper + 1e-9).all()
