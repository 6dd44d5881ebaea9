"""Arm-aware pairing of one-hand grasps (synmandex_data/execute/pairs.py): greedy matching, config, and
the real pre-pairing + two-hand IK on the Lift env's robot with grasps whose reachability is known."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_data.execute.pairs import PairingConfig, PairingError, arm_reach_points, match


def test_match_is_greedy_by_score_uses_each_grasp_once_and_orders_yaws_by_cost():
    inf = np.inf
    cost = np.full((3, 2, 2), inf)  # (yaw, left, right)
    cost[0, 0, 0], cost[2, 0, 0] = 0.9, 0.4  # pair (0, 0) at yaws 0 and 2, cheaper at 2
    cost[1, 1, 0] = 0.5
    cost[1, 1, 1] = 0.7
    score = np.array([[1.0, 0.0], [2.0, 0.5]])
    assert match(cost, score, set(), set(), set()) == [(1, 0, [1])]  # (1, 0) best; (0, 0)/(1, 1) then blocked
    # (1, 0) banned: (0, 0) and (1, 1) are both free
    assert match(cost, score, {(1, 0)}, set(), set()) == [(0, 0, [2, 0]), (1, 1, [1])]
    # hands already paired are not matched again
    assert match(cost, score, set(), {1}, set()) == [(0, 0, [2, 0])]
    assert match(np.full((3, 2, 2), inf), score, set(), set(), set()) == []


def test_config_is_validated_and_reach_points_are_the_shoulders():
    assert PairingConfig.from_dict(None).mode == "joint"
    with pytest.raises(PairingError, match="mode"):
        PairingConfig.from_dict({"mode": "greedy"})
    with pytest.raises(PairingError, match="unknown"):
        PairingConfig.from_dict({"modes": "joint"})
    pts = arm_reach_points((0.1, 0.0))
    assert pts["left"][1] > 0 > pts["right"][1]  # the left arm stands on +y
    np.testing.assert_allclose(pts["left"], [-0.7, 0.3, 0.1625], atol=1e-3)


def _home_roots():
    """The bimanual robot's home pose (36,) and the world poses (4, 4) of its two hand roots there."""
    import torch

    from synmandex_data.execute.ik import _robot
    from synmandex_envs.robots.bimanual import arm_home_pose

    robot = _robot("cpu", torch.float64, True)
    q_home = arm_home_pose().astype(np.float64)
    poses = robot.kin.link_poses(robot.t(q_home)[None])[0].numpy()
    return q_home, {s: poses[int(i)] for s, i in zip(("left", "right"), robot.root_idx.tolist())}


def _ball():
    """The manifest's ball_006 (its ObjectRef and asset)."""
    from synmandex_data.runner import ObjectSelection

    ref = ObjectSelection.from_config({"object_ids": ["ball_006"]}).resolve()[0][0]
    return ref, ref.load()


def _grasp(side: str, world_from_root: np.ndarray, joints: np.ndarray, world_from_object: np.ndarray, q1: float,
           index: int):
    from synmandex_data.execute.keyframes import matrix_to_pq
    from synmandex_data.grasp.metrics import GraspMetrics
    from synmandex_data.records import HandPose, Provenance, RefinedGrasp

    pq = matrix_to_pq(np.linalg.inv(world_from_object) @ world_from_root)
    pose = HandPose(side, pq[:3], pq[3:], np.asarray(joints, dtype=np.float64), f"xhand_{side}")
    return RefinedGrasp([pose], GraspMetrics(q1, 0.0, 4, True, True), None, Provenance("ball_006", "random", index, 0))


