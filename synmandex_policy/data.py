"""The policy's side of the dataset contract: checks, loading with action chunks, statistics, batches.

A SynManDex dataset is a LeRobot v3 dataset (read with ``ledataset``) plus a side file
``<root>/meta/synmandex/info.json`` (``schema_version`` ``synmandex-dataset/1``, ``fps``,
``num_points``, ``joint_names`` (36), ``joint_limits`` (36, 2) rad). Frame features used here:
``observation.state`` (36,) rad, ``action`` (36,) absolute joint targets (rad),
``observation.pointcloud`` (N, 3) world-frame points (m, possibly float16), ``observation.pointcloud_segment``
(N,) segment ids. Chunks of ``H`` actions come from ``delta_timestamps`` with ``action_is_pad``.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from synmandex_policy.model import ACTION_KEY, PAD_KEY, POINTS_KEY, SEGMENT_KEY, STATE_KEY

SCHEMA_VERSION = "synmandex-dataset/1"
INFO_RELPATH = Path("meta") / "synmandex" / "info.json"
EPISODES_RELPATH = Path("meta") / "synmandex" / "episodes.jsonl"
BATCH_KEYS = (STATE_KEY, ACTION_KEY, PAD_KEY, POINTS_KEY, SEGMENT_KEY)


class DatasetMismatchError(ValueError):
    """A dataset (or a dataset/checkpoint pair) that does not fit the expected schema; names the field."""


@dataclass
class DatasetInfo:
    """The SynManDex side info of a dataset (units: Hz, rad)."""

    schema_version: str
    fps: float
    num_points: int
    joint_names: list[str]
    joint_limits: np.ndarray
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain types only (stored inside checkpoints)."""
        return {"schema_version": self.schema_version, "fps": float(self.fps), "num_points": int(self.num_points),
                "joint_names": list(self.joint_names), "joint_limits": np.asarray(self.joint_limits).tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "info") -> "DatasetInfo":
        """Validate and build; raises :class:`DatasetMismatchError` naming the bad field and ``source``."""
        missing = [k for k in ("schema_version", "fps", "num_points", "joint_names", "joint_limits") if k not in data]
        if missing:
            raise DatasetMismatchError(f"{source}: missing field(s) {missing}")
        if data["schema_version"] != SCHEMA_VERSION:
            raise DatasetMismatchError(f"{source}: schema_version {data['schema_version']!r}, expected {SCHEMA_VERSION!r}")
        names = list(data["joint_names"])
        limits = np.asarray(data["joint_limits"], dtype=np.float64)
        if limits.shape != (len(names), 2):
            raise DatasetMismatchError(f"{source}: joint_limits shape {limits.shape} does not match "
                                       f"{len(names)} joint_names (expected ({len(names)}, 2))")
        if not np.all(limits[:, 0] < limits[:, 1]):
            raise DatasetMismatchError(f"{source}: joint_limits need lower < upper (joints "
                                       f"{[names[i] for i in np.nonzero(limits[:, 0] >= limits[:, 1])[0]]})")
        if float(data["fps"]) <= 0 or int(data["num_points"]) <= 0:
            raise DatasetMismatchError(f"{source}: fps {data['fps']} and num_points {data['num_points']} must be > 0")
        extra = {k: v for k, v in data.items() if k not in ("schema_version", "fps", "num_points", "joint_names",
                                                            "joint_limits")}
        return cls(data["schema_version"], float(data["fps"]), int(data["num_points"]), names, limits, extra)


def read_dataset_info(root: str | Path) -> DatasetInfo:
    """Read and validate ``<root>/meta/synmandex/info.json`` (raises :class:`DatasetMismatchError`).

    Uses the dataset layer's ``synmandex_data.dataset.check_dataset`` (side tables, LeRobot info,
    feature dtypes and shapes, counts) when that package is importable; otherwise checks the side info
    alone, so a user holding only a downloaded dataset and this package can still train.
    """
    try:
        from synmandex_data.dataset import DatasetError, check_dataset
    except ImportError:
        check_dataset = None
    if check_dataset is not None:
        try:
            full = check_dataset(root)
        except DatasetError as err:
            raise DatasetMismatchError(str(err)) from err
        return DatasetInfo(full.schema_version, float(full.fps), int(full.num_points), list(full.joint_names),
                           np.asarray(full.joint_limits, dtype=np.float64), {"raw": full.raw})
    path = Path(root) / INFO_RELPATH
    if not path.is_file():
        raise DatasetMismatchError(f"{root}: not a SynManDex dataset (no {INFO_RELPATH})")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise DatasetMismatchError(f"{path}: not valid JSON ({err})") from err
    return DatasetInfo.from_dict(data, source=str(path))


