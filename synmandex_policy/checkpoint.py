"""Policy checkpoints: tensors and plain types only, so ``torch.load(weights_only=True)`` reads them.

Layout (``FORMAT = "synmandex-policy/1"``)::

    format, policy_config (dict with "type"), model (state_dict, incl. the normalizer's statistics),
    dataset (DatasetInfo.to_dict() of the training set), trainer (epoch, step, history, ...),
    optimizer / scaler state (optional, for resuming),
    ema (optional: {"decay", "updates", "model": state_dict} of :class:`~synmandex_policy.ema.WeightEMA`)

Loading checks the format string, builds the registered config, and loads the state dict strictly;
any mismatch raises :class:`CheckpointError` naming it. ``weights`` picks the trained (``"raw"``) or the
EMA weights (``"ema"``); ``"auto"`` takes the EMA ones when the checkpoint has them (checkpoints written
before EMA existed have none and load their trained weights).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

from synmandex_policy.config import PolicyConfigError, config_from_dict
from synmandex_policy.data import DatasetInfo, DatasetMismatchError
from synmandex_policy.ema import WeightEMA
from synmandex_policy.model import ChunkPolicy

FORMAT = "synmandex-policy/1"
WEIGHTS = ("auto", "raw", "ema")


class CheckpointError(ValueError):
    """A checkpoint that cannot be loaded (wrong format/version, config, shapes); names the mismatch."""


def save_checkpoint(path: str | Path, policy: ChunkPolicy, dataset: DatasetInfo, trainer: dict[str, Any] | None = None,
                    optimizer: torch.optim.Optimizer | None = None, scaler: Any | None = None,
                    ema: WeightEMA | None = None) -> Path:
    """Write atomically (temp file + rename); returns ``path``. ``ema``: its shadow weights go in too."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload: dict[str, Any] = {
        "format": FORMAT,
        "policy_config": policy.config.to_dict(),
        "model": {k: v.detach().cpu() for k, v in policy.state_dict().items()},
        "dataset": dataset.to_dict(),
        "trainer": dict(trainer or {}),
    }
    if optimizer is not None:
        payload["optimizer"] = optimizer.state_dict()
    if scaler is not None:
        payload["scaler"] = scaler.state_dict()
    if ema is not None:
        payload["ema"] = ema.state_dict()
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The raw payload, loaded with ``weights_only=True`` and format-checked."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # pickle / zip errors come in many types
        raise CheckpointError(f"checkpoint {path}: cannot be read with weights_only=True ({err})") from err
    if not isinstance(payload, dict) or "format" not in payload:
        raise CheckpointError(f"checkpoint {path}: no 'format' field; not a SynManDex policy checkpoint")
    if payload["format"] != FORMAT:
        raise CheckpointError(f"checkpoint {path}: format {payload['format']!r}, this code reads {FORMAT!r}")
    for key in ("policy_config", "model", "dataset"):
        if key not in payload:
            raise CheckpointError(f"checkpoint {path}: missing {key!r}")
    return payload


def select_weights(payload: dict[str, Any], weights: str = "auto", source: str = "checkpoint") -> tuple[dict, str]:
    """``(state_dict, "raw" | "ema")``: the weights ``weights`` asks for (see the module docstring)."""
    if weights not in WEIGHTS:
        raise CheckpointError(f"{source}: weights must be one of {WEIGHTS}, got {weights!r}")
    ema = payload.get("ema")
    if weights == "ema" and ema is None:
        raise CheckpointError(f"{source}: weights='ema' but the checkpoint has no EMA weights "
                              f"(trained without train.ema_decay, or written before EMA existed)")
    if ema is not None and weights != "raw":
        if not isinstance(ema, dict) or not isinstance(ema.get("model"), dict):
            raise CheckpointError(f"{source}: 'ema' entry has no 'model' state_dict")
        return ema["model"], "ema"
    return payload["model"], "raw"


def policy_from_payload(payload: dict[str, Any], source: str = "checkpoint", weights: str = "auto") -> ChunkPolicy:
    """Build the registered policy of ``payload`` and load its ``weights`` (:func:`select_weights`) strictly."""
    try:
        config = config_from_dict(payload["policy_config"])
    except (PolicyConfigError, TypeError) as err:
        raise CheckpointError(f"{source}: bad policy_config ({err})") from err
    policy = ChunkPolicy(config)
    own = policy.state_dict()
    saved, _ = select_weights(payload, weights, source)
    missing = sorted(set(own) - set(saved))
    unexpected = sorted(set(saved) - set(own))
    if missing or unexpected:
        raise CheckpointError(f"{source}: state_dict keys differ from policy {config.type!r}: missing {missing[:5]}, "
                              f"unexpected {unexpected[:5]}")
    for key, value in own.items():
        if tuple(saved[key].shape) != tuple(value.shape):
            raise CheckpointError(f"{source}: {key} has shape {tuple(saved[key].shape)}, policy {config.type!r} "
                                  f"expects {tuple(value.shape)}")
    policy.load_state_dict(saved, strict=True)
    if not bool(policy.normalizer.fitted):
        raise CheckpointError(f"{source}: normalizer statistics were never fitted")
    return policy


def load_policy(path: str | Path, device: str | torch.device = "cpu",
                weights: str = "auto") -> tuple[ChunkPolicy, DatasetInfo, dict[str, Any]]:
    """``(policy in eval mode on device, training DatasetInfo, trainer record)`` from a checkpoint.

    ``weights``: ``"auto"`` (EMA weights when present, else the trained ones), ``"raw"`` or ``"ema"``; the
    trainer record's ``"weights"`` says which were loaded."""
    payload = read_checkpoint(path)
    policy = policy_from_payload(payload, source=f"checkpoint {path}", weights=weights)
    try:
        info = DatasetInfo.from_dict(payload["dataset"], source=f"checkpoint {path} dataset")
    except DatasetMismatchError as err:
        raise CheckpointError(str(err)) from err
    if len(info.joint_names) != policy.config.action_dim:
        raise CheckpointError(f"checkpoint {path}: {len(info.joint_names)} joint names but action_dim "
                              f"{policy.config.action_dim}")
    trainer = dict(payload.get("trainer", {}))
    trainer["weights"] = select_weights(payload, weights)[1]
    return policy.to(device).eval(), info, trainer
