"""to_dict / from_dict of the stage records: JSON round trips rebuild equal records; bad dicts are named."""
from __future__ import annotations

import json

import numpy as np
import pytest

from synmandex_data.grasp.metrics import GraspMetrics
from synmandex_data.records import FailureReason, HandPose, Provenance, RecordError, RefinedGrasp, RobotSeed


def _pose(side: str, k: float) -> HandPose:
    return HandPose(side, [0.1 * k, -0.02, 0.15], [0.9, 0.1, -0.3, 0.2], np.linspace(0, k, 12), f"xhand_{side}")


def _json(d: dict) -> dict:
    return json.loads(json.dumps(d))  # what a file round trip sees


def _same_pose(a: HandPose, b: HandPose) -> None:
    assert (a.side, a.hand) == (b.side, b.hand)
    for f in ("position", "quaternion", "joints"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-15)


def test_provenance_and_hand_pose_round_trip():
    prov = Provenance("mug_007", "human_prior", 3, 123456789)
    assert Provenance.from_dict(_json(prov.to_dict())) == prov
    pose = _pose("left", 0.5)
    _same_pose(HandPose.from_dict(_json(pose.to_dict())), pose)
    assert np.linalg.norm(pose.quaternion) == pytest.approx(1.0)  # normalized on construction


def test_robot_seed_round_trip_unimanual_and_bimanual():
    for poses in ([_pose("right", 1.0)], [_pose("left", 0.2), _pose("right", 0.7)]):
        seed = RobotSeed(poses, Provenance("box_003", "random", 1, 42))
        back = RobotSeed.from_dict(_json(seed.to_dict()))
        assert back.side == seed.side and back.provenance == seed.provenance
        for a, b in zip(back.poses, seed.poses):
            _same_pose(a, b)


def test_refined_grasp_round_trip_with_metrics_and_failure():
    m = GraspMetrics(q1=0.031, max_penetration_m=0.0012, n_contact_regions=4, force_closure=True,
                     contact_success=True, q1_reason="")
    for failure in (None, FailureReason.penetration):
        g = RefinedGrasp([_pose("right", 1.0)], m, failure, Provenance("can_001", "human_prior", 0, 7),
                         {"energy": 1.5, "terms": np.array([0.1, 0.2])})
        back = RefinedGrasp.from_dict(_json(g.to_dict()))
        assert back.metrics == m and back.failure == failure and back.admitted == (failure is None)
        assert back.extras == {"energy": 1.5, "terms": [0.1, 0.2]} and back.provenance == g.provenance
        _same_pose(back.poses[0], g.poses[0])
    bare = RefinedGrasp([_pose("left", 0.0)], None, None, Provenance("x", "random", 0, 0))
    assert RefinedGrasp.from_dict(_json(bare.to_dict())).metrics is None


def test_bad_dicts_name_the_problem():
    d = RobotSeed([_pose("right", 1.0)], Provenance("a", "random", 0, 0)).to_dict()
    with pytest.raises(RecordError, match=r"unknown HandPose keys \['joint'\]"):
        HandPose.from_dict({**d["poses"][0], "joint": [0.0]})
    with pytest.raises(RecordError, match="unknown RobotSeed keys"):
        RobotSeed.from_dict({**d, "score": 1})
    with pytest.raises(RecordError, match="provenance source"):
        Provenance.from_dict({**d["provenance"], "source": "magic"})
    with pytest.raises(RecordError, match="needs a dict"):
        RobotSeed.from_dict([d])
