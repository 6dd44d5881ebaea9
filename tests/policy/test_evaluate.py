"""Evaluator: scheduling helpers, demo errors, reports (fast); rollouts in SynManDex-Lift-v0 (slow)."""
from __future__ import annotations

import json
import os
import sys

import numpy as np
import pytest

from synmandex_policy.report import frame_strip, markdown, summarize
from synmandex_policy.rollout import (Demo, EpisodeJob, EpisodeResult, demo_errors, plan_rounds, replay_actor,
                                      seeds_for_objects)


def demo(n=5, yaw=0.0, obj="a", value=0.0) -> Demo:
    return Demo(0, obj, yaw, np.full((n, 36), value), np.full((n, 36), value))


def test_plan_rounds_groups_by_yaw_and_size():
    jobs = [EpisodeJob("a", 0.0), EpisodeJob("b", 0.5), EpisodeJob("c", 0.0), EpisodeJob("d", 0.0)]
    rounds = plan_rounds(jobs, 2)
    assert [[j.object_id for j in r] for r in rounds] == [["a", "c"], ["d"], ["b"]]


def test_seeds_pick_the_wanted_objects():
    from synmandex_envs.tasks.scene_objects import object_for_seed

    pool = [f"obj_{i}" for i in range(7)]
    wanted = ["obj_3", "obj_3", "obj_0", "obj_6"]
    seeds = seeds_for_objects(wanted, pool, start=100)
    assert len(set(seeds)) == 4 and all(s >= 100 for s in seeds)
    assert [object_for_seed(pool, s) for s in seeds] == wanted
    with pytest.raises(ValueError, match="not in the env's object pool"):
        seeds_for_objects(["nope"], pool)


def test_demo_errors_align_steps_and_hold_past_the_end():
    d = Demo(3, "a", 0.0, np.arange(4)[:, None] * np.ones((4, 36)), np.arange(4)[:, None] * np.ones((4, 36)) * 2)
    executed = np.arange(6)[:, None] * np.ones((6, 36))  # steps 4, 5 compare with the demo's last action (3)
    l2, drift = demo_errors(executed, np.full(36, 6.0), d)
    np.testing.assert_allclose(l2, np.mean([0, 0, 0, 0, 1, 2]) * 6.0)  # |x| * sqrt(36)
    np.testing.assert_allclose(drift, 0.0)  # final state vs demo state at step min(6, 3) = 3 -> 6
    assert demo_errors(executed, np.zeros(36), None) == (None, None)


def test_replay_actor_holds_the_last_action():
    jobs = [EpisodeJob("a", demo=demo(3, value=1.0)), EpisodeJob("b", demo=demo(5, value=2.0))]
    act = replay_actor(jobs, num_envs=3, block=4)
    out = act({}, 2, np.ones(3, bool))
    assert out.shape == (3, 4, 36)
    assert np.all(out[0] == 1.0) and np.all(out[1] == 2.0) and np.all(out[2] == 2.0)
    with pytest.raises(ValueError, match="demo"):
        replay_actor([EpisodeJob("a")], 1)


def result(obj, ok, l2=None):
    return EpisodeResult(obj, 0.0, 0, ok, 10, 0.12 if ok else 0.0, l2, l2, None)


def test_summary_and_markdown():
    rs = [result("a", True, 0.2), result("a", False, 0.4), result("b", True)]
    s = summarize(rs)
    assert s["overall"]["success_pct"] == pytest.approx(200 / 3) and s["overall"]["avg_l2_rad"] == pytest.approx(0.3)
    assert [r["object_id"] for r in s["per_object"]] == ["a", "b"] and s["per_object"][1]["avg_l2_rad"] is None
    report = {"policy": "pointnet", "config": {"split": "heldout", "checkpoint": "c.pt", "execute_steps": 8,
                                               "max_steps": 200}, "closed_loop": s, "open_loop": s}
    text = markdown(report)
    assert "| closed loop (receding horizon) | 3 | 66.7 | 0.300 |" in text and "| b | 1 | 100.0 | - |" in text


def test_markdown_of_an_open_loop_only_report():
    s = summarize([result("a", True, 0.0), result("b", False, 0.0)])
    report = {"policy": "pointnet", "config": {"split": "heldout", "checkpoint": "c.pt", "execute_steps": 8,
                                               "max_steps": 200}, "open_loop": s}
    text = markdown(report)
    assert "closed loop (receding" not in text and "| open-loop demo replay | 2 | 50.0 |" in text
    assert "## Per object (open loop)" in text and "| b | 1 | 0.0 |" in text


def test_nothing_to_evaluate_is_refused(tmp_path):
    from synmandex_policy.evaluate import EvalConfig, EvaluationError, evaluate

    with pytest.raises(EvaluationError, match="closed_loop=false needs open_loop=true"):
        evaluate(EvalConfig(checkpoint=str(tmp_path / "none.pt"), out_dir=str(tmp_path / "e"), closed_loop=False))


def test_frame_strip_png(tmp_path):
    frames = [np.full((48, 64, 3), i * 20, np.uint8) for i in range(12)]
    path = frame_strip(frames, "title", tmp_path / "s.png", max_frames=5, height=24)
    from PIL import Image

    img = Image.open(path)
    assert img.size == (5 * 32, 24 + 22)


