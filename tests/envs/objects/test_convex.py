"""CoACD convex decomposition: convex parts that cover the mesh, cached on disk by content."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from synmandex_envs.objects import cache_dir, convex_decomposition
from synmandex_envs.objects import convex as convex_module
from synmandex_envs.objects.convex import decomposition_key, load_parts


def _l_shape() -> trimesh.Trimesh:
    """A small non-convex L (two 8x2x2 cm / 2x6x2 cm bars), one watertight solid."""
    a = trimesh.creation.box([0.08, 0.02, 0.02])
    b = trimesh.creation.box([0.02, 0.06, 0.02])
    b.apply_translation([0.03, 0.02, 0.0])
    return trimesh.boolean.union([a, b], engine="manifold")


def test_cache_dir_follows_environment(_objects_cache_dir):
    assert cache_dir() == _objects_cache_dir


def test_unknown_coacd_parameter_is_refused():
    with pytest.raises(TypeError, match="unknown CoACD parameters"):
        convex_decomposition(_l_shape(), thresh=0.1)


def test_key_depends_on_mesh_and_parameters():
    m = _l_shape()
    k = decomposition_key(m, {"threshold": 0.1})
    assert k == decomposition_key(m.copy(), {"threshold": 0.1})
    assert k != decomposition_key(m, {"threshold": 0.05})
    moved = m.copy()
    moved.apply_translation([0.001, 0, 0])
    assert k != decomposition_key(moved, {"threshold": 0.1})


@pytest.mark.slow
def test_parts_are_convex_cover_the_mesh_and_are_cached(_objects_cache_dir, monkeypatch):
    mesh = _l_shape()
    paths = convex_decomposition(mesh)
    assert len(paths) >= 2  # an L is not convex: one hull would fill the corner
    assert all(p.is_file() and str(p).startswith(str(_objects_cache_dir)) for p in paths)
    parts = load_parts(paths)
    for part in parts:
        assert part.is_watertight
        assert part.volume == pytest.approx(part.convex_hull.volume, rel=1e-6)  # convex
    total = sum(p.volume for p in parts)
    assert 0.9 * mesh.volume <= total <= 1.5 * mesh.volume
    # points sampled inside the mesh lie inside some part
    rng = np.random.default_rng(0)
    pts = rng.uniform(mesh.bounds[0], mesh.bounds[1], size=(4000, 3))
    pts = pts[mesh.contains(pts)]
    covered = np.zeros(len(pts), dtype=bool)
    for part in parts:
        covered |= part.contains(pts)
    assert covered.mean() > 0.95
    # the corner of the L's bounding box (outside the mesh) stays mostly empty
    corner = np.array([[-0.03, 0.04, 0.0]])
    assert not mesh.contains(corner)[0]
    assert not any(p.contains(corner)[0] for p in parts)
    # second call: served from the cache (CoACD is not run again), same files untouched, no
    # temporary folders left
    mtimes = [p.stat().st_mtime_ns for p in paths]

    def _no_second_run(*_args, **_kwargs):
        raise AssertionError("CoACD ran again for a cached mesh")

    monkeypatch.setattr(convex_module, "_run_coacd", _no_second_run)
    again = convex_decomposition(mesh.copy())
    assert again == paths
    assert [p.stat().st_mtime_ns for p in again] == mtimes
    assert not [p for p in (cache_dir() / "convex").iterdir() if p.name.startswith(".")]


def test_coacd_failure_is_an_error_unless_hull_fallback_is_asked_for():
    from synmandex_envs.objects import ConvexDecompositionError

    box = trimesh.creation.box([0.03, 0.02, 0.01])
    # a parameter CoACD's C interface rejects makes the run itself fail
    with pytest.raises(ConvexDecompositionError, match="CoACD failed"):
        convex_decomposition(box, threshold="not-a-number")
    with pytest.warns(UserWarning, match="single convex hull"):
        paths = convex_decomposition(box, threshold="not-a-number", allow_hull_fallback=True)
    (part,) = load_parts(paths)
    assert part.volume == pytest.approx(box.volume, rel=1e-6)
    index = (paths[0].parent / "parts.json").read_text()
    assert '"hull_fallback": true' in index
