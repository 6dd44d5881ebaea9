"""Config records built from plain dicts (Hydra/OmegaConf sections converted to dicts by :func:`plain`)."""
from __future__ import annotations

import dataclasses
from typing import Any


def known_fields(record_type: type, values: dict | None, error: type[Exception], what: str, hint: str = "") -> dict[str, Any]:
    """Copy of ``values`` after checking every key names a field of the dataclass ``record_type``.

    Raises ``error("unknown <what> [keys]<hint>")`` so a misspelt config key is never silently ignored.
    """
    values = dict(values or {})
    unknown = set(values) - {f.name for f in dataclasses.fields(record_type)}
    if unknown:
        raise error(f"unknown {what} {sorted(unknown)}{hint}")
    return values


def plain(cfg: Any) -> dict[str, Any]:
    """A command config as a plain, resolved dict (a Hydra/OmegaConf DictConfig is converted, a
    mapping copied, None gives ``{}``): the command layer calls this, library functions then take
    plain values or config dataclasses, never a DictConfig."""
    from omegaconf import OmegaConf

    if cfg is None:
        return {}
    if OmegaConf.is_config(cfg):
        return dict(OmegaConf.to_container(cfg, resolve=True))
    return dict(cfg)
