"""``ObjectAsset``: one graspable object with its mesh, mass properties and rest pose on a table.

Frames and units: the object frame has its origin at the mesh's axis-aligned bounding-box centre
and z up in the object's designed orientation; lengths in metres, density kg/m^3, mass kg, inertia
kg m^2 (3x3 about the centre of mass, axes of the object frame). Quaternions are wxyz.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import trimesh
from trimesh import transformations as tf

from synmandex_envs.runtime import atomic_write, cache_dir

# Bump when mesh generation, rest-pose selection or the cache layout changes: invalidates caches.
ASSET_VERSION = 5

# Rest-pose selection (see compute_rest_pose): a stable hull facet is a candidate support when
# its tipping angle is at least min(_MIN_TIP_DEG, _REST_CANDIDATE_FRACTION * best tipping angle).
_MIN_TIP_DEG = 5.0
_REST_CANDIDATE_FRACTION = 0.5


class AssetError(ValueError):
    """An object asset could not be built (bad mesh, bad density)."""


@dataclass(frozen=True)
class RestPose:
    """Pose of the object frame resting on a table top at z = 0 (table frame, metres, wxyz).

    Unpacks as ``position, quaternion = asset.rest_pose``.
    """

    position: np.ndarray  # (3,) object-frame origin in the table frame
    quaternion: np.ndarray  # (4,) wxyz, object frame -> table frame

    def matrix(self) -> np.ndarray:
        """4x4 homogeneous transform object frame -> table frame."""
        T = tf.quaternion_matrix(self.quaternion)
        T[:3, 3] = self.position
        return T

    def __iter__(self) -> Iterator[np.ndarray]:
        yield self.position
        yield self.quaternion


@dataclass
class ObjectAsset:
    """A rigid object ready for simulation and grasp synthesis.

    ``mesh`` is watertight, in the object frame. ``convex_parts`` (paths of convex OBJ files, same
    frame) are computed lazily with CoACD on first access and cached on disk.
    """

    object_id: str
    class_name: str
    split: str
    mesh: trimesh.Trimesh
    density: float
    mass: float
    inertia: np.ndarray
    com: np.ndarray
    extents: np.ndarray
    rest_pose: RestPose
    mesh_path: Path
    params: dict = field(default_factory=dict)
    source: str = "procedural"
    allow_hull_fallback: bool = False
    _convex_parts: list[Path] | None = field(default=None, repr=False)

    @property
    def convex_parts(self) -> list[Path]:
        """CoACD convex decomposition of ``mesh`` as OBJ paths (object frame); computed on first use."""
        if self._convex_parts is None:
            from synmandex_envs.objects.convex import convex_decomposition

            self._convex_parts = convex_decomposition(self.mesh, allow_hull_fallback=self.allow_hull_fallback)
        return list(self._convex_parts)

    @property
    def volume(self) -> float:
        """Enclosed volume, m^3."""
        return float(self.mesh.volume)


def _tilt_rotation(up: np.ndarray) -> np.ndarray:
    """Smallest rotation taking the object-frame direction ``up`` onto +z (no extra yaw)."""
    u = np.asarray(up, dtype=np.float64)
    u = u / np.linalg.norm(u)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(u, z)
    s, c = np.linalg.norm(axis), float(np.dot(u, z))
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])  # upside down: flip about x
    return tf.rotation_matrix(np.arctan2(s, c), axis / s)[:3, :3]


def _facet_stability(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every planar facet of the convex hull: outward normal, COM height above the facet's
    plane, and the margin (m) by which the COM's projection lies inside the facet polygon
    (negative: outside, the object would tip over)."""
    from scipy.spatial import ConvexHull, QhullError

    hull = mesh.convex_hull
    com = np.asarray(mesh.center_mass)
    v, f, fn = hull.vertices, hull.faces, hull.face_normals
    # group faces lying in the same plane (to 1e-6 in normal, 1e-7 m in offset). trimesh's own
    # facets merge faces within an angle tolerance, which puts nearly-coplanar neighbours in one
    # "facet" that then does not lie flat on the table.
    offset = np.einsum("ij,ij->i", fn, v[f[:, 0]])
    keys = np.column_stack([np.round(fn / 1e-6), np.round(offset / 1e-7)]).astype(np.int64)
    _, plane_id, plane_count = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    plane_id = plane_id.reshape(-1)
    grouped = plane_count[plane_id] > 1
    groups = [np.flatnonzero(plane_id == i) for i in np.flatnonzero(plane_count > 1)]
    normals, heights, margins = [], [], []
    # single-triangle facets, vectorised: distance of the projected COM to the three edge lines
    tri = np.flatnonzero(~grouped)
    if len(tri):
        n = fn[tri]
        a = v[f[tri]]  # (T, 3, 3)
        h = np.einsum("ij,ij->i", a[:, 0] - com, n)
        p = com + h[:, None] * n
        m = np.full(len(tri), np.inf)
        for k in range(3):
            e0, e1 = a[:, k], a[:, (k + 1) % 3]
            inward = np.cross(n, e1 - e0)
            inward /= np.linalg.norm(inward, axis=1, keepdims=True) + 1e-300
            m = np.minimum(m, np.einsum("ij,ij->i", p - e0, inward))
        normals.append(n)
        heights.append(h)
        margins.append(m)
    for g in groups:  # coplanar groups: margin against the whole facet polygon
        n = fn[g].mean(axis=0)
        n /= np.linalg.norm(n)
        pts = v[np.unique(f[g])]
        h = float(np.dot(pts[0] - com, n))
        p = com + h * n
        b1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        b1 /= np.linalg.norm(b1)
        b2 = np.cross(n, b1)
        pts2 = np.stack([pts @ b1, pts @ b2], axis=1)
        try:
            eq = ConvexHull(pts2).equations  # a.x + b.y + c <= 0 inside, (a, b) unit
        except QhullError:
            continue
        m = -float(np.max(eq[:, :2] @ np.array([p @ b1, p @ b2]) + eq[:, 2]))
        normals.append(n[None])
        heights.append(np.array([h]))
        margins.append(np.array([m]))
    return np.concatenate(normals), np.concatenate(heights), np.concatenate(margins)


