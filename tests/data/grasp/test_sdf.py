"""ObjectSDF: accuracy against exact references, sign/normal conventions, gradients, cache."""
from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh

from synmandex_data.grasp.sdf import ObjectSDF, SDFError, exact_signed_distance_np

BOX_EXTENTS = np.array([0.06, 0.04, 0.10])


def box_sdf_analytic(p: np.ndarray) -> np.ndarray:
    """Exact SDF of an axis-aligned box centred at the origin (negative inside)."""
    q = np.abs(p) - BOX_EXTENTS / 2
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    inside = np.minimum(q.max(axis=-1), 0.0)
    return outside + inside


def near_surface_points(mesh: trimesh.Trimesh, n: int, band: float, seed: int) -> np.ndarray:
    """Points within ``band`` of the surface: surface samples pushed along +-normal, plus a uniform fill."""
    rng = np.random.default_rng(seed)
    pts, fid = trimesh.sample.sample_surface(mesh, n, seed=seed)
    offs = rng.uniform(-band, band, size=(n, 1))
    shell = pts + offs * mesh.face_normals[fid]
    box = rng.uniform(mesh.bounds[0] - band, mesh.bounds[1] + band, size=(n, 3))
    return np.concatenate([shell, box])


@pytest.fixture(scope="module")
def box_mesh():
    return trimesh.creation.box(extents=BOX_EXTENTS)


@pytest.fixture(scope="module")
def capsule_mesh():
    return trimesh.creation.capsule(height=0.06, radius=0.02, count=[16, 16])


def report(name, err):
    print(f"{name}: max {err.max() * 1e3:.4f} mm, median {np.median(err) * 1e3:.6f} mm, n={len(err)}")


def test_exact_reference_matches_analytic_box(box_mesh):
    pts = near_surface_points(box_mesh, 2000, 0.03, seed=1)
    sdf, nrm = exact_signed_distance_np(box_mesh, pts)
    assert np.abs(sdf - box_sdf_analytic(pts)).max() < 1e-9
    assert np.allclose(np.linalg.norm(nrm, axis=-1), 1.0)


def test_query_error_box_within_half_mm(box_mesh, sdf_cache):
    sdf = ObjectSDF.from_mesh(box_mesh, resolution=40, padding=0.025)
    pts = near_surface_points(box_mesh, 3000, 0.02, seed=2)
    ref = box_sdf_analytic(pts)
    pts = pts[np.abs(ref) <= 0.02]
    ref = ref[np.abs(ref) <= 0.02]
    got, _ = sdf.query(torch.as_tensor(pts, dtype=torch.float32))
    err = np.abs(got.numpy() - ref)
    report("box grid+fallback vs analytic", err)
    assert err.max() <= 5e-4
    # The box's kinks (edges, medial planes) need the exact fallback; it must be in use.
    assert sdf.n_exact_cells > 0


def test_query_error_capsule_within_half_mm(capsule_mesh, sdf_cache):
    sdf = ObjectSDF.from_mesh(capsule_mesh, resolution=40, padding=0.025)
    pts = near_surface_points(capsule_mesh, 3000, 0.02, seed=3)
    ref = -trimesh.proximity.signed_distance(capsule_mesh, pts)  # trimesh: positive inside
    band = np.abs(ref) <= 0.02
    got, _ = sdf.query(torch.as_tensor(pts[band], dtype=torch.float32))
    err = np.abs(got.numpy() - ref[band])
    report("capsule grid+fallback vs trimesh", err)
    assert err.max() <= 5e-4
    assert np.median(err) < 1e-4


def test_sign_and_normals(box_mesh, sdf_cache):
    sdf = ObjectSDF.from_mesh(box_mesh, resolution=32, padding=0.02)
    pts = torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, 0.06], [0.035, 0.0, 0.0], [0.0, -0.021, 0.01]])
    d, n = sdf.query(pts)
    assert d[0] < -0.019  # centre: 2 cm deep (the y half-extent)
    assert d[1] == pytest.approx(0.01, abs=1e-5) and d[2] == pytest.approx(0.005, abs=1e-5)
    assert d[3] == pytest.approx(0.001, abs=1e-5)
    assert torch.allclose(n[1], torch.tensor([0.0, 0.0, 1.0]), atol=1e-3)
    assert torch.allclose(n[2], torch.tensor([1.0, 0.0, 0.0]), atol=1e-3)
    assert torch.allclose(n[3], torch.tensor([0.0, -1.0, 0.0]), atol=1e-3)


