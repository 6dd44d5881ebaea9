"""The holding hand's own closure check of two-hand keyframes (synmandex_data/tasks/holder.py), on real
refined grasps of mug_000 (one-hand and jointly refined, a small budget), the real metric and SAPIEN."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from omegaconf import OmegaConf

from synmandex_data.cli import load_config
from synmandex_data.grasp.metrics import ferrari_canny_q1
from synmandex_data.tasks.holder import (FLOATING_UNSTABLE, NO_FORCE_CLOSURE, HolderCheck, HolderCheckConfig,
                                         HolderCheckError, HolderVerdict, one_hand)
from synmandex_data.tasks.pairing import pair_grasp


@pytest.fixture(scope="module")
def refined():
    from synmandex_data.grasp.refine import RefineConfig, cached_hand_models, refine_object
    from synmandex_envs.objects.source import load_object

    refine = OmegaConf.to_container(load_config("task-eval", []), resolve=True)["refine"]
    refine["optimizer"] = {**refine.get("optimizer", {}), "steps": 200}
    asset = load_object("mug_000")
    out = {}
    for key, hands in {"left": ["xhand_left"], "right": ["xhand_right"], "both": ["xhand_left", "xhand_right"]}.items():
        cfg = RefineConfig.from_dict({**refine, "hands": hands, "n_seeds": 8})
        out[key] = refine_object(asset, cached_hand_models(tuple(hands), "cpu"), cfg, "cpu", rng_seed=0).grasps
    return asset, refine, out


def _fc(grasps, want: bool):
    hit = [g for g in grasps if g.metrics.force_closure == want and g.metrics.q1 != 0.0]
    if not hit:
        pytest.skip(f"no {'FC' if want else 'non-FC'} grasp in this small refinement")
    return hit[0]


def test_holder_of_a_paired_keyframe_scores_as_its_own_one_hand_grasp(refined):
    asset, refine, g = refined
    check = HolderCheck(asset, refine, HolderCheckConfig(mode="enforce", static=True))
    for side in ("left", "right"):
        mine = check.hand_metrics(g[side], side)
        # the stored pose (position + quaternion, float64) of the optimizer's float32 root moves pads by ~1e-7 m
        assert np.allclose([m.q1 for m in mine], [x.metrics.q1 for x in g[side]], atol=1e-4)
        assert [m.force_closure for m in mine] == [x.metrics.force_closure for x in g[side]]
        assert [m.n_contact_regions for m in mine] == [x.metrics.n_contact_regions for x in g[side]]


def test_verdict_judges_the_named_hand_only(refined):
    asset, refine, g = refined
    left_ok, right_bad = _fc(g["left"], True), _fc(g["right"], False)
    pair = pair_grasp(left_ok, right_bad, 0, 0)
    check = HolderCheck(asset, refine, HolderCheckConfig(static=True))
    v_left, v_right = check.verdict(pair, "left"), check.verdict(pair, "right")
    assert v_left.failure is None and v_left.force_closure and np.isclose(v_left.q1, left_ok.metrics.q1, atol=1e-4)
    assert v_right.failure == NO_FORCE_CLOSURE and v_right.q1 <= 0.0
    assert json.loads(json.dumps(v_right.to_dict()))["failure"] == NO_FORCE_CLOSURE
    # static: false (the default) records the verdict without failing on it
    recorded = HolderCheck(asset, refine).verdict(pair, "right")
    assert recorded.failure is None and not recorded.force_closure and not recorded.static_checked


def test_a_hand_alone_never_closes_more_than_both_hands_together(refined):
    """The union of both hands' cone wrenches contains each hand's: a hand alone in force closure
    (Q1 > 0, the origin's distance to its hull) has Q1 <= Q1(both). Outside force closure Q1 is not
    a distance (0 for sets spanning < 6-D, the most violated facet plane otherwise), so no order
    holds there. A joint keyframe admitted on both hands can still fail for one of them."""
    asset, refine, g = refined
    check = HolderCheck(asset, refine, HolderCheckConfig(static=True))
    left, right = check.hand_metrics(g["both"], "left"), check.hand_metrics(g["both"], "right")
    closing_alone = 0
    for joint, ml, mr in zip(g["both"], left, right):
        for m in (ml, mr):
            if m.q1 > 0.0:
                closing_alone += 1
                assert m.q1 <= joint.metrics.q1 + 1e-4
    assert closing_alone > 0  # the order was checked at least once
    assert all(np.isfinite(m.q1) for m in left + right)


def test_floating_check_of_the_holder_alone(refined):
    """SAPIEN: the holder is judged at its own pose; the same hand 10 cm off the object cannot hold it."""
    asset, refine, g = refined
    left_ok, right_any = _fc(g["left"], True), g["right"][0]
    check = HolderCheck(asset, refine, HolderCheckConfig(static=True, simulate=True))
    v = check.verdict(pair_grasp(left_ok, right_any, 0, 0), "left")
    assert v.stable is not None and len(v.slips) == 6 and all(np.isfinite(v.slips))
    away = dataclasses.replace(left_ok.poses[0], position=left_ok.poses[0].position + np.array([0.0, 0.0, 0.10]))
    far = dataclasses.replace(left_ok, poses=[away])
    report = check.floating(pair_grasp(far, right_any, 0, 0), "left")
    assert not report.stable and max(report.slips) > 0.02
    assert HolderVerdict("left", 0.1, True, 3, stable=False).failure == FLOATING_UNSTABLE


def test_one_hand_and_config_errors(refined):
    _, _, g = refined
    assert [p.side for p in one_hand(g["both"][0], "right").poses] == ["right"]
    with pytest.raises(HolderCheckError):
        one_hand(g["left"][0], "right")
    with pytest.raises(HolderCheckError):
        HolderCheckConfig.from_dict({"mode": "sometimes"})
    with pytest.raises(HolderCheckError):
        HolderCheckConfig.from_dict({"simulat": True})


def test_summary_counts_holder_rejections_and_failing_trials(tmp_path):
    from synmandex_data.tasks.evaluate import summarize, summary_markdown

    base = {"protocol": "handover_l2r", "keyframe_valid": True, "hand_fc": {"both": True}}

    def held(fc: bool) -> dict:  # handover_l2r: the right hand receives
        return {"left": {"final_fc": True}, "right": {"final_fc": fc}}

    rows = [{**base, "object_id": "a", "success": True, "failure": "none",
             "holder": {"failure": None}, "possession_closure": held(True)},
            {**base, "object_id": "a", "success": False, "failure": "release_drop",
             "holder": {"failure": NO_FORCE_CLOSURE}, "possession_closure": held(True)},
            {**base, "object_id": "b", "success": False, "failure": "release_drop",
             "holder": {"failure": NO_FORCE_CLOSURE}, "possession_closure": held(False)}]
    (tmp_path / "objects").mkdir()
    for oid, funnel in (("a", {"handover_l2r_holder_checked": 3, f"handover_l2r_holder_rejected_{NO_FORCE_CLOSURE}": 1}),
                        ("b", {"handover_l2r_holder_checked": 1, f"handover_l2r_holder_rejected_{NO_FORCE_CLOSURE}": 1})):
        (tmp_path / "objects" / f"{oid}.json").write_text(json.dumps(
            {"rows": [r for r in rows if r["object_id"] == oid], "funnel": funnel}))
    t = summarize(tmp_path, ["handover_l2r"])["handover_l2r"]
    assert t["holder_checked"] == 4 and t["holder_rejected"] == {NO_FORCE_CLOSURE: 2}
    assert t["holder_failing_trials"] == 2 and t["holder_failing_outcomes"] == {"release_drop": 2}
    assert t["holder_passing_success_pct"] == 100.0 and t["holder_failing_success_pct"] == 0.0
    assert t["possession_judged_trials"] == 3 and t["possession_failing_trials"] == 1
    assert t["possession_passing_success_pct"] == 50.0 and t["possession_failing_success_pct"] == 0.0
    assert "checked 4, rejected" in summary_markdown("x", {"handover_l2r": t})


def test_possession_check_rejects_a_lift_whose_holder_contacts_do_not_close(tmp_path, refined):
    from synmandex_data.tasks.evaluate import _Runner
    from synmandex_data.tasks.holder import NO_POSSESSION_CLOSURE
    from synmandex_data.tasks.protocols import get_protocol
    from synmandex_data.tasks.trials import LiftOutcome

    asset, refine, _ = refined

    def Holder(mode):  # noqa: N802
        return HolderCheck(asset, refine, HolderCheckConfig(mode=mode))

    def lift(fc_left: bool, fc_right: bool) -> LiftOutcome:
        out = LiftOutcome(None, True, None, "valid")
        out.timings["possession_closure"] = {"left": {"final_fc": fc_left}, "right": {"final_fc": fc_right}}
        return out

    r2l, l2r = get_protocol("handover_r2l"), get_protocol("handover_l2r")  # receivers: left, right
    enforce = _Runner(None, None, {}, 0, tmp_path, "x", Holder("enforce"))
    assert enforce.possession_rejected(r2l, lift(False, True)) and not enforce.possession_rejected(l2r, lift(False, True))
    assert enforce.funnel == {f"handover_r2l_holder_rejected_{NO_POSSESSION_CLOSURE}": 1}
    assert not enforce.possession_rejected(get_protocol("pick_offhand"), lift(False, False))  # no single holder
    record = _Runner(None, None, {}, 0, tmp_path, "x", Holder("record"))
    assert not record.possession_rejected(r2l, lift(False, True))  # counted, not rejected
    assert record.funnel == {f"handover_r2l_holder_rejected_{NO_POSSESSION_CLOSURE}": 1}


def test_executed_hand_pose_is_the_palm_in_the_object_frame_with_the_hand_joints():
    import gymnasium as gym
    import torch

    import synmandex_envs  # noqa: F401
    from synmandex_data.execute.keyframes import pose_matrix
    from synmandex_data.execute.phases import hand_slices
    from synmandex_data.tasks.holder import executed_hand_pose

    env = gym.make("SynManDex-Handover-v0", object_id="mug_000", obs_mode="state", control_mode="pd_joint_pos",
                   sim_backend="physx_cpu")
    try:
        env.reset(seed=0, options={"object_yaw": 0.7})
        u = env.unwrapped
        q = u.agent.get_qpos_ordered()[0].cpu().numpy()
        for side in ("left", "right"):
            hp = executed_hand_pose(u, side)
            world_obj = pose_matrix(*np.split(u.obj.pose.raw_pose[0].cpu().numpy().astype(float), [3]))
            world_palm = pose_matrix(*np.split(u.agent.palm_links[side].pose.raw_pose[0].cpu().numpy().astype(float), [3]))
            assert np.allclose(world_obj @ pose_matrix(hp.position, hp.quaternion), world_palm, atol=1e-5)
            assert np.allclose(hp.joints, q[hand_slices(side)[1]]) and hp.side == side and hp.hand == f"xhand_{side}"
        env.step(torch.zeros(1, 36))  # the pose follows the sim
        assert executed_hand_pose(u, "left").position.shape == (3,)
    finally:
        env.close()


def test_executed_floating_stage_rejects_a_holder_that_cannot_keep_the_object(tmp_path, refined):
    """Check 4 on the holder's executed pose: a hand 10 cm off the object is rejected by name (enforce) or
    only counted (record); the report is kept in the lift's possession record."""
    from synmandex_data.tasks.evaluate import _Runner
    from synmandex_data.tasks.holder import EXECUTED_UNSTABLE
    from synmandex_data.tasks.protocols import get_protocol
    from synmandex_data.tasks.trials import LiftOutcome

    asset, refine, g = refined
    pose = _fc(g["left"], True).poses[0]
    far = dataclasses.replace(pose, position=pose.position + np.array([0.0, 0.0, 0.10]))

    def lift() -> LiftOutcome:
        out = LiftOutcome(None, True, None, "valid")
        out.timings["possession_closure"] = {"left": {"final_fc": False, "hand_pose": far.to_dict()},
                                             "right": {"final_fc": True}}
        return out

    r2l = get_protocol("handover_r2l")  # the left hand receives
    cfg = dict(possession=False, possession_simulate=True)
    enforce = _Runner(None, None, {}, 0, tmp_path, "x", HolderCheck(asset, refine, HolderCheckConfig(**cfg)))
    kept = lift()
    assert enforce.possession_rejected(r2l, kept)
    assert enforce.funnel == {f"handover_r2l_holder_rejected_{EXECUTED_UNSTABLE}": 1}
    report = kept.timings["possession_closure"]["left"]["executed_floating"]
    assert report["stable"] is False and max(report["slips"]) > 0.02
    record = _Runner(None, None, {}, 0, tmp_path, "x",
                     HolderCheck(asset, refine, HolderCheckConfig(mode="record", **cfg)))
    assert not record.possession_rejected(r2l, lift()) and record.funnel == enforce.funnel