def compute_rest_pose(mesh: trimesh.Trimesh) -> RestPose:
    """Deterministic statically stable resting pose of ``mesh`` on a table top at z = 0.

    Each planar facet of the convex hull is a candidate support. A facet is stable when the
    centre of mass projects inside it; its tipping angle ``atan(margin / COM height)`` says how
    hard it is to knock over. Among the stable facets whose tipping angle is at least
    min(5 deg, half the best one), the one whose up direction is tilted least from the designed
    z axis wins (no yaw is added: an upright mug keeps the identity orientation, a lying flute
    stays lying). The translation puts the lowest vertex exactly on z = 0 with the object-frame
    origin above the table origin (x = y = 0).
    """
    normals, heights, margins = _facet_stability(mesh)
    stable = margins > 0
    if not stable.any():  # numerically degenerate hull: keep the designed orientation
        R = np.eye(3)
    else:
        tip = np.where(stable, np.arctan2(np.maximum(margins, 0), np.maximum(heights, 1e-12)), -1.0)
        keep = np.flatnonzero(tip >= min(np.deg2rad(_MIN_TIP_DEG), _REST_CANDIDATE_FRACTION * tip.max()))
        tilt = np.arccos(np.clip(-normals[keep, 2], -1.0, 1.0))  # support normal -n becomes +z
        best = min(range(len(keep)), key=lambda k: (round(float(tilt[k]), 6), -float(tip[keep[k]])))
        R = _tilt_rotation(-normals[keep[best]])
    z = (mesh.vertices @ R.T)[:, 2]
    T = np.eye(4)
    T[:3, :3] = R
    q = tf.quaternion_from_matrix(T)
    if q[0] < 0:  # canonical sign
        q = -q
    return RestPose(position=np.array([0.0, 0.0, -float(z.min())]), quaternion=q)


