"""Ferrari-Canny Q1 and grasp metrics on cases whose answer is known by hand."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_data.grasp.metrics import (
    GraspMetrics,
    MetricsError,
    ferrari_canny_q1,
    friction_cone_wrenches,
    grasp_metrics,
    q1_batch,
    q1_from_wrenches,
    summarize,
)

R = 0.05  # sphere / cylinder radius, m


def sphere_contacts(dirs) -> tuple[np.ndarray, np.ndarray]:
    d = np.asarray(dirs, dtype=float)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    return R * d, d  # points, outward normals


def test_cross_polytope_q1_is_one_over_sqrt6():
    # Hull of {+-e_i} in 6-D is the cross-polytope sum|x_i| <= 1: facet distance 1/sqrt(6).
    w = np.vstack([np.eye(6), -np.eye(6)])
    assert q1_from_wrenches(w).q1 == pytest.approx(1 / np.sqrt(6), rel=1e-9)


def test_scaled_cross_polytope():
    # {+-2 e_1, +-e_2..e_6}: facets sum|x_i|/a_i <= 1, distance 1/sqrt(sum 1/a_i^2) = 1/sqrt(5.25).
    a = np.array([2.0, 1, 1, 1, 1, 1])
    w = np.vstack([np.diag(a), -np.diag(a)])
    assert q1_from_wrenches(w).q1 == pytest.approx(1 / np.sqrt(5.25), rel=1e-9)
    # Q1 is homogeneous of degree 1 in the wrenches.
    assert q1_from_wrenches(3 * w).q1 == pytest.approx(3 / np.sqrt(5.25), rel=1e-9)


def test_origin_outside_hull_gives_nonpositive_q1():
    w = np.vstack([np.eye(6), -np.eye(6)]) + np.array([2.0, 0, 0, 0, 0, 0])
    res = q1_from_wrenches(w)
    assert res.q1 < 0 and not res.force_closure
    assert res.q1 == pytest.approx(-(2 - 1) / np.sqrt(6), rel=1e-6)


def test_two_antipodal_point_contacts_cannot_resist_torque_about_their_axis():
    # Hard-finger point contacts at +-R e_x: every force's torque (R e_x) x f is orthogonal to e_x,
    # so torque about the grasp axis is unresistable for any mu: rank 5, Q1 = 0.
    p, n = sphere_contacts([[1, 0, 0], [-1, 0, 0]])
    res = ferrari_canny_q1(p, n, mu=1.0, torque_scale=R)
    assert res.q1 == 0.0 and "rank 5" in res.reason


def test_two_antipodal_pairs_on_sphere_fc_iff_friction():
    p, n = sphere_contacts([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])
    assert ferrari_canny_q1(p, n, mu=0.0, torque_scale=R).q1 == 0.0
    q = [ferrari_canny_q1(p, n, mu=mu, torque_scale=R).q1 for mu in (0.1, 0.3, 0.5, 1.0)]
    assert all(v > 0 for v in q)
    assert np.all(np.diff(q) > 0)  # wider cones, larger margin


def test_frictionless_sphere_is_never_force_closure():
    # Frictionless contact forces on a sphere all pass through its centre: no torque at all.
    rng = np.random.default_rng(0)
    p, n = sphere_contacts(rng.normal(size=(12, 3)))
    res = ferrari_canny_q1(p, n, mu=0.0, torque_scale=R)
    assert res.q1 == 0.0 and "rank 3" in res.reason


def test_three_contacts_at_120_deg_on_cylinder_equator():
    # Radial normals in the z = 0 plane. Forces: in-plane from the normals, vertical from friction;
    # torque about the axis (z) from tangential friction at radius R; in-plane torques from vertical
    # friction forces at in-plane offsets. So FC iff mu > 0.
    ang = np.deg2rad([0.0, 120.0, 240.0])
    p = np.stack([R * np.cos(ang), R * np.sin(ang), np.zeros(3)], axis=1)
    n = p / R
    assert ferrari_canny_q1(p, n, mu=0.0, torque_scale=R).q1 == 0.0
    assert ferrari_canny_q1(p, n, mu=0.5, torque_scale=R).q1 > 0.0
    # Same three contacts bunched on one side (0, 30, 60 deg): the normal forces can't balance.
    ang = np.deg2rad([0.0, 30.0, 60.0])
    p1 = np.stack([R * np.cos(ang), R * np.sin(ang), np.zeros(3)], axis=1)
    assert ferrari_canny_q1(p1, p1 / R, mu=0.5, torque_scale=R).q1 <= 0.0


def test_normals_convention_and_torque_scale():
    p, n = sphere_contacts([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])
    out = ferrari_canny_q1(p, n, mu=0.5, torque_scale=R).q1
    inward = ferrari_canny_q1(p, -n, mu=0.5, torque_scale=R, outward=False).q1
    assert out == pytest.approx(inward)
    # One contact with its normal the wrong way round pushes the object the same way as its
    # antipodal partner; only the other pair's friction resists +x, so the margin shrinks.
    # (Flipping *all* normals negates the whole wrench set and leaves Q1 unchanged.)
    n_bad = n.copy()
    n_bad[1] *= -1
    assert ferrari_canny_q1(p, n_bad, mu=0.5, torque_scale=R).q1 < 0.75 * out
    assert ferrari_canny_q1(p, -n, mu=0.5, torque_scale=R).q1 == pytest.approx(out)
    w1 = friction_cone_wrenches(p, n, 0.5, torque_scale=R)
    w2 = friction_cone_wrenches(p, n, 0.5, torque_scale=2 * R)
    assert w1.shape == (4 * 8, 6)
    assert np.allclose(w1[:, :3], w2[:, :3]) and np.allclose(w1[:, 3:], 2 * w2[:, 3:])
    # Every edge carries a unit normal force component.
    assert np.allclose((w1[:, :3] * np.repeat(-n, 8, axis=0)).sum(-1), 1.0)


def test_bad_inputs():
    with pytest.raises(MetricsError, match=r"\(K, 3\)"):
        ferrari_canny_q1(np.zeros((3, 2)), np.zeros((3, 2)), 0.5)
    with pytest.raises(MetricsError, match="friction"):
        ferrari_canny_q1(np.zeros((3, 3)), np.ones((3, 3)), -0.1)
    with pytest.raises(MetricsError, match="wrenches"):
        q1_from_wrenches(np.zeros((10, 5)))


def test_grasp_metrics_record_and_summary():
    p, n = sphere_contacts([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]])
    dist = np.array([0.001, -0.0005, 0.002, 0.0, 0.05])  # last one is far: inactive
    regions = np.array([0, 1, 2, 2, 3])
    m = grasp_metrics(p, n, dist, regions, max_penetration_m=0.0008, mu=0.5, torque_scale=R)
    assert m.n_contact_regions == 3 and m.contact_success
    assert m.force_closure and m.q1 == pytest.approx(
        ferrari_canny_q1(p[:4], n[:4], 0.5, torque_scale=R).q1
    )
    rep = m.report()
    assert rep["max_penetration_mm"] == pytest.approx(0.8) and "max_penetration_m" not in rep
    weak = grasp_metrics(p[:2], n[:2], dist[:2], regions[:2], 0.004, mu=0.5, torque_scale=R)
    assert not weak.force_closure and not weak.contact_success and weak.q1_reason
    s = summarize([m, weak])
    assert s["fc_pct"] == 50.0 and s["contact_pct"] == 50.0
    assert s["penetration_mm_mean"] == pytest.approx(2.4)
    assert isinstance(m, GraspMetrics)


def test_q1_batch_pool_matches_inline():
    rng = np.random.default_rng(3)
    sets = [sphere_contacts(rng.normal(size=(k, 3))) for k in (4, 5, 6, 4, 12, 2)]
    inline = q1_batch(sets, mu=0.5, workers=1, torque_scale=R)
    pooled = q1_batch(sets, mu=0.5, workers=2, torque_scale=R, chunksize=2)
    assert [r.q1 for r in inline] == pytest.approx([r.q1 for r in pooled], abs=1e-12)
    assert inline[-1].q1 == 0.0 and inline[-1].reason  # two contacts: degenerate
    assert inline[0].q1 == pytest.approx(ferrari_canny_q1(*sets[0], 0.5, torque_scale=R).q1, abs=1e-12)
