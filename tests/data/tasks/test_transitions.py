"""Task transitions (motions, protocols), two-hand pairing and the Table 6/7 pooling; no simulation."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from synmandex_data.execute.collision import RobotSphereModel
from synmandex_data.execute.keyframes import HandKeyframe, Keyframe
from synmandex_data.execute.phases import hand_slices
from synmandex_data.tasks.motions import MotionBuilder, MotionError, Sequence, smooth_resample
from synmandex_data.tasks.pairing import merge_configurations, pair_keyframes
from synmandex_data.tasks.protocols import PROTOCOLS, Context, ProtocolError, TransitionConfig, get_protocol
from synmandex_envs.robots.bimanual import arm_home_pose


@pytest.fixture(scope="module")
def mb():
    return MotionBuilder()


def _keyframe(mb: MotionBuilder, q: np.ndarray, object_xy=(0.0, 0.0)) -> Keyframe:
    hands = {s: HandKeyframe(s, f"xhand_{s}", mb.hand_root(q, s), q[hand_slices(s)[1]]) for s in ("left", "right")}
    wfo = np.eye(4)
    wfo[:2, 3] = object_xy
    return Keyframe("obj", wfo, 0.0, hands, grasp=None)


def _hold_q(mb: MotionBuilder) -> np.ndarray:
    """Home arms, hands half closed (a stand-in for a squeezed grasp)."""
    q = arm_home_pose().astype(np.float64)
    for s in ("left", "right"):
        h = hand_slices(s)[1]
        q[h] = 0.5 * (mb.lower[h] + mb.upper[h])
    return q


def test_smooth_resample_hits_the_waypoints_and_ends_still():
    q0, wps = np.zeros(2), np.array([[1.0, 0.0], [1.0, 2.0]])
    rows = smooth_resample(q0, wps, 20)
    assert rows.shape == (20, 2) and np.allclose(rows[-1], [1.0, 2.0])
    steps = np.linalg.norm(np.diff(np.concatenate([q0[None], rows]), axis=0), axis=1)
    assert steps[0] < steps[9] and steps[-1] < steps[9]  # zero speed at both ends (smoothstep)
    with pytest.raises(MotionError):
        smooth_resample(q0, wps, 0)


def test_translate_moves_the_hand_root_and_keeps_fingers(mb):
    q = _hold_q(mb)
    start = mb.hand_root(q, "right")
    rows = mb.translate(q, ["right"], [0.03, -0.2, 0.0], 30)
    assert rows.shape == (30, 36)
    end = mb.hand_root(rows[-1], "right")
    assert np.linalg.norm(end[:3, 3] - start[:3, 3] - [0.03, -0.2, 0.0]) < 2e-3
    assert np.allclose(end[:3, :3], start[:3, :3], atol=1e-2)  # rotation held
    assert np.allclose(rows[:, 24:36], q[24:36]) and np.allclose(rows[:, :18], q[:18])  # left side untouched
    mid = mb.hand_root(rows[15], "right")[:3, 3] - start[:3, 3]
    assert abs(np.cross(mid, [0.03, -0.2, 0.0])).max() < 2e-3  # on the straight line
    with pytest.raises(MotionError, match="from its goal"):
        mb.translate(q, ["right"], [2.0, 0.0, 0.0], 10)


def test_open_hand_reaches_the_open_pose(mb):
    q = _hold_q(mb)
    rows = mb.open_hand(q, "left", 12)
    assert np.allclose(rows[-1, 6:18], np.clip(mb.open_hands["left"], mb.lower[6:18], mb.upper[6:18]))
    assert np.allclose(rows[:, 24:36], q[24:36]) and np.allclose(rows[:, :6], q[:6])


def test_sequence_records_segment_starts():
    seq = Sequence(np.zeros(36)).add("a", np.ones((3, 36))).add("b", np.full((2, 36), 2.0)).add("c", np.zeros((0, 36)))
    assert seq.bounds == {"a": 0, "b": 3} and seq.actions.shape == (5, 36) and np.allclose(seq.q, 2.0)


@pytest.mark.parametrize("name", sorted(PROTOCOLS))
def test_each_protocol_builds_a_finite_transition_within_limits(mb, name):
    p = get_protocol(name)
    q = _hold_q(mb)
    cfg = TransitionConfig()
    seq = p.build(mb, q, Context(_keyframe(mb, q), (0.05, -0.25), 0.15), cfg)
    a = seq.actions
    assert a.ndim == 2 and a.shape[1] == 36 and np.isfinite(a).all()
    assert (a >= mb.lower - 1e-5).all() and (a <= mb.upper + 1e-5).all()
    assert list(seq.bounds.values()) == sorted(seq.bounds.values()) and len(a) > cfg.settle_steps


def test_handover_opens_the_releasing_hand_and_squeezes_the_receiver(mb):
    q = _hold_q(mb)
    cfg = TransitionConfig(receiver_squeeze=0.1)
    seq = get_protocol("handover_l2r").build(mb, q, Context(_keyframe(mb, q)), cfg)
    end = seq.actions[-1].astype(np.float64)
    assert np.allclose(end[6:18], np.clip(mb.open_hands["left"], mb.lower[6:18], mb.upper[6:18]), atol=1e-5)
    closing = np.sign(q[24:36] - mb.open_hands["right"])
    assert np.all((end[24:36] - q[24:36]) * closing >= -1e-6) and np.abs(end[24:36] - q[24:36]).max() > 0.05
    # the left palm backed off along its approach direction (and up); the right arm did not move
    kf = _keyframe(mb, q)
    moved = mb.hand_root(end, "left")[:3, 3] - mb.hand_root(q, "left")[:3, 3]
    want = -cfg.retract_distance * kf.hands["left"].approach_direction() + [0, 0, cfg.retract_up]
    assert np.linalg.norm(moved - want) < 3e-3 and np.allclose(end[18:24], q[18:24], atol=1e-6)
    assert list(seq.bounds) == ["squeeze_right", "release_left", "retract_left", "hold"]


def test_pick_zone_carries_to_the_target_then_lowers_and_lets_go(mb):
    q = _hold_q(mb)
    cfg = TransitionConfig()
    ctx = Context(_keyframe(mb, q, object_xy=(0.0, 0.0)), (0.05, -0.25), 0.15)
    seq = get_protocol("pick_zone").build(mb, q, ctx, cfg)
    a = seq.actions.astype(np.float64)
    at_place = a[seq.bounds["release_right"] - 1]
    moved = mb.hand_root(at_place, "right")[:3, 3] - mb.hand_root(q, "right")[:3, 3]
    assert np.linalg.norm(moved - [0.05, -0.25, -(0.15 - cfg.place_clearance)]) < 3e-3
    assert np.allclose(a[-1, 24:36], np.clip(mb.open_hands["right"], mb.lower[24:36], mb.upper[24:36]), atol=1e-5)


def test_push_vector_directions():
    from synmandex_data.tasks.protocols import push_vector

    hk = SimpleNamespace(approach_direction=lambda: np.array([0.0, -1.0, 0.0]))
    ctx = Context(SimpleNamespace(hands={"right": hk}))
    assert np.allclose(push_vector(ctx, "right", TransitionConfig(push_distance=0.02)), [0, -0.02, 0])
    assert np.allclose(push_vector(ctx, "right", TransitionConfig(push_direction="up")), [0, 0, 0.02])
    lateral = push_vector(ctx, "right", TransitionConfig(push_direction="lateral"))
    assert abs(lateral @ [0, -1, 0]) < 1e-9 and np.isclose(np.linalg.norm(lateral), 0.02)


def test_transition_config_is_validated():
    with pytest.raises(ProtocolError, match="unknown"):
        TransitionConfig.from_dict({"release_stepz": 3})
    with pytest.raises(ProtocolError, match="push_direction"):
        TransitionConfig.from_dict({"push_direction": "sideways"})
    with pytest.raises(ProtocolError, match="settle_steps"):
        TransitionConfig.from_dict({"settle_steps": 0})
    with pytest.raises(ProtocolError, match="unknown protocol"):
        get_protocol("juggle")


def test_merge_takes_each_side_from_its_own_solution():
    ql, qr = np.full(36, 1.0), np.full(36, 2.0)
    q = merge_configurations(ql, qr)
    assert np.allclose(q[:18], 1.0) and np.allclose(q[18:], 2.0)


def _solved(side, i, q, yaw=0.0):
    from synmandex_data.tasks.trials import Solved

    hk = HandKeyframe(side, f"xhand_{side}", np.eye(4), np.zeros(12))
    kf = Keyframe("obj", np.eye(4), yaw, {side: hk}, grasp=None)
    sol = SimpleNamespace(q=q, wrist_pos_err={side: 0.001}, wrist_rot_err={side: 0.01})
    return Solved(i, kf, sol)


def _grasp(side, q1):
    from synmandex_data.grasp.metrics import GraspMetrics
    from synmandex_data.records import HandPose, Provenance, RefinedGrasp

    pose = HandPose(side, np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(12), f"xhand_{side}")
    return RefinedGrasp([pose], GraspMetrics(q1, 0.0, 4, True, True), None, Provenance("obj", "random", 0, 0))


def test_pairing_is_greedy_by_summed_q1_uses_each_grasp_once_and_checks_collisions():
    import dataclasses

    home = arm_home_pose().astype(np.float64)
    collision = RobotSphereModel()
    left_g = [_grasp("left", q) for q in (0.1, 0.3)]
    right_g = [_grasp("right", q) for q in (0.2, 0.05)]
    left = [_solved("left", 0, home), _solved("left", 1, home)]
    right = [_solved("right", 0, home), _solved("right", 1, home)]
    for s in left + right:  # a dataclass stand-in for IKSolution, so replace() works
        s.sol = dataclasses.make_dataclass("Sol", ["q", "wrist_pos_err", "wrist_rot_err"])(**vars(s.sol))
    pairs = pair_keyframes(left, right, left_g, right_g, collision, None, lambda kf: None, max_pairs=10)
    got = [(kf.grasp.extras["paired_from"]["left"], kf.grasp.extras["paired_from"]["right"]) for kf, _ in pairs]
    assert got == [(1, 0), (0, 1)]  # 0.3 + 0.2 first; then the only unused pair
    kf, sol = pairs[0]
    assert set(kf.hands) == {"left", "right"} and set(sol.wrist_pos_err) == {"left", "right"}
    assert [p.side for p in kf.grasp.poses] == ["left", "right"] and kf.grasp.extras["hand_metrics"]["left"]["q1"] == 0.3
    # a left "solution" whose arm sweeps into the right arm is never paired
    rng = np.random.default_rng(0)
    tries = np.repeat(home[None], 512, 0)
    tries[:, :6] = rng.uniform(collision.kin.lower[:6].numpy(), collision.kin.upper[:6].numpy(), (512, 6))
    clear = collision.min_clearances(collision.spheres(torch.as_tensor(tries, dtype=torch.float32)))["left_right"]
    bad = tries[int(torch.argmin(clear))]  # the left arm deepest into the right one
    assert float(clear.min()) < 0 and not collision.is_collision_free(merge_configurations(bad, home)[None])[0]
    left[1].sol = dataclasses.replace(left[1].sol, q=bad)
    got = [kf.grasp.extras["paired_from"]["left"] for kf, _ in
           pair_keyframes(left, right, left_g, right_g, collision, None, lambda kf: None, max_pairs=10)]
    assert 1 not in got and got == [0]
    # nor one whose left hand sits on the right hand (the IK's left-right check leaves hands alone)
    from synmandex_data.tasks.pairing import hand_clearance

    mb = MotionBuilder()
    onto = mb.translate(home, ["left"], mb.hand_root(home, "right")[:3, 3] - mb.hand_root(home, "left")[:3, 3]
                        + [0.0, 0.0, 0.02], 8)[-1]
    assert hand_clearance(collision, merge_configurations(onto, home)[None])[0] < 0
    assert hand_clearance(collision, home[None])[0] > 0.1
    left[1].sol = dataclasses.replace(left[1].sol, q=onto)
    got = [kf.grasp.extras["paired_from"]["left"] for kf, _ in
           pair_keyframes(left, right, left_g, right_g, collision, None, lambda kf: None, max_pairs=10)]
    assert got == [0]
    # different yaws never pair
    right_y = [_solved("right", 0, home, yaw=1.57)]
    right_y[0].sol = right[0].sol
    assert pair_keyframes(left[:1], right_y, left_g, right_g, collision, None, lambda kf: None, max_pairs=5) == []


def test_summarize_pools_object_files(tmp_path):
    from synmandex_data.tasks.evaluate import summarize, summary_markdown

    def row(protocol, valid, success, failure, slip=None, fc=True, obj="a"):
        r = {"protocol": protocol, "object_id": obj, "hand_fc": {"right": fc}, "keyframe_valid": valid,
             "success": success, "failure": failure}
        if slip is not None:
            r["info"] = {"slip": slip, "final_check": success or slip > 0.04, "final_fc": success}
        return r

    rows_a = [row("handover_l2r", True, True, "none", 0.01), row("handover_l2r", True, False, "release_slip", 0.05),
              row("pick_zone", False, False, "slip", fc=False)]
    rows_b = [row("handover_l2r", False, False, "single_hand", obj="b"),
              row("handover_l2r", True, False, "release_slip", 0.03, obj="b")]
    (tmp_path / "objects").mkdir()
    for name, rows in (("a", rows_a), ("b", rows_b)):
        (tmp_path / "objects" / f"{name}.json").write_text(json.dumps({"rows": rows}))
    table = summarize(tmp_path, ["handover_l2r", "pick_zone", "ingrasp"])
    h = table["handover_l2r"]
    assert h["trials"] == 4 and h["objects"] == 2
    assert np.isclose(h["keyframe_valid_pct"], 75.0) and np.isclose(h["success_pct"], 25.0)
    assert h["main_failure"] == "release_slip" and h["failures"] == {"release_slip": 2, "single_hand": 1}
    assert h["main_task_failure"] == "release_slip" and np.isclose(h["task_success_pct"], 100.0 / 3)
    # final check = held lifted alone AND force closure (the 5 cm slip trial holds it, without FC)
    assert np.isclose(h["slip_cm"], 3.0) and np.isclose(h["final_check_pct"], 25.0) and np.isclose(h["final_fc_pct"], 25.0)
    assert np.isclose(table["pick_zone"]["keyframe_fc_pct"], 0.0) and table["pick_zone"]["slip_cm"] is None
    assert "ingrasp" not in table
    md = summary_markdown("t", table)
    assert "| Bimanual handover | self handover, left -> right release | 4 | 2 |" in md and "| release_slip |" in md
