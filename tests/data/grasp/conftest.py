"""Fixtures for the grasp-refinement tests (the sphere_on_table scene is in tests/data/conftest.py)."""
from __future__ import annotations

import pytest


@pytest.fixture
def sdf_cache(tmp_path, monkeypatch):
    """An empty SDF cache directory for the test."""
    path = tmp_path / "cache"
    monkeypatch.setenv("SYNMANDEX_CACHE_DIR", str(path))
    return path
