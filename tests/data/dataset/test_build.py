"""Shards -> LeRobot v3 dataset through ledataset, read back by the real loader (offline)."""
from __future__ import annotations

import json
import shutil
import socket

import numpy as np
import pytest
import torch

from synmandex_data.dataset import (DatasetError, EpisodeMeta, build_lerobot_dataset, check_dataset, open_dataset,
                                    read_episode_meta, read_frames, read_info, read_rejected, read_shard,
                                    shard_path, write_shard)

pytestmark = [
    pytest.mark.slow,  # importing ledataset + the robot package alone takes > 10 s here
    # ledataset stores a (1,)-shaped feature ("phase") as a scalar column and calls int() on each
    # (1,) array; numpy 2.2 deprecates that (a library issue, harmless here).
    pytest.mark.filterwarnings("ignore:Conversion of an array with ndim > 0 to a scalar:DeprecationWarning"),
]

REPO_ID = "synmandex/test-tiny"
N = 64
FRAMES = {"mug_001": [20, 40], "bowl_002": [27], "cup_003": []}  # cup_003: nothing admitted


class _Guard:
    def __init__(self):
        self.attempts = []

    def __call__(self, *args, **kwargs):
        self.attempts.append(args[1:2] or args[:1])
        raise OSError("network access attempted")


def _guarded(mp: pytest.MonkeyPatch) -> _Guard:
    guard = _Guard()
    for owner, name in ((socket.socket, "connect"), (socket.socket, "connect_ex"), (socket, "getaddrinfo"),
                        (socket, "create_connection")):
        mp.setattr(owner, name, guard)
    return guard


def _write_shards(folder, make_episode, make_rejected, frames=FRAMES):
    paths = []
    for k, (obj, lengths) in enumerate(frames.items()):
        eps = [make_episode(obj, i, T, num_points=N, hands="both" if obj == "bowl_002" else "right")
               for i, T in enumerate(lengths)]
        rej = [make_rejected(obj, 100 + k), make_rejected(obj, 101 + k, "ik_unreachable")]
        paths.append(write_shard(shard_path(folder, obj), eps, rej, {"object_id": obj, "funnel": {"ik": k}}))
    return paths


@pytest.fixture(scope="module")
def built(tmp_path_factory, make_episode, make_rejected):
    """The tiny dataset, built and opened with every socket refused (the guard stays on for the
    module's tests); also its shards and the refused attempts. The Arrow cache goes to a temp dir."""
    base = tmp_path_factory.mktemp("ds")
    with pytest.MonkeyPatch.context() as mp:
        import datasets.config

        mp.setattr(datasets.config, "HF_DATASETS_CACHE", base / "hf_cache")  # keep the Arrow cache here
        guard = _guarded(mp)
        shards = _write_shards(base / "shards", make_episode, make_rejected)
        info = {"generator_config": {"seeds_per_object": 8, "out": base / "dataset"},
                "funnel": {"candidates": 30, "lift": 3}}
        root = build_lerobot_dataset(reversed(shards), base / "dataset", REPO_ID, fps=20, num_points=N, info=info)
        ds = open_dataset(root)
        yield {"base": base, "root": root, "shards": shards, "attempts": guard.attempts, "ds": ds, "mp": mp}


def _episodes_in_order(shards):
    """The (frames, meta) pairs in dataset order: shards by object id, episodes as written."""
    by_id = sorted((read_shard(p) for p in shards), key=lambda s: s.object_id)
    return [pair for s in by_id for pair in s.episodes]


def test_build_is_offline(built):
    assert built["attempts"] == []


