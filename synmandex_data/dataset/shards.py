"""Per-object shards: the generator's resumable unit of output.

One object's admitted episodes (frames + metadata), its rejected candidates and free per-object
``extra`` go into one compressed ``.npz`` (arrays ``{i}/state`` ... plus the JSON header as a uint8
array), written to a temporary sibling and renamed over the target, so a shard either exists whole
or not at all: a killed run loses at most the object in flight, and "shard exists" means "done".
The final LeRobot dataset is assembled from the shards sorted by object id (:mod:`.build`), so a
resumed run gives the same dataset as an uninterrupted one.
"""
from __future__ import annotations

import json
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synmandex_data.dataset.records import EpisodeFrames, EpisodeMeta, check_rejected_row, jsonable
from synmandex_data.dataset.schema import DatasetError

SHARD_FORMAT = "synmandex-shard/1"
SHARD_SUFFIX = ".npz"
_HEADER = "__header__"
_ARRAYS = ("state", "action", "points", "segments", "phase")
_SAFE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


@dataclass
class Shard:
    """One object's output: ``episodes`` in generation order, ``rejected`` rows, ``extra`` dict."""

    path: Path
    object_id: str
    episodes: list[tuple[EpisodeFrames, EpisodeMeta]]
    rejected: list[dict[str, Any]]
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class ShardHeader:
    """A shard's JSON part only (cheap to read: no arrays are decompressed)."""

    path: Path
    object_id: str
    num_episodes: int
    num_frames: list[int]
    num_points: list[int]
    metas: list[dict[str, Any]]
    tasks: list[str]
    rejected: list[dict[str, Any]]
    extra: dict[str, Any]


def shard_path(shard_dir: str | Path, object_id: str) -> Path:
    """``shard_dir/<object_id>.npz``; object ids must be file-name safe (letters, digits, ``._-``)."""
    if not isinstance(object_id, str) or not _SAFE_ID.match(object_id):
        raise DatasetError(f"object id {object_id!r} is not usable as a shard file name")
    return Path(shard_dir) / f"{object_id}{SHARD_SUFFIX}"


def write_shard(path: str | Path, episodes: list[tuple[EpisodeFrames, EpisodeMeta]],
                rejected: list[dict[str, Any]], extra: dict[str, Any]) -> Path:
    """Write one object's shard atomically (temp file + ``os.replace``); returns the path.

    ``extra["object_id"]`` names the object (required, so an object with nothing admitted still
    leaves a shard); every episode's meta and rejected row must carry the same object id, episodes
    must share one point count and their phase boundaries must match their frames."""
    path = Path(path)
    object_id = extra.get("object_id") if isinstance(extra, dict) else None
    if not isinstance(object_id, str) or not object_id:
        raise DatasetError(f"write_shard({path}): extra['object_id'] (str) is required")
    arrays, ep_headers = {}, []
    for i, pair in enumerate(episodes):
        frames, meta = _check_pair(pair, i, object_id, path)
        if ep_headers and frames.num_points != ep_headers[0]["num_points"]:
            raise DatasetError(f"write_shard({path}): episode {i} has {frames.num_points} points, episode 0 has "
                               f"{ep_headers[0]['num_points']}")
        for name in _ARRAYS:
            arrays[f"{i}/{name}"] = getattr(frames, name)
        ep_headers.append({"meta": meta.to_dict(), "task": frames.task, "num_frames": frames.num_frames,
                           "num_points": frames.num_points})
    rows = [check_rejected_row(r) for r in rejected]
    for r in rows:
        if r["object_id"] != object_id:
            raise DatasetError(f"write_shard({path}): rejected row of {r['object_id']!r} in shard of {object_id!r}")
    header = {"format": SHARD_FORMAT, "object_id": object_id, "episodes": ep_headers, "rejected": rows,
              "extra": jsonable(extra)}
    arrays[_HEADER] = np.frombuffer(json.dumps(header, sort_keys=True).encode(), dtype=np.uint8)
    _atomic_savez(path, arrays)
    return path


def _check_pair(pair, i: int, object_id: str, path: Path) -> tuple[EpisodeFrames, EpisodeMeta]:
    if not (isinstance(pair, tuple) and len(pair) == 2 and isinstance(pair[0], EpisodeFrames)
            and isinstance(pair[1], EpisodeMeta)):
        raise DatasetError(f"write_shard({path}): episode {i} must be a (EpisodeFrames, EpisodeMeta) tuple")
    frames, meta = pair
    if meta.object_id != object_id:
        raise DatasetError(f"write_shard({path}): episode {i} is of {meta.object_id!r}, shard is of {object_id!r}")
    meta.check_frames(frames)
    return frames, meta


def _atomic_savez(path: Path, arrays: dict[str, np.ndarray]) -> None:
    # The project's one crash-safe write (temp file in the same folder + os.replace); imported here
    # because synmandex_envs is slow to import and readers of this package do not need it.
    from synmandex_envs.runtime import atomic_write

    atomic_write(path, lambda f: np.savez_compressed(f, **arrays))


def _open(path: Path):
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as e:
        raise DatasetError(f"cannot read shard {path}: {e}") from e


def _header(npz, path: Path) -> dict[str, Any]:
    if _HEADER not in npz.files:
        raise DatasetError(f"{path} is not a SynManDex shard (no header)")
    header = json.loads(npz[_HEADER].tobytes().decode())
    if header.get("format") != SHARD_FORMAT:
        raise DatasetError(f"{path}: shard format {header.get('format')!r}, expected {SHARD_FORMAT!r}")
    return header


def read_shard_header(path: str | Path) -> ShardHeader:
    """The JSON part of a shard (object id, metadata, counts) without decompressing its arrays."""
    path = Path(path)
    with _open(path) as npz:
        h = _header(npz, path)
    eps = h["episodes"]
    return ShardHeader(path=path, object_id=h["object_id"], num_episodes=len(eps),
                       num_frames=[e["num_frames"] for e in eps], num_points=[e["num_points"] for e in eps],
                       metas=[e["meta"] for e in eps], tasks=[e["task"] for e in eps],
                       rejected=h["rejected"], extra=h["extra"])


def iter_shard_episodes(path: str | Path):
    """Yield a shard's ``(EpisodeFrames, EpisodeMeta)`` pairs one at a time (bounded memory)."""
    path = Path(path)
    with _open(path) as npz:
        h = _header(npz, path)
        for i, e in enumerate(h["episodes"]):
            try:
                arrs = {name: npz[f"{i}/{name}"] for name in _ARRAYS}
            except KeyError as err:
                raise DatasetError(f"{path}: episode {i} misses array {err}") from err
            yield EpisodeFrames(task=e["task"], **arrs), EpisodeMeta.from_dict(e["meta"])


def read_shard(path: str | Path) -> Shard:
    """Everything in a shard (arrays included); see :func:`read_shard_header` for the cheap part."""
    path = Path(path)
    header = read_shard_header(path)
    return Shard(path=path, object_id=header.object_id, episodes=list(iter_shard_episodes(path)),
                 rejected=header.rejected, extra=header.extra)
