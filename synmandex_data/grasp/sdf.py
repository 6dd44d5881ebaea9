"""Object signed-distance queries for grasp refinement.

:class:`ObjectSDF` answers "how far is this point from the object surface, and which way is out"
for large batches of points (hand surface points, collision-sphere centres, contact points), in
torch, differentiably with respect to the points.

Convention: the signed distance is **negative inside** the object and positive outside (trimesh's
``proximity.signed_distance`` is positive inside; this module does not use it). Normals point
**outward** (the direction of increasing signed distance). All lengths are metres, in the object
frame of the mesh given to :meth:`ObjectSDF.from_mesh`.

How it works
------------
* A regular grid over the mesh bounds (plus ``padding``) holds the exact signed distance and the
  exact outward direction at every node within ``exact_band`` (+ margin) of the surface; nodes
  farther out take the upsampled values of the exact stride-2 subgrid. Exact values come from
  this module's own batched point-triangle closest-point routine (Ericson's region test) with the sign taken from
  angle-weighted pseudo-normals (Baerentzen & Aanaes 2005), so vertices and edges get the right sign.
  trimesh's own closest-point query is ~5k points/s on a 1k-face mesh, too slow for ~10^5 nodes,
  and it can miss the closest face of large triangles. Long faces are split for the candidate
  search only (``max_edge``); winners are evaluated on their unsplit parent face.
* A query interpolates the grid trilinearly. Trilinear interpolation of a distance field is accurate
  where the field is smooth and wrong by up to ~h/2 across its kinks (the medial axis inside a box,
  sharp edges, thin walls). Cells whose 8 corner normals disagree by more than ``2 * tolerance / h``
  radians (interpolating across a normal turn of theta costs about h*theta/4) and that lie within
  ``exact_band`` of the surface are *flagged* at build time, and so is every cell with a corner
  within one cell diagonal of the surface (``exact_surface``: surface detail the corners miss,
  such as thin air gaps and creases). A flagged cell stores candidate faces and points in it get
  the exact distance to the nearest candidate instead. Rough cells whose conservative list (every
  face whose bounding box is within ``min corner |d| + 1.5 * diagonal`` of the cell centre, hence
  every face that can be closest somewhere in the cell) has <= 128 faces store that list: exact.
  Other cells store a heuristic list: the closest faces of the cell's corners and centre (27-point
  sample for deep medial cells such as a bottle's axis) plus every face sharing a vertex with
  them; it can miss a face that is closest only strictly inside the cell. Measured at the default
  grid (48 cells, spacing <= 4 mm) on sphere/box/capsule/fan-capped cylinder/torus primitives and
  procedural library objects (cup, bottle, stapler, donut, piggy bank, handlebar; points within
  2 cm of the surface): max error 0.12-0.38 mm against the 0.5 mm ``tolerance``. The price is
  CPU query time (~10-40 us per point with backward on a loaded 2-core machine); with
  ``tolerance >= voxel`` the fallback is off and queries are pure trilinear (~1-3 us per point).
  :meth:`ObjectSDF.query_exact` is exact everywhere.
* Points outside the grid get the distance at the nearest grid point plus the distance to it
  (an upper bound that keeps the gradient pointing back toward the object).

Grids are cached on disk (``SYNMANDEX_CACHE_DIR``, default ``<repo>/.cache/synmandex``) keyed by a
hash of the mesh arrays and the build parameters.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import trimesh
from scipy.spatial import cKDTree

from synmandex_envs import runtime

__all__ = ["ObjectSDF", "SDFError", "cache_dir", "exact_signed_distance_np"]

_CACHE_VERSION = "sdf-v2"  # bump when the build changes: old cache entries are then ignored
_DEFAULT_RESOLUTION = 48  # cells along the longest padded axis
_DEFAULT_MAX_VOXEL = 0.004  # m; measured: <= 0.42 mm error within 2 cm on the procedural library
# Upper bound on point x candidate-triangle pairs evaluated at once (memory ~ 40 floats per pair).
_PAIR_BUDGET = 2_000_000


class SDFError(ValueError):
    """Raised for meshes or queries the SDF cannot handle (open mesh, bad shapes, bad parameters)."""


def cache_dir() -> Path:
    """Directory for cached SDF grids: ``$SYNMANDEX_CACHE_DIR`` or ``<repo>/.cache/synmandex``."""
    return runtime.cache_dir()


# ----------------------------------------------------------------------------------------------
# Mesh preprocessing: outward face normals and pseudo-normals for edges and vertices.
# ----------------------------------------------------------------------------------------------
@dataclass
class _MeshTables:
    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int64
    face_normals: np.ndarray  # (F, 3) unit outward
    edge_normals: np.ndarray  # (F, 3, 3): pseudo-normal of local edge k (0: v0v1, 1: v1v2, 2: v2v0)
    vertex_normals: np.ndarray  # (V, 3) angle-weighted pseudo-normals
    vertex_faces: np.ndarray  # (V, k) faces around each vertex, -1 padded
    vertex_tree: cKDTree  # over vertices
    centroid_tree: cKDTree  # over face centroids
    face_radius: float  # max distance from a face centroid to its corners
    face_lo: np.ndarray  # (F, 3) face bounding boxes
    face_hi: np.ndarray  # (F, 3)
    face_neighbors: np.ndarray  # (F, 3) faces sharing an edge with each face, -1 padded
    parent: np.ndarray | None = None  # (F,) face of ``base`` each face was split from
    base: "_MeshTables | None" = None  # the unsplit mesh (None: these tables are the base)

    @property
    def root(self) -> "_MeshTables":
        return self if self.base is None else self.base


def _normalize_np(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def _mesh_tables(
    mesh: trimesh.Trimesh, require_watertight: bool, max_edge: float | None = None
) -> _MeshTables:
    if not isinstance(mesh, trimesh.Trimesh):
        raise SDFError(f"ObjectSDF needs a trimesh.Trimesh, got {type(mesh).__name__}")
    if len(mesh.faces) == 0:
        raise SDFError("ObjectSDF: the mesh has no faces")
    mesh = mesh.copy()
    # Duplicate vertices would split edges and break the pseudo-normals' sign test.
    mesh.merge_vertices()
    mesh.remove_unreferenced_vertices()
    if require_watertight and not mesh.is_watertight:
        raise SDFError(
            "ObjectSDF: the mesh is not watertight, so inside/outside is undefined; "
            "repair it (synmandex_envs.objects processing) or pass require_watertight=False"
        )
    if mesh.is_watertight and mesh.volume < 0:
        mesh.invert()  # faces wound inward: flip so that face normals point out
    base = _tables_from(mesh)
    # Split long faces for the candidate search (midpoint subdivision leaves the surface, hence
    # the SDF, unchanged, and new edges/vertices get the right pseudo-normals). Small faces keep
    # the culling tight; long thin faces (cylinder sides) otherwise make every face a candidate
    # everywhere. Results are reported on the base mesh's faces via ``parent``.
    if max_edge is None:
        max_edge = float(np.ptp(mesh.vertices, axis=0).max()) / 4.0
    if max_edge > 0 and mesh.edges_unique_length.max() > max_edge:
        v_sub, f_sub, parent = trimesh.remesh.subdivide_to_size(
            mesh.vertices, mesh.faces, max_edge=max_edge, return_index=True
        )
        sub = trimesh.Trimesh(v_sub, f_sub, process=False)
        sub.merge_vertices()  # keeps face order: parent stays aligned
        search = _tables_from(sub)
        search.parent = np.asarray(parent, dtype=np.int64)
        search.base = base
        return search
    return base


def _tables_from(mesh: trimesh.Trimesh) -> _MeshTables:
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    tri = v[f]  # (F, 3, 3)
    fn = _normalize_np(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))

    # Edge pseudo-normals: sum of the normals of the faces sharing the edge.
    local = np.array([[0, 1], [1, 2], [2, 0]])
    edges = np.sort(f[:, local], axis=-1).reshape(-1, 2)  # (3F, 2)
    uniq, inverse = np.unique(edges, axis=0, return_inverse=True)
    acc = np.zeros((len(uniq), 3))
    np.add.at(acc, inverse.reshape(-1), np.repeat(fn, 3, axis=0))
    en = _normalize_np(acc)[inverse.reshape(-1)].reshape(-1, 3, 3)

    # Vertex pseudo-normals: face normals weighted by the face's angle at the vertex.
    vn = np.zeros_like(v)
    for k in range(3):
        e1 = tri[:, (k + 1) % 3] - tri[:, k]
        e2 = tri[:, (k + 2) % 3] - tri[:, k]
        cosang = np.sum(_normalize_np(e1) * _normalize_np(e2), axis=-1)
        ang = np.arccos(np.clip(cosang, -1.0, 1.0))
        np.add.at(vn, f[:, k], fn * ang[:, None])
    vn = _normalize_np(vn)
    vf = np.asarray(mesh.vertex_faces, dtype=np.int64)
    centroids = tri.mean(axis=1)
    face_radii = np.linalg.norm(tri - centroids[:, None], axis=-1).max(axis=1)
    nb = np.full((len(f), 3), -1, dtype=np.int64)
    count = np.zeros(len(f), dtype=np.int64)
    for a, b in np.asarray(mesh.face_adjacency, dtype=np.int64):
        if count[a] < 3:
            nb[a, count[a]] = b
            count[a] += 1
        if count[b] < 3:
            nb[b, count[b]] = a
            count[b] += 1
    return _MeshTables(v, f, fn, en, vn, vf, cKDTree(v), cKDTree(centroids),
                       float(face_radii.max()), tri.min(axis=1), tri.max(axis=1), nb)


# ----------------------------------------------------------------------------------------------
# Exact point-to-triangle closest points (batched, torch, differentiable w.r.t. the points).
# ----------------------------------------------------------------------------------------------
def _safe_div(num: torch.Tensor, den: torch.Tensor) -> torch.Tensor:
    # torch.where evaluates both branches; a zero denominator in an unselected branch would
    # still poison gradients with NaN, so denominators are made nonzero first.
    den = torch.where(den.abs() > 1e-30, den, torch.ones_like(den))
    return num / den


def _closest_point_triangle(p: torch.Tensor, a: torch.Tensor, b: torch.Tensor, c: torch.Tensor):
    """Closest point on triangles (a, b, c) to points p, all (..., 3) broadcastable.

    Returns (closest (..., 3), region (...) int64) with region 0 = face interior,
    1/2/3 = edge v0v1 / v1v2 / v2v0, 4/5/6 = vertex v0 / v1 / v2 (Ericson, Real-Time
    Collision Detection 5.1.5, evaluated branch-free with the original test priority).
    """
    ab, ac, ap = b - a, c - a, p - a
    d1 = (ab * ap).sum(-1)
    d2 = (ac * ap).sum(-1)
    bp = p - b
    d3 = (ab * bp).sum(-1)
    d4 = (ac * bp).sum(-1)
    cp = p - c
    d5 = (ab * cp).sum(-1)
    d6 = (ac * cp).sum(-1)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2

    denom = va + vb + vc
    v = _safe_div(vb, denom)
    w = _safe_div(vc, denom)
    closest = a + ab * v[..., None] + ac * w[..., None]
    region = torch.zeros(closest.shape[:-1], dtype=torch.int64, device=p.device)

    # Overwrite in reverse priority so the first matching test of the sequential algorithm wins.
    def put(mask, point, code):
        nonlocal closest, region
        closest = torch.where(mask[..., None], point, closest)
        region = torch.where(mask, torch.full_like(region, code), region)

    m_bc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    t_bc = _safe_div(d4 - d3, (d4 - d3) + (d5 - d6))
    put(m_bc, b + (c - b) * t_bc[..., None], 2)
    m_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    put(m_ac, a + ac * _safe_div(d2, d2 - d6)[..., None], 3)
    m_c = (d6 >= 0) & (d5 <= d6)
    put(m_c, c.expand_as(closest), 6)
    m_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    put(m_ab, a + ab * _safe_div(d1, d1 - d3)[..., None], 1)
    m_b = (d3 >= 0) & (d4 <= d3)
    put(m_b, b.expand_as(closest), 5)
    m_a = (d1 <= 0) & (d2 <= 0)
    put(m_a, a.expand_as(closest), 4)
    return closest, region


class _ExactTables:
    """Mesh tables as torch tensors on one device/dtype, for exact queries."""

    def __init__(self, tables: _MeshTables, device: torch.device, dtype: torch.dtype):
        kw = dict(device=device, dtype=dtype)
        # The candidate search runs over ``tables``' (possibly split) faces in float32 (2-3x
        # faster on CPU; a near-tie it gets wrong changes the distance by ~1e-9 m).
        self.tri_search = torch.as_tensor(tables.vertices[tables.faces], device=device, dtype=torch.float32)
        # The winner is evaluated on its unsplit parent face in ``dtype``: splitting long faces
        # into 4 creates T-junctions on the short edges of unsplit neighbours, whose edge/vertex
        # pseudo-normals would then be wrong; the parent mesh's are right.
        root = tables.root
        self.parent = None if tables.parent is None else torch.as_tensor(tables.parent, device=device)
        self.tri = torch.as_tensor(root.vertices[root.faces], **kw)  # (F, 3, 3)
        self.face_normals = torch.as_tensor(root.face_normals, **kw)
        self.edge_normals = torch.as_tensor(root.edge_normals, **kw)
        # Vertex pseudo-normals gathered per face corner: (F, 3, 3).
        self.corner_normals = torch.as_tensor(root.vertex_normals[root.faces], **kw)
        self.n_faces = len(root.faces)


def _exact_from_candidates(
    points: torch.Tensor, cand: torch.Tensor, tables: _ExactTables, return_face: bool = False
):
    """Exact signed distance and outward normal of points (N, 3) given candidate faces (N, M).

    ``cand`` holds face indices of the search mesh, -1 for padding; every row needs at least one
    valid entry and must contain the true closest face. Differentiable w.r.t. ``points``. The
    returned face indexes the unsplit (root) mesh.
    """
    rows = torch.arange(len(points), device=points.device)
    # Pass 1, no autograd: which candidate is closest. Keeping the (N, M) temporaries out of the
    # autograd graph is what makes large candidate sets affordable.
    with torch.no_grad():
        valid = cand >= 0
        idx = cand.clamp(min=0)
        tri = tables.tri_search[idx]  # (N, M, 3, 3)
        p = points.detach().to(torch.float32)[:, None, :]
        closest, _ = _closest_point_triangle(p, tri[..., 0, :], tri[..., 1, :], tri[..., 2, :])
        sq = ((p - closest) ** 2).sum(-1)
        sq = torch.where(valid, sq, torch.full_like(sq, float("inf")))
        face = idx[rows, sq.argmin(dim=1)]
        if tables.parent is not None:
            face = tables.parent[face]
    # Pass 2: the winning (unsplit) face only, with gradients.
    tri_b = tables.tri[face]
    closest_b, reg = _closest_point_triangle(points, tri_b[:, 0], tri_b[:, 1], tri_b[:, 2])
    diff_b = points - closest_b
    # Pseudo-normal of the closest feature decides the sign (ties between faces sharing that
    # feature are harmless: they share its pseudo-normal).
    fn = tables.face_normals[face]
    en = tables.edge_normals[face, (reg - 1).clamp(0, 2)]
    vn = tables.corner_normals[face, (reg - 4).clamp(0, 2)]
    pseudo = torch.where((reg == 0)[:, None], fn, torch.where((reg <= 3)[:, None], en, vn))
    sign = torch.where((diff_b * pseudo).sum(-1) >= 0, 1.0, -1.0).to(points.dtype)
    dist = torch.sqrt((diff_b * diff_b).sum(-1).clamp(min=1e-24))
    # Face region: the signed plane distance is smooth (no sqrt kink at the surface).
    plane = (diff_b * fn).sum(-1)
    sdf = torch.where(reg == 0, plane, sign * dist)
    # Outward direction: away from the closest point, or the pseudo-normal when on the surface.
    away = sign[:, None] * diff_b.detach() / dist.detach()[:, None]
    flat = (reg == 0) | (dist.detach() < 1e-9)
    normal = torch.where(flat[:, None], pseudo, away)
    if return_face:
        return sdf, normal.detach(), face
    return sdf, normal.detach()


def _pad(lists: list, width: int | None = None) -> np.ndarray:
    m = max(1, max((len(x) for x in lists), default=1)) if width is None else width
    arr = np.full((len(lists), m), -1, dtype=np.int64)
    for i, x in enumerate(lists):
        arr[i, : len(x)] = x
    return arr


def _run_batched(points: np.ndarray, cand: np.ndarray, tables: _ExactTables):
    """Exact SDF, normals and closest face of points (N, 3) against per-point candidates (N, M)."""
    sdf = np.empty(len(points))
    nrm = np.empty((len(points), 3))
    face = np.empty(len(points), dtype=np.int64)
    chunk = max(1, _PAIR_BUDGET // max(1, cand.shape[1]))
    with torch.no_grad():
        for s in range(0, len(points), chunk):
            a, b, f = _exact_from_candidates(
                torch.as_tensor(points[s : s + chunk], dtype=tables.tri.dtype),
                torch.as_tensor(cand[s : s + chunk]),
                tables,
                return_face=True,
            )
            sdf[s : s + chunk] = a.numpy()
            nrm[s : s + chunk] = b.numpy()
            face[s : s + chunk] = f.numpy()
    return sdf, nrm, face


def exact_signed_distance_np(
    mesh: trimesh.Trimesh, points: np.ndarray, require_watertight: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Exact signed distance (negative inside, m) and outward normals for points (N, 3) in the mesh frame.

    Float64 on CPU; used to build grids and as the reference for admission metrics.
    """
    tables = _mesh_tables(mesh, require_watertight)
    sdf, nrm, _ = _exact_np(tables, np.asarray(points, dtype=np.float64).reshape(-1, 3))
    return sdf, nrm