def test_plain_lerobot_loader_returns_what_was_written(built):
    from ledataset.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(REPO_ID, root=built["root"])
    pairs = _episodes_in_order(built["shards"])
    assert ds.num_episodes == 3 and len(ds) == sum(f.num_frames for f, _ in pairs) == 87
    k = 0
    for ep, (frames, _) in enumerate(pairs):
        for t in range(frames.num_frames):
            item = ds[k]
            assert item["episode_index"].item() == ep and item["frame_index"].item() == t
            np.testing.assert_allclose(item["observation.state"].numpy(), frames.state[t], rtol=1e-6)
            np.testing.assert_allclose(item["action"].numpy(), frames.action[t], rtol=1e-6)
            assert item["observation.pointcloud"].dtype == torch.float32
            np.testing.assert_allclose(item["observation.pointcloud"].numpy(), frames.points[t], rtol=1e-6)
            np.testing.assert_array_equal(item["observation.pointcloud_segment"].numpy(), frames.segments[t])
            assert item["phase"].item() == frames.phase[t] and item["task"] == "lift the mug"
            k += 1


def test_read_frames_matches_the_lerobot_loader(built):
    from ledataset.datasets.lerobot_dataset import LeRobotDataset

    arrays = read_frames(built["root"])
    ds = LeRobotDataset(REPO_ID, root=built["root"])
    assert arrays["observation.pointcloud"].shape == (87, N, 3) and arrays["observation.pointcloud"].dtype == np.float32
    assert arrays["index"].tolist() == list(range(87))
    for k in (0, 19, 20, 59, 60, 86):
        item = ds[k]
        for name, arr in arrays.items():
            np.testing.assert_allclose(arr[k], item[name].numpy(), rtol=1e-7, err_msg=f"{name}[{k}]")


def test_action_chunks_pad_at_episode_ends(built):
    ds, pairs = built["ds"], _episodes_in_order(built["shards"])
    start = 0
    for frames, _ in pairs:
        T = frames.num_frames
        for t in (0, T - 16, T - 5, T - 1):
            item = ds[start + t]
            assert item["action"].shape == (16, 36) and item["action_is_pad"].shape == (16,)
            valid = min(16, T - t)
            assert item["action_is_pad"].tolist() == [False] * valid + [True] * (16 - valid)
            want = frames.action[np.minimum(np.arange(t, t + 16), T - 1)]  # padding repeats the last action
            np.testing.assert_allclose(item["action"].numpy(), want, rtol=1e-6)
        start += T
    batch = next(iter(torch.utils.data.DataLoader(ds, batch_size=8, shuffle=False)))
    assert batch["action"].shape == (8, 16, 36) and batch["action_is_pad"].dtype == torch.bool
    assert batch["observation.pointcloud"].shape == (8, N, 3) and batch["observation.pointcloud"].dtype == torch.float32
    assert batch["observation.pointcloud_segment"].dtype == torch.int64 and batch["phase"].shape == (8,)


def test_side_tables_round_trip(built):
    from synmandex_envs.observations import Segment
    from synmandex_envs.robots.bimanual import BIMANUAL_JOINT_NAMES

    root, pairs = built["root"], _episodes_in_order(built["shards"])
    rows = read_episode_meta(root)
    assert [r["episode_index"] for r in rows] == [0, 1, 2]
    assert [EpisodeMeta.from_dict(r) for r in rows] == [m for _, m in pairs]
    assert [r["object_id"] for r in rows] == ["bowl_002", "mug_001", "mug_001"]
    lr_eps = built["ds"].meta.episodes
    assert [(r["dataset_from_index"], r["dataset_to_index"], r["num_frames"]) for r in rows] == \
        [(e["dataset_from_index"], e["dataset_to_index"], e["length"]) for e in lr_eps]
    rejected = read_rejected(root)
    assert [(r["object_id"], r["failure"]) for r in rejected] == [
        ("bowl_002", "lift_failed"), ("bowl_002", "ik_unreachable"), ("cup_003", "lift_failed"),
        ("cup_003", "ik_unreachable"), ("mug_001", "lift_failed"), ("mug_001", "ik_unreachable")]
    assert rejected[0]["provenance"]["seed_index"] == 101 and rejected[0]["lift_height"] == 0.031
    info = read_info(root)
    assert info["joint_names"] == list(BIMANUAL_JOINT_NAMES) and np.asarray(info["joint_limits"]).shape == (36, 2)
    assert info["segment_names"] == [s.name.lower() for s in sorted(Segment, key=int)]
    assert info["generator_config"] == {"seeds_per_object": 8, "out": str(root)} and info["funnel"]["lift"] == 3
    assert info["objects"] == ["bowl_002", "cup_003", "mug_001"] and info["num_frames"] == 87
    assert info["counts"]["rejected_by_failure"] == {"ik_unreachable": 3, "lift_failed": 3}
    assert info["counts"]["episodes_by_hands"] == {"both": 1, "right": 2}
    di = check_dataset(root, num_points=N, fps=20)
    assert (di.repo_id, di.num_episodes, di.num_points, di.tasks) == (REPO_ID, 3, N, ("lift the mug",))
    assert di.joint_limits.shape == (36, 2) and np.all(di.joint_limits[:, 0] <= di.joint_limits[:, 1])


