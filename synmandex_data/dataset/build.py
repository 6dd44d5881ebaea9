"""Assemble per-object shards into one LeRobot v3 dataset (through ``ledataset``, never by hand).

Shards are taken in object-id order, episodes in their shard's order, so the same set of shards
always gives the same dataset, however the generator run was interrupted and resumed. The dataset
is written into a temporary sibling folder (``LeRobotDataset.create`` refuses an existing folder),
finalized, given its side tables, then swapped into ``root`` (an older build there is replaced).
"""
from __future__ import annotations

import json
import os
import shutil
from collections import Counter
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from synmandex_data.dataset import schema as S
from synmandex_data.dataset.offline import hub_offline, lerobot_dataset_class
from synmandex_data.dataset.records import EpisodeFrames, jsonable
from synmandex_data.dataset.shards import ShardHeader, iter_shard_episodes, read_shard_header

# info.json keys the builder owns; a caller's ``info`` may add others (generator_config, funnel...).
RESERVED_INFO = ("schema_version", "repo_id", "fps", "num_points", "robot_type", "num_episodes", "num_frames",
                 "num_rejected", "tasks", "segment_names", "phase_names", "features", "objects", "counts")
_POINTS_NP = np.dtype(S.POINTS_DTYPE)


def build_lerobot_dataset(shard_paths: Iterable[str | Path], root: str | Path, repo_id: str,
                          fps: int = S.DEFAULT_FPS, num_points: int = S.DEFAULT_NUM_POINTS,
                          info: dict[str, Any] | None = None) -> Path:
    """Write the episodes of ``shard_paths`` as a LeRobot v3 dataset at ``root``; returns ``root``.

    ``info`` goes into ``meta/synmandex/info.json`` beside the builder's own keys (e.g.
    ``generator_config``, ``funnel``; ``joint_names`` (36) / ``joint_limits`` (36, 2) rad override
    the robot package's). An existing ``root`` is replaced only if it is a SynManDex dataset (or
    empty). No network access (see :mod:`.offline`)."""
    root = Path(root)
    headers = _sorted_headers(shard_paths)
    if not any(h.num_episodes for h in headers):
        raise S.DatasetError(f"no admitted episodes in {len(headers)} shard(s): a LeRobot dataset needs at least one")
    _check_points(headers, int(num_points))
    side_info = _side_info(headers, repo_id, int(fps), int(num_points), info or {})
    _check_replaceable(root)
    root.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale_siblings(root)
    tmp = root.parent / f".{root.name}.build-{os.getpid()}"
    try:
        rows = _write_lerobot(headers, tmp, repo_id, int(fps), int(num_points))
        _write_side_tables(tmp, rows, [r for h in headers for r in h.rejected], side_info)
        _swap_into(tmp, root)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return root


def _sorted_headers(shard_paths: Iterable[str | Path]) -> list[ShardHeader]:
    headers = [read_shard_header(p) for p in shard_paths]
    seen: dict[str, Path] = {}
    for h in headers:
        if h.object_id in seen:
            raise S.DatasetError(f"object {h.object_id!r} appears in two shards: {seen[h.object_id]} and {h.path}")
        seen[h.object_id] = h.path
    return sorted(headers, key=lambda h: h.object_id)


def _check_points(headers: list[ShardHeader], num_points: int) -> None:
    for h in headers:
        for i, n in enumerate(h.num_points):
            if n != num_points:
                raise S.DatasetError(f"{h.path}: episode {i} has {n} points per frame, the dataset has {num_points}")


def _side_info(headers: list[ShardHeader], repo_id: str, fps: int, num_points: int,
               info: dict[str, Any]) -> dict[str, Any]:
    clash = sorted(set(info) & set(RESERVED_INFO))
    if clash:
        raise S.DatasetError(f"info keys {clash} are written by the builder; pass them as arguments or rename them")
    names, limits = _joint_table(info)
    metas = [m for h in headers for m in h.metas]
    rejected = [r for h in headers for r in h.rejected]
    counts = {"objects": len(headers), "episodes": len(metas), "rejected": len(rejected),
              "episodes_by_hands": dict(sorted(Counter(m["hands"] for m in metas).items())),
              "episodes_by_seed_source": dict(sorted(Counter(m["seed_source"] for m in metas).items())),
              "rejected_by_failure": dict(sorted(Counter(r["failure"] for r in rejected).items())),
              "held_at_end": sum(bool(m["held_at_end"]) for m in metas)}
    features = {k: {"dtype": v["dtype"], "shape": list(v["shape"])} for k, v in S.lerobot_features(num_points).items()}
    return {**jsonable(info), "schema_version": S.SCHEMA_VERSION, "repo_id": repo_id, "fps": fps,
            "num_points": num_points, "robot_type": S.ROBOT_TYPE, "num_episodes": len(metas),
            "num_frames": int(sum(sum(h.num_frames) for h in headers)), "num_rejected": len(rejected),
            "tasks": sorted({t for h in headers for t in h.tasks}), "joint_names": names, "joint_limits": limits,
            "segment_names": list(_segment_names()), "phase_names": list(S.PHASE_NAMES), "features": features,
            "objects": [h.object_id for h in headers], "counts": counts}