# --------------------------------------------------------------------------------------------- #
# slow: real rollouts in SynManDex-Lift-v0 through make_vec_env
# --------------------------------------------------------------------------------------------- #
@pytest.fixture(scope="module")
def rest_setup(tmp_path_factory):
    """A toy dataset with the robot's real joint names whose demos hold the rest pose on a train object,
    and an untrained tiny policy fitted on it (its zero-initialized head outputs the mean action = rest)."""
    from synmandex_envs.agents.bimanual_ur5e_xhand import bimanual_rest_qpos
    from synmandex_envs.objects import list_objects
    from synmandex_envs.robots.bimanual import BIMANUAL_JOINT_NAMES

    from synmandex_policy.checkpoint import save_checkpoint
    from synmandex_policy.config import make_config
    from synmandex_policy.data import open_dataset, read_dataset_info
    from synmandex_policy.trainer import TrainConfig, build_policy

    sys.path.insert(0, os.path.dirname(__file__))
    from conftest import TINY_POLICY

    rest = bimanual_rest_qpos().astype(np.float32)
    obj = list_objects("train")[0].object_id
    root2 = tmp_path_factory.mktemp("rest") / "rest_hold"
    write_rest_dataset(root2, rest, obj, list(BIMANUAL_JOINT_NAMES))
    ds, info = open_dataset(root2, 16)
    policy = build_policy(make_config("pointnet", **TINY_POLICY), ds, info, TrainConfig(str(root2), "unused"))
    ckpt = save_checkpoint(tmp_path_factory.mktemp("ck") / "rest.pt", policy.eval(), read_dataset_info(root2))
    return {"root": root2, "ckpt": ckpt, "object": obj, "rest": rest}


def write_rest_dataset(root, rest, obj, names, frames=30, num_points=128):
    """One episode: state = action = the rest pose, toy clouds (only the schema matters here)."""
    from ledataset.datasets.lerobot_dataset import LeRobotDataset

    features = {"observation.state": {"dtype": "float32", "shape": (36,), "names": None},
                "action": {"dtype": "float32", "shape": (36,), "names": None},
                "observation.pointcloud": {"dtype": "float32", "shape": (num_points, 3), "names": ["point", "xyz"]},
                "observation.pointcloud_segment": {"dtype": "uint8", "shape": (num_points,), "names": None},
                "phase": {"dtype": "int64", "shape": (1,), "names": None}}
    ds = LeRobotDataset.create("test/rest", fps=20, features=features, root=root, use_videos=False)
    rng = np.random.default_rng(0)
    for _ in range(frames):
        ds.add_frame({"observation.state": rest, "action": rest,
                      "observation.pointcloud": rng.uniform(-0.5, 0.5, (num_points, 3)).astype(np.float32),
                      "observation.pointcloud_segment": rng.integers(0, 3, num_points).astype(np.uint8),
                      "phase": np.array([0]), "task": "hold"})
    ds.save_episode()
    ds.finalize()
    info = {"schema_version": "synmandex-dataset/1", "repo_id": "test/rest", "fps": 20, "num_points": num_points,
            "num_episodes": 1, "num_frames": frames, "tasks": ["hold"], "joint_names": names,
            "joint_limits": np.tile([-6.3, 6.3], (36, 1)).tolist(), "segment_names": ["table", "object", "robot"],
            "phase_names": ["approach", "pregrasp", "close", "squeeze", "lift", "hold"]}
    (root / "meta" / "synmandex").mkdir(parents=True, exist_ok=True)
    (root / "meta" / "synmandex" / "episodes.jsonl").write_text(json.dumps(
        {"episode_index": 0, "object_id": obj, "extras": {"object_yaw": 0.0}}) + "\n")
    (root / "meta" / "synmandex" / "info.json").write_text(json.dumps(info))


@pytest.mark.slow
def test_closed_and_open_loop_in_the_lift_env(rest_setup, tmp_path):
    from synmandex_policy.evaluate import EvalConfig, evaluate

    cfg = EvalConfig(checkpoint=str(rest_setup["ckpt"]), out_dir=str(tmp_path / "eval"), split="seen",
                     object_ids=[rest_setup["object"]], episodes_per_yaw=2, num_envs=2, execute_steps=4, max_steps=12,
                     reference_dataset=str(rest_setup["root"]), open_loop=True, open_loop_hold_steps=2, strips=1,
                     strip_every=4)
    report = evaluate(cfg)
    closed, opened = report["closed_loop"], report["open_loop"]
    assert closed["overall"]["episodes"] == 2 and opened["overall"]["episodes"] == 1
    # holding the rest pose lifts nothing; the policy's mean action is the rest pose (float32 round-off)
    assert closed["overall"]["success_pct"] == 0.0 and opened["overall"]["success_pct"] == 0.0
    assert closed["overall"]["avg_l2_rad"] < 1e-4 and opened["overall"]["avg_l2_rad"] == 0.0
    assert all(e["steps"] == 12 for e in closed["episodes"]) and opened["episodes"][0]["steps"] == 32
    # the PD drives hold the rest pose: small terminal drift against the demo's (rest) state
    assert opened["overall"]["drift_rad"] < 0.05 and closed["overall"]["drift_rad"] < 0.05
    out = tmp_path / "eval"
    assert json.loads((out / "eval.json").read_text())["policy"] == "pointnet"
    assert "open-loop demo replay" in (out / "eval.md").read_text()
    assert len(report["strips"]) == 1 and os.path.getsize(report["strips"][0]) > 1000