def read_episode_objects(root: str | Path) -> list[str]:
    """Object id of every episode, in episode-index order, from ``meta/synmandex/episodes.jsonl``."""
    path = Path(root) / EPISODES_RELPATH
    if not path.is_file():
        raise DatasetMismatchError(f"{root}: no {EPISODES_RELPATH} (per-episode object ids)")
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    if [r.get("episode_index") for r in rows] != list(range(len(rows))):
        raise DatasetMismatchError(f"{path}: rows are not in episode-index order 0..{len(rows) - 1}")
    missing = [r["episode_index"] for r in rows if not r.get("object_id")]
    if missing:
        raise DatasetMismatchError(f"{path}: episodes {missing[:5]} have no object_id")
    return [str(r["object_id"]) for r in rows]


def check_compatible(expected: DatasetInfo, found: DatasetInfo, what: str = "dataset") -> None:
    """Raise :class:`DatasetMismatchError` when ``found`` cannot be used where ``expected`` was trained."""
    if found.schema_version != expected.schema_version:
        raise DatasetMismatchError(f"{what}: schema_version {found.schema_version!r} != {expected.schema_version!r}")
    if list(found.joint_names) != list(expected.joint_names):
        diff = [(i, a, b) for i, (a, b) in enumerate(zip(expected.joint_names, found.joint_names)) if a != b]
        raise DatasetMismatchError(f"{what}: joint_names differ ({len(found.joint_names)} vs "
                                   f"{len(expected.joint_names)}; first differences {diff[:3]})")
    if found.num_points != expected.num_points:
        raise DatasetMismatchError(f"{what}: num_points {found.num_points} != {expected.num_points}")
    if abs(found.fps - expected.fps) > 1e-6:
        raise DatasetMismatchError(f"{what}: fps {found.fps} != {expected.fps}")


def expected_features(info: DatasetInfo) -> dict[str, tuple[int, ...]]:
    """Shapes the policy needs from the LeRobot features."""
    d, n = len(info.joint_names), info.num_points
    return {STATE_KEY: (d,), ACTION_KEY: (d,), POINTS_KEY: (n, 3), SEGMENT_KEY: (n,)}


def check_features(features: dict[str, Any], info: DatasetInfo, source: str) -> None:
    """Raise naming the first missing or wrong-shaped feature of a LeRobot ``meta.features`` dict."""
    for key, shape in expected_features(info).items():
        if key not in features:
            raise DatasetMismatchError(f"{source}: feature {key!r} missing (have {sorted(features)})")
        got = tuple(features[key]["shape"])
        if got != shape:
            raise DatasetMismatchError(f"{source}: feature {key!r} has shape {got}, expected {shape}")


def resolve_root(root: str | Path | None, repo_id: str | None) -> Path:
    """A local dataset folder from ``root`` or from ``repo_id`` under the LeRobot cache (no download)."""
    if root:
        return Path(root).expanduser()
    if repo_id:
        from ledataset.utils.constants import HF_LEROBOT_HOME

        return Path(HF_LEROBOT_HOME) / repo_id
    raise DatasetMismatchError("no dataset: give dataset.root or dataset.repo_id")


def open_dataset(root: str | Path, horizon: int, repo_id: str | None = None, episodes: list[int] | None = None):
    """``(LeRobotDataset, DatasetInfo)`` with ``H = horizon`` action chunks, checked against the schema."""
    os.environ.setdefault("HF_HUB_OFFLINE", "1")  # a failed local load must not fall back to the Hub
    from ledataset.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root)
    info = read_dataset_info(root)
    ds = LeRobotDataset(repo_id or f"local/{root.name}", root=root, episodes=episodes,
                        delta_timestamps={ACTION_KEY: [k / info.fps for k in range(horizon)]})
    check_features(ds.meta.features, info, str(root))
    if abs(float(ds.meta.fps) - info.fps) > 1e-6:
        raise DatasetMismatchError(f"{root}: LeRobot fps {ds.meta.fps} != synmandex info fps {info.fps}")
    return ds, info


