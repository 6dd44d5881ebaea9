"""Every procedural class yields one closed, outward-oriented solid within its documented size range."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_envs.objects import procedural
from synmandex_envs.objects.procedural import CLASS_NAMES, CLASS_SPECS, ProceduralError

SEEDS = (0, 1, 2, 3)


def test_library_has_25_distinct_classes():
    assert len(CLASS_NAMES) == 25
    assert len(set(CLASS_NAMES)) == 25
    for name in ("bottle", "mug", "bowl", "banana", "handlebar", "piggy_bank"):
        assert name in CLASS_NAMES


@pytest.mark.parametrize("class_name", CLASS_NAMES)
def test_class_generates_valid_solids(class_name):
    spec = CLASS_SPECS[class_name]
    lo, hi = spec.size_range
    for seed in SEEDS:
        mesh, params = procedural.generate(class_name, np.random.default_rng(seed))
        assert mesh.is_watertight, (class_name, seed)
        assert mesh.is_winding_consistent, (class_name, seed)
        assert mesh.volume > 0, (class_name, seed)
        # one connected body (a floor that came loose from a cup would show up here)
        assert len(mesh.split(only_watertight=False)) == 1, (class_name, seed)
        size = float(mesh.extents.max())
        assert lo <= size <= hi, f"{class_name} seed {seed}: largest extent {size:.3f} m not in {spec.size_range}"
        assert float(mesh.extents.min()) > 0.005, (class_name, seed)
        np.testing.assert_allclose(mesh.bounds.mean(axis=0), 0.0, atol=1e-9)  # bbox-centred frame
        d0, d1 = spec.density_range
        assert d0 <= params["density"] <= d1


@pytest.mark.parametrize("class_name", CLASS_NAMES)
def test_generation_is_deterministic(class_name):
    # (generation speed is a benchmark figure, not a test: tests must not depend on timing)
    m1, p1 = procedural.generate(class_name, np.random.default_rng(123))
    m2, p2 = procedural.generate(class_name, np.random.default_rng(123))
    assert p1 == p2
    np.testing.assert_allclose(m1.vertices, m2.vertices, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(m1.faces, m2.faces)
    # rebuilding from the recorded parameters alone gives the same mesh (what the manifest relies on)
    m3 = procedural.build_mesh(class_name, p1)
    np.testing.assert_allclose(m1.vertices, m3.vertices, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(m1.faces, m3.faces)


def test_different_seeds_give_different_objects():
    a, pa = procedural.generate("mug", np.random.default_rng(0))
    b, pb = procedural.generate("mug", np.random.default_rng(1))
    assert pa != pb
    assert not np.allclose(a.extents, b.extents)


def test_hollow_vessels_are_hollow():
    # a mug's solid volume must be far below its bounding cylinder's (it has a cavity)
    mesh, p = procedural.generate("mug", np.random.default_rng(5))
    full = np.pi * p["radius"] ** 2 * p["height"]
    assert mesh.volume < 0.5 * full
    # the cavity axis point halfway up is empty space, the wall point is solid
    centre_x = mesh.bounds[0, 0] + p["radius"]  # body axis (handle extends +x)
    z_mid = mesh.bounds[0, 2] + p["height"] / 2
    inside = mesh.contains([[centre_x, 0.0, z_mid], [centre_x - p["radius"] + p["wall"] / 2, 0.0, z_mid]])
    assert inside.tolist() == [False, True]


def test_unknown_class_is_a_clear_error():
    with pytest.raises(ProceduralError, match="unknown object class 'teapot'"):
        procedural.generate("teapot", np.random.default_rng(0))
