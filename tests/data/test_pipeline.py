"""``python -m synmandex_data generate`` end to end on two small manifest objects (real refinement,
IK, OMPL approach, SAPIEN rollouts, LeRobot v3 writing): the dataset loads in the real loader with
16-step action chunks, a SIGKILLed run resumed ends with the same dataset as an uninterrupted one,
and executor=ray gives the same shards as the local pool."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
OBJECTS = ["apple_000", "can_000"]
SMALL = ["objects.object_ids=[" + ",".join(OBJECTS) + "]", "n_seeds=8", "refine.optimizer.steps=80",
         "execute.max_rollouts=2", "execute.ik.num_seeds=16", "execute.num_points=256", "strips=1"]


def _env(tmp_root: Path) -> dict:
    env = dict(os.environ)
    env.update(HF_HUB_OFFLINE="1", HF_HOME=str(tmp_root / "hf"), WANDB_MODE="disabled")
    return env


def _generate(out: Path, *extra: str, wait: bool = True) -> subprocess.Popen | subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "synmandex_data", "generate", f"out_dir={out}", *SMALL, *extra]
    if wait:
        return subprocess.run(cmd, cwd=REPO, env=_env(out.parent), capture_output=True, text=True, timeout=1800)
    return subprocess.Popen(cmd, cwd=REPO, env=_env(out.parent), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _dataset_arrays(root: Path) -> dict[str, np.ndarray]:
    import pyarrow.parquet as pq

    tables = [pq.read_table(p) for p in sorted((root / "data").rglob("*.parquet"))]
    out = {}
    for name in ("observation.state", "action", "episode_index", "frame_index"):
        out[name] = np.concatenate([np.asarray(t.column(name).to_pylist(), dtype=np.float64) for t in tables])
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("gen") / "reference"
    res = _generate(out)
    assert res.returncode == 0, res.stderr[-3000:]
    return out


def test_generate_writes_a_loadable_dataset_and_summary(reference, tmp_path):
    from synmandex_data.dataset import check_dataset, open_dataset, read_episode_meta, read_rejected

    summary = json.loads((reference / "summary.json").read_text())
    counts = summary["funnel"]["counts"]
    assert counts["candidates"] == 8 * len(OBJECTS)
    assert counts["executed"] <= 2 * len(OBJECTS)
    assert counts["lift"] == summary["episodes"] >= 1
    for name in ("summary.md", "funnel.png"):
        assert (reference / name).stat().st_size > 0
    assert list((reference / "strips").glob("*.png"))
    root = reference / "dataset"
    check_dataset(root)
    metas = read_episode_meta(root)
    assert len(metas) == counts["lift"]
    assert all(m["lift_height"] > 0.10 for m in metas)
    assert {r["failure"] for r in read_rejected(root)} <= {
        "penetration", "no_force_closure", "too_few_contacts", "table_collision", "self_collision", "ik_unreachable",
        "arm_collision", "lift_failed", "slip", "disturbed_before_grasp", "sim_unstable", "floating_unstable"}
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    ds = open_dataset(root, horizon=16, cache_dir=tmp_path / "cache")
    item = ds[0]
    assert tuple(item["action"].shape) == (16, 36)
    assert tuple(item["observation.pointcloud"].shape) == (256, 3)
    assert item["action_is_pad"].shape[0] == 16
    # the stored actions are the plan's absolute joint targets: inside the robot's joint limits
    info = json.loads((root / "meta" / "synmandex" / "info.json").read_text())
    lim = np.asarray(info["joint_limits"])
    act = _dataset_arrays(root)["action"]
    assert np.all(act >= lim[:, 0] - 1e-5) and np.all(act <= lim[:, 1] + 1e-5)


def test_sigkill_then_resume_gives_the_same_dataset(reference, tmp_path):
    out = tmp_path / "killed"
    proc = _generate(out, wait=False)
    shards = out / "shards"
    deadline = time.time() + 1500
    while time.time() < deadline and not list(shards.glob("*.npz")) and proc.poll() is None:
        time.sleep(0.5)
    assert proc.poll() is None, "the run ended before it could be killed: make the test run longer"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished = sorted(p.name for p in shards.glob("*.npz"))
    assert len(finished) == 1 and not (out / "dataset").exists()
    stamp = (shards / finished[0]).stat().st_mtime_ns
    res = _generate(out)
    assert res.returncode == 0, res.stderr[-3000:]
    assert (shards / finished[0]).stat().st_mtime_ns == stamp, "a finished object was redone"
    assert "1 already done" in res.stdout
    a, b = _dataset_arrays(reference / "dataset"), _dataset_arrays(out / "dataset")
    for name in a:
        assert a[name].shape == b[name].shape, name
        np.testing.assert_allclose(a[name], b[name], atol=1e-5, err_msg=name)


def test_ray_executor_matches_the_local_pool(reference, tmp_path):
    pytest.importorskip("ray")
    from synmandex_data.dataset import iter_shard_episodes

    out = tmp_path / "ray"
    res = _generate(out, "executor=ray", "workers=2", "strips=0")
    assert res.returncode == 0, res.stderr[-3000:]
    for oid in OBJECTS:
        ref = list(iter_shard_episodes(reference / "shards" / f"{oid}.npz"))
        got = list(iter_shard_episodes(out / "shards" / f"{oid}.npz"))
        assert len(ref) == len(got)
        for (fa, ma), (fb, mb) in zip(ref, got):
            assert ma.provenance == mb.provenance
            np.testing.assert_allclose(fa.action, fb.action, atol=1e-5)
            np.testing.assert_allclose(fa.state, fb.state, atol=1e-4)
