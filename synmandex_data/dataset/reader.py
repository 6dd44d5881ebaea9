"""Read a SynManDex dataset: schema check, the real LeRobot loader, side tables.

:func:`check_dataset` and the side-table readers use only the files (json / jsonl), so a trainer
can validate a dataset without the object library, the robot package or the (slow to import)
LeRobot library; :func:`open_dataset` returns ``ledataset``'s own ``LeRobotDataset``.
"""
from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from synmandex_data.dataset import schema as S
from synmandex_data.dataset.offline import hub_offline, lerobot_dataset_class

LEROBOT_CODEBASE_VERSION = "v3.0"
SIDE_INFO_KEYS = ("repo_id", "fps", "num_points", "num_episodes", "num_frames", "tasks", "joint_names",
                  "joint_limits", "segment_names", "phase_names")


@dataclass(frozen=True)
class DatasetInfo:
    """What a trainer needs to know about a dataset. ``joint_limits``: (36, 2) [lower, upper] rad in
    ``joint_names`` order; ``raw``: the whole ``meta/synmandex/info.json`` (generator config, funnel,
    counts)."""

    root: Path
    repo_id: str
    schema_version: str
    fps: int
    num_points: int
    num_episodes: int
    num_frames: int
    joint_names: tuple[str, ...]
    joint_limits: np.ndarray
    segment_names: tuple[str, ...]
    phase_names: tuple[str, ...]
    tasks: tuple[str, ...]
    raw: dict[str, Any]


