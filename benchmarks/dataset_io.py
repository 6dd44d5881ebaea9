"""Dataset I/O: disk per episode, shard and LeRobot write time, load time and samples/s in the real loader.

Synthetic episodes shaped like the generator's (``--frames`` frames at 20 Hz, ``--points`` points per
frame laid out like the synthetic point cloud of ``SynManDex-Lift-v0``: 10 % static table points,
50 % object points moving rigidly, 40 % robot points moving; smooth 36-D joint ramps), written as
one shard per episode, assembled with ``build_lerobot_dataset`` (ledataset), then loaded with
``open_dataset`` (``LeRobotDataset`` with 16-step action chunks) twice: cold (empty Arrow cache,
includes the parquet -> Arrow conversion) and warm (cache reused). samples/s: a shuffled
``torch.utils.data.DataLoader`` at ``--batch`` over ``--batches`` batches. ``read_frames``: the
whole dataset read into numpy with pyarrow (the fast path for in-memory training).

    python benchmarks/dataset_io.py [--episodes 20] [--frames 100] [--points 2048] [--batch 32] [--workers 0]
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np


def synthetic_pair(object_id: str, frames: int, points: int, rng: np.random.Generator):
    from synmandex_data.dataset import EpisodeFrames, EpisodeMeta, Phase, make_keyframe

    T, N = frames, points
    n_table, n_obj = N // 10, N // 2
    n_robot = N - n_table - n_obj
    t = np.linspace(0.0, 1.0, T)
    state = rng.uniform(-1, 1, 36)[None] * t[:, None] + rng.normal(0, 0.002, (T, 36))
    table = np.c_[rng.uniform(-0.6, 0.6, (n_table, 2)), np.zeros(n_table)]
    obj = rng.normal(0, 0.04, (n_obj, 3)) + [0.5, 0.0, 0.05]
    lift = np.clip(t - 0.6, 0, None)[:, None, None] * np.array([0, 0, 0.4])
    robot = rng.uniform([-0.5, -0.5, 0.0], [0.8, 0.5, 0.9], (n_robot, 3))
    robot_t = robot[None] + 0.3 * t[:, None, None] * rng.normal(0, 1, (1, n_robot, 3))
    pts = np.concatenate([np.broadcast_to(table, (T, n_table, 3)), obj[None] + lift, robot_t], axis=1)
    seg = np.repeat(np.r_[np.zeros(n_table), np.ones(n_obj), np.full(n_robot, 2)][None], T, axis=0)
    phase = np.minimum((t * len(Phase)).astype(int), len(Phase) - 1)
    ep = EpisodeFrames(state=state, action=state + 0.01, points=pts, segments=seg, phase=phase, task="lift the mug")
    prov = {"object_id": object_id, "source": "human_prior", "seed_index": 0, "rng_seed": 0}
    meta = EpisodeMeta(object_id=object_id, class_name="mug", split="train", hands="right", roles={"right": "power"},
                       phase_boundaries=ep.phase_boundaries(),
                       keyframe=make_keyframe([{"side": "right", "position": [0, 0, 0.1], "quaternion": [1, 0, 0, 0],
                                                "joints": [0.0] * 12}], [0.5, 0, 0.05], [1, 0, 0, 0]),
                       grasp_metrics={"q1": 0.02}, ik_residuals={"wrist_m": 1e-3}, lift_height=0.14,
                       held_at_end=True, seed_source="human_prior", provenance=prov)
    return ep, meta


def folder_bytes(path: Path, pattern: str = "**/*") -> int:
    return sum(p.stat().st_size for p in path.glob(pattern) if p.is_file())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--points", type=int, default=2048)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--batches", type=int, default=30)
    ap.add_argument("--workers", type=int, default=0)
    ap.add_argument("--keep", type=Path, default=None, help="build here and keep it (default: a temp dir)")
    args = ap.parse_args()

    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    import torch

    from synmandex_data.dataset import build_lerobot_dataset, open_dataset, read_frames, write_shard
    from synmandex_data.dataset.offline import lerobot_dataset_class

    work = Path(tempfile.mkdtemp(prefix="synmandex_dataset_io_"))
    rng = np.random.default_rng(0)
    pairs = [synthetic_pair(f"obj_{i:03d}", args.frames, args.points, rng) for i in range(args.episodes)]
    lerobot_dataset_class()  # import ledataset before timing (~10 s on this machine)
    from synmandex_envs.observations import Segment  # noqa: F401  (the builder's checks import it)

    start = time.perf_counter()
    shards = [write_shard(work / "shards" / f"{m.object_id}.npz", [(f, m)], [], {"object_id": m.object_id})
              for f, m in pairs]
    t_shard = (time.perf_counter() - start) / args.episodes
    root = args.keep or work / "dataset"
    start = time.perf_counter()
    build_lerobot_dataset(shards, root, "synmandex/bench", num_points=args.points, info={})
    t_build = (time.perf_counter() - start) / args.episodes

    data_b, all_b = folder_bytes(root, "data/**/*.parquet"), folder_bytes(root)
    shard_b = folder_bytes(work / "shards")
    raw_b = sum(f.state.nbytes + f.action.nbytes + f.points.nbytes + f.segments.nbytes + f.phase.nbytes
                for f, _ in pairs)
    print(f"episodes {args.episodes} x {args.frames} frames, {args.points} points, torch threads {torch.get_num_threads()}")
    print(f"disk per episode: dataset {all_b / args.episodes / 1e6:.2f} MB (data parquet {data_b / args.episodes / 1e6:.2f} MB), "
          f"shard {shard_b / args.episodes / 1e6:.2f} MB, raw arrays {raw_b / args.episodes / 1e6:.2f} MB")
    print(f"write per episode: shard {t_shard * 1e3:.0f} ms, LeRobot build {t_build * 1e3:.0f} ms")

    cache = work / "hf_cache"
    for label in ("cold", "warm"):
        start = time.perf_counter()
        ds = open_dataset(root, horizon=16, cache_dir=cache)
        print(f"load ({label} cache): {time.perf_counter() - start:.2f} s for {len(ds)} frames")
    start = time.perf_counter()
    arrays = read_frames(root)
    print(f"read_frames (pyarrow, all frames in memory): {time.perf_counter() - start:.2f} s, "
          f"{sum(a.nbytes for a in arrays.values()) / 1e6:.0f} MB")
    loader = torch.utils.data.DataLoader(ds, batch_size=args.batch, shuffle=True, num_workers=args.workers,
                                         generator=torch.Generator().manual_seed(0))
    it = iter(loader)
    batch = next(it)  # first batch (worker start) not timed
    start, n = time.perf_counter(), 0
    for _ in range(args.batches):
        try:
            batch = next(it)
        except StopIteration:
            it = iter(loader)
            batch = next(it)
        n += batch["action"].shape[0]
    dt = time.perf_counter() - start
    print(f"loader: {n / dt:.0f} samples/s at batch {args.batch}, {args.workers} workers "
          f"(action {tuple(batch['action'].shape)}, points {tuple(batch['observation.pointcloud'].shape)})")
    shutil.rmtree(work)


if __name__ == "__main__":
    main()
