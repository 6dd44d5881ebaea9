"""SynManDex learner: a point-cloud chunk policy (paper Sec. 3.3, Eq. 9-11, App. J), its trainer and evaluator.

LeRobot's pattern: a policy is a registered config (:mod:`.config`: ``pointnet``, ``scene_only``,
``pooled``) + one model (:class:`.model.ChunkPolicy`: PointNet++ set abstraction -> action-query
readout -> truncated-normal head bounded by the joint limits) + its processor (:mod:`.processor`:
normalization statistics of the training set, stored in the model's state dict and so in every
checkpoint). The learner meets the generator only through the dataset (:mod:`.data`) and the env
API (:mod:`.evaluate`, :mod:`.rollout`).

    from synmandex_policy import make_config, TrainConfig, train, load_policy, EvalConfig, evaluate

Names are imported lazily so ``import synmandex_policy`` stays cheap.
"""
from __future__ import annotations

import importlib

_EXPORTS = {
    "POLICY_CONFIGS": "config", "PolicyConfig": "config", "make_config": "config", "register_policy": "config",
    "config_from_dict": "config",
    "ChunkPolicy": "model",
    "NormalizationStats": "processor", "compute_stats": "processor",
    "DatasetInfo": "data", "DatasetMismatchError": "data", "open_dataset": "data", "read_dataset_info": "data",
    "InMemoryChunks": "data",
    "save_checkpoint": "checkpoint", "load_policy": "checkpoint", "CheckpointError": "checkpoint",
    "TrainConfig": "trainer", "TrainResult": "trainer", "train": "trainer",
    "EvalConfig": "evaluate", "evaluate": "evaluate",
    "truncnorm_log_prob": "distributions", "chunk_nll": "distributions",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'synmandex_policy' has no attribute {name!r}")
    return getattr(importlib.import_module(f"synmandex_policy.{_EXPORTS[name]}"), name)