def _decoded(root):
    """Every parquet file of the dataset, decoded column by column (numeric -> numpy, else lists)."""
    import pyarrow.parquet as pq

    out = {}
    for path in sorted(root.rglob("*.parquet")):
        table = pq.read_table(path)
        cols = {}
        for c in table.column_names:
            values = table.column(c).to_pylist()
            try:
                arr = np.array(values)
                cols[c] = arr if arr.dtype.kind in "fiub" else values
            except ValueError:  # ragged lists (e.g. per-episode task lists)
                cols[c] = values
        out[str(path.relative_to(root))] = cols
    return out


def test_rebuild_from_the_same_shards_is_identical(built, tmp_path):
    # Shards handed over in another order (as a resumed run lists them): the same dataset.
    shards = [built["shards"][i] for i in (1, 2, 0)]
    again = build_lerobot_dataset(shards, tmp_path / "again", REPO_ID, fps=20, num_points=N,
                                  info={"generator_config": {"seeds_per_object": 8, "out": built["root"]},
                                        "funnel": {"candidates": 30, "lift": 3}})
    a, b = _decoded(built["root"]), _decoded(again)
    assert sorted(a) == sorted(b) and len(a) >= 2
    for name in a:
        assert sorted(a[name]) == sorted(b[name]), name
        for col in a[name]:
            x, y = a[name][col], b[name][col]
            if isinstance(x, np.ndarray):
                assert isinstance(y, np.ndarray) and x.shape == y.shape, (name, col)
                np.testing.assert_allclose(x.astype(float), y.astype(float), rtol=1e-12, err_msg=f"{name}:{col}")
            else:
                assert x == y, (name, col)
    for side in ("meta/synmandex/episodes.jsonl", "meta/synmandex/rejected.jsonl", "meta/synmandex/info.json",
                 "meta/info.json"):
        assert (built["root"] / side).read_text() == (again / side).read_text(), side


def test_rebuild_replaces_an_older_build(built, tmp_path, make_episode):
    root = tmp_path / "ds"
    build_lerobot_dataset(built["shards"], root, REPO_ID, num_points=N, info={})
    assert open_dataset(root, cache_dir=tmp_path / "cache").num_episodes == 3
    new = write_shard(tmp_path / "new" / "pan_004.npz", [make_episode("pan_004", 0, 18, num_points=N, rng_seed=5)],
                      [], {"object_id": "pan_004"})
    build_lerobot_dataset([new], root, REPO_ID, num_points=N, info={})
    ds = open_dataset(root, cache_dir=tmp_path / "cache")  # same path, same cache: must not serve stale frames
    frames = read_shard(new).episodes[0][0]
    assert ds.num_episodes == 1 and len(ds) == 18
    np.testing.assert_allclose(ds[17]["observation.state"].numpy(), frames.state[17], rtol=1e-6)
    assert [r["object_id"] for r in read_episode_meta(root)] == ["pan_004"] and read_rejected(root) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "ds", "new"]  # no temp folders left