def _load_json(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise S.DatasetError(f"missing {path}: not a finished SynManDex dataset")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise S.DatasetError(f"{path}: not valid JSON ({e})") from e


def _read_jsonl(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        raise S.DatasetError(f"missing side table {path}")
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def read_info(root: str | Path) -> dict[str, Any]:
    """``meta/synmandex/info.json`` as a dict (no checks; see :func:`check_dataset`)."""
    return _load_json(Path(root) / S.INFO_FILE)


def read_episode_meta(root: str | Path) -> list[dict[str, Any]]:
    """``meta/synmandex/episodes.jsonl``: one dict per episode in episode-index order (the
    :class:`~synmandex_data.dataset.records.EpisodeMeta` fields plus ``episode_index``,
    ``num_frames``, ``task``, ``dataset_from_index``, ``dataset_to_index``)."""
    return _read_jsonl(Path(root) / S.EPISODES_FILE)


def read_rejected(root: str | Path) -> list[dict[str, Any]]:
    """``meta/synmandex/rejected.jsonl``: rejected candidates (object_id, failure, stage, provenance, ...)."""
    return _read_jsonl(Path(root) / S.REJECTED_FILE)


def check_dataset(root: str | Path, num_points: int | None = None, fps: int | None = None) -> DatasetInfo:
    """Check that ``root`` holds a finished SynManDex dataset of this schema version (and, when
    given, this point count and fps); raise :class:`DatasetError` naming the first mismatch."""
    root = Path(root)
    side = read_info(root)
    version = side.get("schema_version")
    if version != S.SCHEMA_VERSION:
        raise S.DatasetError(f"{root}: schema version {version!r}, this code reads {S.SCHEMA_VERSION!r}")
    missing = [k for k in SIDE_INFO_KEYS if k not in side]
    if missing:
        raise S.DatasetError(f"{root}: {S.INFO_FILE} misses keys {missing}")
    lr = _load_json(root / S.LEROBOT_INFO_FILE)
    if lr.get("codebase_version") != LEROBOT_CODEBASE_VERSION:
        raise S.DatasetError(f"{root}: LeRobot codebase_version {lr.get('codebase_version')!r}, "
                             f"expected {LEROBOT_CODEBASE_VERSION!r}")
    n = int(side.get("num_points", -1))
    _expect(root, "num_points", n, num_points)
    _expect(root, "fps", int(lr.get("fps", -1)), fps)
    _expect(root, "fps (side info vs LeRobot info)", int(lr.get("fps", -1)), side.get("fps"))
    _check_features(root, lr.get("features", {}), n)
    _check_counts(root, side, lr)
    names, limits = side.get("joint_names", []), np.asarray(side.get("joint_limits", []), dtype=float)
    if len(names) != S.NUM_JOINTS or limits.shape != (S.NUM_JOINTS, 2):
        raise S.DatasetError(f"{root}: joint table has {len(names)} names and limits of shape {limits.shape}, "
                             f"expected {S.NUM_JOINTS} and ({S.NUM_JOINTS}, 2)")
    return DatasetInfo(root=root, repo_id=str(side["repo_id"]), schema_version=version, fps=int(lr["fps"]),
                       num_points=n, num_episodes=int(side["num_episodes"]), num_frames=int(side["num_frames"]),
                       joint_names=tuple(names), joint_limits=limits, segment_names=tuple(side["segment_names"]),
                       phase_names=tuple(side["phase_names"]), tasks=tuple(side["tasks"]), raw=side)


def _expect(root: Path, what: str, got: Any, want: Any) -> None:
    if want is not None and got != want:
        raise S.DatasetError(f"{root}: {what} is {got}, expected {want}")


def _check_features(root: Path, features: dict[str, Any], num_points: int) -> None:
    for key, want in S.lerobot_features(max(num_points, 1)).items():
        if key not in features:
            raise S.DatasetError(f"{root}: feature {key!r} missing (has {sorted(features)})")
        got = features[key]
        if got.get("dtype") != want["dtype"]:
            raise S.DatasetError(f"{root}: feature {key!r} has dtype {got.get('dtype')!r}, expected {want['dtype']!r}")
        if tuple(got.get("shape", ())) != tuple(want["shape"]):
            raise S.DatasetError(f"{root}: feature {key!r} has shape {tuple(got.get('shape', ()))}, "
                                 f"expected {tuple(want['shape'])}")


def _check_counts(root: Path, side: dict[str, Any], lr: dict[str, Any]) -> None:
    _expect(root, "LeRobot total_episodes", int(lr.get("total_episodes", -1)), side.get("num_episodes"))
    _expect(root, "LeRobot total_frames", int(lr.get("total_frames", -1)), side.get("num_frames"))
    if not list((root / "data").glob("*/*.parquet")) or not list((root / "meta" / "episodes").glob("*/*.parquet")):
        raise S.DatasetError(f"{root}: no data/ or meta/episodes/ parquet files")
    rows = read_episode_meta(root)
    _expect(root, "episodes.jsonl rows", len(rows), side.get("num_episodes"))
    if [r.get("episode_index") for r in rows] != list(range(len(rows))):
        raise S.DatasetError(f"{root}: episodes.jsonl is not in episode-index order 0..{len(rows) - 1}")


def open_dataset(root: str | Path, repo_id: str | None = None, horizon: int = 16,
                 episodes: list[int] | None = None, delta_timestamps: dict[str, list[float]] | None = None,
                 cache_dir: str | Path | None = None):
    """The dataset in ``ledataset``'s real loader, yielding ``horizon``-step action chunks.

    Each item has ``action`` (horizon, 36) float32 (absolute targets, rad) and ``action_is_pad``
    (horizon,) bool (True past the episode end, where the last action is repeated),
    ``observation.state`` (36,) float32, ``observation.pointcloud`` (N, 3) float32 (world frame,
    m), ``observation.pointcloud_segment`` (N,) int64, ``phase`` 0-d int64,
    ``task`` str, plus LeRobot's index columns. ``delta_timestamps`` adds/overrides keys (seconds,
    multiples of 1/fps). ``repo_id`` defaults to the one recorded at build time. The schema is
    checked first (:func:`check_dataset`), so a broken folder raises :class:`DatasetError` instead
    of the library's fall-back to the Hugging Face Hub; loading never uses the network.
    Loading converts the parquet files into an Arrow cache (memory-mapped afterwards) under
    ``cache_dir``, by default the ``datasets`` cache (``$HF_HOME/datasets``)."""
    info = check_dataset(root)
    dt = {**S.action_delta_timestamps(horizon, info.fps), **(delta_timestamps or {})}
    LeRobotDataset = lerobot_dataset_class()
    with hub_offline(), _datasets_cache(cache_dir):
        try:
            return LeRobotDataset(repo_id or info.repo_id, root=Path(root), episodes=episodes, delta_timestamps=dt)
        except (OSError, ValueError, KeyError) as e:
            raise S.DatasetError(f"{root}: LeRobotDataset could not load it locally: {e}") from e


FRAME_COLUMNS = (S.STATE, S.ACTION, S.POINTS, S.SEGMENTS, S.PHASE, "timestamp", "frame_index", "episode_index",
                 "index", "task_index")


def read_frames(root: str | Path, columns: tuple[str, ...] = FRAME_COLUMNS) -> dict[str, np.ndarray]:
    """All frames of the dataset as numpy arrays in dataset-index order, read straight from its
    parquet files with pyarrow (no ``ledataset``, no Arrow cache): ``observation.state`` /
    ``action`` (F, 36) float32, ``observation.pointcloud`` (F, N, 3) float32,
    ``observation.pointcloud_segment`` (F, N) uint8, ``phase`` / ``episode_index`` / ... (F,).
    The same values the LeRobot loader hands out per frame (a test checks it), for trainers that
    keep the whole dataset in memory instead of paying the loader's per-item Python conversion."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    root = Path(root)
    info = check_dataset(root)
    shapes = {k: tuple(v["shape"]) for k, v in S.lerobot_features(info.num_points).items()}
    paths = sorted((root / "data").glob("*/*.parquet"))
    table = pa.concat_tables([pq.read_table(p, columns=list(dict.fromkeys((*columns, "index")))) for p in paths])
    order = np.argsort(_column(table, "index"), kind="stable")
    out = {}
    for name in columns:
        arr = _column(table, name)
        shape = shapes.get(name, ())
        out[name] = arr.reshape(len(table), *(() if shape == (1,) else shape))[order]
    return out


def _column(table, name: str) -> np.ndarray:
    """A column's values flattened to numpy (fixed-size lists and datasets' ArrayND extension types)."""
    col = table.column(name).combine_chunks()
    if hasattr(col, "storage"):  # datasets.Array2D is an Arrow extension type over nested lists
        col = col.storage
    while hasattr(col, "flatten") and hasattr(col.type, "value_type"):
        col = col.flatten()
    return col.to_numpy(zero_copy_only=False)


@contextlib.contextmanager
def _datasets_cache(cache_dir: str | Path | None):
    """Point the ``datasets`` Arrow cache at ``cache_dir`` while the loader is built (the library
    has no argument for it; ``datasets`` reads this module constant when it builds the cache)."""
    if cache_dir is None:
        yield
        return
    import datasets.config as ds_config

    saved = ds_config.HF_DATASETS_CACHE
    ds_config.HF_DATASETS_CACHE = Path(cache_dir)
    try:
        yield
    finally:
        ds_config.HF_DATASETS_CACHE = saved
