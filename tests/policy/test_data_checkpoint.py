"""Dataset contract (schema checks, in-memory chunks == LeRobot chunks, statistics) and checkpoints."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from synmandex_policy.checkpoint import FORMAT, CheckpointError, load_policy, read_checkpoint, save_checkpoint
from synmandex_policy.config import make_config
from synmandex_policy.data import (DatasetInfo, DatasetMismatchError, InMemoryChunks, check_compatible, collate,
                                   open_dataset, read_dataset_info, read_episode_objects, stats_arrays)
from synmandex_policy.model import ChunkPolicy
from synmandex_policy.processor import compute_stats


def test_info_and_episode_objects(toy_dataset):
    info = read_dataset_info(toy_dataset)
    assert info.schema_version == "synmandex-dataset/1" and info.num_points == 128 and info.fps == 20
    assert len(info.joint_names) == 36 and info.joint_limits.shape == (36, 2)
    assert read_episode_objects(toy_dataset) == [f"toy_{i:03d}" for i in range(4)]


@pytest.mark.parametrize("override,needle", [({"schema_version": "synmandex-dataset/0"}, "schema"),
                                             ({"num_points": 64}, "observation.pointcloud"),
                                             ({"joint_limits": [[0, 1]] * 35}, "joint")])
def test_bad_dataset_names_the_mismatch(dataset_factory, override, needle):
    root = dataset_factory("bad", episodes=1, frames=4, info_overrides=override)
    with pytest.raises(DatasetMismatchError, match=needle):
        read_dataset_info(root)


def test_check_compatible_names_the_field():
    base = DatasetInfo("synmandex-dataset/1", 20.0, 2048, [f"j{i}" for i in range(36)], np.tile([-1.0, 1.0], (36, 1)))
    other = DatasetInfo.from_dict({**base.to_dict(), "num_points": 1024})
    with pytest.raises(DatasetMismatchError, match="num_points"):
        check_compatible(base, other)
    renamed = DatasetInfo.from_dict({**base.to_dict(), "joint_names": [f"k{i}" for i in range(36)]})
    with pytest.raises(DatasetMismatchError, match="joint_names"):
        check_compatible(base, renamed)


def test_in_memory_chunks_equal_lerobot_chunks(toy_dataset):
    ds, _ = open_dataset(toy_dataset, horizon=16)
    mem = InMemoryChunks(ds, 16)
    assert len(mem) == len(ds) == 4 * 24
    for i in (0, 7, 8, 23, 24, 50, 95):  # episode starts, ends and chunks running past the end
        a, b = ds[i], mem[i]
        assert b["action"].shape == (16, 36) and b["action_is_pad"].shape == (16,)
        for key in ("observation.state", "action", "action_is_pad", "observation.pointcloud_segment"):
            assert torch.equal(torch.as_tensor(a[key]).to(b[key].dtype), b[key]), (i, key)
        torch.testing.assert_close(a["observation.pointcloud"].float(), b["observation.pointcloud"].float())
    assert bool(mem[23]["action_is_pad"][1:].all()) and not bool(mem[23]["action_is_pad"][0])
    batch = collate([mem[0], mem[23]])
    assert batch["observation.pointcloud"].dtype == torch.float32 and batch["action"].shape == (2, 16, 36)


def test_stats_over_training_frames(toy_dataset):
    ds, info = open_dataset(toy_dataset, horizon=16)
    states, actions, clouds = stats_arrays(ds, max_point_frames=10)
    assert states.shape == actions.shape == (96, 36) and clouds.shape == (10, 128, 3)
    stats = compute_stats(states, actions, clouds, info.joint_limits)
    mem = InMemoryChunks(ds, 16)
    np.testing.assert_allclose(stats.action_mean, mem.action.double().mean(0).numpy(), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(stats.action_std, np.maximum(mem.action.double().std(0, correction=0).numpy(), 0.05),
                               rtol=1e-4)


def toy_policy(tiny_policy, name="pointnet"):
    rng = np.random.default_rng(0)
    stats = compute_stats(rng.normal(size=(20, 36)), rng.normal(size=(20, 36)), rng.normal(size=(2, 128, 3)),
                          np.tile([-2.0, 2.0], (36, 1)))
    return ChunkPolicy(make_config(name, **tiny_policy), stats)


def toy_info():
    return DatasetInfo("synmandex-dataset/1", 20.0, 128, [f"j{i}" for i in range(36)], np.tile([-2.0, 2.0], (36, 1)))


def test_checkpoint_round_trip_weights_only(tmp_path, tiny_policy):
    policy = toy_policy(tiny_policy, "scene_only").eval()
    opt = torch.optim.AdamW(policy.parameters(), lr=1e-4)
    policy.loss({"observation.pointcloud": torch.rand(2, 128, 3),
                 "observation.pointcloud_segment": torch.randint(0, 3, (2, 128)),
                 "action": torch.zeros(2, 16, 36)})[0].backward()
    opt.step()
    path = save_checkpoint(tmp_path / "c.pt", policy, toy_info(), {"epoch": 3, "history": [{"loss": 1.5}]}, opt)
    raw = torch.load(path, weights_only=True)  # plain types and tensors only
    assert raw["format"] == FORMAT and "optimizer" in raw
    loaded, info, trainer = load_policy(path)
    assert loaded.config == policy.config and trainer["epoch"] == 3 and info.num_points == 128
    batch = {"observation.pointcloud": torch.rand(1, 128, 3), "observation.pointcloud_segment": torch.randint(0, 3, (1, 128))}
    torch.testing.assert_close(loaded.predict_chunk(batch), policy.predict_chunk(batch))
    torch.testing.assert_close(loaded.normalizer.action_std, policy.normalizer.action_std)


def test_bad_checkpoints_name_the_mismatch(tmp_path, tiny_policy):
    policy = toy_policy(tiny_policy)
    path = save_checkpoint(tmp_path / "c.pt", policy, toy_info())
    payload = read_checkpoint(path)
    cases = {
        "format": ({**payload, "format": "synmandex-policy/0"}, "format"),
        "shape": ({**payload, "model": {**payload["model"], "head.weight": torch.zeros(3, 3)}}, "head.weight"),
        "type": ({**payload, "policy_config": {**payload["policy_config"], "type": "nope"}}, "unknown policy"),
        "keys": ({**payload, "model": {k: v for k, v in payload["model"].items() if k != "head.bias"}}, "head.bias"),
        "dataset": ({**payload, "dataset": {**payload["dataset"], "schema_version": "x"}}, "schema_version"),
    }
    for name, (bad, needle) in cases.items():
        torch.save(bad, tmp_path / f"{name}.pt")
        with pytest.raises(CheckpointError, match=needle):
            load_policy(tmp_path / f"{name}.pt")
    (tmp_path / "junk.pt").write_text(json.dumps({"a": 1}))
    with pytest.raises(CheckpointError, match="weights_only"):
        load_policy(tmp_path / "junk.pt")
    with pytest.raises(CheckpointError, match="does not exist"):
        load_policy(tmp_path / "missing.pt")
