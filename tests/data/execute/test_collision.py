"""The bimanual sphere collision model: table, arms crossing, object, self pairs, penalty, planner check."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.execute.collision import CollisionMargins, RobotSphereModel
from synmandex_envs.robots.bimanual import BIMANUAL_JOINT_NAMES, arm_home_pose

LEFT_PAN = BIMANUAL_JOINT_NAMES.index("left_shoulder_pan_joint")
RIGHT_PAN = BIMANUAL_JOINT_NAMES.index("right_shoulder_pan_joint")
RIGHT_LIFT = BIMANUAL_JOINT_NAMES.index("right_shoulder_lift_joint")


@pytest.fixture(scope="module")
def model():
    return RobotSphereModel(dtype=torch.float64)


def _q(*rows):
    return torch.as_tensor(np.stack(rows))


def test_home_is_collision_free_with_clearance(model):
    c = model.spheres(_q(arm_home_pose()))
    clear = model.min_clearances(c)
    assert clear["arm_table"] > 0.05 and clear["hand_table"] > 0.1 and clear["left_right"] > 0.1
    assert clear["self"] > 0.0 and clear["arm_object"] == float("inf")
    assert model.is_collision_free(arm_home_pose()[None]).tolist() == [True]
    assert float(model.penalty(c)) == 0.0


def test_sphere_below_the_table_is_detected(model):
    q = arm_home_pose()
    c = model.spheres(_q(q)).clone()
    hand = int(model.hand_table_idx[0])
    c[0, hand, 2] = model.radii[hand] - 0.02  # 2 cm into the table
    clear = model.min_clearances(c)
    assert clear["hand_table"] == pytest.approx(-0.02, abs=1e-9)
    assert model.violations(c)["hand_table"].item()
    # the real thing: shoulder lift pushed down until the right arm's wrist goes under the table
    low = q.copy()
    low[RIGHT_LIFT] = -0.59  # upper limit: upper arm nearly horizontal, forearm hangs down
    clear_low = model.min_clearances(model.spheres(_q(low)))
    assert min(clear_low["arm_table"], clear_low["hand_table"]) < 0
    assert model.is_collision_free(np.stack([q, low])).tolist() == [True, False]


def test_arms_crossing_is_detected(model):
    q = arm_home_pose()
    crossed = q.copy()
    crossed[LEFT_PAN] -= 0.6  # both shoulders swing their arms towards the midline and past it
    crossed[RIGHT_PAN] += 0.6
    c = model.spheres(_q(q, crossed))
    clear = model.min_clearances(c)["left_right"]
    assert clear[0] > 0.1 and clear[1] < 0
    assert model.is_collision_free(np.stack([q, crossed])).tolist() == [True, False]


def test_object_points_against_arm_spheres(model):
    q = arm_home_pose()
    c = model.spheres(_q(q))
    arm_sphere = int(model.object_idx[-1])  # a right-arm wrist sphere
    touching = c[0, arm_sphere] + torch.tensor([model.radii[arm_sphere] - 0.01, 0.0, 0.0], dtype=torch.float64)
    far = torch.tensor([[0.3, 0.0, 0.05]], dtype=torch.float64)
    assert model.min_clearances(c, far)["arm_object"] > 0.1
    inside = torch.cat([far, touching[None]])
    assert model.min_clearances(c, inside)["arm_object"] == pytest.approx(-0.01, abs=1e-9)
    assert model.is_collision_free(q[None], inside.numpy()).tolist() == [False]
    # one cloud per configuration
    per_config = torch.stack([far, far])
    assert model.min_clearances(c.expand(2, -1, -1), per_config)["arm_object"].shape == (2,)


def test_object_check_ignores_hand_spheres_unless_asked():
    m = RobotSphereModel(dtype=torch.float64)
    m_palm = RobotSphereModel(dtype=torch.float64, object_hand_root=True)
    c = m.spheres(_q(arm_home_pose()))
    palm = int(m_palm.palm_idx[0])
    point = c[0, palm][None]  # a point at a palm sphere centre
    assert m.min_clearances(c, point)["hand_object"] == float("inf")
    assert m_palm.min_clearances(c, point)["hand_object"] < 0


def test_self_pairs_skip_neighbours_and_hand_internals(model):
    names = model.kin.link_names
    link = model.kin.sphere_link_ids
    pairs = {(names[link[a]], names[link[b]]) for a, b in model.self_pairs.tolist()}
    assert ("right_forearm_link", "right_hand_link") in pairs
    assert ("right_wrist_1_link", "right_wrist_2_link") not in pairs  # adjacent
    assert ("right_wrist_1_link", "right_wrist_3_link") not in pairs  # nest by design
    assert not any("hand" in a and "hand" in b for a, b in pairs)
    assert all(a.split("_")[0] == b.split("_")[0] for a, b in pairs)


def test_penalty_gradient_pushes_out_of_the_table(model):
    c = model.spheres(_q(arm_home_pose())).clone()
    hand = int(model.hand_table_idx[0])
    c[0, hand, 2] = 0.0
    c.requires_grad_(True)
    pen = model.penalty(c, margins=CollisionMargins(), buffer=0.005)
    pen.sum().backward()
    assert pen.item() > 0 and c.grad[0, hand, 2] < 0  # descent raises the sphere


def test_restricted_model_agrees_near_its_start(model):
    q = arm_home_pose()
    crossed = q.copy()
    crossed[LEFT_PAN] -= 0.6
    crossed[RIGHT_PAN] += 0.6
    c = model.spheres(_q(q, crossed))
    small = model.restricted(c, within=0.05)
    assert len(small.left_right_pairs) < 0.1 * len(model.left_idx) * len(model.right_idx)
    full, part = model.min_clearances(c), small.min_clearances(c)
    assert float(part["left_right"][1]) == pytest.approx(float(full["left_right"][1]))
    assert torch.allclose(model.penalty(c, buffer=0.01), small.penalty(c, buffer=0.01))


def test_margins_from_dict_rejects_unknown_keys():
    assert CollisionMargins.from_dict({"arm_table": 0.02}).arm_table == 0.02
    with pytest.raises(ValueError, match="armtable"):
        CollisionMargins.from_dict({"armtable": 0.02})


def test_bad_q_shape_is_named(model):
    with pytest.raises(ValueError, match="36"):
        model.is_collision_free(np.zeros((2, 30)))
