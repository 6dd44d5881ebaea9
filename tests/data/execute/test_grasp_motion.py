"""GraspMotionPlanner: the generator's and the task trials' one way from a solved keyframe to a plan."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.dataset.schema import Phase
from synmandex_data.execute.collision import RobotSphereModel
from synmandex_data.execute.grasp_motion import GraspMotionPlanner
from synmandex_data.execute.ik import HandTarget, IKConfig, solve_ik_batch
from synmandex_data.execute.keyframes import HandKeyframe, Keyframe
from synmandex_data.execute.phases import PhaseConfig, hand_slices
from synmandex_data.execute.planner import PlannerConfig, hand_object_clearance
from synmandex_data.records import FailureReason
from synmandex_envs.robots.bimanual import arm_home_pose, hand_spec

PALM_DOWN_RIGHT = np.array([[0, 0, -1], [1, 0, 0], [0, -1, 0]], float)


@pytest.fixture(scope="module")
def solved():
    """A right palm-down grasp 12 cm above the table in front of the robot, solved by the real IK."""
    pose = np.eye(4)
    pose[:3, :3] = PALM_DOWN_RIGHT
    pose[:3, 3] = np.array([0.0, -0.05, 0.12]) + PALM_DOWN_RIGHT @ np.array([0.0, 0.0, 0.06])
    joints = hand_spec("right").open_pose_vector()
    ik = IKConfig.from_dict({"num_seeds": 48})
    sol = solve_ik_batch([[HandTarget("right", pose, joints)]], cfg=ik, home_q=arm_home_pose(), seed=[0])[0]
    assert sol.failure is None
    kf = Keyframe("none", np.eye(4), 0.0, {"right": HandKeyframe("right", "xhand_right", pose, joints)}, None)
    return kf, np.asarray(sol.q, dtype=np.float64), ik


def _planner(ik, **phases) -> GraspMotionPlanner:
    model = RobotSphereModel(device="cpu")
    limits = torch.stack([model.kin.lower, model.kin.upper], 1).numpy().astype(np.float64)
    open_hands = {s: hand_spec(s).open_pose_vector() for s in ("left", "right")}
    return GraspMotionPlanner(model, arm_home_pose(), open_hands, limits, ik,
                              PlannerConfig.from_dict({"time_limit_s": 2.0, "seed": 1}),
                              PhaseConfig.from_dict(phases), 0.05)


def test_plan_starts_home_ends_lifted_and_keeps_the_hand_off_the_object(solved):
    kf, q, ik = solved
    palm = kf.hands["right"].palm_centre()
    pts = palm + np.random.default_rng(0).normal(0.0, 0.01, (64, 3)) - np.array([0, 0, 0.04])  # under the palm
    planner = _planner(ik, approach_hand_clearance=0.01, pregrasp_offset_max=0.12)
    plan, failure, stage = planner.plan(kf, q, pts)
    assert failure is None and stage == "plan"
    np.testing.assert_allclose(plan.actions[0], arm_home_pose(), atol=0.2)  # the first target leaves home
    approach = plan.actions[plan.phase == Phase.APPROACH]
    assert len(approach) > 0
    assert hand_object_clearance(planner.collision, approach, pts, ["right"]).min() >= 0.01 - 1e-6
    left = slice(0, 18)
    np.testing.assert_allclose(plan.actions[:, left], np.repeat(arm_home_pose()[None, left], len(plan), 0), atol=1e-9)
    assert plan.waypoints["pregrasp_offset"][0] in planner.phase_cfg.pregrasp_offsets()


def test_unplannable_approach_is_an_arm_collision(solved):
    kf, q, ik = solved
    # a wall of object points around the right arm's home configuration: no collision-free start
    model = RobotSphereModel(device="cpu")
    centres = model.spheres(torch.as_tensor(arm_home_pose()[None], dtype=model.dtype))[0].numpy()
    right_arm = (model.sphere_side == 1).numpy() & model.sphere_is_arm.numpy()
    pts = centres[right_arm][2:6].astype(np.float64)
    plan, failure, stage = _planner(ik).plan(kf, q, pts)
    assert plan is None and failure == FailureReason.arm_collision and stage == "approach_plan"


def test_lift_beyond_reach_is_ik_unreachable(solved):
    kf, q, ik = solved
    plan, failure, stage = _planner(ik, lift_height=3.0).plan(kf, q, np.zeros((0, 3)) + 5.0)
    assert plan is None and failure == FailureReason.ik_unreachable and stage == "pregrasp_or_lift_ik"


def test_inward_move_that_sweeps_the_hand_through_the_object_is_not_executed(solved):
    """Points 2.5 cm back from the palm along the approach lie on every inward move (6-12 cm back-offs): with
    ``inward_hand_clearance`` the keyframe is rejected before the approach is planned; without it (the
    generator's default) the same keyframe is planned as before."""
    kf, q, ik = solved
    hand = kf.hands["right"]
    pts = hand.palm_centre() - 0.025 * hand.approach_direction() + np.random.default_rng(1).normal(0, 0.003, (32, 3))
    plan, failure, stage = _planner(ik, pregrasp_offset_max=0.12, inward_hand_clearance=0.0).plan(kf, q, pts)
    assert plan is None and failure == FailureReason.arm_collision and stage == "inward_plan"
    plan, failure, stage = _planner(ik, pregrasp_offset_max=0.12).plan(kf, q, pts)
    assert failure is None and np.isinf(plan.waypoints["inward_hand_clearance"][0])


def test_the_opening_whose_inward_move_keeps_the_hand_farthest_from_the_object_is_used(solved):
    """Object points where a well-closed hand's fingers sweep on the inward move: of the pre-grasp openings tried
    (0.5 first), the plan uses the one whose commanded inward move has the largest least hand clearance (here the
    fully open hand), recomputed here from the plan's rows and from each opening's own inward move."""
    from synmandex_data.execute.phases import inward_rows

    kf, q, ik = solved
    planner = _planner(ik, pregrasp_open_fraction=0.5, pregrasp_open_fractions=[0.0, 1.0])
    h = hand_slices("right")[1]
    open_ = planner.open_hands["right"]
    closed = open_ + 0.6 * (planner.limits[h, 1] - open_)  # a grasp with the fingers well closed
    hand = HandKeyframe("right", "xhand_right", kf.hands["right"].world_from_root, closed)
    kf = Keyframe("none", np.eye(4), 0.0, {"right": hand}, None)
    q = q.copy()
    q[h] = closed
    side = hand.world_from_root[:3, 1]  # 4 cm beside the palm, 4 cm in front of it: where the closing fingers sweep
    pts = (hand.palm_centre() + 0.04 * hand.approach_direction() + 0.04 * side
           + np.random.default_rng(2).normal(0, 0.005, (32, 3)))
    plan, failure, _ = planner.plan(kf, q, pts)
    assert failure is None
    rows = plan.actions[plan.boundaries["pregrasp"]:plan.boundaries["close"]].astype(np.float64)
    used = hand_object_clearance(planner.collision, rows, pts, ["right"]).min()
    np.testing.assert_allclose(used, plan.waypoints["inward_hand_clearance"][0], atol=1e-5)
    others = []
    for f in (0.0, 0.5, 1.0):
        pre = q.copy()
        pre[hand_slices("right")[1]] = (1 - f) * np.asarray(hand.joints) + f * planner.open_hands["right"]
        from synmandex_data.execute.cartesian import straight_move

        back = straight_move(pre, {"right": hand.backed_off(0.06)})
        others.append(hand_object_clearance(planner.collision, inward_rows(back.q, q, ["right"], 16), pts, ["right"]).min())
    assert len({round(c, 4) for c in others}) > 1  # the premise: the openings differ here
    assert used >= max(others) - 1e-5 and plan.waypoints["pregrasp_open_fraction"][0] == 1.0 == (0.0, 0.5, 1.0)[int(np.argmax(others))]


def test_open_fractions_start_with_the_configured_one_and_are_checked():
    assert PhaseConfig().open_fractions() == [1.0]
    assert PhaseConfig(pregrasp_open_fraction=0.5, pregrasp_open_fractions=[1.0, 0.5, 0.25]).open_fractions() == [0.5, 1.0, 0.25]
    from synmandex_data.execute.phases import PhaseError

    with pytest.raises(PhaseError, match="open_fraction"):
        PhaseConfig.from_dict({"pregrasp_open_fractions": [1.5]})
    with pytest.raises(PhaseError, match="inward_hand_clearance"):
        PhaseConfig.from_dict({"inward_hand_clearance": float("nan")})
