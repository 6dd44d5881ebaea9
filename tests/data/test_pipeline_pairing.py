"""generate's two-hand pairing options (synmandex_data/pipeline.py): validation, the arm-aware refine
config, and the funnel rows of hands that found no partner."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_data.pipeline import GenerateError, GenerateJob, _row, _rejected_row


def _job(**kw) -> GenerateJob:
    base = dict(out_dir="/tmp/unused", source="random", hands=["xhand_left", "xhand_right"], n_seeds=4,
                refine={"init_random": {"oversample": 2}}, execute={"object_xy": [0.1, 0.0]})
    return GenerateJob(**{**base, **kw})


def test_pairing_modes_are_validated():
    assert _job()._pairing.mode == "joint"
    assert _job(pairing={"mode": "arm_aware"})._pairing.mode == "arm_aware"
    with pytest.raises(GenerateError, match="needs hands"):
        _job(hands=["xhand_right"], pairing={"mode": "arm_aware"})
    with pytest.raises(GenerateError, match="mode"):
        _job(pairing={"mode": "sideways"})


def test_arm_seeds_put_the_arm_bases_into_a_two_hand_runs_random_init_only():
    assert _job(pairing={"arm_seeds": False})._refine_dict() == {"init_random": {"oversample": 2}}
    assert _job(hands=["xhand_right"])._refine_dict() == {"init_random": {"oversample": 2}}  # unimanual: unchanged
    assert _job(hands=["xhand_left"], pair_side=True)._refine_dict()["init_random"]["side_halves"] is True
    init = _job()._refine_dict()["init_random"]  # the default for two hands
    assert init["oversample"] == 2 and init["side_halves"] is True
    left, right = init["reach_from"]["left"], init["reach_from"]["right"]
    assert left[1] > 0 > right[1] and left[0] == pytest.approx(-0.7)  # the base at x = -0.6, object at x = 0.1


def _grasp(side: str):
    from synmandex_data.grasp.metrics import GraspMetrics
    from synmandex_data.records import HandPose, Provenance, RefinedGrasp

    pose = HandPose(side, np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(12), f"xhand_{side}")
    return RefinedGrasp([pose], GraspMetrics(0.1, 0.0, 4, True, True), None, Provenance("obj", "random", 0, 0))


def test_an_unpaired_hand_is_an_executed_candidate_rejected_at_pairing():
    from synmandex_data.execute.stage import ExecutedCandidate
    from synmandex_data.records import FailureReason
    from synmandex_data.report import funnel_counts

    g = _grasp("left")
    row = _row(g, ExecutedCandidate(g, None, None, FailureReason.arm_collision, "pairing"))
    assert row["executed"] and row["ik_failure"] == "arm_collision" and row["failure"] == "arm_collision"
    assert "ik" not in row and row["rollout_failure"] is None
    f = funnel_counts([row, _row(_grasp("right"))])
    assert f["counts"]["executed"] == 1 and f["counts"]["ik"] == 0 and f["failures"]["arm_collision"] == 1
    rej = _rejected_row(row)
    assert rej["stage"] == "pairing" and rej["failure"] == "arm_collision"