def test_build_refuses_a_foreign_folder_and_bad_input(built, tmp_path, make_episode):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    with pytest.raises(DatasetError, match="not a SynManDex dataset; refusing to replace it"):
        build_lerobot_dataset(built["shards"], foreign, REPO_ID, num_points=N)
    assert (foreign / "notes.txt").read_text() == "keep me"
    with pytest.raises(DatasetError, match="episode 0 has 64 points per frame, the dataset has 2048"):
        build_lerobot_dataset(built["shards"], tmp_path / "x", REPO_ID)
    with pytest.raises(DatasetError, match="object 'mug_001' appears in two shards"):
        dup = shutil.copy(built["shards"][0], tmp_path / "copy.npz")
        build_lerobot_dataset([built["shards"][0], dup], tmp_path / "x", REPO_ID, num_points=N)
    with pytest.raises(DatasetError, match="no admitted episodes"):
        build_lerobot_dataset([built["shards"][2]], tmp_path / "x", REPO_ID, num_points=N)
    with pytest.raises(DatasetError, match=r"info keys \['fps'\] are written by the builder"):
        build_lerobot_dataset(built["shards"], tmp_path / "x", REPO_ID, num_points=N, info={"fps": 30})
    assert not (tmp_path / "x").exists()


def _edit_json(path, fn):
    d = json.loads(path.read_text())
    fn(d)
    path.write_text(json.dumps(d))


@pytest.mark.parametrize("file, edit, pattern", [
    ("meta/synmandex/info.json", lambda d: d.update(schema_version="synmandex-dataset/0"),
     "schema version 'synmandex-dataset/0', this code reads 'synmandex-dataset/1'"),
    ("meta/info.json", lambda d: d["features"].pop("observation.pointcloud"), "feature 'observation.pointcloud' missing"),
    ("meta/info.json", lambda d: d["features"]["action"].update(shape=[35]), r"feature 'action' has shape \(35,\)"),
    ("meta/info.json", lambda d: d["features"]["observation.pointcloud_segment"].update(dtype="int64"),
     "feature 'observation.pointcloud_segment' has dtype 'int64', expected 'uint8'"),
    ("meta/info.json", lambda d: d.update(total_episodes=4), "LeRobot total_episodes is 4, expected 3"),
    ("meta/synmandex/info.json", lambda d: d.update(joint_names=d["joint_names"][:35]), "joint table has 35 names"),
    ("meta/synmandex/info.json", lambda d: d.pop("segment_names"), r"misses keys \['segment_names'\]"),
])
def test_check_dataset_names_the_mismatch(built, tmp_path, file, edit, pattern):
    root = shutil.copytree(built["root"], tmp_path / "copy")
    _edit_json(root / file, edit)
    with pytest.raises(DatasetError, match=pattern):
        check_dataset(root)


def test_check_dataset_expectations_and_missing_files(built, tmp_path):
    with pytest.raises(DatasetError, match="num_points is 64, expected 2048"):
        check_dataset(built["root"], num_points=2048)
    with pytest.raises(DatasetError, match="fps is 20, expected 30"):
        check_dataset(built["root"], fps=30)
    with pytest.raises(DatasetError, match="missing .*meta/synmandex/info.json"):
        check_dataset(tmp_path)


def test_broken_folder_fails_locally_without_trying_the_hub(built, tmp_path, monkeypatch):
    root = shutil.copytree(built["root"], tmp_path / "broken")
    for p in (root / "data").rglob("*.parquet"):
        p.unlink()
    import huggingface_hub.constants

    # Lift the test command's offline setting: the library itself would now go to the Hub ...
    monkeypatch.delenv("HF_HUB_OFFLINE", raising=False)
    monkeypatch.setattr(huggingface_hub.constants, "HF_HUB_OFFLINE", False)
    guard = _guarded(monkeypatch)
    from ledataset.datasets.lerobot_dataset import LeRobotDataset

    with pytest.raises(Exception):
        LeRobotDataset(REPO_ID, root=root)
    assert guard.attempts, "the guard should have seen the library's Hub fall-back"
    guard.attempts.clear()
    # ... while open_dataset stops at the schema check, and hub_offline blocks a fall-back anyway.
    with pytest.raises(DatasetError, match="no data/ or meta/episodes/ parquet files"):
        open_dataset(root)
    assert guard.attempts == []
    from synmandex_data.dataset.offline import hub_offline

    with hub_offline(), pytest.raises(Exception) as err:
        LeRobotDataset(REPO_ID, root=root)
    assert guard.attempts == [] and "offline" in repr(err.value).lower()
