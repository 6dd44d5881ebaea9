"""Basis Point Set (BPS) object encoding (Prokudin et al. 2019): a fixed-length shape code for the prior.

A fixed basis of ``n_points`` points is drawn uniformly inside a ball of ``radius`` metres around the
object-frame origin (the object centre) with a fixed ``seed``; an object's code is, for every basis
point, the Euclidean distance (metres) to the nearest point of the object's surface. The code is in
the object frame and is not normalised for object size, so it carries absolute scale (which matters
for grasp width).

Codes are cached per object: in memory and as ``<cache>/bps/<object key>.npz`` where the cache root
is ``SYNMANDEX_CACHE_DIR`` or ``<repo>/.cache/synmandex``. The key hashes the geometry and the basis
configuration, so a changed mesh or basis never returns a stale code.
"""
from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from synmandex_envs import runtime

__all__ = ["BPSError", "BPSEncoder", "cache_root", "sample_ball"]


class BPSError(ValueError):
    """Bad input to the BPS encoder."""


def cache_root() -> Path:
    """``SYNMANDEX_CACHE_DIR`` or ``<repo>/.cache/synmandex`` (same rule as the object library)."""
    return runtime.cache_dir()


def sample_ball(n: int, radius: float, seed: int) -> np.ndarray:
    """``n`` points uniform in the ball of ``radius`` (float64, (n,3)), deterministic in ``seed``."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # Radius ~ r * U^(1/3) makes the density uniform in volume.
    r = radius * rng.random(n) ** (1.0 / 3.0)
    return d * r[:, None]


class BPSEncoder:
    """``BPSEncoder(n_points=1024, radius=0.2, seed=0).encode(mesh | points | asset) -> (n_points,) float32``.

    Inputs: a ``trimesh.Trimesh`` (exact point-to-surface distance), an (M,3) array of surface points
    (nearest-point distance), or anything with a ``.mesh`` attribute (an ``ObjectAsset``; its
    ``object_id`` names the cache file). All in the object frame, metres.
    """

    def __init__(self, n_points: int = 1024, radius: float = 0.2, seed: int = 0, cache: bool = True) -> None:
        if n_points < 1:
            raise BPSError(f"n_points must be >= 1, got {n_points}")
        if radius <= 0:
            raise BPSError(f"radius must be > 0 m, got {radius}")
        self.n_points = int(n_points)
        self.radius = float(radius)
        self.seed = int(seed)
        self.cache = cache
        self.basis = sample_ball(self.n_points, self.radius, self.seed)
        self._memory: dict[str, np.ndarray] = {}

    @property
    def config(self) -> dict[str, Any]:
        return {"n_points": self.n_points, "radius": self.radius, "seed": self.seed}

    def _key(self, kind: str, arrays: list[np.ndarray], object_id: str | None) -> str:
        h = hashlib.sha1()
        h.update(f"bps-v1:{kind}:{self.n_points}:{self.radius!r}:{self.seed}".encode())
        for a in arrays:
            h.update(np.ascontiguousarray(a).tobytes())
        name = "".join(c if c.isalnum() or c in "-_." else "_" for c in (object_id or "obj"))
        return f"{name}-{h.hexdigest()[:16]}"

    def encode(self, obj: Any, object_id: str | None = None) -> np.ndarray:
        """BPS code (n_points,) float32, metres; cached per object."""
        import trimesh

        if hasattr(obj, "mesh") and not isinstance(obj, trimesh.Trimesh):
            object_id = object_id or getattr(obj, "object_id", None)
            obj = obj.mesh
        if isinstance(obj, trimesh.Trimesh):
            if len(obj.faces) == 0:
                raise BPSError("mesh has no faces")
            verts = np.asarray(obj.vertices, dtype=np.float64)
            key = self._key("mesh", [verts, np.asarray(obj.faces, dtype=np.int64)], object_id)
        else:
            verts = np.asarray(obj, dtype=np.float64)
            if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) == 0:
                raise BPSError(f"points must be (M,3) with M >= 1, got {verts.shape}")
            key = self._key("points", [verts], object_id)
        if not np.isfinite(verts).all():
            raise BPSError("object geometry contains NaN or inf")
        if key in self._memory:
            return self._memory[key].copy()
        path = cache_root() / "bps" / f"{key}.npz"
        if self.cache and path.exists():
            with np.load(path) as z:
                code = z["code"]
            if code.shape == (self.n_points,):
                self._memory[key] = code
                return code.copy()
        code = self._compute(obj if isinstance(obj, trimesh.Trimesh) else verts)
        if self.cache:
            runtime.atomic_write(path, lambda fh: np.savez(
                fh, code=code, basis_config=np.array([self.n_points, self.radius, self.seed])))
        self._memory[key] = code
        return code.copy()

    def _compute(self, geom: Any) -> np.ndarray:
        import trimesh

        if isinstance(geom, trimesh.Trimesh):
            # Exact distance to the triangle surface (not only to vertices): thin or coarse meshes stay correct.
            _, dist, _ = trimesh.proximity.closest_point(geom, self.basis)
        else:
            from scipy.spatial import cKDTree

            dist, _ = cKDTree(geom).query(self.basis, k=1)
        return np.asarray(dist, dtype=np.float32)

    def encode_many(self, objects: list[Any]) -> np.ndarray:
        """Stacked codes (N, n_points) for a list of meshes / point arrays / assets."""
        return np.stack([self.encode(o) for o in objects])
