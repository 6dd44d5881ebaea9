"""Per-object shards: lossless round trip, atomic writes, consistency checks."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_data.dataset import (DatasetError, read_shard, read_shard_header, shard_path, write_shard)


def _assert_frames_close(a, b):
    for name in ("state", "action", "points", "segments", "phase"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        np.testing.assert_allclose(x, y, rtol=1e-7, atol=0, err_msg=name)
    assert a.task == b.task


def test_shard_round_trip(tmp_path, make_episode, make_rejected):
    eps = [make_episode("mug_001", i, 20 + 5 * i, num_points=32) for i in range(3)]
    rej = [make_rejected("mug_001", 9), make_rejected("mug_001", 10, "ik_unreachable")]
    extra = {"object_id": "mug_001", "funnel": {"candidates": 12, "fc": 5}, "seconds": np.float64(3.5)}
    path = write_shard(shard_path(tmp_path, "mug_001"), eps, rej, extra)
    assert path == tmp_path / "mug_001.npz"
    shard = read_shard(path)
    assert shard.object_id == "mug_001" and len(shard.episodes) == 3
    for (f0, m0), (f1, m1) in zip(eps, shard.episodes):
        _assert_frames_close(f0, f1)
        assert m0 == m1
    assert [r["failure"] for r in shard.rejected] == ["lift_failed", "ik_unreachable"]
    assert shard.rejected[1]["provenance"]["seed_index"] == 10 and shard.rejected[0]["lift_height"] == 0.031
    assert shard.extra == {"object_id": "mug_001", "funnel": {"candidates": 12, "fc": 5}, "seconds": 3.5}
    header = read_shard_header(path)
    assert header.num_frames == [20, 25, 30] and header.num_points == [32, 32, 32]
    assert header.metas[2] == eps[2][1].to_dict() and header.tasks == ["lift the mug"] * 3


def test_object_with_nothing_admitted_still_leaves_a_shard(tmp_path, make_rejected):
    path = write_shard(tmp_path / "bowl_002.npz", [], [make_rejected("bowl_002", 0)], {"object_id": "bowl_002"})
    shard = read_shard(path)
    assert shard.episodes == [] and len(shard.rejected) == 1


def test_failed_write_keeps_the_old_shard_and_no_temp_file(tmp_path, make_episode, monkeypatch):
    path = tmp_path / "mug_001.npz"
    write_shard(path, [make_episode("mug_001", 0, 20, num_points=8)], [], {"object_id": "mug_001"})
    before = path.read_bytes()

    def _dies_mid_write(f, **arrays):
        f.write(b"half a zip")
        raise KeyboardInterrupt  # like a kill arriving during the write

    monkeypatch.setattr(np, "savez_compressed", _dies_mid_write)
    with pytest.raises(KeyboardInterrupt):
        write_shard(path, [make_episode("mug_001", 1, 30, num_points=8)], [], {"object_id": "mug_001"})
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mug_001.npz"]
    assert read_shard(path).episodes[0][0].num_frames == 20


def test_shard_consistency_errors(tmp_path, make_episode, make_rejected):
    ep = make_episode("mug_001", 0, 20, num_points=8)
    with pytest.raises(DatasetError, match=r"extra\['object_id'\] \(str\) is required"):
        write_shard(tmp_path / "a.npz", [ep], [], {})
    with pytest.raises(DatasetError, match="episode 0 is of 'mug_001', shard is of 'bowl_002'"):
        write_shard(tmp_path / "a.npz", [ep], [], {"object_id": "bowl_002"})
    with pytest.raises(DatasetError, match="rejected row of 'bowl_002' in shard of 'mug_001'"):
        write_shard(tmp_path / "a.npz", [ep], [make_rejected("bowl_002", 1)], {"object_id": "mug_001"})
    other = make_episode("mug_001", 1, 20, num_points=16)
    with pytest.raises(DatasetError, match="episode 1 has 16 points, episode 0 has 8"):
        write_shard(tmp_path / "a.npz", [ep, other], [], {"object_id": "mug_001"})
    with pytest.raises(DatasetError, match=r"must be a \(EpisodeFrames, EpisodeMeta\) tuple"):
        write_shard(tmp_path / "a.npz", [ep[0]], [], {"object_id": "mug_001"})
    ep[1].phase_boundaries = {"approach": 0}
    with pytest.raises(DatasetError, match="phase_boundaries"):
        write_shard(tmp_path / "a.npz", [ep], [], {"object_id": "mug_001"})
    assert not (tmp_path / "a.npz").exists()


def test_unreadable_shards_raise_named_errors(tmp_path):
    bad = tmp_path / "broken.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(DatasetError, match="cannot read shard .*broken.npz"):
        read_shard(bad)
    plain = tmp_path / "plain.npz"
    np.savez(plain, x=np.zeros(3))
    with pytest.raises(DatasetError, match="not a SynManDex shard"):
        read_shard_header(plain)
    with pytest.raises(DatasetError, match="not usable as a shard file name"):
        shard_path(tmp_path, "../escape")
