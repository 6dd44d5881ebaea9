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


# ------------------------------------------------------------------ hand clearances on the collision primitives
def _palm_box(model, q: np.ndarray, side: str = "right") -> tuple[np.ndarray, np.ndarray]:
    """(world-from-box (4, 4), full edge lengths (3,)) of the palm's collision box at configuration ``q`` (36,)."""
    from synmandex_envs.robots.geometry import primitive_pose

    name = f"{side}_hand_link"
    (prim,) = model.kin.spec.link(name).collision
    assert prim.kind == "box"
    pose = model.kin.link_poses(torch.as_tensor(q[None], dtype=model.dtype))[0, model.kin.link_index(name)]
    return pose.numpy().astype(np.float64) @ primitive_pose(prim), np.asarray(prim.size, dtype=np.float64)


def _corners(box: np.ndarray, size: np.ndarray, out: float) -> np.ndarray:
    """(8, 3) world points ``out`` m beyond the box corners along their diagonals."""
    signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], dtype=np.float64)
    local = signs * size / 2 + out * signs / np.sqrt(3)
    return local @ box[:3, :3].T + box[:3, 3]


def test_hand_shapes_measure_the_palm_box_exactly_where_the_spheres_under_cover_it():
    """Points 5 mm beyond the palm box's corners are 5 mm from the hand's shapes, while the sphere model puts them
    more than 1.5 cm away (the corners stand ~18 mm outside its spheres); a point on a face is 3 mm off both ways
    round; the box centre is half the thickness inside."""
    from synmandex_data.execute.grasp_motion import HandShapes

    model = RobotSphereModel(device="cpu")
    shapes, q = HandShapes(model), arm_home_pose()
    box, size = _palm_box(model, q)
    corners = _corners(box, size, 0.005)
    exact = np.array([shapes.clearance(q[None], p[None], ["right"])[0] for p in corners])
    spheres = np.array([hand_object_clearance(model, q[None], p[None], ["right"])[0] for p in corners])
    far = spheres > 0.01  # corners away from the fingers, whose capsules may be nearer
    assert far.sum() >= 4
    np.testing.assert_allclose(exact[far], 0.005, atol=1e-5)
    assert spheres[far].min() > 0.015
    face = box[:3, :3] @ np.array([0.0, size[1] / 2 + 0.003, 0.0]) + box[:3, 3]
    np.testing.assert_allclose(shapes.clearance(q[None], face[None], ["right"]), 0.003, atol=1e-5)
    np.testing.assert_allclose(shapes.clearance(q[None], box[:3, 3][None], ["right"]), -size.min() / 2, atol=1e-5)
    assert np.isinf(shapes.clearance(q[None], np.zeros((0, 3)), ["right"])).all()


def test_hand_shapes_contain_the_sphere_model():
    """The spheres lie inside the primitives they were fitted to, so the primitives' clearance is never larger than
    the spheres' (random configurations and points, both hands, several chunks)."""
    from synmandex_data.execute.grasp_motion import HandShapes

    model = RobotSphereModel(device="cpu")
    rng = np.random.default_rng(0)
    q = rng.uniform(model.kin.lower.numpy(), model.kin.upper.numpy(), (300, 36))
    pts = rng.normal(0.0, 0.3, (200, 3))
    exact = HandShapes(model).clearance(q, pts, ["left", "right"])
    spheres = hand_object_clearance(model, q, pts, ["left", "right"])
    assert exact.shape == (300,) and (exact <= spheres + 1e-5).all()
    assert (spheres - exact).max() > 0.01


def test_shape_checked_approach_rejects_a_pre_grasp_whose_palm_box_corner_is_at_the_object(solved):
    """Object points 5 mm beyond a palm box corner at the pre-grasp pose: the sphere model sees them >= 1 cm away and
    plans the approach (generator default); with ``hand_shape_checks: [approach]`` the 1 cm approach clearance is
    measured on the box, so the pre-grasp is invalid; on harmless points the shape-checked approach keeps every
    primitive >= 1 cm off them."""
    from synmandex_data.execute.grasp_motion import HandShapes

    kf, q, ik = solved
    base = _planner(ik, approach_hand_clearance=0.01)
    q_back = base.inward_start(kf, q, 0.06, np.zeros((0, 3)))[0]
    corners = _corners(*_palm_box(base.collision, q_back), 0.005)
    shapes = HandShapes(base.collision)
    clear = [(hand_object_clearance(base.collision, q_back[None], p[None], ["right"])[0],
              shapes.clearance(q_back[None], p[None], ["right"])[0]) for p in corners]
    pick = int(np.argmax([c[0] for c in clear]))
    pts = corners[pick][None] + np.random.default_rng(3).normal(0.0, 0.0005, (8, 3))
    assert hand_object_clearance(base.collision, q_back[None], pts, ["right"])[0] >= 0.01  # the premise
    plan, failure, _ = base.plan(kf, q, pts)
    assert failure is None
    checked = _planner(ik, approach_hand_clearance=0.01, hand_shape_checks=["approach"])
    plan, failure, stage = checked.plan(kf, q, pts)
    assert plan is None and failure == FailureReason.arm_collision and stage == "approach_plan"
    palm = kf.hands["right"].palm_centre()
    pts = palm + np.random.default_rng(0).normal(0.0, 0.01, (64, 3)) - np.array([0, 0, 0.04])
    plan, failure, _ = _planner(ik, approach_hand_clearance=0.01, hand_shape_checks=["approach"],
                                pregrasp_offset_max=0.12).plan(kf, q, pts)
    assert failure is None
    approach = plan.actions[plan.phase == Phase.APPROACH].astype(np.float64)
    assert shapes.clearance(approach, pts, ["right"]).min() >= 0.01 - 1e-5


