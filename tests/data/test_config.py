"""Config records from dicts: a misspelt key is an error that names it, never silently dropped."""
from __future__ import annotations

from dataclasses import dataclass

import pytest

from synmandex_data.config import known_fields
from synmandex_data.grasp.optimizer import OptimizerConfig, OptimizerError


@dataclass
class _Cfg:
    steps: int = 1
    lr: float = 0.1


def test_known_keys_pass_through_as_a_copy():
    values = {"steps": 3}
    out = known_fields(_Cfg, values, ValueError, "options")
    assert out == {"steps": 3} and out is not values
    assert known_fields(_Cfg, None, ValueError, "options") == {}


def test_unknown_keys_raise_the_given_error_naming_them():
    with pytest.raises(KeyError, match=r"unknown options \['lr_typo', 'stpes'\]; see docs"):
        known_fields(_Cfg, {"stpes": 2, "lr_typo": 1}, KeyError, "options", "; see docs")
    with pytest.raises(OptimizerError, match=r"unknown optimizer options \['stepz'\]"):
        OptimizerConfig.from_dict({"stepz": 10})


def test_plain_converts_dictconfig_and_copies_mappings():
    from omegaconf import OmegaConf

    from synmandex_data.config import plain

    cfg = OmegaConf.create({"split": "train", "out": "${split}_dir", "nested": {"a": [1, 2]}})
    d = plain(cfg)
    assert d == {"split": "train", "out": "train_dir", "nested": {"a": [1, 2]}}  # interpolations resolved
    assert type(d) is dict and type(d["nested"]) is dict
    src = {"a": 1}
    assert plain(src) == src and plain(src) is not src and plain(None) == {}