def mesh_hash(mesh: trimesh.Trimesh) -> str:
    """Content hash of a mesh's vertices and faces (hex)."""
    h = hashlib.sha1()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return h.hexdigest()


def write_mesh_file(mesh: trimesh.Trimesh, path: Path) -> Path:
    """Write ``mesh`` as OBJ atomically (skips when the file already exists)."""
    path = Path(path)
    if not path.exists():
        atomic_write(path, trimesh.exchange.obj.export_obj(mesh, include_normals=False,
                                                                 include_texture=False, digits=10).encode())
    return path


def make_asset(object_id: str, class_name: str, split: str, mesh: trimesh.Trimesh, density: float, *,
               params: dict | None = None, source: str = "procedural", rest_pose: RestPose | None = None,
               mesh_dir: Path | None = None, allow_hull_fallback: bool = False) -> ObjectAsset:
    """Build an ``ObjectAsset`` from a watertight object-frame mesh and a density (kg/m^3).

    Mass properties come from the closed surface (divergence theorem, via trimesh); the mesh file
    is written to ``mesh_dir`` (default ``cache_dir()/objects/meshes``) named by content hash.
    """
    if not mesh.is_watertight or mesh.volume <= 0:
        raise AssetError(f"{object_id}: mesh must be watertight with positive volume "
                         f"(watertight={mesh.is_watertight}, volume={mesh.volume:.3e} m^3)")
    if not np.isfinite(density) or density <= 0:
        raise AssetError(f"{object_id}: density must be a positive finite kg/m^3, got {density!r}")
    mesh.density = float(density)
    mass = float(mesh.mass)
    inertia = np.asarray(mesh.moment_inertia, dtype=np.float64).copy()
    com = np.asarray(mesh.center_mass, dtype=np.float64).copy()
    if rest_pose is None:
        rest_pose = compute_rest_pose(mesh)
    mesh_dir = Path(mesh_dir) if mesh_dir is not None else cache_dir() / "objects" / "meshes"
    mesh_path = write_mesh_file(mesh, mesh_dir / f"{object_id}-{mesh_hash(mesh)[:16]}.obj")
    return ObjectAsset(object_id=object_id, class_name=class_name, split=split, mesh=mesh,
                       density=float(density), mass=mass, inertia=inertia, com=com,
                       extents=np.asarray(mesh.extents, dtype=np.float64).copy(), rest_pose=rest_pose,
                       mesh_path=mesh_path, params=dict(params or {}), source=source,
                       allow_hull_fallback=allow_hull_fallback)


def params_key(class_name: str, params: dict[str, Any]) -> str:
    """Stable hash of a procedural object's class + parameters + ``ASSET_VERSION``."""
    blob = json.dumps({"class": class_name, "params": params, "v": ASSET_VERSION}, sort_keys=True)
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


def save_cached_geometry(path: Path, mesh: trimesh.Trimesh, rest_pose: RestPose) -> None:
    """Store mesh arrays + rest pose exactly (npz) so reloads skip meshing and the stable-pose search."""
    import io

    buf = io.BytesIO()
    np.savez(buf, vertices=mesh.vertices, faces=mesh.faces, position=rest_pose.position,
             quaternion=rest_pose.quaternion)
    atomic_write(Path(path), buf.getvalue())


def load_cached_geometry(path: Path) -> tuple[trimesh.Trimesh, RestPose] | None:
    """Inverse of ``save_cached_geometry``; ``None`` when missing or unreadable (then rebuilt)."""
    try:
        with np.load(path) as z:
            # process=False: keep boolean-output vertices unmerged (see procedural._finalize)
            mesh = trimesh.Trimesh(z["vertices"], z["faces"], process=False)
            pose = RestPose(position=z["position"].copy(), quaternion=z["quaternion"].copy())
    except (OSError, KeyError, ValueError):
        return None
    return mesh, pose
