"""``python -m synmandex_data task-eval`` end to end on one object with a tiny budget (slow: refinement,
IK, planning and rollouts in the real envs), its resumability, and saved-episode replays."""
from __future__ import annotations

import json

import numpy as np
import pytest

from synmandex_data.cli import load_config
from synmandex_data.tasks.evaluate import main
from synmandex_envs.tasks.handover import HandoverEnv
from synmandex_envs.tasks.pick_place import PickPlaceEnv

KEYFRAME_STAGE_FAILURES = {"ik_unreachable", "arm_collision", "lift_failed", "slip", "disturbed_before_grasp",
                           "sim_unstable", "single_hand", "transition_unreachable"}


@pytest.mark.slow
def test_task_eval_runs_resumes_and_replays(tmp_path, capsys):
    out = tmp_path / "te"
    overrides = [f"out_dir={out}", "objects.object_ids=[mug_000]", "n_seeds=8", "refine.optimizer.steps=80",
                 "execute.ik.num_seeds=16", "execute.yaws=[0.0,1.5708]", "protocols=[pick_zone,handover_l2r]",
                 "trials_per_object=1", "strips=1"]
    summary = main(load_config("task-eval", overrides))
    obj = json.loads((out / "objects" / "mug_000.json").read_text())
    assert obj["funnel"]["right_grasps"] == 8 and obj["funnel"]["left_grasps"] == 8
    allowed = {"pick_zone": set(PickPlaceEnv.FAILURES), "handover_l2r": set(HandoverEnv.FAILURES)}
    for row in obj["rows"]:
        assert row["protocol"] in allowed and row["object_id"] == "mug_000"
        if not row["keyframe_valid"]:
            assert not row["success"] and row["failure"] in KEYFRAME_STAGE_FAILURES
        else:
            assert row["failure"] in allowed[row["protocol"]] and row["success"] == (row["failure"] == "none")
    table = summary["table"]
    for name, t in table.items():
        rs = [r for r in obj["rows"] if r["protocol"] == name]
        assert t["trials"] == len(rs) and np.isclose(t["success_pct"], 100.0 * np.mean([r["success"] for r in rs]))
    assert (out / "summary.md").read_text().startswith("# task-eval")
    # every valid trial saved its episode (save_episodes=1); each saved protocol got a strip
    saved = sorted(p.name.split("__")[1] for p in (out / "episodes").glob("*.npz"))
    assert saved == sorted(r["protocol"] for r in obj["rows"] if r["keyframe_valid"])
    assert sorted(p.name.split("_mug")[0] for p in (out / "strips").glob("*.png")) == saved
    if saved:
        from synmandex_data.tasks.strips import load_episode, render_episode

        ep = load_episode(next((out / "episodes").glob("*.npz")))
        assert ep["lift_actions"].shape[1] == 36 and ep["meta"]["possession"]["object_id"] == "mug_000"
        frames, labels = render_episode(next((out / "episodes").glob("*.npz")))
        assert labels[0] == "start" and "possession" in labels and labels[-1] == "end"
    # a second run finds the object done and pools the same table
    capsys.readouterr()
    again = main(load_config("task-eval", overrides + ["strips=0"]))
    assert "1 already done" in capsys.readouterr().out and again["table"] == table


@pytest.mark.slow
def test_task_generate_records_successful_trials_as_a_lerobot_dataset(tmp_path):
    from synmandex_data.dataset import check_dataset, read_episode_meta, read_shard_header

    out = tmp_path / "tg"
    summary = main(load_config("task-generate", [
        f"out_dir={out}", "objects.object_ids=[mug_000]", "n_seeds=8", "refine.optimizer.steps=80",
        "execute.ik.num_seeds=16", "protocols=[pick_zone]", "trials_per_object=2", "execute.num_points=256"]))
    rows = json.loads((out / "objects" / "mug_000.json").read_text())["rows"]
    wins = [r for r in rows if r["success"]]
    assert wins, "the mug's pick-and-place trials are expected to succeed with this budget (seed 0)"
    assert read_shard_header(out / "shards" / "mug_000.npz").num_episodes == len(wins)
    info = check_dataset(summary["dataset"], num_points=256)
    assert info.num_episodes == len(wins) and info.tasks == ("put the mug in the target zone",)
    for meta in read_episode_meta(summary["dataset"]):
        ex = meta["extras"]
        assert ex["protocol"] == "pick_zone" and meta["roles"] == {"right": "grasp"} and meta["hands"] == "right"
        bounds = ex["transition_bounds"]
        assert ex["transition_start"] == meta["phase_boundaries"]["hold"] + 16  # after the lift's 16 hold steps
        assert min(bounds.values()) == ex["transition_start"] and max(bounds.values()) < meta["num_frames"]
        assert len(ex["possession"]["qpos"]) == 36
    # the lift part of every recorded episode, replayed in a fresh Lift env, ends in the recorded
    # possession state (not only the env's first rollout: recorded lifts rebuild the scene)
    from synmandex_data.dataset import iter_shard_episodes
    from synmandex_data.tasks.possessions import possession_from_episode

    for frames, meta in iter_shard_episodes(out / "shards" / "mug_000.npz"):
        state = possession_from_episode(frames, meta, upto=meta.extras["transition_start"])
        want = meta.extras["possession"]
        assert state.extras["max_joint_error"] < 1e-3 and np.allclose(state.qpos, want["qpos"], atol=1e-3)
        assert np.linalg.norm(state.object_pose[:3] - np.asarray(want["object_pose"][:3])) < 2e-3