def _joint_table(info: dict[str, Any]) -> tuple[list[str], list[list[float]]]:
    """36 joint names and (36, 2) limits [lower, upper] rad: from ``info`` or the robot package."""
    if "joint_names" in info and "joint_limits" in info:
        names, limits = [str(n) for n in info["joint_names"]], np.asarray(info["joint_limits"], dtype=float)
    else:
        from synmandex_envs.robots.bimanual import BIMANUAL_JOINT_NAMES, bimanual_spec

        lower, upper = bimanual_spec().joint_limits()
        names, limits = list(BIMANUAL_JOINT_NAMES), np.stack([lower, upper], axis=1)
    if len(names) != S.NUM_JOINTS or limits.shape != (S.NUM_JOINTS, 2) or not np.all(limits[:, 0] <= limits[:, 1]):
        raise S.DatasetError(f"joint table must be {S.NUM_JOINTS} names and ({S.NUM_JOINTS}, 2) limits "
                             f"with lower <= upper, got {len(names)} names and limits {limits.shape}")
    return names, limits.tolist()


def _segment_names() -> tuple[str, ...]:
    """The schema's segment names, checked against the env package's ``Segment`` enum."""
    from synmandex_envs.observations import Segment

    env_names = tuple(s.name.lower() for s in sorted(Segment, key=int))
    if env_names != S.SEGMENT_NAMES or [int(s) for s in sorted(Segment, key=int)] != list(range(len(env_names))):
        raise S.DatasetError(f"Segment enum {env_names} drifted from the dataset schema {S.SEGMENT_NAMES}")
    return S.SEGMENT_NAMES


def _check_replaceable(root: Path) -> None:
    if root.exists() and (not root.is_dir() or (any(root.iterdir()) and not (root / S.INFO_FILE).is_file())):
        raise S.DatasetError(f"{root} exists and is not a SynManDex dataset; refusing to replace it")


def _remove_stale_siblings(root: Path) -> None:
    """Temporary folders left by a build killed before its swap (one build per root at a time)."""
    for p in root.parent.glob(f".{root.name}.build-*"):
        shutil.rmtree(p, ignore_errors=True)
    for p in root.parent.glob(f".{root.name}.old-*"):
        shutil.rmtree(p, ignore_errors=True)


def _write_lerobot(headers: list[ShardHeader], tmp: Path, repo_id: str, fps: int,
                   num_points: int) -> list[dict[str, Any]]:
    """All episodes through ``ledataset`` into ``tmp``; returns the episodes.jsonl rows."""
    LeRobotDataset = lerobot_dataset_class()
    rows: list[dict[str, Any]] = []
    start = 0
    with hub_offline():
        ds = LeRobotDataset.create(repo_id, fps, S.lerobot_features(num_points), root=tmp,
                                   robot_type=S.ROBOT_TYPE, use_videos=False)
        try:
            for h in headers:
                for frames, meta in iter_shard_episodes(h.path):
                    _add_episode(ds, frames)
                    rows.append({"episode_index": len(rows), "num_frames": frames.num_frames, "task": frames.task,
                                 "dataset_from_index": start, "dataset_to_index": start + frames.num_frames,
                                 **meta.to_dict()})
                    start += frames.num_frames
        finally:
            ds.finalize()  # without it the parquet footers are missing and a reload goes to the Hub
    return rows


def _add_episode(ds, frames: EpisodeFrames) -> None:
    points = frames.points.astype(_POINTS_NP, copy=False)
    for t in range(frames.num_frames):
        ds.add_frame({S.STATE: frames.state[t], S.ACTION: frames.action[t], S.POINTS: points[t],
                      S.SEGMENTS: frames.segments[t], S.PHASE: frames.phase[t:t + 1], "task": frames.task})
    ds.save_episode()


def _write_jsonl(path: Path, rows: list[dict[str, Any]]) -> None:
    with open(path, "w") as f:
        for r in rows:
            f.write(json.dumps(r, sort_keys=True) + "\n")


def _write_side_tables(tmp: Path, rows: list[dict], rejected: list[dict], side_info: dict) -> None:
    side = tmp / S.SIDE_DIR
    side.mkdir(parents=True, exist_ok=True)
    _write_jsonl(tmp / S.EPISODES_FILE, rows)
    _write_jsonl(tmp / S.REJECTED_FILE, rejected)
    # info.json last: its presence marks a complete build (check_dataset and _check_replaceable rely on it).
    (tmp / S.INFO_FILE).write_text(json.dumps(side_info, indent=1, sort_keys=True) + "\n")


def _swap_into(tmp: Path, root: Path) -> None:
    """Rename ``tmp`` onto ``root``. A directory cannot be renamed over a non-empty one, so an older
    build is first moved aside and deleted after; a crash between the two renames leaves it in
    ``.<root>.old-<pid>`` (removed by the next build)."""
    if root.exists():
        old = root.parent / f".{root.name}.old-{os.getpid()}"
        os.rename(root, old)
        os.rename(tmp, root)
        shutil.rmtree(old)
    else:
        os.rename(tmp, root)
