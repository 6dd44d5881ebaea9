"""SynManDex dataset layer: admitted rollouts -> per-object shards -> a LeRobot v3 dataset.

Writer side (generator): :class:`EpisodeFrames` + :class:`EpisodeMeta` per episode ->
:func:`write_shard` per object -> :func:`build_lerobot_dataset`. Reader side (trainer):
:func:`check_dataset`, :func:`open_dataset` (``ledataset``'s ``LeRobotDataset`` with action
chunks), :func:`read_episode_meta`, :func:`read_rejected`. Schema: :mod:`.schema`.
Importing this package does not import ``ledataset`` or the env package (both are slow to import).
"""
from synmandex_data.dataset.build import build_lerobot_dataset
from synmandex_data.dataset.reader import (DatasetInfo, check_dataset, open_dataset, read_episode_meta, read_frames,
                                           read_info, read_rejected)
from synmandex_data.dataset.records import EpisodeFrames, EpisodeMeta, make_keyframe
from synmandex_data.dataset.schema import (ACTION, PHASE, PHASE_NAMES, POINTS, SCHEMA_VERSION, SEGMENT_NAMES,
                                           SEGMENTS, STATE, DatasetError, Phase)
from synmandex_data.dataset.shards import (Shard, ShardHeader, iter_shard_episodes, read_shard, read_shard_header,
                                           shard_path, write_shard)

__all__ = ["ACTION", "PHASE", "PHASE_NAMES", "POINTS", "SCHEMA_VERSION", "SEGMENTS", "SEGMENT_NAMES", "STATE",
           "DatasetError", "DatasetInfo", "EpisodeFrames", "EpisodeMeta", "Phase", "Shard", "ShardHeader",
           "build_lerobot_dataset", "check_dataset", "iter_shard_episodes", "make_keyframe", "open_dataset",
           "read_episode_meta", "read_frames", "read_info", "read_rejected", "read_shard", "read_shard_header", "shard_path",
           "write_shard"]
