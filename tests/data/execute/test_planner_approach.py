"""Approach validity: the moving hands' spheres kept off the object points (the arm-only object check
of the collision model lets an open hand sweep through the object)."""
import numpy as np
import pytest
import torch

from synmandex_data.execute.collision import CollisionMargins, RobotSphereModel
from synmandex_data.execute.phases import hand_slices
from synmandex_data.execute.planner import PlannerError, approach_checker, hand_object_clearance
from synmandex_envs.robots.bimanual import arm_home_pose


@pytest.fixture(scope="module")
def model():
    return RobotSphereModel(device="cpu")


def _hand_sphere(model, q, side):
    centres = model.spheres(torch.as_tensor(q[None], dtype=model.dtype))[0]
    sel = torch.nonzero(~model.sphere_is_arm & (model.sphere_side == (0 if side == "left" else 1))).flatten()
    i = int(sel[0])
    return centres[i].numpy().astype(np.float64), float(model.radii[i])


def test_clearance_of_a_point_on_a_hand_sphere_and_far_away(model):
    q = arm_home_pose()
    c, r = _hand_sphere(model, q, "right")
    on = np.array([c + np.array([r, 0.0, 0.0])])  # on the sphere's surface
    assert abs(hand_object_clearance(model, q[None], on, ["right"])[0]) < 1e-4
    inside = np.array([c])
    assert hand_object_clearance(model, q[None], inside, ["right"])[0] == pytest.approx(-r, abs=1e-4)
    # the left hand is far from a point at the right hand
    assert hand_object_clearance(model, q[None], inside, ["left"])[0] > 0.2
    assert np.isinf(hand_object_clearance(model, q[None], np.zeros((0, 3)), ["right"])[0])
    with pytest.raises(PlannerError, match="36"):
        hand_object_clearance(model, q[None, :30], inside, ["right"])


def test_checker_rejects_a_hand_in_the_object_only_with_a_hand_clearance(model):
    q = arm_home_pose()
    c, r = _hand_sphere(model, q, "right")
    pts = c + np.random.default_rng(0).normal(0.0, 0.002, (20, 3))  # a small "object" inside a hand sphere
    arm_idx = np.arange(36)[hand_slices("right")[0]]
    arms = q[arm_idx][None]
    arm_only = approach_checker(model, q, arm_idx, pts, CollisionMargins(), ["right"], None)
    with_hand = approach_checker(model, q, arm_idx, pts, CollisionMargins(), ["right"], 0.01)
    assert arm_only(arms).tolist() == [bool(model.is_collision_free(q[None], pts, CollisionMargins())[0])]
    assert with_hand(arms).tolist() == [False]
    far = pts + np.array([0.0, 0.0, 1.5])  # lifted far above the robot
    assert approach_checker(model, q, arm_idx, far, CollisionMargins(), ["right"], 0.01)(arms).tolist() == \
        [bool(model.is_collision_free(q[None], far, CollisionMargins())[0])]