def _candidate_pairs(
    tables: _MeshTables, centres: np.ndarray, radii: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(owner, face) pairs: every face whose bounding box comes within ``radii`` of ``centres``.

    Conservative: the bounding-box distance never exceeds the true point-triangle distance.
    """
    radii = radii * (1 + 1e-7) + 1e-9
    # A centroid ball of radius r + max face radius holds every face that comes within r...
    lists = tables.centroid_tree.query_ball_point(centres, radii + tables.face_radius)
    lengths = np.fromiter((len(c) for c in lists), dtype=np.int64, count=len(lists))
    owner = np.repeat(np.arange(len(centres)), lengths)
    flat = np.fromiter((f for c in lists for f in c), dtype=np.int64, count=int(lengths.sum()))
    # ...then the per-face bounding box trims it (long thin faces make the ball loose).
    d = np.maximum(0.0, np.maximum(tables.face_lo[flat] - centres[owner],
                                   centres[owner] - tables.face_hi[flat]))
    keep = np.einsum("ij,ij->i", d, d) <= radii[owner] ** 2
    return owner[keep], flat[keep]


def _point_candidates(
    tables: _MeshTables, points: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(point, face) pairs that can hold each point's closest face, given |sdf(p)| <= upper(p)."""
    return _candidate_pairs(tables, points, upper)


def _exact_np(
    tables: _MeshTables, points: np.ndarray, dtype: torch.dtype = torch.float64
) -> tuple[np.ndarray, np.ndarray]:
    """Exact signed distance, outward normals and closest face of points (N, 3), numpy."""
    ex = _ExactTables(tables, torch.device("cpu"), dtype)
    # Tight upper bound on each point's |distance|: the exact distance to the faces around its
    # nearest vertex (usually the true answer already).
    # (Any face gives an upper bound; a few faces of the nearest vertex keep this pass cheap even
    # around high-valence vertices such as a cap's fan centre.)
    _, vi = tables.vertex_tree.query(points)
    upper, _, _ = _run_batched(points, tables.vertex_faces[vi][:, :6], ex)
    upper = np.abs(upper)
    owner, flat = _point_candidates(tables, points, upper)
    lengths = np.bincount(owner, minlength=len(points))
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    order = np.argsort(lengths, kind="stable")
    sorted_len = lengths[order]
    sdf = np.empty(len(points))
    nrm = np.empty((len(points), 3))
    face = np.empty(len(points), dtype=np.int64)
    i = 0
    while i < len(order):
        # Sorted by candidate count; a batch spans counts within 1.5x so padding wastes little.
        m0 = max(1, int(sorted_len[i]))
        j = int(np.searchsorted(sorted_len, max(int(1.5 * m0), m0 + 4), side="right"))
        j = max(i + 1, min(j, i + max(1, _PAIR_BUDGET // max(1, int(sorted_len[j - 1])))))
        sel = order[i:j]
        m = max(1, int(lengths[sel].max()))
        col = np.arange(m)
        cand = np.where(col[None] < lengths[sel, None],
                        flat[np.minimum(starts[sel, None] + col[None], len(flat) - 1)], -1)
        s, n, f = _run_batched(points[sel], cand, ex)
        sdf[sel] = s
        nrm[sel] = n
        face[sel] = f
        i = j
    return sdf, nrm, face


# ----------------------------------------------------------------------------------------------
# The grid.
# ----------------------------------------------------------------------------------------------
def _mesh_hash(mesh: trimesh.Trimesh, params: tuple) -> str:
    h = hashlib.sha256()
    h.update(_CACHE_VERSION.encode())
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    h.update(repr(params).encode())
    return h.hexdigest()[:24]


class ObjectSDF:
    """Signed distance (negative inside, m) and outward normals of one rigid object, queried in torch.

    Build with :meth:`from_mesh`; query with :meth:`query` (grid + exact fallback, differentiable),
    :meth:`distance` (the same distances without normals, cheaper) or :meth:`query_exact` (exact
    everywhere, slower; for metrics). Points are in the object
    (mesh) frame.
    """

    def __init__(
        self,
        values: np.ndarray,
        normals: np.ndarray,
        origin: np.ndarray,
        voxel: float,
        flagged: np.ndarray,
        cell_cands: np.ndarray,
        tables: _MeshTables,
        params: dict,
        device: torch.device | str = "cpu",
        dtype: torch.dtype = torch.float32,
    ):
        self.device = torch.device(device)
        self.dtype = dtype
        self.voxel = float(voxel)
        self.shape = tuple(int(s) for s in values.shape)
        self.params = dict(params)
        kw = dict(device=self.device, dtype=dtype)
        self.origin = torch.as_tensor(origin, **kw)
        self.values = torch.as_tensor(values, **kw)
        self.node_normals = torch.as_tensor(normals, **kw)
        # The grid as grid_sample volumes, (1, C, nz, ny, nx): grid_sample reads its sample
        # coordinates (x, y, z) as indices into (W, H, D), so storing the grid z-major lets
        # object-frame xyz go in unpermuted. Distance alone (the differentiable channel),
        # normals alone and both (one no-grad pass).
        self._vol_d = self.values.permute(2, 1, 0)[None, None].contiguous()
        self._vol_n = self.node_normals.permute(3, 2, 1, 0)[None].contiguous()
        self._vol_dn = torch.cat([self._vol_d, self._vol_n], dim=1).contiguous()
        # Object-frame offset (m) -> grid_sample's [-1, 1] (align_corners=True: -1 and 1 are the
        # first and last nodes).
        n_minus_1 = torch.as_tensor([s - 1 for s in self.shape], **kw)
        self._to_unit = 2.0 / (self.voxel * n_minus_1)
        # cell id -> row in cell_cands, or -1 when the cell is interpolated.
        cells = tuple(s - 1 for s in self.shape)
        lookup = np.full(int(np.prod(cells)), -1, dtype=np.int64)
        lookup[flagged] = np.arange(len(flagged))
        self._cell_row = torch.as_tensor(lookup, device=self.device)
        self._cell_cands = torch.as_tensor(cell_cands, device=self.device)
        self._cell_width = (self._cell_cands >= 0).sum(dim=1)
        edges = [0, 8, 16, 32, 64, 128]
        while edges[-1] < cell_cands.shape[1]:
            edges.append(edges[-1] * 2)
        self._width_buckets = [(a, min(b, cell_cands.shape[1])) for a, b in zip(edges[:-1], edges[1:])
                               if a < cell_cands.shape[1]]
        self._flagged = flagged
        self._tables = tables
        # Fallback candidates index the unsplit mesh (few, large faces are fine there).
        self._exact = _ExactTables(tables.root, self.device, dtype)
        self._exact_cpu64: _ExactTables | None = None
        self.lo = self.origin
        self.hi = self.origin + self.voxel * torch.as_tensor(
            [s - 1 for s in self.shape], **kw
        )

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mesh(
        cls,
        mesh: trimesh.Trimesh,
        resolution: int | None = None,
        padding: float = 0.03,
        voxel_size: float | None = None,
        max_voxel: float | None = None,
        tolerance: float = 5e-4,
        exact_band: float = 0.02,
        exact_surface: bool = True,
        device: torch.device | str = "cpu",
        dtype: torch.dtype = torch.float32,
        cache: bool = True,
        require_watertight: bool = True,
    ) -> "ObjectSDF":
        """Build (or load from cache) the SDF of a watertight mesh given in the object frame (m).

        Args:
            mesh: watertight triangle mesh, metres, object frame.
            resolution: grid cells along the longest padded axis (ignored if ``voxel_size`` is set).
                Default (None): 48 cells with the spacing capped at 4 mm (``max_voxel``), which
                keeps long objects accurate; an explicit value is used as given.
            padding: margin (m) added around the mesh bounds on every side.
            voxel_size: grid spacing (m); overrides ``resolution`` and ``max_voxel``.
            max_voxel: upper bound (m) on the spacing chosen from ``resolution`` (None: 4 mm when
                ``resolution`` is None, no bound otherwise).
            tolerance: target max error (m) of :meth:`query` within ``exact_band`` of the surface;
                sets which cells use the exact fallback.
            exact_band: distance (m) from the surface within which ``tolerance`` is aimed at.
            exact_surface: also use the exact fallback in every cell with a corner within one cell
                diagonal of the surface (surface detail the corners miss: thin air gaps, creases);
                about 2-3x the query cost on CPU. Ignored when ``tolerance >= voxel`` (grid-only
                accuracy requested).
            device, dtype: where queries run.
            cache: read/write the grid under :func:`cache_dir`.
            require_watertight: refuse open meshes (inside/outside would be undefined).
        """
        if resolution is None:
            resolution = _DEFAULT_RESOLUTION
            if max_voxel is None:
                max_voxel = _DEFAULT_MAX_VOXEL
        if resolution < 2 and voxel_size is None:
            raise SDFError(f"ObjectSDF: resolution must be >= 2, got {resolution}")
        if padding < 0 or tolerance <= 0 or exact_band < 0:
            raise SDFError("ObjectSDF: padding and exact_band must be >= 0 and tolerance > 0")
        bmin = np.asarray(mesh.bounds[0], dtype=np.float64) - padding
        bmax = np.asarray(mesh.bounds[1], dtype=np.float64) + padding
        ext = bmax - bmin
        if voxel_size is not None:
            h = float(voxel_size)
        else:
            # Long objects (handlebars, vases) would otherwise get coarse voxels along their thin
            # axes too, where curvature is high; cap the spacing.
            h = float(ext.max() / resolution)
            if max_voxel is not None:
                h = min(h, float(max_voxel))
        if h <= 0:
            raise SDFError(f"ObjectSDF: voxel size must be positive, got {h}")
        n = np.maximum(3, np.ceil(ext / h).astype(np.int64) + 1)
        n = n + (1 - n % 2)  # odd node counts: the build solves the stride-2 subgrid first
        if np.prod(n) > 64_000_000:
            raise SDFError(f"ObjectSDF: grid {tuple(n)} is too large; raise voxel_size")
        params = dict(voxel=h, shape=tuple(int(x) for x in n), padding=padding,
                      tolerance=tolerance, exact_band=exact_band, exact_surface=bool(exact_surface))
        tables = _mesh_tables(mesh, require_watertight)
        key = _mesh_hash(mesh, tuple(sorted(params.items())))
        path = cache_dir() / f"{key}.npz"
        if cache and path.is_file():
            try:
                z = np.load(path)
                return cls(z["values"], z["normals"], z["origin"], float(z["voxel"]),
                           z["flagged"], z["cell_cands"], tables, params, device, dtype)
            except (OSError, KeyError, ValueError):
                pass  # a corrupt cache entry is rebuilt below
        origin = bmin
        values, normals, flagged, cell_cands = _build_grid(tables, origin, h, n, tolerance, exact_band,
                                                           exact_surface)
        if cache:
            # Atomic write: a crash never leaves a truncated cache entry.
            runtime.atomic_write(path, lambda fh: np.savez(fh, values=values, normals=normals, origin=origin, voxel=h,
                                                           flagged=flagged, cell_cands=cell_cands))
        return cls(values, normals, origin, h, flagged, cell_cands, tables, params, device, dtype)

    @property
    def n_exact_cells(self) -> int:
        """Number of grid cells that use the exact fallback."""
        return int(len(self._flagged))

    # ------------------------------------------------------------------ queries
    def query(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Signed distance (..., ) in m (negative inside) and outward unit normals (..., 3).

        ``points`` (..., 3) in the object frame, on this SDF's device. The distance is
        differentiable w.r.t. ``points``; normals are returned detached.
        """
        return self._query(points, True, "query")

    def distance(self, points: torch.Tensor) -> torch.Tensor:
        """Signed distance (..., ) in m (negative inside), differentiable w.r.t. ``points``.

        Equals ``query(points)[0]`` without the cost of the normals (for penetration terms).
        """
        return self._query(points, False, "distance")[0]

    def smooth_normals(self, points: torch.Tensor) -> torch.Tensor:
        """Outward unit normals (..., 3) that are differentiable w.r.t. ``points`` (..., 3, object
        frame): the trilinear interpolation of the node normals, normalised, with weights that
        keep their gradient (so force-balance terms can slide contacts along the surface).

        Grid-only (no exact fallback); points outside the grid take the nearest grid point's value.
        """
        if points.shape[-1] != 3:
            raise SDFError(f"ObjectSDF.smooth_normals: points must have shape (..., 3), got {tuple(points.shape)}")
        p = points.reshape(-1, 3).to(self.dtype)
        pc = torch.maximum(torch.minimum(p, self.hi), self.lo)
        nrm = self._sample(self._vol_n, self._unit(pc))  # (3, N)
        # sqrt of the clamped sum of squares == norm clamped at 1e-9, and fast in this layout.
        nrm = nrm / (nrm * nrm).sum(0).clamp(min=1e-18).sqrt()
        return nrm.T.reshape(points.shape).to(points.dtype)

    def _unit(self, pc: torch.Tensor) -> torch.Tensor:
        """In-grid points (N, 3) -> grid_sample coordinates (1, N, 1, 1, 3)."""
        return ((pc - self.origin) * self._to_unit - 1.0).view(1, -1, 1, 1, 3)

    @staticmethod
    def _sample(vol: torch.Tensor, unit: torch.Tensor) -> torch.Tensor:
        """Trilinear interpolation of a (1, C, nx, ny, nz) volume at ``unit`` -> (C, N): one
        grid_sample call (mode "bilinear" is trilinear on a 5-D input). Callers clamp points to
        the grid first, so padding_mode only matters for float rounding at the last node, where
        "border" keeps the sample on the grid."""
        out = torch.nn.functional.grid_sample(vol, unit, mode="bilinear", padding_mode="border",
                                              align_corners=True)
        return out.view(vol.shape[1], -1)

    def _query(self, points: torch.Tensor, with_normals: bool, name: str):
        if points.shape[-1] != 3:
            raise SDFError(f"ObjectSDF.{name}: points must have shape (..., 3), got {tuple(points.shape)}")
        lead = points.shape[:-1]
        p = points.reshape(-1, 3).to(self.dtype)
        pc = torch.maximum(torch.minimum(p, self.hi), self.lo)
        outside = (p - pc).norm(dim=-1)
        unit = self._unit(pc)

        def sample(vol: torch.Tensor) -> torch.Tensor:  # (C, N)
            return self._sample(vol, unit)

        nrm = None
        if not with_normals:
            sdf = sample(self._vol_d)[0]
        elif torch.is_grad_enabled() and unit.requires_grad:
            # Normals are detached: sample them in a second, gradient-free call so that the
            # backward pass only runs through the distance channel.
            sdf = sample(self._vol_d)[0]
            with torch.no_grad():
                nrm = sample(self._vol_n)
        else:
            both = sample(self._vol_dn)
            sdf, nrm = both[0], both[1:]
        if nrm is not None:
            # Channel-major (3, N): a sum of squares is ~50x faster than Tensor.norm over dim 0
            # or over a transposed view on CPU; normals carry no gradient, so no sqrt(0) concern.
            nrm = (nrm / (nrm * nrm).sum(0).sqrt().clamp(min=1e-12)).T

        if len(self._flagged):
            sdf, nrm = self._exact_fallback(p, pc, outside, sdf, nrm)
        sdf = sdf + outside
        if nrm is None:
            return sdf.reshape(lead), None
        return sdf.reshape(lead), nrm.reshape(*lead, 3).detach()

    def _exact_fallback(self, p: torch.Tensor, pc: torch.Tensor, outside: torch.Tensor,
                        sdf: torch.Tensor, nrm: torch.Tensor | None):
        """Replace the interpolated values of points (N, 3) inside flagged cells (and inside the
        grid) by exact ones. ``nrm`` None: distances only."""
        nx, ny, nz = self.shape
        cmax = torch.as_tensor([nx - 2, ny - 2, nz - 2], device=self.device)
        with torch.no_grad():
            u = (pc - self.origin) / self.voxel
            i0 = torch.minimum(u.floor().long().clamp(min=0), cmax)
        ix, iy, iz = i0.unbind(-1)
        cell = (ix * (ny - 1) + iy) * (nz - 1) + iz
        row = self._cell_row[cell]
        use = (row >= 0) & (outside == 0)
        if bool(use.any()):
            sel = use.nonzero().squeeze(-1)
            rows = row[sel]
            width = self._cell_width[rows]
            # Bucket by candidate count (rows are valid-first), so a few long lists (cells by a
            # high-valence vertex) do not make every point pay for the longest one.
            for lo, hi in self._width_buckets:
                b = ((width > lo) & (width <= hi)).nonzero().squeeze(-1)
                if len(b) == 0:
                    continue
                es, en = self._exact_chunked(p[sel[b]], self._cell_cands[rows[b], :hi])
                sdf = sdf.index_put((sel[b],), es)
                if nrm is not None:
                    nrm = nrm.index_put((sel[b],), en)
        return sdf, nrm

    def _exact_chunked(self, p: torch.Tensor, cand: torch.Tensor):
        chunk = max(1, _PAIR_BUDGET // cand.shape[1])
        if len(p) <= chunk:
            return _exact_from_candidates(p, cand, self._exact)
        parts = [_exact_from_candidates(p[s : s + chunk], cand[s : s + chunk], self._exact)
                 for s in range(0, len(p), chunk)]
        return torch.cat([a for a, _ in parts]), torch.cat([b for _, b in parts])

    def query_exact(self, points: torch.Tensor | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact signed distance (m, negative inside) and outward normals, float64 numpy.

        Not differentiable; for admission metrics (max penetration) and tests.
        """
        pts = points.detach().cpu().numpy() if isinstance(points, torch.Tensor) else np.asarray(points)
        if pts.shape[-1] != 3:
            raise SDFError(f"ObjectSDF.query_exact: points must have shape (..., 3), got {pts.shape}")
        lead = pts.shape[:-1]
        s, n, _ = _exact_np(self._tables, pts.reshape(-1, 3).astype(np.float64))
        return s.reshape(lead), n.reshape(*lead, 3)


def _dedupe_rows(cand: np.ndarray) -> np.ndarray:
    """Per row: unique ids first, then -1 padding."""
    cand = np.sort(cand, axis=1)
    cand[:, 1:][cand[:, 1:] == cand[:, :-1]] = -1
    return -np.sort(-cand, axis=1)


def _build_grid(tables: _MeshTables, origin: np.ndarray, h: float, n: np.ndarray,
                tolerance: float, exact_band: float, exact_surface: bool = True,
                max_exact_candidates: int = 128):
    """Exact node values/normals (within the band), flagged cells and their candidate faces.

    ``n`` must be odd per axis: the stride-2 subgrid is solved exactly first, and fine nodes far
    from the surface (beyond the band by more than the coarse interpolation error) take its
    trilinear upsampling.
    """
    axes = [origin[k] + h * np.arange(n[k]) for k in range(3)]
    coarse_axes = [a[::2] for a in axes]
    cnodes = np.stack(np.meshgrid(*coarse_axes, indexing="ij"), axis=-1).reshape(-1, 3)
    cs, cn, cf = _exact_np(tables, cnodes)
    cshape = tuple(len(a) for a in coarse_axes)
    coarse = torch.as_tensor(np.concatenate([cs.reshape(*cshape, 1), cn.reshape(*cshape, 3)], -1))
    up = torch.nn.functional.interpolate(
        coarse.permute(3, 0, 1, 2)[None], size=tuple(int(x) for x in n), mode="trilinear",
        align_corners=True,
    )[0].permute(1, 2, 3, 0).numpy()
    values = up[..., 0].copy()
    normals = _normalize_np(up[..., 1:])
    faces = np.full(tuple(n), -1, dtype=np.int64)  # closest face per node where solved exactly
    diag = h * np.sqrt(3.0)
    # The SDF is 1-Lipschitz, so upsampling errs by at most the coarse cell diagonal (2 * diag).
    need = np.abs(values) <= exact_band + 4 * diag
    need[::2, ::2, ::2] = False  # already exact
    idx = np.nonzero(need.reshape(-1))[0]
    if len(idx):
        fine = np.stack(np.unravel_index(idx, tuple(n)), -1) * h + origin
        fs, fn, ff = _exact_np(tables, fine)
        values.reshape(-1)[idx] = fs
        normals.reshape(-1, 3)[idx] = fn
        faces.reshape(-1)[idx] = ff
    values[::2, ::2, ::2] = cs.reshape(cshape)
    normals[::2, ::2, ::2] = cn.reshape(*cshape, 3)
    faces[::2, ::2, ::2] = cf.reshape(cshape)

    # Corner statistics per cell: min |sdf|, the spread of corner normals, corner closest faces.
    corners_v, corners_n, corners_f = [], [], []
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                sl = (slice(dx, n[0] - 1 + dx), slice(dy, n[1] - 1 + dy), slice(dz, n[2] - 1 + dz))
                corners_v.append(np.abs(values[sl]))
                corners_n.append(normals[sl])
                corners_f.append(faces[sl])
    cv = np.stack(corners_v, axis=-1)  # (cx, cy, cz, 8)
    cnr = np.stack(corners_n, axis=-2)  # (cx, cy, cz, 8, 3)
    mean = _normalize_np(cnr.sum(axis=-2))
    spread = np.arccos(np.clip((cnr * mean[..., None, :]).sum(-1).min(axis=-1), -1.0, 1.0))
    # Interpolating across a kink where the normal turns by theta errs by about h*theta/4 (a smooth
    # turn: h*theta/8); flag at half the budget (theta > 2*tolerance/h) for margin.
    near = cv.min(axis=-1) <= exact_band + diag
    rough = spread > 2 * tolerance / h
    # A cell with a corner within one diagonal of the surface may hold surface detail its corners
    # do not see (a thin air gap, a fin, a crease): the surface itself is always exact.
    # Skipped when the caller's tolerance is no tighter than the voxel (grid-only accuracy asked).
    surface = (cv.min(axis=-1) < diag) & exact_surface & (tolerance < h)
    flagged = np.nonzero((near & (rough | surface)).reshape(-1))[0].astype(np.int64)
    if len(flagged) == 0:
        return values, normals, flagged, np.full((0, 1), -1, dtype=np.int64)
    # Candidates of a flagged cell: the closest faces of its 8 corners and of its centre, plus
    # every face sharing an edge with those. A cell is ~h wide, so a point inside it is closest
    # to one of the corners' faces or to a neighbour of one (e.g. the other triangle of a box side
    # at the box corner, or the next facet of a tessellated curve); the tests check the resulting
    # error against exact references.
    root = tables.root
    cf8 = np.stack(corners_f, axis=-1).reshape(-1, 8)[flagged]
    cells = np.array(np.unravel_index(flagged, tuple(n - 1))).T
    _, _, centre_face = _exact_np(tables, origin + h * (cells + 0.5))
    seed = np.concatenate([cf8, centre_face[:, None]], axis=1)  # (Fc, 9) root faces, -1 = none
    # Vertex ring: every face sharing a vertex with a seed face (fan caps: all the fan's slices).
    verts = np.where(seed[..., None] >= 0, root.faces[np.maximum(seed, 0)], -1).reshape(len(seed), -1)
    verts = _dedupe_rows(verts)
    verts = verts[:, : max(1, int((verts >= 0).sum(axis=1).max()))]
    ring = np.where(verts[..., None] >= 0, root.vertex_faces[np.maximum(verts, 0)], -1)
    cand = np.concatenate([seed, ring.reshape(len(seed), -1)], axis=1)
    cand = _dedupe_rows(cand)
    # Rough cells (normals turn inside): where the conservative list (every face that can be
    # closest anywhere in the cell: bounding box within min corner |d| + 1.5 diag of the centre)
    # is short -- near the surface, thin walls and rims where the heuristic can miss a face -- use
    # it instead: exact. Smooth surface cells keep the short heuristic list (their corners see
    # the faces that matter; this keeps surface queries cheap).
    rough_f = rough.reshape(-1)[flagged]
    radii = cv.reshape(-1, 8)[flagged].min(axis=-1) + 1.5 * diag
    rough_idx = np.nonzero(rough_f)[0]
    owner, face = _candidate_pairs(tables, origin + h * (cells[rough_idx] + 0.5), radii[rough_idx])
    owner = rough_idx[owner]
    if tables.parent is not None:
        face = tables.parent[face]
    pairs = np.unique(owner * (len(root.faces) + 1) + face)
    owner, face = pairs // (len(root.faces) + 1), pairs % (len(root.faces) + 1)
    count = np.bincount(owner, minlength=len(seed))
    use = (count > 0) & (count <= max_exact_candidates)
    heur = np.nonzero(rough_f & ~use)[0]
    if len(heur):
        # Cells left to the heuristic sit on medial surfaces far from the surface (e.g. a bottle's
        # axis, where every facet around is nearly equidistant): seed them more densely, with the
        # closest faces of the 18 edge/face midpoints of the cell too (a 3x3x3 sample).
        offs = np.array([[a, b, c] for a in (0, 0.5, 1) for b in (0, 0.5, 1) for c in (0, 0.5, 1)
                         if 0.5 in (a, b, c) and (a, b, c) != (0.5, 0.5, 0.5)])
        mids = origin + h * (cells[heur, None, :] + offs[None])  # (Hc, 18, 3)
        _, _, mid_face = _exact_np(tables, mids.reshape(-1, 3))
        mid_face = mid_face.reshape(len(heur), -1)
        mid_ring = root.face_neighbors[mid_face].reshape(len(heur), -1)
        extra = np.full((len(cand), mid_face.shape[1] + mid_ring.shape[1]), -1, dtype=np.int64)
        extra[heur] = np.concatenate([mid_face, mid_ring], axis=1)
        cand = _dedupe_rows(np.concatenate([cand, extra], axis=1))
    if use.any():
        width = max(cand.shape[1], int(count[use].max()))
        cand = np.concatenate([cand, np.full((len(cand), width - cand.shape[1]), -1, np.int64)], 1)
        keep = use[owner]
        col = np.arange(len(owner)) - np.concatenate([[0], np.cumsum(count)[:-1]])[owner]
        cand[use] = -1
        cand[owner[keep], col[keep]] = face[keep]
    width = max(1, int((cand >= 0).sum(axis=1).max()))
    return values, normals, flagged, np.ascontiguousarray(cand[:, :width])
