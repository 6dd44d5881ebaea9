"""What the taxonomy synthesizer (:mod:`.synthesize`) knows about one object: :class:`SurfaceGeometry`.

Surface samples with outward normals, principal axes by PCA of the surface (``e0 >= e1 >= e2``
extents), the rest pose on the table, a fast approximate signed distance (nearest surface sample,
signed by its normal; error about the sample spacing, ~1-2 mm) for the batched search, local chords
(how wide the object is along a line), cross-section centres and side-handle detection. All numpy,
object frame, metres.

Not the refinement's torch geometry (:class:`synmandex_data.grasp.energies.ObjectGeometry`: an SDF
grid and surface points for the energies); this one serves the synthesizer's placement only.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from synmandex_data.human_prior.corpus_config import CorpusError
from synmandex_envs.robots.transforms import quat_to_matrix_np

__all__ = ["SurfaceGeometry", "surface_geometry", "unit", "perp_basis"]


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` (..., 3) scaled to unit length along its last axis (zero vectors stay ~zero)."""
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def perp_basis(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (..., 3) completing unit ``d`` (..., 3) to a right-handed orthonormal frame."""
    ref = np.where(np.abs(d[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    e1 = unit(np.cross(d, ref))
    return e1, np.cross(d, e1)


@dataclass
class SurfaceGeometry:
    """What the synthesizer knows about one object, in its object frame (m).

    centre: centre of mass; axes (3,3): principal axes as columns, longest first (right-handed);
    extents (3,): surface extent along each axis; samples/normals (N,3): surface points and outward
    normals; rest_R/rest_t: object -> table frame of the rest pose (table top z = 0); up: the table's
    +z in the object frame.
    """

    object_id: str
    class_name: str
    mesh: trimesh.Trimesh
    centre: np.ndarray
    axes: np.ndarray
    extents: np.ndarray
    samples: np.ndarray
    normals: np.ndarray
    rest_R: np.ndarray
    rest_t: np.ndarray
    up: np.ndarray
    tree: cKDTree = field(repr=False)
    far: float = 0.04  # m: distances beyond this are reported as ``far`` by :meth:`sdf`

    @classmethod
    def from_asset(cls, asset: Any, n_samples: int = 20000, seed: int = 0) -> "SurfaceGeometry":
        """From an ``ObjectAsset`` (mesh in the object frame, ``rest_pose`` position + wxyz quaternion)."""
        mesh = asset.mesh
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise CorpusError(f"{getattr(asset, 'object_id', '?')}: asset has no triangle mesh")
        pos, quat = asset.rest_pose
        return cls.from_mesh(mesh, asset.object_id, getattr(asset, "class_name", ""),
                             quat_to_matrix_np(quat), np.asarray(pos, dtype=np.float64), n_samples, seed)

    @classmethod
    def from_mesh(cls, mesh: trimesh.Trimesh, object_id: str = "mesh", class_name: str = "",
                  rest_R: np.ndarray | None = None, rest_t: np.ndarray | None = None,
                  n_samples: int = 20000, seed: int = 0) -> "SurfaceGeometry":
        """From a mesh in the object frame; without a rest pose the mesh rests with its lowest point on z = 0."""
        pts, fid = trimesh.sample.sample_surface(mesh, int(n_samples), seed=int(seed))
        pts = np.asarray(pts, dtype=np.float64)
        nrm = np.asarray(mesh.face_normals[fid], dtype=np.float64)
        if rest_R is None:
            rest_R = np.eye(3)
        if rest_t is None:
            rest_t = np.array([0.0, 0.0, -float(mesh.vertices[:, 2].min())])
        centre = np.asarray(mesh.center_mass if mesh.is_volume else pts.mean(0), dtype=np.float64)
        cov = np.cov((pts - pts.mean(0)).T)
        w, v = np.linalg.eigh(cov)
        axes = v[:, np.argsort(w)[::-1]]
        if np.linalg.det(axes) < 0:
            axes[:, 2] = -axes[:, 2]
        proj = (pts - centre) @ axes
        extents = proj.max(0) - proj.min(0)
        order = np.argsort(extents)[::-1]  # longest first (variance order can differ for hollow shapes)
        axes, extents = axes[:, order], extents[order]
        if np.linalg.det(axes) < 0:
            axes[:, 2] = -axes[:, 2]
        up = np.asarray(rest_R, dtype=np.float64).T @ np.array([0.0, 0.0, 1.0])
        return cls(object_id, class_name, mesh, centre, axes, extents, pts, nrm,
                   np.asarray(rest_R, dtype=np.float64), np.asarray(rest_t, dtype=np.float64), up, cKDTree(pts))

    # ------------------------------------------------------------------ queries
    def sdf(self, points: np.ndarray) -> np.ndarray:
        """Approximate signed distance (m, negative inside) of points (..., 3): distance to the
        nearest surface sample, signed by that sample's outward normal."""
        p = np.asarray(points, dtype=np.float64)
        flat = p.reshape(-1, 3)
        # Nearest-neighbour search far from the surface is what costs (the search ball grows), and
        # only the band near the surface matters for contact: beyond ``far`` the distance is reported
        # as ``far`` (outside). A point can only get deeper than ``far`` inside by crossing the band,
        # where the synthesizer stops; the final keypoint check is exact.
        dist, idx = self.tree.query(flat, k=1, distance_upper_bound=self.far)
        miss = ~np.isfinite(dist)
        idx = np.where(miss, 0, idx)
        side = np.einsum("ij,ij->i", flat - self.samples[idx], self.normals[idx])
        out = np.where(side < 0, -dist, dist)
        out[miss] = self.far
        return out.reshape(p.shape[:-1])

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Alias of :meth:`sdf` (the name other modules use)."""
        return self.sdf(points)

    @property
    def points(self) -> np.ndarray:
        """Alias of ``samples``."""
        return self.samples

    @property
    def table_z(self) -> float:
        """Object-frame height of the table plane along ``up`` (exact when the rest pose is upright)."""
        return float(-self.rest_t[2]) if np.allclose(self.rest_R, np.eye(3)) else float(
            (self.samples @ self.up).min())

    def world_z(self, points: np.ndarray) -> np.ndarray:
        """Height (m) above the table top of object-frame points (..., 3) in the rest pose."""
        return np.asarray(points) @ self.rest_R[2] + self.rest_t[2]

    def world(self, points: np.ndarray) -> np.ndarray:
        """Table-frame coordinates (m) of object-frame points (..., 3) in the rest pose."""
        return np.asarray(points) @ self.rest_R.T + self.rest_t

    def full_chord(self, origin: np.ndarray, direction: np.ndarray, radius: float = 0.004) -> float:
        """Extent (m) of the object along the line ``origin + s direction`` (outermost crossings), 0 if missed."""
        rel = self.samples - origin
        s = rel @ direction
        near = np.linalg.norm(rel - s[:, None] * direction, axis=1) < radius
        if not near.any():
            return 0.0
        return float(s[near].max() - s[near].min())

    def local_chord(self, origin: np.ndarray, directions: np.ndarray, reach: float = 0.1,
                    radius: float = 0.004) -> tuple[np.ndarray, np.ndarray]:
        """For a point ``origin`` inside the object, the chord through it along each of ``directions``
        (K,3): returns (widths (K,), midpoints (K,3)); inf width where a side has no crossing."""
        idx = self.tree.query_ball_point(origin, reach)
        pts = self.samples[idx] - origin
        nrm = self.normals[idx]
        widths = np.full(len(directions), np.inf)
        mids = np.repeat(origin[None], len(directions), axis=0)
        if len(pts) == 0:
            return widths, mids
        s = pts @ directions.T  # (M,K)
        off = np.linalg.norm(pts[:, None, :] - s[..., None] * directions[None], axis=-1)
        # A crossing of the line has its normal roughly along the line; this keeps samples of a
        # nearby surface running parallel to the line (the entry face just above ``origin``) out.
        near = (off < radius) & (np.abs(nrm @ directions.T) > 0.5)
        for k in range(len(directions)):
            sk = s[near[:, k], k]
            pos, neg = sk[sk > 0], sk[sk < 0]
            if len(pos) and len(neg):
                hi, lo = pos.min(), neg.max()
                widths[k] = hi - lo
                mids[k] = origin + 0.5 * (hi + lo) * directions[k]
        return widths, mids

    def slab_centre(self, axis: np.ndarray, s: float, half: float = 0.008) -> np.ndarray | None:
        """Centroid of the surface samples whose coordinate along ``axis`` (from ``centre``) is within
        ``half`` of ``s``: the centre of the cross-section there (follows curved objects)."""
        proj = (self.samples - self.centre) @ axis
        sel = np.abs(proj - s) < half
        if sel.sum() < 8:
            return None
        return self.samples[sel].mean(0)

    def handle(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(bar point, outward horizontal direction) of a side handle: the surface region farthest
        from the vertical axis through the body (median of the samples), or None when nothing sticks out."""
        up = self.up
        rel = self.samples - np.median(self.samples, axis=0)
        horiz = rel - (rel @ up)[:, None] * up
        r = np.linalg.norm(horiz, axis=1)
        far = r > np.quantile(r, 0.995)
        h = unit(horiz[far].mean(0))
        along = horiz @ h
        band = (along > along.max() - 0.012) & (r > 0) & ((horiz / np.maximum(r, 1e-9)[:, None]) @ h > 0.9)
        if band.sum() < 8:
            return None
        body_r = np.median(r[(horiz @ h) < 0]) if ((horiz @ h) < 0).any() else 0.0
        if along.max() < body_r + 0.02:  # nothing protrudes 2 cm beyond the body: no handle
            return None
        return self.samples[band].mean(0) - 0.005 * h, h


def surface_geometry(mesh: trimesh.Trimesh, n_surface: int = 20000, seed: int = 0) -> SurfaceGeometry:
    """:class:`SurfaceGeometry` of a bare mesh (object frame, resting with its lowest point on the table)."""
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise CorpusError("need a non-empty trimesh.Trimesh")
    return SurfaceGeometry.from_mesh(mesh, n_samples=n_surface, seed=seed)