@pytest.mark.slow
def test_pairs_put_each_hand_on_its_own_arm_side_with_a_collision_free_merged_configuration():
    """Grasps made from the home pose's hand roots, the object between them: the home left + home right
    hands pair (at yaw 0, where each hand is on its own arm's side); a left grasp moved 15 cm toward the
    right hand, past the object's centre line (reachable by the left arm alone at yaw 0, higher Q1, so
    matched first if it were compatible) collides with the right arm / hand in the merged configuration
    at every yaw and is never paired."""
    import torch

    from synmandex_data.execute.keyframes import object_world_pose
    from synmandex_data.execute.pairs import compatible, pair_and_solve, side_branches
    from synmandex_data.execute.phases import hand_slices
    from synmandex_data.execute.stage import ExecuteConfig, ObjectExecutor
    from synmandex_data.records import FailureReason
    from synmandex_data.tasks.pairing import hand_clearance

    torch.set_num_threads(1)
    q_home, roots = _home_roots()
    ref, asset = _ball()
    mid = 0.5 * (roots["left"][:2, 3] + roots["right"][:2, 3])
    cfg = ExecuteConfig.from_dict({"object_xy": mid.tolist(), "yaws": [0.0, 1.5708, 3.1416], "ik_yaws": 2,
                                   "record": False, "ik": {"num_seeds": 32}})
    w_obj = object_world_pose(asset.rest_pose.position, asset.rest_pose.quaternion, cfg.object_xy, 0.0)
    joints = {s: q_home[hand_slices(s)[1]] for s in ("left", "right")}
    crossed = roots["left"].copy()
    crossed[1, 3] = roots["right"][1, 3] + 0.15  # 5 cm past the centre line, on the right arm's side
    left = [_grasp("left", crossed, joints["left"], w_obj, 0.9, 0),
            _grasp("left", roots["left"], joints["left"], w_obj, 0.1, 1)]
    right = [_grasp("right", roots["right"], joints["right"], w_obj, 0.2, 0)]
    with ObjectExecutor(asset, cfg, object_dir=ref.object_dir) as executor:
        bl = [side_branches(executor, g, "left", 2, 0) for g in left]
        br = [side_branches(executor, g, "right", 2, 0) for g in right]
        assert bl[0].ok[0].any() and bl[1].ok[0].any() and br[0].ok[0].any()  # each alone is reachable at yaw 0
        cost = compatible(executor, bl, br, left[0], 0, PairingConfig().hand_margin)
        # yaw 0: the home pair is compatible (cost = its farthest joint from home: ~0); the crossed left
        # hand is not (its arm / hand runs into the right's); yaw pi swaps the sides: arms cross
        assert np.isfinite(cost[0, 1, 0]) and cost[0, 1, 0] < 1e-3
        assert not np.isfinite(cost[:, 0, 0]).any() and not np.isfinite(cost[2, 1, 0])
        pairs, unpaired = pair_and_solve(executor, left, right, PairingConfig(mode="arm_aware"), seed=0)
    assert [(p.left, p.right) for p in pairs] == [(1, 0)]
    p = pairs[0]
    assert p.sol.failure is None and p.keyframe.object_yaw == 0.0
    q = np.asarray(p.sol.q)
    assert executor.collision.is_collision_free(q[None], None, executor.ik_cfg.margins)[0]
    assert hand_clearance(executor.collision, q[None])[0] >= PairingConfig().hand_margin
    hands = p.keyframe.hands
    assert hands["left"].world_from_root[1, 3] > cfg.object_xy[1] > hands["right"].world_from_root[1, 3]
    assert [pose.side for pose in p.grasp.poses] == ["left", "right"]
    assert set(unpaired) == {("left", 0)}
    why, last = unpaired[("left", 0)]
    assert why == FailureReason.arm_collision and last is None  # reachable alone, no partner fits beside it


