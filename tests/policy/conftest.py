"""Fixtures for the policy tests: tiny SynManDex-schema LeRobot datasets written with ``ledataset``.

A dataset is a set of episodes of a toy "reach the object" task whose actions depend on the point
cloud: each episode places an object blob (segment OBJECT) at a random xy offset ``o`` on a table
(segment TABLE); a robot blob (segment ROBOT) moves from home towards the object over the episode,
and the 36-D action at frame ``t`` is ``a_j = c_j * o_x + d_j * o_y + e_j * t / T`` (rad), so a policy
must read the object's position from the points (and the progress from the robot points).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

FPS = 20
JOINTS = 36
SCHEMA = "synmandex-dataset/1"


def toy_episode(rng: np.random.Generator, frames: int, num_points: int) -> dict[str, np.ndarray]:
    """One toy episode: states, actions ``(T, 36)`` rad, clouds ``(T, N, 3)`` m, segments ``(T, N)``."""
    coeff = np.random.default_rng(1234).uniform(-1, 1, size=(3, JOINTS))  # fixed across episodes
    offset = rng.uniform(-0.1, 0.1, size=2)
    t = np.arange(frames) / max(frames - 1, 1)
    actions = (coeff[0] * offset[0] * 8 + coeff[1] * offset[1] * 8)[None] + coeff[2][None] * t[:, None]
    states = np.concatenate([actions[:1], actions[:-1]], axis=0)
    n_table, n_obj = num_points // 4, num_points // 2
    n_robot = num_points - n_table - n_obj
    clouds, segs = [], []
    for k in range(frames):
        table = np.c_[rng.uniform(-0.4, 0.4, (n_table, 2)), np.zeros(n_table)]
        obj = np.c_[offset + rng.normal(0, 0.02, (n_obj, 2)), rng.uniform(0, 0.08, n_obj)]
        home, goal = np.array([-0.5, 0.0, 0.4]), np.r_[offset, 0.1]
        centre = home + (goal - home) * t[k]
        robot = centre + rng.normal(0, 0.03, (n_robot, 3))
        clouds.append(np.concatenate([table, obj, robot]))
        segs.append(np.r_[np.zeros(n_table), np.ones(n_obj), np.full(n_robot, 2)])
    return {"state": states.astype(np.float32), "action": actions.astype(np.float32),
            "cloud": np.asarray(clouds, dtype=np.float32), "segment": np.asarray(segs, dtype=np.uint8)}


def write_toy_dataset(root: Path, episodes: int = 4, frames: int = 24, num_points: int = 128, seed: int = 0,
                      info_overrides: dict | None = None, joint_names: list[str] | None = None,
                      joint_limits: np.ndarray | None = None, object_ids: list[str] | None = None) -> Path:
    """Write a toy dataset with the SynManDex schema at ``root`` (must not exist) and return ``root``.

    The LeRobot part goes through ``ledataset``; the side tables (``meta/synmandex/info.json`` with the
    keys ``synmandex_data.dataset.check_dataset`` requires, and ``episodes.jsonl`` with one object id
    per episode) are written here. ``info_overrides`` replaces info.json keys (to build bad datasets).
    """
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    from ledataset.datasets.lerobot_dataset import LeRobotDataset

    features = {
        "observation.state": {"dtype": "float32", "shape": (JOINTS,), "names": None},
        "action": {"dtype": "float32", "shape": (JOINTS,), "names": None},
        "observation.pointcloud": {"dtype": "float32", "shape": (num_points, 3), "names": ["point", "xyz"]},
        "observation.pointcloud_segment": {"dtype": "uint8", "shape": (num_points,), "names": None},
        "phase": {"dtype": "int64", "shape": (1,), "names": None},
    }
    repo_id = f"test/{root.name}"
    ds = LeRobotDataset.create(repo_id, fps=FPS, features=features, root=root, use_videos=False)
    rng = np.random.default_rng(seed)
    object_ids = object_ids or [f"toy_{i:03d}" for i in range(episodes)]
    rows = []
    for e in range(episodes):
        ep = toy_episode(rng, frames, num_points)
        for k in range(frames):
            ds.add_frame({"observation.state": ep["state"][k], "action": ep["action"][k],
                          "observation.pointcloud": ep["cloud"][k], "observation.pointcloud_segment": ep["segment"][k],
                          "phase": np.array([min(3, 4 * k // frames)], dtype=np.int64), "task": "lift the object"})
        ds.save_episode()
        rows.append({"episode_index": e, "object_id": object_ids[e % len(object_ids)], "split": "train",
                     "num_frames": frames, "dataset_from_index": e * frames, "dataset_to_index": (e + 1) * frames})
    ds.finalize()
    limits = joint_limits if joint_limits is not None else np.tile([-2.0, 2.0], (JOINTS, 1))
    info = {"schema_version": SCHEMA, "repo_id": repo_id, "fps": FPS, "num_points": num_points,
            "num_episodes": episodes, "num_frames": episodes * frames, "tasks": ["lift the object"],
            "joint_names": joint_names or [f"joint_{i:02d}" for i in range(JOINTS)],
            "joint_limits": np.asarray(limits).tolist(), "segment_names": ["table", "object", "robot"],
            "phase_names": ["approach", "pregrasp", "close", "squeeze", "lift", "hold"]}
    info.update(info_overrides or {})
    side = root / "meta" / "synmandex"
    side.mkdir(parents=True, exist_ok=True)
    (side / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (side / "info.json").write_text(json.dumps(info))
    return root


@pytest.fixture(autouse=True)
def _offline_hf(tmp_path_factory, monkeypatch):
    """Keep LeRobot/HF caches in a tmp dir and the Hub offline for every policy test."""
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    monkeypatch.setenv("WANDB_MODE", "disabled")
    if "HF_HOME" not in os.environ:
        monkeypatch.setenv("HF_HOME", str(tmp_path_factory.getbasetemp() / "hf"))


@pytest.fixture(scope="session")
def toy_dataset(tmp_path_factory) -> Path:
    """A 4-episode x 24-frame toy dataset with 128 points (shared, read-only)."""
    os.environ.setdefault("HF_HOME", str(tmp_path_factory.getbasetemp() / "hf"))
    return write_toy_dataset(tmp_path_factory.mktemp("toy") / "toy_ds")


@pytest.fixture
def dataset_factory(tmp_path):
    """``make(name, **kwargs)`` -> a fresh toy dataset under this test's tmp dir."""

    def make(name: str = "ds", **kwargs) -> Path:
        return write_toy_dataset(tmp_path / name, **kwargs)

    return make


TINY_POLICY = dict(num_points=128, d_model=32, readout_layers=1, num_heads=2, pooled_hidden=64,
                   levels=[dict(npoint=32, radius=0.1, nsample=8, mlp=[16, 16]),
                           dict(npoint=8, radius=0.3, nsample=8, mlp=[32])])
"""A policy small enough for unit tests (128 points, 2 tiny set-abstraction levels)."""


@pytest.fixture
def tiny_policy() -> dict:
    """Field overrides for a tiny policy config (a fresh copy per test)."""
    import copy

    return copy.deepcopy(TINY_POLICY)