def _column(table, name: str) -> np.ndarray:
    col = table.column(name).combine_chunks()
    if hasattr(col, "storage") or "extension" in str(col.type):  # datasets' Array2D extension arrays
        return np.asarray(col.to_numpy(zero_copy_only=False))
    depth, arr = 0, col
    shape = []
    while str(arr.type).startswith(("fixed_size_list", "list")):
        shape.append(arr.type.list_size if hasattr(arr.type, "list_size") else -1)
        arr = arr.flatten()
        depth += 1
    return np.asarray(arr).reshape(len(col), *shape) if depth else np.asarray(arr)


def stats_arrays(ds, max_point_frames: int = 256, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All training states and actions ``(F, 36)`` and the clouds ``(F', N, 3)`` of up to ``max_point_frames``
    frames drawn evenly (seeded) from the dataset's frames, read column-wise from its Arrow table."""
    table = ds.hf_dataset.with_format("arrow")
    cols = table.select_columns([STATE_KEY, ACTION_KEY])[:]
    states, actions = _column(cols, STATE_KEY), _column(cols, ACTION_KEY)
    n = len(table)
    rng = np.random.default_rng(seed)
    pick = np.sort(rng.choice(n, size=min(n, max_point_frames), replace=False))
    clouds = _column(table.select_columns([POINTS_KEY])[pick.tolist()], POINTS_KEY).astype(np.float32)
    return states.astype(np.float32), actions.astype(np.float32), clouds


class InMemoryChunks(torch.utils.data.Dataset):
    """The policy's columns of a LeRobot dataset held in memory, with the same ``H``-step action chunks.

    Reads the Arrow table that ``ledataset`` loaded (points kept in their stored dtype, e.g. float16)
    once, then serves samples by index arithmetic: the chunk of frame ``t`` is ``a[t : t + H]`` with
    steps past the episode's last frame repeating that frame and flagged in ``action_is_pad``,
    exactly as ``delta_timestamps`` does (a test compares the two). ~100x cheaper per sample than
    ``LeRobotDataset.__getitem__`` on these machines.
    """

    def __init__(self, ds, horizon: int):
        table = ds.hf_dataset.with_format("arrow")
        cols = table.select_columns([STATE_KEY, ACTION_KEY, SEGMENT_KEY, "episode_index"])[:]
        self.state = torch.from_numpy(_column(cols, STATE_KEY).astype(np.float32, copy=True))
        self.action = torch.from_numpy(_column(cols, ACTION_KEY).astype(np.float32, copy=True))
        self.segment = torch.from_numpy(_column(cols, SEGMENT_KEY).astype(np.uint8, copy=True))
        self.points = torch.from_numpy(np.array(_column(table.select_columns([POINTS_KEY])[:], POINTS_KEY), copy=True))
        episode = _column(cols, "episode_index").astype(np.int64).reshape(-1)
        # last row of each frame's episode (rows of one episode are contiguous in a LeRobot table)
        last = np.empty(len(episode), dtype=np.int64)
        ends = np.r_[np.nonzero(np.diff(episode))[0], len(episode) - 1]
        starts = np.r_[0, ends[:-1] + 1]
        for a, b in zip(starts, ends):
            last[a : b + 1] = b
        self.last = torch.from_numpy(last)
        self.horizon = int(horizon)
        self.offsets = torch.arange(self.horizon)

    def __len__(self) -> int:
        return len(self.state)

    def nbytes(self) -> int:
        return sum(t.element_size() * t.numel() for t in (self.state, self.action, self.segment, self.points))

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        idx = i + self.offsets
        pad = idx > self.last[i]
        idx = torch.minimum(idx, self.last[i])
        return {STATE_KEY: self.state[i], ACTION_KEY: self.action[idx], PAD_KEY: pad,
                POINTS_KEY: self.points[i], SEGMENT_KEY: self.segment[i]}


def collate(samples: list[dict]) -> dict[str, torch.Tensor]:
    """Stack the policy's keys of LeRobot samples (points cast to float32, segment ids to int64)."""
    out = {}
    for key in BATCH_KEYS:
        if key in samples[0]:
            out[key] = torch.stack([torch.as_tensor(s[key]) for s in samples])
    out[POINTS_KEY] = out[POINTS_KEY].float()
    out[SEGMENT_KEY] = out[SEGMENT_KEY].long()
    return out
