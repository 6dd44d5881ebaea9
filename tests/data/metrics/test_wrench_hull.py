"""The subset method for exact Q1 against the full-hull reference (same values, both hull cases)."""
from __future__ import annotations

import numpy as np
import pytest

import synmandex_data.metrics.wrench_hull as wh
from synmandex_data.grasp.metrics import (
    ferrari_canny_q1,
    friction_cone_wrenches,
    q1_batch,
    q1_from_wrenches,
    q1_reference,
)

R = 0.05  # m, object radius and torque scale


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def hand_like_sets(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """(points, outward normals, mu): 2-5 fingers of 1-4 nearby pads each on a sphere or a box,
    like the refined hands' active pads (clustered contacts, 16-160 edge wrenches)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        fingers = rng.integers(2, 6)
        centres = _unit(rng.normal(size=(fingers, 3)))
        dirs = np.concatenate([_unit(c + 0.15 * rng.normal(size=(rng.integers(1, 5), 3))) for c in centres])
        if i % 3 == 2:  # box 6 x 4 x 10 cm: points on the face each direction hits, face normals
            half = np.array([0.03, 0.02, 0.05])
            t = 1.0 / np.max(np.abs(dirs) / half, axis=1)
            p = dirs * t[:, None]
            axis = np.argmax(np.abs(p) / half, axis=1)
            nrm = np.zeros_like(p)
            nrm[np.arange(len(p)), axis] = np.sign(p[np.arange(len(p)), axis])
        else:
            p, nrm = R * dirs, dirs
        out.append((p, nrm, float(rng.choice([0.3, 0.5, 1.0]))))
    return out


@pytest.fixture(scope="module")
def cases():
    """Wrench sets with their reference Q1 (computed once: the full hull is the slow part)."""
    rows = []
    for p, n, mu in hand_like_sets(48, seed=7):
        w = friction_cone_wrenches(p, n, mu, torque_scale=R)
        rows.append((w, q1_reference(w)))
    return rows


def test_subset_q1_equals_full_hull_q1(cases):
    fc = nonfc = 0
    for w, ref in cases:
        fast = q1_from_wrenches(w)
        assert fast.q1 == pytest.approx(ref.q1, abs=1e-9)
        assert fast.reason == ref.reason
        if not ref.reason:
            fc += ref.q1 > 1e-9
            nonfc += ref.q1 < -1e-9
    # Both hull cases are exercised, not just one of them.
    assert fc >= 8 and nonfc >= 8


def test_fast_paths_decide_without_the_full_hull(cases, monkeypatch):
    calls = []
    full = wh.q1_reference_value
    monkeypatch.setattr(wh, "q1_reference_value", lambda w: calls.append(1) or full(w))
    regular = [w for w, ref in cases if not ref.reason]
    for w in regular:
        wh.q1_exact_value(w)
    # The full hull is only a rare fallback (precision trouble on a subset).
    assert len(calls) <= 0.1 * len(regular)


def test_inside_and_outside_routes_give_the_reference_value(cases):
    inside = outside = 0
    for w, ref in cases:
        if ref.reason:
            continue
        u, hu = wh.min_support_search(w)
        tol = 1e-12 * max(1.0, float(np.abs(w).max()))
        if ref.q1 > 1e-9:
            assert hu.min() >= ref.q1 - 1e-12  # a search value of h bounds Q1 from above
            v = wh._q1_inside(w, u, float(hu.min()), tol, 1)
            inside += v is not None
            assert v is None or v == pytest.approx(ref.q1, abs=1e-9)
        elif ref.q1 < -1e-9:
            v = wh._q1_outside(w, u[np.argsort(hu)], tol, 12)
            outside += v is not None
            assert v is None or v == pytest.approx(ref.q1, abs=1e-9)
    assert inside >= 8 and outside >= 8


def test_removing_hidden_points_keeps_the_visible_facets(cases):
    # Points whose segment from the origin enters the hull first lie on no facet visible from the
    # origin: dropping them leaves Q1 (the most violated visible facet) unchanged.
    checked = 0
    for w, ref in cases:
        if ref.reason or ref.q1 >= -1e-9:
            continue
        tol = 1e-12 * max(1.0, float(np.abs(w).max()))
        keep = wh._not_hidden(w, wh.ConvexHull(w).equations, np.arange(len(w)), tol)
        if keep.sum() > 6 and keep.sum() < len(w):
            assert q1_reference(w[keep]).q1 == pytest.approx(ref.q1, abs=1e-9)
            checked += 1
        if checked == 6:
            break
    assert checked == 6


def test_known_polytopes():
    # Cross-polytope shifted by 2 e_1: origin outside, most violated facet at -(2 - 1)/sqrt(6).
    cross = np.vstack([np.eye(6), -np.eye(6)])
    assert q1_from_wrenches(cross + 2 * np.eye(6)[0]).q1 == pytest.approx(-1 / np.sqrt(6), rel=1e-9)
    # Hypercube [-1, 1]^6 (64 vertices): inradius 1 about the origin.
    cube = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T
    assert q1_from_wrenches(cube).q1 == pytest.approx(1.0, rel=1e-9)
    assert q1_from_wrenches(0.5 * cube + 0.2).q1 == pytest.approx(0.3, rel=1e-9)


def test_batch_and_reference_switch_agree():
    sets = [(p, n) for p, n, _ in hand_like_sets(8, seed=11)]
    fast = q1_batch(sets, mu=0.5, workers=1, torque_scale=R)
    ref = q1_batch(sets, mu=0.5, workers=1, torque_scale=R, reference=True)
    assert [f.q1 for f in fast] == pytest.approx([r.q1 for r in ref], abs=1e-9)
    p, n = sets[0]
    assert ferrari_canny_q1(p, n, 0.5, torque_scale=R, reference=True).q1 == pytest.approx(ref[0].q1, abs=0)
