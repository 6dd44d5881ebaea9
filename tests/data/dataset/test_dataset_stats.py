"""benchmarks/dataset_stats.py on a tiny LeRobot dataset built from synthetic generator episodes."""
from __future__ import annotations

import dataclasses
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from synmandex_data.dataset import build_lerobot_dataset, make_keyframe, read_episode_meta, shard_path, write_shard

pytestmark = [
    pytest.mark.slow,  # building the dataset imports ledataset (> 10 s here)
    pytest.mark.filterwarnings("ignore:Conversion of an array with ndim > 0 to a scalar:DeprecationWarning"),
]

SCRIPT = Path(__file__).resolve().parents[3] / "benchmarks" / "dataset_stats.py"
N = 64
LENGTHS = {"mug_001": [20, 40], "bowl_002": [27]}
RX90 = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]  # wxyz: +90 deg about x
HALF = np.array([0.01, 0.015, 0.02])  # the test box's half extents (m)


def _load_script():
    spec = importlib.util.spec_from_file_location("dataset_stats", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses resolve string annotations through sys.modules
    spec.loader.exec_module(mod)
    return mod


def _box_gap(p: np.ndarray) -> np.ndarray:
    """Unsigned distance (m) of points (n, 3) to the surface of the centred box with half extents HALF."""
    q = np.abs(p) - HALF
    return np.abs(np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0))


@pytest.fixture(scope="module")
def built(tmp_path_factory, make_episode):
    """Three episodes; the second mug episode's hand = the first's turned +90 deg about the object x."""
    import datasets.config

    base = tmp_path_factory.mktemp("stats")
    pairs = {obj: [make_episode(obj, i, T, num_points=N) for i, T in enumerate(lengths)]
             for obj, lengths in LENGTHS.items()}
    (f0, m0), (f1, m1) = pairs["mug_001"]
    hand = dict(m0.keyframe["hands"][0])
    turned = {**hand, "quaternion": RX90}
    kf = m1.keyframe["object_pose"]
    pairs["mug_001"][1] = (f1, dataclasses.replace(m1, keyframe=make_keyframe([turned], kf["position"],
                                                                              kf["quaternion"])))
    shards = [write_shard(shard_path(base / "shards", obj), eps, [], {"object_id": obj}) for obj, eps in pairs.items()]
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(datasets.config, "HF_DATASETS_CACHE", base / "hf_cache")
        root = build_lerobot_dataset(shards, base / "dataset", "synmandex/test-stats", fps=20, num_points=N, info={})
    frames = {(m.object_id, m.provenance["seed_index"]): f for eps in pairs.values() for f, m in eps}
    ordered = [frames[(r["object_id"], r["provenance"]["seed_index"])] for r in read_episode_meta(root)]
    return {"root": root, "frames": ordered, "mod": _load_script()}


def test_coverage_and_lengths(built):
    st = built["mod"].dataset_stats(built["root"])
    assert (st["episodes"], st["objects"], st["classes"]) == (3, 2, 1)
    assert st["demos_per_object"] == {"mean": 1.5, "min": 1, "max": 2}
    assert st["frames"]["mean"] == pytest.approx(29.0) and (st["frames"]["min"], st["frames"]["max"]) == (20, 40)
    assert st["per_object"]["mug_001"]["demos"] == 2 and st["per_object"]["bowl_002"]["modes"] == 1


def test_approach_turns_with_the_hand(built):
    """The turned demo's approach is the first one's turned by the same rotation (object frame), its
    tilt is measured from world -z, and the pairwise angle / mode count of the object follow."""
    mod = built["mod"]
    rows = read_episode_meta(built["root"])
    g = {(r.object_id, r.num_frames): r for r in mod.grasp_rows(rows)}
    n0, n1 = np.array(g[("mug_001", 20)].approach), np.array(g[("mug_001", 40)].approach)
    rot = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float)  # +90 deg about x
    np.testing.assert_allclose(n1, rot @ n0, atol=1e-6)
    expected_tilt = np.degrees(np.arccos(np.clip(-(rot @ n0)[2], -1, 1)))
    assert g[("mug_001", 40)].tilt_deg == pytest.approx(expected_tilt, abs=1e-4)
    pair = np.degrees(np.arccos(np.clip(n0 @ n1, -1, 1)))
    obj = mod.per_object(list(g.values()), mode_deg=45.0)["mug_001"]
    assert obj["pair_deg_mean"] == pytest.approx(pair, abs=1e-4)
    assert obj["modes"] == (1 if pair <= 45.0 else 2)
    assert mod.per_object(list(g.values()), mode_deg=pair + 1.0)["mug_001"]["modes"] == 1


def test_action_figures_stay_within_episodes(built):
    """Step increments, second differences and chunk motions never pair frames of two episodes."""
    st = built["mod"].action_stats(built["root"], horizon=16)
    a = [f.action.astype(np.float32).astype(np.float64) for f in built["frames"]]
    q = [f.state.astype(np.float32).astype(np.float64) for f in built["frames"]]
    step = np.concatenate([np.linalg.norm(np.diff(x, axis=0), axis=1) for x in a])
    jerk = np.concatenate([np.linalg.norm(x[2:] - 2 * x[1:-1] + x[:-2], axis=1) for x in a])
    chunk = np.concatenate([np.linalg.norm(x[15:] - s[:-15], axis=1) for x, s in zip(a, q)])
    allv = np.concatenate(a)
    assert st["frames"] == len(allv) == 87
    assert st["step_mean"] == pytest.approx(step.mean(), rel=1e-6)
    assert st["jerk_mean"] == pytest.approx(jerk.mean(), rel=1e-6)
    assert st["chunk_motion_mean"] == pytest.approx(chunk.mean(), rel=1e-6)
    assert st["std_mean"] == pytest.approx(allv.std(axis=0).mean(), rel=1e-6)
    assert st["lead_mean"] == pytest.approx(np.linalg.norm(allv - np.concatenate(q), axis=1).mean(), rel=1e-6)


def test_contacts_against_a_box(built):
    """Region gaps = the nearest pad's distance to a box's surface (closed form); palm gap and the
    touching-region count in the grasp rows follow from them."""
    import trimesh

    from synmandex_data.metrics.descriptors import hand_batch
    from synmandex_data.records import HandPose

    mod = built["mod"]
    rows = read_episode_meta(built["root"])
    box = trimesh.creation.box(extents=2 * HALF)
    batch = hand_batch([HandPose.from_dict(r["keyframe"]["hands"][0]) for r in rows])
    gaps = mod.region_gaps(batch, [r["object_id"] for r in rows], lambda oid: box)
    for i in range(len(rows)):
        d = _box_gap(batch.pads[i])
        want = [d[batch.pad_regions == k].min() for k in range(len(mod.REGIONS))]
        np.testing.assert_allclose(gaps[i], want, atol=1e-7)
    touch = float(np.median(gaps))  # some regions in, some out
    g = mod.grasp_rows(rows, lambda oid: box, touch_m=touch)
    assert [x.palm_gap_m for x in g] == pytest.approx(list(gaps[:, mod.PALM]), abs=1e-9)
    assert [x.touching_regions for x in g] == [int((row < touch).sum()) for row in gaps]
    assert all(x.touching_regions == -1 for x in mod.grasp_rows(rows))