def test_points_outside_grid_grow_with_distance(box_mesh, sdf_cache):
    sdf = ObjectSDF.from_mesh(box_mesh, resolution=24, padding=0.01)
    far = torch.tensor([[0.0, 0.0, 0.2], [0.0, 0.0, 0.4]])
    d, _ = sdf.query(far)
    # Outside the grid the value is an upper bound that still grows with distance.
    assert d[0] >= 0.15 - 1e-4 and d[1] > d[0] + 0.19


def test_gradient_is_finite_and_matches_normal(capsule_mesh, sdf_cache):
    sdf = ObjectSDF.from_mesh(capsule_mesh, resolution=32, padding=0.02)
    pts = near_surface_points(capsule_mesh, 200, 0.015, seed=4)  # 400 points
    p = torch.as_tensor(pts, dtype=torch.float32).requires_grad_(True)
    d, n = sdf.query(p)
    d.sum().backward()
    g = p.grad
    assert torch.isfinite(g).all()
    gn = g / g.norm(dim=-1, keepdim=True)
    cos = (gn * n).sum(-1)
    # Autograd of the distance and the reported normal agree (both ~ the SDF gradient).
    assert torch.quantile(cos, 0.05) > 0.95
    # Batched leading dims are preserved.
    d2, n2 = sdf.query(p.detach().reshape(20, 20, 3))
    assert d2.shape == (20, 20) and n2.shape == (20, 20, 3)
    assert torch.allclose(d2.reshape(-1), d.detach(), atol=1e-7)


def test_cache_roundtrip(box_mesh, sdf_cache):
    a = ObjectSDF.from_mesh(box_mesh, resolution=20, padding=0.01)
    files = list(sdf_cache.glob("*.npz"))
    assert len(files) == 1
    b = ObjectSDF.from_mesh(box_mesh, resolution=20, padding=0.01)
    assert torch.equal(a.values, b.values) and a.n_exact_cells == b.n_exact_cells
    # Different parameters are a different cache entry.
    ObjectSDF.from_mesh(box_mesh, resolution=16, padding=0.01)
    assert len(list(sdf_cache.glob("*.npz"))) == 2


def test_bad_input_errors(box_mesh, sdf_cache):
    open_mesh = box_mesh.copy()
    open_mesh.update_faces(np.arange(len(open_mesh.faces)) != 0)
    with pytest.raises(SDFError, match="watertight"):
        ObjectSDF.from_mesh(open_mesh, resolution=16)
    sdf = ObjectSDF.from_mesh(box_mesh, resolution=16, padding=0.01)
    with pytest.raises(SDFError, match=r"\(\.\.\., 3\)"):
        sdf.query(torch.zeros(4, 2))