@pytest.mark.slow
def test_pair_seeds_pairs_compatible_one_hand_seeds_first_and_tops_up_by_index():
    """Seeds from the home hand roots (object between them): the crossed left seed is never paired by
    reach; with room for two pairs the unused seeds top up in index order."""
    from synmandex_data.execute.keyframes import matrix_to_pq, object_world_pose
    from synmandex_data.execute.pairs import pair_seeds
    from synmandex_data.execute.phases import hand_slices
    from synmandex_data.execute.stage import ExecuteConfig, ObjectExecutor
    from synmandex_data.records import HandPose, Provenance, RobotSeed

    q_home, roots = _home_roots()
    _, asset = _ball()
    mid = 0.5 * (roots["left"][:2, 3] + roots["right"][:2, 3])
    cfg = ExecuteConfig.from_dict({"object_xy": mid.tolist(), "yaws": [0.0, 3.1416], "record": False})
    w_obj = object_world_pose(asset.rest_pose.position, asset.rest_pose.quaternion, cfg.object_xy, 0.0)

    def seed(side, tf, k):
        pq = matrix_to_pq(np.linalg.inv(w_obj) @ tf)
        pose = HandPose(side, pq[:3], pq[3:], q_home[hand_slices(side)[1]], f"xhand_{side}")
        return RobotSeed([pose], Provenance("ball_006", "human_prior", k, 3))

    crossed = roots["left"].copy()
    crossed[1, 3] = roots["right"][1, 3] + 0.15
    far_right = roots["right"].copy()
    far_right[1, 3] -= 0.6  # out of both arms' reach
    left = [seed("left", crossed, 0), seed("left", roots["left"], 1)]
    right = [seed("right", far_right, 0), seed("right", roots["right"], 1)]
    with ObjectExecutor(asset, cfg) as executor:  # no env is built: pairing needs none
        one, fit1 = pair_seeds(executor, left, right, 1, PairingConfig(), seed=0)
        two, fit2 = pair_seeds(executor, left, right, 2, PairingConfig(), seed=0)
        assert executor._runner is None  # before close(), which resets it
    assert fit1 == fit2 == 1
    assert len(one) == 1 and [p.side for p in one[0].poses] == ["left", "right"]
    np.testing.assert_allclose(one[0].poses[0].position, left[1].poses[0].position)
    np.testing.assert_allclose(one[0].poses[1].position, right[1].poses[0].position)
    # the top-up pairs the unused left 0 with the unused right 0; seed indices are the new order
    assert len(two) == 2 and [s.provenance.seed_index for s in two] == [0, 1]
    np.testing.assert_allclose(two[1].poses[0].position, left[0].poses[0].position)
    np.testing.assert_allclose(two[1].poses[1].position, right[0].poses[0].position)
    assert two[1].provenance.source == "human_prior"


@pytest.mark.slow
def test_reachable_seeds_puts_seeds_the_own_arm_reaches_first_then_tops_up_in_order():
    """One-hand right seeds: one 60 cm past the right arm's reach, one at the home hand root. The
    reachable one comes first whatever the given order; with room for both the unreachable one tops
    up; the seed indices are the new order."""
    from synmandex_data.execute.keyframes import matrix_to_pq, object_world_pose
    from synmandex_data.execute.pairs import reachable_seeds
    from synmandex_data.execute.phases import hand_slices
    from synmandex_data.execute.stage import ExecuteConfig, ObjectExecutor
    from synmandex_data.records import HandPose, Provenance, RobotSeed

    q_home, roots = _home_roots()
    root = roots["right"]
    _, asset = _ball()
    cfg = ExecuteConfig.from_dict({"object_xy": [root[0, 3], root[1, 3] + 0.15], "yaws": [0.0, 3.1416],
                                   "record": False})
    w_obj = object_world_pose(asset.rest_pose.position, asset.rest_pose.quaternion, cfg.object_xy, 0.0)

    def seed(tf, k):
        pq = matrix_to_pq(np.linalg.inv(w_obj) @ tf)
        pose = HandPose("right", pq[:3], pq[3:], q_home[hand_slices("right")[1]], "xhand_right")
        return RobotSeed([pose], Provenance("ball_006", "human_prior", k, 3))

    far = root.copy()
    far[1, 3] -= 0.6
    seeds = [seed(far, 0), seed(root, 1)]
    with ObjectExecutor(asset, cfg) as executor:
        one, ok1 = reachable_seeds(executor, seeds, 1, 2, seed=0)
        two, ok2 = reachable_seeds(executor, seeds, 2, 2, seed=0)
        assert executor._runner is None  # the choice needs no SAPIEN env (checked before close() resets it)
    assert (ok1, ok2) == (1, 1)  # of the two given seeds, one is reachable
    np.testing.assert_allclose(one[0].poses[0].position, seeds[1].poses[0].position)
    assert [s.provenance.seed_index for s in two] == [0, 1]
    np.testing.assert_allclose(two[1].poses[0].position, seeds[0].poses[0].position)