def test_shape_checked_inward_move_reports_and_checks_the_primitives_clearance(solved):
    """Object points 5 mm beyond a palm box corner at the grasp (the end of the inward move): with
    ``hand_shape_checks: [inward]`` the plan's inward clearance is the primitives' along its own pregrasp rows,
    about 5 mm, more than 1 cm below the spheres', and the inward check rejects on it where the spheres would pass."""
    from synmandex_data.execute.grasp_motion import HandShapes

    kf, q, ik = solved
    model = RobotSphereModel(device="cpu")
    corners = _corners(*_palm_box(model, q), 0.005)
    pick = int(np.argmax([hand_object_clearance(model, q[None], p[None], ["right"])[0] for p in corners]))
    pts = corners[pick][None] + np.random.default_rng(4).normal(0.0, 0.0005, (8, 3))
    planner = _planner(ik, inward_hand_clearance=-0.05, hand_shape_checks=["inward"])
    plan, failure, _ = planner.plan(kf, q, pts)
    assert failure is None
    rows = plan.actions[plan.boundaries["pregrasp"]:plan.boundaries["close"]].astype(np.float64)
    used = plan.waypoints["inward_hand_clearance"][0]
    np.testing.assert_allclose(used, HandShapes(planner.collision).clearance(rows, pts, ["right"]).min(), atol=1e-5)
    spheres = hand_object_clearance(planner.collision, rows, pts, ["right"]).min()
    assert used < 0.007 and spheres > used + 0.01
    limit = float(used) + 0.002
    plan, failure, stage = _planner(ik, inward_hand_clearance=limit, hand_shape_checks=["inward"]).plan(kf, q, pts)
    assert plan is None and stage == "inward_plan"
    plan, failure, stage = _planner(ik, inward_hand_clearance=limit).plan(kf, q, pts)
    assert failure is None and plan.waypoints["inward_hand_clearance"][0] > limit


def test_hand_shape_checks_are_validated():
    from synmandex_data.execute.phases import PhaseError

    assert PhaseConfig.from_dict({"hand_shape_checks": ["approach", "inward"]}).hand_shape_checks == ["approach", "inward"]
    with pytest.raises(PhaseError, match="hand_shape_checks"):
        PhaseConfig.from_dict({"hand_shape_checks": ["lift"]})


# ------------------------------------------------------------------ the two hands apart on a two-hand approach
PALM_DOWN_LEFT = np.array([[0, 0, -1], [-1, 0, 0], [0, 1, 0]], float)


@pytest.fixture(scope="module")
def solved_two_hand():
    """Both hands palm-down 12 cm above the table, palm centres 28 cm apart, solved together by the real IK."""
    targets, hands = [], {}
    for side, rot, y in (("left", PALM_DOWN_LEFT, 0.14), ("right", PALM_DOWN_RIGHT, -0.14)):
        pose = np.eye(4)
        pose[:3, :3] = rot
        pose[:3, 3] = np.array([0.0, y, 0.12]) + rot @ np.array([0.0, 0.0, 0.06])
        joints = hand_spec(side).open_pose_vector()
        targets.append(HandTarget(side, pose, joints))
        hands[side] = HandKeyframe(side, f"xhand_{side}", pose, joints)
    ik = IKConfig.from_dict({"num_seeds": 48})
    sol = solve_ik_batch([targets], cfg=ik, home_q=arm_home_pose(), seed=[0])[0]
    assert sol.failure is None
    return Keyframe("none", np.eye(4), 0.0, hands, None), np.asarray(sol.q, dtype=np.float64), ik


def test_hand_hand_clearance_is_the_least_gap_between_the_two_hands_spheres():
    from synmandex_data.execute.grasp_motion import hand_hand_clearance

    model = RobotSphereModel(device="cpu")
    q = np.random.default_rng(5).uniform(model.kin.lower.numpy(), model.kin.upper.numpy(), (20, 36))
    c = model.spheres(torch.as_tensor(q, dtype=model.dtype)).numpy().astype(np.float64)
    r = model.radii.numpy().astype(np.float64)
    hand, side = ~model.sphere_is_arm.numpy(), model.sphere_side.numpy()
    left, right = np.nonzero(hand & (side == 0))[0], np.nonzero(hand & (side == 1))[0]
    brute = [min(np.linalg.norm(ci[a] - ci[b]) - r[a] - r[b] for a in left for b in right) for ci in c]
    np.testing.assert_allclose(hand_hand_clearance(model, q), brute, atol=1e-5)


def test_two_hand_approach_keeps_the_hands_apart_when_asked(solved_two_hand):
    """With ``approach_hand_hand_clearance`` every executed approach row keeps the hands' spheres that far apart; a
    limit no approach can meet (the hands start 16 cm apart at home) leaves the keyframe unplannable, while
    the generator's default (no check) plans it."""
    from synmandex_data.execute.grasp_motion import hand_hand_clearance

    kf, q, ik = solved_two_hand
    pts = np.zeros((0, 3)) + 5.0
    plan, failure, _ = _planner(ik, approach_hand_hand_clearance=0.01).plan(kf, q, pts)
    assert failure is None
    approach = plan.actions[plan.phase == Phase.APPROACH].astype(np.float64)
    assert hand_hand_clearance(RobotSphereModel(device="cpu"), approach).min() >= 0.01 - 1e-6
    plan, failure, stage = _planner(ik, approach_hand_hand_clearance=0.5).plan(kf, q, pts)
    assert plan is None and failure == FailureReason.arm_collision and stage == "approach_plan"
    plan, failure, _ = _planner(ik).plan(kf, q, pts)
    assert failure is None
