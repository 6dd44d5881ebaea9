"""Fixtures for the grasp-refinement tests."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

SPHERE_RADIUS = 0.04  # m, the sphere object of the refinement tests


@pytest.fixture(scope="session")
def sphere_on_table():
    """A sphere of radius ``SPHERE_RADIUS`` resting on the table: (mesh, grid SDF, world-from-object rest pose).

    The SDF is built once per session; each test module makes its own ObjectGeometry sample count.
    """
    from synmandex_data.grasp.sdf import ObjectSDF

    mesh = trimesh.creation.icosphere(subdivisions=3, radius=SPHERE_RADIUS)
    sdf = ObjectSDF.from_mesh(mesh, resolution=24, tolerance=1.0, cache=False)
    rest = np.eye(4)
    rest[2, 3] = SPHERE_RADIUS  # lowest point at table height 0
    return mesh, sdf, rest


@pytest.fixture
def sdf_cache(tmp_path, monkeypatch):
    """An empty SDF cache directory for the test."""
    path = tmp_path / "cache"
    monkeypatch.setenv("SYNMANDEX_CACHE_DIR", str(path))
    return path
