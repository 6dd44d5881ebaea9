"""Batched arm-hand IK: oracle agreement, unimanual home, typed rejections, config, determinism."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.execute import ur5e_analytic as ua
from synmandex_data.execute.collision import CollisionMargins, RobotSphereModel
from synmandex_data.execute.ik import HandTarget, IKConfig, IKError, IKSolution, solve_ik, solve_ik_batch
from synmandex_data.records import FailureReason
from synmandex_envs.robots.bimanual import arm_home_pose, bimanual_spec, hand_spec
from synmandex_envs.robots.kinematics import HandKinematics

ARM = {"left": slice(0, 6), "right": slice(18, 24)}
HAND = {"left": slice(6, 18), "right": slice(24, 36)}
# hand-link axes (columns) in the world for a palm facing down with the fingers along +x
PALM_DOWN = {"right": np.array([[0, 0, -1], [1, 0, 0], [0, -1, 0]], float),
             "left": np.array([[0, 0, -1], [-1, 0, 0], [0, 1, 0]], float)}
FAST = dict(num_seeds=48)


def palm_down(side: str, x: float, y: float, z: float) -> np.ndarray:
    """World pose of the hand root link with the palm centre (6 cm from it) at (x, y, z)."""
    pose = np.eye(4)
    pose[:3, :3] = PALM_DOWN[side]
    pose[:3, 3] = np.array([x, y, z]) + PALM_DOWN[side] @ np.array([0.0, 0.0, 0.06])
    return pose


def target(side, pose, joints=None, keypoints=None):
    return HandTarget(side, pose, hand_spec(side).open_pose_vector() if joints is None else joints, keypoints)


@pytest.fixture(scope="module")
def kin():
    return HandKinematics(bimanual_spec(), dtype=torch.float64, surface_points_per_link=0)


def _hand_root(kin, q, side):
    return kin.link_poses(torch.as_tensor(np.atleast_2d(q)))[:, kin.link_index(f"{side}_hand_link")].numpy()


def _rot_err(a, b):
    return float(np.arccos(np.clip((np.trace(a[:3, :3] @ b[:3, :3].T) - 1) / 2, -1, 1)))


def test_oracle_agreement_on_random_reachable_poses(kin):
    """FK of random in-limit configurations clear of collisions by 1 cm beyond the margins; the
    optimizer alone (no analytic seeds) must reach each wrist pose within 1 mm / 0.5 deg, on a
    branch of the closed form."""
    rng = np.random.default_rng(3)
    model = RobotSphereModel(kin=kin)
    home = arm_home_pose()
    lower, upper = (torch.stack([kin.lower, kin.upper]).numpy())
    clear_by_1cm = CollisionMargins(**{k: v + 0.01 for k, v in CollisionMargins().as_dict().items()})
    keyframes, truth = [], []
    while len(keyframes) < 8:
        side = ("left", "right")[len(keyframes) % 2]
        q = home.copy()
        q[ARM[side]] = rng.uniform(lower[ARM[side]], upper[ARM[side]])
        if not model.is_collision_free(q[None], margins=clear_by_1cm)[0]:
            continue
        keyframes.append([target(side, _hand_root(kin, q, side)[0])])
        truth.append((side, q))
    sols = solve_ik_batch(keyframes, cfg=IKConfig(variant="wrist_only", analytic_seeds=False, **FAST), seed=1)
    for sol, (side, q) in zip(sols, truth):
        assert sol.valid, sol.failure
        reached = _hand_root(kin, sol.q, side)[0]
        goal = _hand_root(kin, q, side)[0]
        assert np.linalg.norm(reached[:3, 3] - goal[:3, 3]) < 1e-3
        assert np.rad2deg(_rot_err(reached, goal)) < 0.5
        assert sol.wrist_pos_err[side] < 1e-3 and np.rad2deg(sol.wrist_rot_err[side]) < 0.5
        closed, ok = ua.solve(ua.UR5eGeometry.from_spec(side), goal)  # the oracle: a closed-form branch
        q_closed = home.copy()
        q_closed[ARM[side]] = closed[0][ok[0]][0]
        oracle = _hand_root(kin, q_closed, side)[0]
        assert np.linalg.norm(reached[:3, 3] - oracle[:3, 3]) < 1e-3 and np.rad2deg(_rot_err(reached, oracle)) < 0.5


def test_unimanual_keeps_the_other_side_at_home():
    home = arm_home_pose()
    sol = solve_ik([target("right", palm_down("right", 0.0, -0.15, 0.15))], cfg=IKConfig(**FAST))
    assert sol.valid, sol.failure
    np.testing.assert_allclose(sol.q[0:18], home[0:18], rtol=0, atol=1e-12)
    assert set(sol.wrist_pos_err) == {"right"}
    assert np.abs(sol.q[ARM["right"]] - home[ARM["right"]]).max() > 1e-3


def test_bimanual_palm_down_targets_are_valid_in_both_variants():
    kf = [target("left", palm_down("left", 0.05, 0.15, 0.12)), target("right", palm_down("right", 0.05, -0.15, 0.12))]
    for variant in ("wrist_only", "full"):
        sol = solve_ik(kf, cfg=IKConfig(variant=variant, **FAST))
        assert sol.valid, (variant, sol.failure)
        assert max(sol.wrist_pos_err.values()) < 1e-3 and sol.keypoint_err < 2e-3
        assert min(sol.clearances.values()) >= 0.0


def test_wrist_only_locks_the_hand_and_full_follows_keypoints(kin):
    side, pose = "right", palm_down("right", 0.0, -0.2, 0.2)
    grasp = hand_spec(side).open_pose_vector()
    closed = grasp.copy()
    closed[3:] += 0.5  # finger flexion
    hk = HandKinematics(hand_spec(side), dtype=torch.float64, surface_points_per_link=0)
    kp = hk.keypoints(torch.as_tensor(closed)[None], torch.as_tensor(pose)[None])[0].numpy()
    tg = [HandTarget(side, pose, grasp, kp)]
    wrist = solve_ik(tg, cfg=IKConfig(variant="wrist_only", reject_keypoint=1.0, **FAST))
    full = solve_ik(tg, cfg=IKConfig(variant="full", reject_keypoint=1.0, **FAST))
    np.testing.assert_allclose(wrist.q[HAND[side]], grasp, atol=1e-12)
    assert full.keypoint_err < 0.5 * wrist.keypoint_err
    assert np.abs(full.q[HAND[side]] - grasp).max() > 0.1
    assert full.wrist_pos_err[side] <= IKConfig().max_wrist_pos_drift + 1e-3


def test_unreachable_target_is_ik_unreachable():
    far = palm_down("right", 1.4, -0.3, 0.3)  # 2 m from the right base
    sol = solve_ik([target("right", far)], cfg=IKConfig(**FAST))
    assert sol.failure == FailureReason.ik_unreachable
    assert sol.wrist_pos_err["right"] > 0.5
    assert sol.q.shape == (36,) and np.all(np.isfinite(sol.q))


def test_target_forcing_the_arm_through_the_table_is_arm_collision(kin):
    q = arm_home_pose()
    q[ARM["right"]] = (1.77, -0.60, 1.72, -1.75, 1.85, 0.45)  # elbow down, forearm under the table
    model = RobotSphereModel(kin=kin)
    assert model.min_clearances(model.spheres(torch.as_tensor(q)[None]))["arm_table"] < -0.05
    goal = _hand_root(kin, q, "right")[0]
    closed, ok = ua.solve(ua.UR5eGeometry.from_spec("right"), goal)
    for branch in closed[0][ok[0]]:  # precondition: every in-limit branch collides
        qb = arm_home_pose()
        qb[ARM["right"]] = branch
        assert not model.is_collision_free(qb[None])[0]
    for variant in ("wrist_only", "full"):
        sol = solve_ik([target("right", goal)], cfg=IKConfig(variant=variant, **FAST))
        assert sol.failure == FailureReason.arm_collision, variant


def test_object_in_the_arms_way_is_arm_collision():
    kf = [target("right", palm_down("right", 0.0, -0.2, 0.1))]
    free = solve_ik(kf, cfg=IKConfig(**FAST))
    assert free.valid
    kin = HandKinematics(bimanual_spec(), dtype=torch.float64, surface_points_per_link=0)
    wrist = kin.link_poses(torch.as_tensor(free.q)[None])[0, kin.link_index("right_wrist_2_link"), :3, 3].numpy()
    blob = wrist + np.random.default_rng(0).normal(scale=0.02, size=(200, 3))  # an object around the wrist
    sol = solve_ik(kf, object_points=blob, cfg=IKConfig(**FAST))
    assert sol.failure == FailureReason.arm_collision
    assert sol.clearances["arm_object"] < IKConfig().margins.arm_object


def test_deterministic_and_batch_independent_with_per_keyframe_seeds():
    kfs = [[target("right", palm_down("right", 0.05, -0.1, 0.2))],
           [target("left", palm_down("left", -0.05, 0.25, 0.1))]]
    cfg = IKConfig(variant="full", analytic_seeds=False, **FAST)
    a = solve_ik_batch(kfs, cfg=cfg, seed=[5, 7])
    b = solve_ik_batch(kfs, cfg=cfg, seed=[5, 7])
    single = solve_ik(kfs[1], cfg=cfg, seed=[7])
    for x, y in zip(a, b):
        np.testing.assert_allclose(x.q, y.q, rtol=0, atol=1e-12)
        assert x.failure == y.failure and x.seed_kind == y.seed_kind
    np.testing.assert_allclose(a[1].q, single.q, rtol=0, atol=1e-9)


def test_config_validation():
    cfg = IKConfig.from_dict({"variant": "wrist_only", "num_seeds": 16, "margins": {"arm_table": 0.02}})
    assert cfg.variant == "wrist_only" and cfg.margins.arm_table == 0.02
    assert IKConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(IKError, match="num_seed"):
        IKConfig.from_dict({"num_seed": 16})
    with pytest.raises(IKError, match="variant"):
        IKConfig(variant="wrist")
    with pytest.raises(ValueError, match="arm_tabel"):
        IKConfig.from_dict({"margins": {"arm_tabel": 0.02}})
    with pytest.raises(IKError, match="max_wrist_pos_drift"):
        IKConfig(max_wrist_pos_drift=0.0)
    from omegaconf import OmegaConf

    hydra_like = OmegaConf.create({"ik": {"variant": "full", "margins": {"self": 0.0}}})
    assert IKConfig.from_dict(dict(hydra_like.ik)).margins.self == 0.0


def test_target_from_a_record_hand_pose():
    from synmandex_data.records import HandPose

    world_from_object = np.eye(4)
    world_from_object[:3, 3] = (0.0, -0.1, 0.05)
    pose = HandPose("right", position=(0.0, -0.1, 0.1), quaternion=(0.0, 0.0, 1.0, 0.0), joints=np.zeros(12))
    tg = HandTarget.from_hand_pose(pose, world_from_object)
    np.testing.assert_allclose(tg.world_from_root[:3, 3], (0.0, -0.2, 0.15), atol=1e-12)
    np.testing.assert_allclose(tg.world_from_root[:3, :3], np.diag([-1.0, 1.0, -1.0]), atol=1e-12)  # pi about y
    assert tg.side == "right" and tg.joints.shape == (12,)


def test_bad_inputs_are_named():
    good = palm_down("right", 0.0, -0.2, 0.2)
    with pytest.raises(IKError, match="side"):
        HandTarget("middle", good, np.zeros(12))
    with pytest.raises(IKError, match="joints"):
        HandTarget("right", good, np.zeros(11))
    with pytest.raises(IKError, match="one left \\+ one right"):
        solve_ik([target("right", good), target("right", good)], cfg=IKConfig(**FAST))
    with pytest.raises(IKError, match="home_q"):
        solve_ik([target("right", good)], cfg=IKConfig(**FAST), home_q=np.zeros(30))


def test_solution_record_round_trips_to_plain_types():
    sol = solve_ik([target("right", palm_down("right", 0.0, -0.2, 0.2))], cfg=IKConfig(**FAST))
    d = sol.to_dict()
    assert isinstance(sol, IKSolution) and d["failure"] is None and len(d["q"]) == 36
    assert set(d["clearances"]) >= {"arm_table", "hand_table", "left_right", "self", "arm_object"}


def test_objective_gradient_matches_finite_differences():
    """The refine stage chains point derivatives with analytic Jacobians: check against central
    differences of its own energy, with every term active (drift, collision, object, keypoints, pinch)."""
    import synmandex_data.execute.ik as ik

    cfg = IKConfig(variant="full", collision_buffer=0.05, max_wrist_pos_drift=0.002, max_wrist_rot_drift=0.02)
    robot = ik._robot("cpu", torch.float64, False)
    home = robot.t(arm_home_pose())
    targets = []
    for side, y in (("left", 0.1), ("right", -0.1)):
        pose = palm_down(side, 0.0, y, 0.1)
        joints = hand_spec(side).open_pose_vector() + 0.2
        hk = HandKinematics(hand_spec(side), dtype=torch.float64, surface_points_per_link=0)
        kp = hk.keypoints(torch.as_tensor(joints)[None], torch.as_tensor(pose)[None])[0].numpy()
        kp[8] = kp[4] + 0.01  # index tip 1.7 cm from the thumb tip: a preserved pinch pair
        targets.append(HandTarget(side, pose, joints, kp))
    obj = np.random.default_rng(0).normal(scale=0.05, size=(100, 3)) + np.array([0.0, 0.0, 0.05])
    b = ik._build_batch(robot, [targets], home, ik._object_tensor(obj, 1, cfg, robot), cfg)
    assert b.pinch_mask.any()
    gen = torch.Generator().manual_seed(0)
    q = b.q_fixed.clone()
    for side in ("left", "right"):
        q[0, ARM[side]] = torch.as_tensor(ua.solve(ua.UR5eGeometry.from_spec(side), targets[0 if side == "left" else 1]
                                                   .world_from_root)[0][0][0])
    q = torch.where(b.free, q + 0.05 * torch.randn(q.shape, generator=gen, dtype=torch.float64), q)
    model = robot.model.restricted(robot.model.spheres(q), b.obj, within=0.2)
    objective, rows = ik._objective(robot, model, b, home, cfg), torch.zeros(1, dtype=torch.long)
    evaluate = lambda x: objective(x, rows)  # noqa: E731
    energy, grad, _ = evaluate(q)
    assert energy.item() > 0
    step = 1e-5  # the drift energy is ~1e3 here: smaller steps drown in its rounding
    for j in torch.nonzero(b.free[0]).squeeze(-1).tolist():
        d = torch.zeros_like(q)
        d[0, j] = step
        fd = (evaluate(q + d)[0] - evaluate(q - d)[0]).item() / (2 * step)
        assert fd == pytest.approx(grad[0, j].item(), rel=1e-4, abs=1e-5), j