def test_fan_capped_cylinder_against_exact_reference(sdf_cache):
    # trimesh cylinders have fan caps (long thin triangles meeting at a high-valence centre): the
    # hardest case for the candidate culling and for the corner-face fallback heuristic.
    mesh = trimesh.creation.cylinder(radius=0.03, height=0.08, sections=32)
    sdf = ObjectSDF.from_mesh(mesh, resolution=32, padding=0.025)
    pts = near_surface_points(mesh, 2000, 0.02, seed=5)
    ref, _ = exact_signed_distance_np(mesh, pts)
    band = np.abs(ref) <= 0.02
    got, _ = sdf.query(torch.as_tensor(pts[band], dtype=torch.float32))
    err = np.abs(got.numpy() - ref[band])
    report("fan-capped cylinder grid+fallback vs exact", err)
    assert err.max() <= 5e-4
    # query_exact agrees with the module-level exact reference.
    ex, _ = sdf.query_exact(pts[:200])
    assert np.allclose(ex, ref[:200], atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("class_name", ["cup", "handlebar"])
def test_default_grid_on_library_objects(class_name, sdf_cache):
    # Thin walls and rims (cup) and a long, thin object (handlebar, ~50 cm) at the default grid.
    from synmandex_envs.objects.procedural import generate

    mesh, _ = generate(class_name, np.random.default_rng(0))
    sdf = ObjectSDF.from_mesh(mesh)
    assert sdf.voxel <= 0.004 + 1e-12
    pts = near_surface_points(mesh, 1500, 0.02, seed=6)
    ref, _ = exact_signed_distance_np(mesh, pts)
    band = np.abs(ref) <= 0.02
    got, _ = sdf.query(torch.as_tensor(pts[band], dtype=torch.float32))
    err = np.abs(got.numpy() - ref[band])
    report(f"{class_name} default grid vs exact", err)
    assert err.max() <= 5e-4


# ---------------------------------------------------------------------------------------------
# The grid_sample query against a plain 8-corner trilinear reference (the pre-grid_sample code).
# ---------------------------------------------------------------------------------------------
def trilinear_reference(sdf: ObjectSDF, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Grid-only query by explicit corner gathers: (distance incl. the outside-the-grid term,
    normalised interpolated normals, in-grid mask), differentiable in the distance."""
    p = points.reshape(-1, 3)
    lo = sdf.origin
    hi = sdf.origin + sdf.voxel * torch.as_tensor([s - 1 for s in sdf.shape], dtype=p.dtype)
    pc = torch.maximum(torch.minimum(p, hi), lo)
    outside = (p - pc).norm(dim=-1)
    u = (pc - sdf.origin) / sdf.voxel
    nx, ny, nz = sdf.shape
    i0 = torch.minimum(u.detach().floor().long().clamp(min=0), torch.as_tensor([nx - 2, ny - 2, nz - 2]))
    t = u - i0.to(p.dtype)
    vals, nrms = sdf.values.reshape(-1), sdf.node_normals.reshape(-1, 3)
    d = torch.zeros(len(p), dtype=p.dtype)
    n = torch.zeros(len(p), 3, dtype=p.dtype)
    for corner in range(8):
        off = [(corner >> 2) & 1, (corner >> 1) & 1, corner & 1]
        w = torch.ones(len(p), dtype=p.dtype)
        for k in range(3):
            w = w * (t[:, k] if off[k] else 1 - t[:, k])
        flat = ((i0[:, 0] + off[0]) * ny + i0[:, 1] + off[1]) * nz + i0[:, 2] + off[2]
        d = d + w * vals[flat]
        n = n + w.detach()[:, None] * nrms[flat]
    n = n / n.norm(dim=-1, keepdim=True).clamp(min=1e-12)
    return d + outside, n, outside == 0


def _probe_points(mesh: trimesh.Trimesh, seed: int) -> torch.Tensor:
    """Near-surface points, a fill of the padded bounds and points well outside the grid."""
    rng = np.random.default_rng(seed)
    near = near_surface_points(mesh, 1500, 0.02, seed=seed)
    far = rng.uniform(mesh.bounds[0] - 0.12, mesh.bounds[1] + 0.12, size=(1000, 3))
    return torch.as_tensor(np.concatenate([near, far]), dtype=torch.float32)


def _value_and_grad(fn, points: torch.Tensor):
    p = points.clone().requires_grad_(True)
    out = fn(p)
    d = out[0] if isinstance(out, tuple) else out
    # Unequal weights, so a permuted or mis-scattered gradient cannot cancel out.
    (d * torch.linspace(0.5, 1.5, len(d))).sum().backward()
    return d.detach(), (out[1] if isinstance(out, tuple) else None), p.grad


@pytest.fixture(scope="module")
def mug_grid_sdf():
    """A library object's grid-only SDF (exact fallback off, as the refinement config builds it)."""
    from synmandex_envs.objects import get_object

    mesh = get_object("mug_003").mesh
    return mesh, ObjectSDF.from_mesh(mesh, resolution=24, tolerance=1.0, cache=False)


def test_grid_query_matches_trilinear_reference(mug_grid_sdf):
    mesh, sdf = mug_grid_sdf
    assert sdf.n_exact_cells == 0
    pts = _probe_points(mesh, seed=11)
    d_ref, n_ref, g_ref = _value_and_grad(lambda p: trilinear_reference(sdf, p)[:2], pts)
    d, n, g = _value_and_grad(sdf.query, pts)
    assert torch.allclose(d, d_ref, atol=1e-6, rtol=0)  # m
    assert torch.allclose(n, n_ref, atol=1e-4, rtol=0)  # normals turn fast only across kinks
    assert torch.allclose(g, g_ref, atol=1e-4, rtol=0)  # unit-ish gradients (m/m)
    assert not n.requires_grad and torch.allclose(n.norm(dim=-1), torch.ones(len(n)), atol=1e-5)
    assert bool((~trilinear_reference(sdf, pts)[2]).any())  # some probes lie outside the grid
    # Leading dims are kept, and the no-grad path (one combined sample) gives the same numbers.
    with torch.no_grad():
        d2, n2 = sdf.query(pts[:2400].reshape(40, 60, 3))
    assert d2.shape == (40, 60) and n2.shape == (40, 60, 3)
    assert torch.allclose(d2.reshape(-1), d[:2400], atol=1e-7) and torch.allclose(n2.reshape(-1, 3), n[:2400], atol=1e-6)


def test_distance_equals_query_values_and_gradients(mug_grid_sdf):
    mesh, sdf = mug_grid_sdf
    pts = _probe_points(mesh, seed=12).reshape(25, -1, 3)
    d_q, _, g_q = _value_and_grad(lambda p: sdf.query(p.reshape(-1, 3)), pts)
    d_d, _, g_d = _value_and_grad(lambda p: sdf.distance(p.reshape(-1, 3)), pts)
    assert torch.equal(d_q, d_d) and torch.equal(g_q, g_d)
    assert sdf.distance(pts).shape == pts.shape[:-1]
    with pytest.raises(SDFError):
        sdf.distance(torch.zeros(3, 2))


def test_exact_fallback_cells_still_exact(sdf_cache):
    """With the exact fallback on, points in flagged cells get the exact distance; the rest the
    trilinear reference (a library box, whose edges and corners flag cells)."""
    from synmandex_envs.objects import get_object

    mesh = get_object("box_003").mesh
    sdf = ObjectSDF.from_mesh(mesh, resolution=24)
    assert sdf.n_exact_cells > 0
    pts = _probe_points(mesh, seed=13)
    d, n, g = _value_and_grad(sdf.query, pts)
    d_ref, n_ref, g_ref = _value_and_grad(lambda p: trilinear_reference(sdf, p)[:2], pts)
    _, _, inside = trilinear_reference(sdf, pts)
    u = ((pts - sdf.origin) / sdf.voxel).floor().long()
    u = torch.minimum(u.clamp(min=0), torch.as_tensor([s - 2 for s in sdf.shape]))
    cell = (u[:, 0] * (sdf.shape[1] - 1) + u[:, 1]) * (sdf.shape[2] - 1) + u[:, 2]
    flagged = torch.as_tensor(np.isin(cell.numpy(), sdf._flagged)) & inside
    assert 100 < int(flagged.sum()) < len(pts) - 100
    exact_d, exact_n = sdf.query_exact(pts[flagged])
    assert np.abs(d[flagged].numpy() - exact_d).max() < 1e-6
    assert np.abs(n[flagged].numpy() - exact_n).max() < 1e-4
    # The gradient of an exact distance is the outward normal (times the test's weights).
    wts = torch.linspace(0.5, 1.5, len(pts))[flagged, None]
    assert torch.allclose(g[flagged], torch.as_tensor(exact_n, dtype=torch.float32) * wts, atol=1e-4)
    rest = ~flagged
    assert torch.allclose(d[rest], d_ref[rest], atol=1e-6, rtol=0)
    assert torch.allclose(n[rest], n_ref[rest], atol=1e-4, rtol=0)
    assert torch.allclose(g[rest], g_ref[rest], atol=1e-4, rtol=0)
    # distance() takes the same fallback.
    assert torch.equal(sdf.distance(pts), d)


def test_smooth_normals_match_trilinear_reference_with_gradients(mug_grid_sdf):
    """smooth_normals: normalised trilinear node normals whose weights keep their gradient."""
    mesh, sdf = mug_grid_sdf
    pts = _probe_points(mesh, seed=14)

    def reference(p):
        lo = sdf.origin
        hi = sdf.origin + sdf.voxel * torch.as_tensor([s - 1 for s in sdf.shape], dtype=p.dtype)
        u = (torch.maximum(torch.minimum(p, hi), lo) - sdf.origin) / sdf.voxel
        nx, ny, nz = sdf.shape
        i0 = torch.minimum(u.detach().floor().long().clamp(min=0), torch.as_tensor([nx - 2, ny - 2, nz - 2]))
        t = u - i0.to(p.dtype)
        nodes = sdf.node_normals.reshape(-1, 3)
        out = torch.zeros_like(p)
        for corner in range(8):
            off = [(corner >> 2) & 1, (corner >> 1) & 1, corner & 1]
            w = torch.ones(len(p), dtype=p.dtype)
            for k in range(3):
                w = w * (t[:, k] if off[k] else 1 - t[:, k])
            out = out + w[:, None] * nodes[((i0[:, 0] + off[0]) * ny + i0[:, 1] + off[1]) * nz + i0[:, 2] + off[2]]
        return out / out.norm(dim=-1, keepdim=True).clamp_min(1e-9)

    weights = torch.as_tensor(np.random.default_rng(15).normal(size=(len(pts), 3)), dtype=torch.float32)
    grads = []
    for fn in (reference, sdf.smooth_normals):
        p = pts.clone().requires_grad_(True)
        n = fn(p)
        (n * weights).sum().backward()
        grads.append((n.detach(), p.grad))
    (n_ref, g_ref), (n_new, g_new) = grads
    assert torch.allclose(n_new, n_ref, atol=1e-4, rtol=0)  # short interpolated normals amplify rounding
    scale = float(g_ref.abs().max())  # ~1/voxel near kinks
    # Where the interpolated normal is short (deep inside) 1/|n| amplifies float32 rounding.
    assert scale > 10 and torch.allclose(g_new, g_ref, atol=1e-4 * scale, rtol=0)
    assert sdf.smooth_normals(pts.reshape(50, -1, 3)).shape == (50, len(pts) // 50, 3)
