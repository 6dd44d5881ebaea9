"""EpisodeFrames / EpisodeMeta validation and JSON round trips (fast: no LeRobot library)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from synmandex_data.dataset import DatasetError, EpisodeFrames, EpisodeMeta, Phase
from synmandex_data.dataset.records import check_rejected_row
from synmandex_data.dataset.schema import PHASE_NAMES, SEGMENT_NAMES, lerobot_features
from synmandex_data.records import HandPose, Provenance


def _fields(frames: EpisodeFrames) -> dict:
    return dict(state=frames.state, action=frames.action, points=frames.points, segments=frames.segments,
                phase=frames.phase, task=frames.task)


def test_frames_cast_to_storage_dtypes(make_episode):
    frames, _ = make_episode("mug_001", 0, 30, num_points=16)
    assert frames.state.dtype == np.float32 and frames.action.dtype == np.float32
    assert frames.points.dtype == np.float32 and frames.points.shape == (30, 16, 3)
    assert frames.segments.dtype == np.uint8 and frames.phase.dtype == np.int64
    assert frames.num_frames == 30 and frames.num_points == 16


@pytest.mark.parametrize("name", ["state", "action", "points"])
def test_non_finite_value_names_field_and_frame(make_episode, name):
    frames, _ = make_episode("mug_001", 0, 20, num_points=8)
    kw = _fields(frames)
    bad = kw[name].astype(np.float64).copy()
    bad[7].flat[3] = np.nan
    kw[name] = bad
    with pytest.raises(DatasetError, match=rf"EpisodeFrames\.{name}: non-finite value at frame 7"):
        EpisodeFrames(**kw)


@pytest.mark.parametrize("name, shape, pattern", [
    ("state", (20, 35), r"state: expected shape \(T, 36\), got \(20, 35\)"),
    ("action", (19, 36), r"action: expected shape \(20, 36\), got \(19, 36\)"),
    ("points", (20, 8, 2), r"points: expected shape \(T, N, 3\)"),
    ("segments", (20, 9), r"segments: expected shape \(20, 8\), got \(20, 9\)"),
    ("phase", (20, 1), r"phase: expected shape \(20\), got \(20, 1\)"),
])
def test_wrong_shape_names_field(make_episode, name, shape, pattern):
    frames, _ = make_episode("mug_001", 0, 20, num_points=8)
    kw = _fields(frames)
    kw[name] = np.zeros(shape)
    with pytest.raises(DatasetError, match=pattern):
        EpisodeFrames(**kw)


def test_bad_ids_and_task_are_refused(make_episode):
    frames, _ = make_episode("mug_001", 0, 20, num_points=8)
    kw = _fields(frames)
    seg = kw["segments"].astype(np.int64)
    seg[4, 2] = len(SEGMENT_NAMES)
    with pytest.raises(DatasetError, match=r"segments: id outside \[0, 2\] at frame 4"):
        EpisodeFrames(**{**kw, "segments": seg})
    phase = kw["phase"].copy()
    phase[10] = 0  # back to approach in the middle of the episode
    with pytest.raises(DatasetError, match="phases must not go back in time; frame 10"):
        EpisodeFrames(**{**kw, "phase": phase})
    with pytest.raises(DatasetError, match="ids must be integers"):
        EpisodeFrames(**{**kw, "phase": kw["phase"] + 0.5})
    with pytest.raises(DatasetError, match="task must be a non-empty string"):
        EpisodeFrames(**{**kw, "task": ""})


def test_phase_boundaries_are_first_frames(make_episode):
    frames, meta = make_episode("mug_001", 0, 24, num_points=8)
    pb = frames.phase_boundaries()
    assert list(pb) == list(PHASE_NAMES)
    for name, start in pb.items():
        assert frames.phase[start] == Phase[name.upper()]
        assert start == 0 or frames.phase[start - 1] < frames.phase[start]
    assert meta.phase_boundaries == pb


def test_meta_round_trips_through_json(make_episode):
    _, meta = make_episode("mug_001", 3, 20, hands="both")
    back = EpisodeMeta.from_dict(json.loads(json.dumps(meta.to_dict())))
    assert back == meta
    assert back.sides == ("left", "right") and back.held_at_end is False


def test_meta_accepts_records_and_numpy(make_episode):
    _, meta = make_episode("mug_001", 0, 20)
    pose = HandPose(side="right", position=np.array([0.1, 0.0, 0.05]), quaternion=[1, 0, 0, 0],
                    joints=np.zeros(12), hand="xhand_right")
    d = meta.to_dict()
    d["keyframe"] = {"hands": [pose], "object_pose": {"position": np.zeros(3), "quaternion": np.array([1., 0, 0, 0])}}
    d["provenance"] = Provenance("mug_001", "human_prior", np.int64(0), np.int64(0))
    d["grasp_metrics"] = {"q1": np.float32(0.5), "contacts": np.arange(3)}
    m = EpisodeMeta(**d)
    assert m.keyframe["hands"][0]["position"] == pytest.approx([0.1, 0.0, 0.05])
    assert m.provenance == {"object_id": "mug_001", "source": "human_prior", "seed_index": 0, "rng_seed": 0}
    assert json.loads(json.dumps(m.to_dict()))["grasp_metrics"]["contacts"] == [0, 1, 2]


@pytest.mark.parametrize("change, pattern", [
    ({"hands": "three"}, "hands must be one of"),
    ({"seed_source": "random"}, "seed_source 'random' != provenance source"),
    ({"object_id": "bowl_002"}, "provenance object_id 'mug_001' != object_id 'bowl_002'"),
    ({"roles": {"left": "support"}}, r"roles: sides \['left'\] not among hands"),
    ({"phase_boundaries": {"wiggle": 3}}, "unknown phases"),
    ({"hands": "both"}, "keyframe: hand sides"),
    ({"lift_height": float("nan")}, "lift_height must be finite"),
    ({"provenance": {"object_id": "mug_001", "source": "human_prior"}}, "needs keys"),
    ({"grasp_metrics": {"q1": float("inf")}}, "non-finite number"),
])
def test_meta_errors_name_the_field(make_episode, change, pattern):
    _, meta = make_episode("mug_001", 0, 20)
    with pytest.raises(DatasetError, match=pattern):
        EpisodeMeta(**{**meta.to_dict(), **change})


def test_meta_from_dict_refuses_unknown_keys(make_episode):
    _, meta = make_episode("mug_001", 0, 20)
    row = {**meta.to_dict(), "episode_index": 4, "num_frames": 20, "task": "lift the mug"}
    assert EpisodeMeta.from_dict(row) == meta  # dataset row keys are ignored
    with pytest.raises(DatasetError, match=r"unknown keys \['lift_heigth'\]"):
        EpisodeMeta.from_dict({**row, "lift_heigth": 0.1})


def test_check_frames_catches_phase_boundary_mismatch(make_episode):
    frames, meta = make_episode("mug_001", 0, 24, num_points=8)
    meta.phase_boundaries = {**meta.phase_boundaries, "lift": 2}
    with pytest.raises(DatasetError, match="phase_boundaries .* != frames' phases"):
        meta.check_frames(frames)


def test_rejected_row_validation(make_rejected):
    row = check_rejected_row(make_rejected("mug_001", 5))
    assert row["failure"] == "lift_failed" and row["provenance"]["seed_index"] == 5
    with pytest.raises(DatasetError, match="is not a FailureReason"):
        check_rejected_row({**row, "failure": "bad_luck"})
    with pytest.raises(DatasetError, match=r"misses \['stage'\]"):
        check_rejected_row({k: v for k, v in row.items() if k != "stage"})
    with pytest.raises(DatasetError, match="provenance object_id"):
        check_rejected_row({**row, "object_id": "bowl_002"})


def test_features_follow_the_fixed_schema():
    f = lerobot_features(2048)
    assert f["observation.state"]["shape"] == (36,) and f["action"]["dtype"] == "float32"
    assert f["observation.pointcloud"]["shape"] == (2048, 3)
    assert f["observation.pointcloud_segment"]["shape"] == (2048,)
    assert f["phase"] == {"dtype": "int64", "shape": (1,), "names": None}
    with pytest.raises(DatasetError, match="num_points must be >= 1"):
        lerobot_features(0)
