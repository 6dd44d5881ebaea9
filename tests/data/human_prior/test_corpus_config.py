"""The synthesizer's config (synmandex_data/human_prior/corpus_config.py): unknown keys and
inconsistent timing are errors."""
from __future__ import annotations

import pytest

from synmandex_data.human_prior.corpus_config import CorpusConfig, CorpusError


def test_bad_config_is_rejected() -> None:
    with pytest.raises(CorpusError):
        CorpusConfig.from_any({"no_such_key": 1})
    with pytest.raises(CorpusError):
        CorpusConfig.from_any({"pre_contact_time": 0.6, "closing_time": 0.5})
