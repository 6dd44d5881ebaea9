"""Taxonomy-driven pre-grasp corpus: place the human hand on an object from its geometry, close the
fingers to contact, and keep the frame 0.2 s before contact.

This is the training corpus of SynManDex-Human when no licensed hand-object data (GRAB, ContactPose)
is at hand (DESIGN.md, "The human prior without MANO files or licensed data"; paper Section 3.2).

Per object (:func:`synthesize_object`):

1. **Geometry** (:class:`ObjectGeometry`): surface samples with outward normals, principal axes by
   PCA of the surface (``e0 >= e1 >= e2`` extents), the rest pose on the table, a fast approximate
   signed distance (nearest surface sample, signed by its normal; error about the sample spacing,
   ~1-2 mm) for the batched search, and local chords (how wide the object is along a line).
2. **Candidates** per taxonomy grasp (:mod:`.taxonomy`) that suits the object's size: a grasp centre,
   an approach direction ``d`` (never from under the table) and an object grip axis ``u``: the
   principal axis for wraps and bar hooks (the palm's radial axis along it), a detected handle bar
   for mugs/pitchers, the narrowest local chord across ``d`` for precision grasps. Seeded random
   draws (position along the axis, approach azimuth/tilt, roll, synergy amplitude, hand scale, side)
   give diversity.
3. **Approach**: the open hand (synergy pre-shape) moves along ``d`` and stops at first contact
   (palm placements) or when the point between the opposing fingertips reaches the grasp centre
   (tip placements).
4. **Closing** (batched over candidates and closure levels): every moving finger follows its synergy
   ``open + t (close - open)`` and stops at the first level where one of its points touches the
   surface (signed distance <= its radius + ``contact_tol``) or reaches the table top, refined by
   bisection; fingers never enter the object or the table. Candidates without the grasp's required
   object contacts are rejected.
5. **Pre-contact frame**: ``pre_contact_time`` (0.2 s) earlier, the hand was
   ``approach_speed * pre_contact_time`` back along ``-d`` and each finger was a fraction
   ``pre_contact_time / closing_time`` back toward the open pre-shape. That frame is the record.
6. **Rejection**: hand points inside the object or below the table plane (z < 0 in the rest pose)
   in the contact or the pre-contact frame, hands of a bimanual pair that overlap, and (final,
   exact point-triangle distance) any keypoint inside the mesh.

Records are :class:`~synmandex_data.human_prior.records.HumanPreGrasp` (object frame; ``wrist_pos`` is
the wrist keypoint, ``wrist_rot`` hand -> object). ``meta`` holds the contact frame
(``contact_wrist_pos``, ``contact_theta``; same ``wrist_rot``), the digits in contact, the back-off
distance and, for bimanual records, the role name (``bimanual``); :func:`contact_keypoints` rebuilds
the contact-frame keypoints. Bimanual pairs share ``pair_id`` (>= 0, unique per object), one left
and one right hand; the left hand takes the site with the larger world y (the left arm stands at
+y, see :mod:`synmandex_envs.robots.bimanual`).

Command: ``python -m synmandex_data corpus [n_objects=20] [out_dir=...] [object_dir=PATH]`` (config
``configs/data/corpus.yaml``; objects from the manifest or a mesh folder, run by
:func:`synmandex_data.runner.run_objects`, each with its own seed ``object_seed(seed, object_id)``)
writes ``<out_dir>/<object_id>.npz`` (:func:`records.save_records`, atomic) plus
``<object_id>.json`` (per-object statistics, written last: it marks the object done, so reruns
skip it), and ``summary.json`` (with the objects skipped and why under ``run``). Read the corpus
back with :func:`load_corpus`.
"""
from __future__ import annotations

import functools
import json
import time
from collections import Counter
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch
import trimesh
from scipy.spatial import cKDTree

from synmandex_data.human_prior.hand_model import FINGER_NAMES, HandModel
from synmandex_data.human_prior.records import HumanPreGrasp, load_records, save_records
from synmandex_data.human_prior.taxonomy import (BIMANUAL_ROLES, GRASPS, HANDLE_CLASSES, BimanualRole,
                                                 GraspType, suitable_grasps, suitable_roles)

__all__ = [
    "CorpusError",
    "CorpusConfig",
    "ObjectGeometry",
    "object_geometry",
    "synthesize_object",
    "synthesize_object_with_stats",
    "contact_keypoints",
    "hand_points",
    "load_corpus",
    "run_corpus",
    "main",
]


class CorpusError(ValueError):
    """Bad corpus configuration or an object the synthesizer cannot handle."""


# ----------------------------------------------------------------------------------------------
# configuration
# ----------------------------------------------------------------------------------------------
@dataclass
class CorpusConfig:
    """Synthesizer parameters (m, s, rad). Mirrors ``configs/data/corpus.yaml`` (``synth`` block).

    singles_per_type: accepted one-hand records kept per suitable grasp type and object;
    candidates_per_type: candidates tried for them. pairs_per_role / candidates_per_role: the same
    for bimanual pairs (two records each). approach_speed (m/s) x pre_contact_time (s) is the
    back-off of the pre-contact frame; pre_contact_time / closing_time is the fraction by which the
    fingers are re-opened. finger_radius / palm_radius: skin radius (m) around the finger / palm
    keypoints (the keypoints are joint centres) at scale 1. contact_tol: a point touches when its
    signed distance is <= radius + contact_tol. table_tol: how far (m) a hand point's skin may
    dip below the table plane. tip_standoff_max: how far (m) short of its grasp centre a precision
    grasp may stop. scale_range / amplitude_range: hand scale and synergy amplitude draws.
    left_fraction: probability of a left hand for one-hand records.
    """

    singles_per_type: int = 6
    candidates_per_type: int = 40
    pairs_per_role: int = 3
    candidates_per_role: int = 16
    approach_speed: float = 0.15
    pre_contact_time: float = 0.2
    closing_time: float = 0.5
    finger_radius: float = 0.008
    palm_radius: float = 0.011
    contact_tol: float = 0.003
    table_tol: float = 0.002
    tip_standoff_max: float = 0.02
    closure_levels: int = 24
    bisection_steps: int = 5
    slide_step: float = 0.006
    n_surface_samples: int = 20000
    scale_range: tuple[float, float] = (0.92, 1.08)
    amplitude_range: tuple[float, float] = (0.9, 1.1)
    cage_amplitude_range: tuple[float, float] = (0.45, 0.75)
    approach_tilt_deg: float = 20.0
    roll_jitter_deg: float = 12.0
    max_approach_up: float = 0.3
    left_fraction: float = 0.5
    thumb_up_fraction: float = 0.8
    wrap_axis_weights: tuple[float, float, float] = (0.6, 0.2, 0.2)
    min_hand_gap: float = 0.01
    device: str = "cpu"

    @classmethod
    def from_any(cls, cfg: Any | None) -> "CorpusConfig":
        """From None (defaults), a CorpusConfig, a dict or an OmegaConf node (unknown keys are errors)."""
        if cfg is None:
            return cls()
        if isinstance(cfg, cls):
            return cfg
        try:
            from omegaconf import DictConfig, OmegaConf

            if isinstance(cfg, DictConfig):
                cfg = OmegaConf.to_container(cfg, resolve=True)
        except ImportError:  # pragma: no cover - omegaconf is a dependency
            pass
        if not isinstance(cfg, dict):
            raise CorpusError(f"corpus config must be a mapping, got {type(cfg).__name__}")
        names = {f.name for f in fields(cls)}
        unknown = set(cfg) - names
        if unknown:
            raise CorpusError(f"unknown corpus synth keys: {sorted(unknown)}")
        kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in cfg.items()}
        out = cls(**kw)
        out.validate()
        return out

    def validate(self) -> None:
        if self.approach_speed < 0 or self.pre_contact_time < 0 or self.closing_time <= 0:
            raise CorpusError("approach_speed and pre_contact_time must be >= 0 and closing_time > 0")
        if self.pre_contact_time > self.closing_time:
            raise CorpusError("pre_contact_time must not exceed closing_time (fingers cannot open past the pre-shape)")
        if self.closure_levels < 2 or self.n_surface_samples < 500:
            raise CorpusError("closure_levels must be >= 2 and n_surface_samples >= 500")
        if min(self.singles_per_type, self.candidates_per_type, self.pairs_per_role, self.candidates_per_role) < 0:
            raise CorpusError("record and candidate counts must be >= 0")


# ----------------------------------------------------------------------------------------------
# object geometry
# ----------------------------------------------------------------------------------------------
def _quat_wxyz_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _perp_basis(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (..., 3) completing unit ``d`` (..., 3) to a right-handed orthonormal frame."""
    ref = np.where(np.abs(d[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    e1 = _unit(np.cross(d, ref))
    return e1, np.cross(d, e1)


@dataclass
class ObjectGeometry:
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
    def from_asset(cls, asset: Any, n_samples: int = 20000, seed: int = 0) -> "ObjectGeometry":
        """From an ``ObjectAsset`` (mesh in the object frame, ``rest_pose`` position + wxyz quaternion)."""
        mesh = asset.mesh
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise CorpusError(f"{getattr(asset, 'object_id', '?')}: asset has no triangle mesh")
        pos, quat = asset.rest_pose
        return cls.from_mesh(mesh, asset.object_id, getattr(asset, "class_name", ""),
                             _quat_wxyz_to_matrix(quat), np.asarray(pos, dtype=np.float64), n_samples, seed)

    @classmethod
    def from_mesh(cls, mesh: trimesh.Trimesh, object_id: str = "mesh", class_name: str = "",
                  rest_R: np.ndarray | None = None, rest_t: np.ndarray | None = None,
                  n_samples: int = 20000, seed: int = 0) -> "ObjectGeometry":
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
        h = _unit(horiz[far].mean(0))
        along = horiz @ h
        band = (along > along.max() - 0.012) & (r > 0) & ((horiz / np.maximum(r, 1e-9)[:, None]) @ h > 0.9)
        if band.sum() < 8:
            return None
        body_r = np.median(r[(horiz @ h) < 0]) if ((horiz @ h) < 0).any() else 0.0
        if along.max() < body_r + 0.02:  # nothing protrudes 2 cm beyond the body: no handle
            return None
        return self.samples[band].mean(0) - 0.005 * h, h


def object_geometry(mesh: trimesh.Trimesh, n_surface: int = 20000, seed: int = 0) -> ObjectGeometry:
    """:class:`ObjectGeometry` of a bare mesh (object frame, resting with its lowest point on the table)."""
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise CorpusError("need a non-empty trimesh.Trimesh")
    return ObjectGeometry.from_mesh(mesh, n_samples=n_surface, seed=seed)


# ----------------------------------------------------------------------------------------------
# hand points (keypoints + bone samples with skin radii)
# ----------------------------------------------------------------------------------------------
def _hand_point_table(finger_radius: float, palm_radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Interpolation matrix (P,21) from keypoints to hand points, owner (P,) (-1 palm, 0-4 digit), radii (P,)."""
    rows: list[np.ndarray] = []
    owner: list[int] = []
    radii: list[float] = []

    def add(weights: dict[int, float], who: int, r: float) -> None:
        row = np.zeros(21)
        for k, w in weights.items():
            row[k] = w
        rows.append(row)
        owner.append(who)
        radii.append(r)

    for k in (0, 1, 5, 9, 13, 17):
        add({k: 1.0}, -1, palm_radius)
    for k in (5, 9, 13, 17):
        for a in (1 / 3, 2 / 3):
            add({0: 1 - a, k: a}, -1, palm_radius)
    add({1: 0.5, 5: 0.5}, -1, palm_radius)
    add({0: 0.4, 1: 0.3, 9: 0.3}, -1, palm_radius)
    for f in range(5):
        b = 1 + 4 * f  # thumb CMC or finger MCP (fixed to the palm)
        chain = (b, b + 1, b + 2, b + 3)
        for j, (p, c) in enumerate(zip(chain[:-1], chain[1:])):
            r = finger_radius * (1.0 if j < 2 else 0.9)
            fr = (1 / 3, 2 / 3) if j == 0 else (0.5,)
            for a in fr:
                add({p: 1 - a, c: a}, f, r)
            add({c: 1.0}, f, r)
    return np.stack(rows), np.array(owner), np.array(radii)


def hand_points(keypoints: np.ndarray, finger_radius: float = 0.008, palm_radius: float = 0.011,
                scale: np.ndarray | float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Collision/contact points of hands: (points (...,P,3), owner (P,), radii (...,P)).

    ``keypoints`` (...,21,3); owner -1 is the palm, 0-4 thumb..little; radii (m) are the skin radii
    around the points, multiplied by the hand ``scale`` (broadcast over the leading dims).
    """
    m, owner, radii = _hand_point_table(finger_radius, palm_radius)
    pts = np.einsum("pk,...kc->...pc", m, keypoints)
    s = np.asarray(scale, dtype=np.float64)
    return pts, owner, radii * s[..., None] if s.ndim else radii * float(s)


# ----------------------------------------------------------------------------------------------
# the batched placement / closing engine
# ----------------------------------------------------------------------------------------------
@dataclass
class _Batch:
    """Candidates of one grasp type (C of them); object frame, m."""

    grasp: GraspType
    role: str
    g: np.ndarray  # (C,3) grasp centre
    d: np.ndarray  # (C,3) approach direction (unit)
    u: np.ndarray  # (C,3) object grip axis (unit, ~perpendicular to d)
    left: np.ndarray  # (C,) bool
    scale: np.ndarray  # (C,)
    amp: np.ndarray  # (C,)
    blend: np.ndarray  # (C,)
    min_contacts: int | None = None
    required: tuple[str, ...] | None = None
    reason: list[str | None] = field(default_factory=list)  # per candidate: None (alive) or why rejected
    debug: dict = field(default_factory=dict)  # per-candidate arrays of the last run, for inspection
    fingers_up: bool = False
    width: np.ndarray | None = None  # (C,) local chord (m) at the grasp centre, 0 where unknown

    def __post_init__(self) -> None:
        if not self.reason:
            self.reason = [None] * len(self.g)
        if self.width is None:
            self.width = np.zeros(len(self.g))



class _Engine:
    """Batched forward kinematics + approximate signed distance for one object."""

    def __init__(self, geom: ObjectGeometry, cfg: CorpusConfig, model: HandModel):
        self.geom, self.cfg, self.model = geom, cfg, model
        self.M, self.owner, self.radii0 = _hand_point_table(cfg.finger_radius, cfg.palm_radius)

    def local(self, theta: np.ndarray, left: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """Keypoints (...,21,3) in the hand frame for angles (...,20), mirrored for left hands, scaled."""
        lead = theta.shape[:-1]
        th = torch.as_tensor(theta.reshape(-1, 20), dtype=torch.float32, device=self.model.device)
        with torch.no_grad():
            kp = self.model.local_keypoints(th).cpu().numpy().astype(np.float64).reshape(*lead, 21, 3)
        mirror = np.where(np.asarray(left)[..., None, None], np.array([1.0, -1.0, 1.0]), 1.0)
        return kp * mirror * np.asarray(scale)[..., None, None]

    def points(self, kp: np.ndarray) -> np.ndarray:
        return np.einsum("pk,...kc->...pc", self.M, kp)

    def clearance(self, pts: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """Signed distance minus skin radius (m) of hand points (...,P,3); negative = skin inside."""
        return self.geom.sdf(pts) - self.radii0 * np.asarray(scale)[..., None]

    def _stop(self, pts: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """(...,P) True where a hand point touches the object or reaches the table top."""
        r = self.radii0 * np.asarray(scale)[..., None]
        return (self.geom.sdf(pts) - r <= self.cfg.contact_tol) | (self.geom.world_z(pts) - r <= 0.0)

    def table_clear(self, pts: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """(...,) True when no point's skin dips more than table_tol below the table plane."""
        z = self.geom.world_z(pts) - self.radii0 * np.asarray(scale)[..., None]
        return z.min(-1) >= -self.cfg.table_tol

    # ------------------------------------------------------------------ orientation
    def orient(self, b: _Batch) -> tuple[np.ndarray, np.ndarray]:
        """Wrist rotations (C,3,3) (hand -> object) and hand-frame reference points (C,3)."""
        gr = b.grasp
        meet = np.asarray(gr.synergy(1.0 / 1.15 if gr.placement == "palm" else 1.0 / 1.3, 1.0))
        open_ = np.asarray(gr.open)
        C = len(b.g)
        kp_meet = self.local(np.broadcast_to(meet, (C, 20)).copy(), b.left, b.scale)
        kp_open = self.local(np.broadcast_to(open_, (C, 20)).copy(), b.left, b.scale)
        ref = kp_meet[:, list(gr.ref_keypoints)].mean(1)
        x = np.array([1.0, 0.0, 0.0])
        a_h = _unit((1 - b.blend)[:, None] * x + b.blend[:, None] * _unit(ref))
        if gr.grip_axis is not None:
            g_h = np.broadcast_to(np.asarray(gr.grip_axis, dtype=np.float64), (C, 3)).copy()
            g_h[:, 1] *= np.where(b.left, -1.0, 1.0)  # mirrored hand: the radial axis flips
        else:
            opp = list(gr.opposition)
            g_h = kp_open[:, opp[1:]].mean(1) - kp_open[:, opp[0]]
        g_h = _unit(g_h - (g_h * a_h).sum(-1, keepdims=True) * a_h)
        if gr.ref_toward is not None:
            # Beside the (nearly still) digit, across the grip: skin radius + half the part + 2 mm.
            toward = np.sign(((kp_open[:, gr.ref_toward] - ref) * g_h).sum(-1, keepdims=True)) * g_h
            ref = ref + toward * (self.cfg.finger_radius * b.scale + 0.5 * b.width + 0.002)[:, None]
        H = np.stack([a_h, g_h, np.cross(a_h, g_h)], axis=-1)
        u = _unit(b.u - (b.u * b.d).sum(-1, keepdims=True) * b.d)
        O = np.stack([b.d, u, np.cross(b.d, u)], axis=-1)
        R = O @ np.swapaxes(H, -1, -2)
        if b.fingers_up:
            # Symmetric roles (cage): turn the hand half a turn about d when its fingers point down.
            flip = (R[:, :, 2] @ self.geom.up) < 0
            Rd = 2.0 * b.d[:, :, None] * b.d[:, None, :] - np.eye(3)  # rotation by pi about d
            R = np.where(flip[:, None, None], Rd @ R, R)
        return R, ref

    # ------------------------------------------------------------------ run
    def run(self, b: _Batch) -> list[dict | None]:
        """Place, close and back off every candidate; returns per candidate a result dict or None
        (``b.reason`` says why)."""
        cfg, geom, gr = self.cfg, self.geom, self.grasp_of(b)
        C = len(b.g)
        if C == 0:
            return []
        R, ref = self.orient(b)
        open_th = np.broadcast_to(np.asarray(gr.open), (C, 20)).copy()
        kp_open_local = self.local(open_th, b.left, b.scale)
        W0 = b.g - np.einsum("cij,cj->ci", R, ref)
        pts0 = self.points(np.einsum("cij,ckj->cki", R, kp_open_local) + W0[:, None])  # (C,P,3)

        # --- approach: slide along d from far away to the first contact (or to the grasp centre).
        far = 0.5 * float(np.linalg.norm(geom.extents)) + 0.12
        alphas = np.arange(far, -1e-9, -cfg.slide_step)
        traj = pts0[:, None] - alphas[None, :, None, None] * b.d[:, None, None, :]  # (C,A,P,3)
        clr = self.clearance(traj, b.scale[:, None]).min(-1)  # (C,A)
        hit = clr <= cfg.contact_tol
        any_hit = hit.any(1)
        k = np.where(any_hit, hit.argmax(1), -1)
        alpha = np.zeros(C)
        lo = alphas[np.maximum(k, 0)]  # touching
        hi = alphas[np.maximum(k - 1, 0)]  # clear
        pend = k > 0
        for _ in range(cfg.bisection_steps):  # all candidates at once
            mid = 0.5 * (lo + hi)
            m = self.clearance(pts0 - mid[:, None, None] * b.d[:, None], b.scale).min(-1)
            tch = m <= cfg.contact_tol
            lo = np.where(pend & tch, mid, lo)
            hi = np.where(pend & ~tch, mid, hi)
        alpha = np.where(pend, hi, 0.0)
        # Which hand part stopped the approach: a precision grasp may stop early when it is one of
        # its own contact digits (the lateral grip's index side meets the part first).
        first = self.owner[self.clearance(pts0 - lo[:, None, None] * b.d[:, None], b.scale).argmin(-1)]
        req_idx = [FINGER_NAMES.index(f) for f in (gr.required if b.required is None else b.required)]
        own_digit = np.isin(first, req_idx) & (gr.ref_toward is not None)
        for c in range(C):
            if k[c] == 0:
                b.reason[c] = "start_in_collision"
            elif k[c] < 0 and gr.placement == "palm":
                b.reason[c] = "no_contact"
            elif gr.placement == "tips" and alpha[c] > cfg.tip_standoff_max * b.scale[c] and not own_digit[c]:
                b.reason[c] = "blocked_approach"
        W = W0 - alpha[:, None] * b.d

        # --- closing: per finger, first closure level that touches, refined by bisection.
        L = cfg.closure_levels
        ts = np.linspace(0.0, 1.0, L)
        th_levels = gr.synergy(ts[None, :, None].repeat(5, -1).repeat(C, 0), b.amp[:, None])  # (C,L,20)
        kp_l = self.local(th_levels, b.left[:, None].repeat(L, 1), b.scale[:, None].repeat(L, 1))
        kp_w = np.einsum("cij,clkj->clki", R, kp_l) + W[:, None, None]
        pts_l = self.points(kp_w)
        # A finger stops at the object (a contact) or at the table top (no contact: fingers that
        # reach past a low object rest on the table instead of going through it).
        stop_l = self._stop(pts_l, b.scale[:, None])  # (C,L,P) bool
        moving = np.array([f in gr.moving for f in FINGER_NAMES])
        t_fin = np.zeros((C, 5))
        lo = np.zeros((C, 5))
        hi = np.zeros((C, 5))
        pending = np.zeros((C, 5), dtype=bool)
        for f in range(5):
            if not moving[f]:
                continue
            touch = stop_l[:, :, self.owner == f].any(-1)  # (C,L)
            first = np.where(touch.any(1), touch.argmax(1), -1)
            t_fin[:, f] = np.where(first < 0, 1.0, 0.0)
            sel = first > 0
            lo[sel, f] = ts[first[sel] - 1]
            hi[sel, f] = ts[first[sel]]
            pending[sel, f] = True
        for _ in range(cfg.bisection_steps):
            mid = np.where(pending, 0.5 * (lo + hi), t_fin)
            th = gr.synergy(mid, b.amp)
            kp = np.einsum("cij,ckj->cki", R, self.local(th, b.left, b.scale)) + W[:, None]
            stop = self._stop(self.points(kp), b.scale)
            tch = np.stack([stop[:, self.owner == f].any(-1) for f in range(5)], -1)  # (C,5)
            hi = np.where(pending & tch, mid, hi)
            lo = np.where(pending & ~tch, mid, lo)
        t_fin = np.where(pending, lo, t_fin)
        th_c = gr.synergy(t_fin, b.amp)
        kp_c = np.einsum("cij,ckj->cki", R, self.local(th_c, b.left, b.scale)) + W[:, None]
        pts_c = self.points(kp_c)
        clr_c = self.clearance(pts_c, b.scale)
        # In contact: within the contact band after closing (bisection leaves a finger a fraction of a
        # millimetre on the clear side of the band edge).
        contact = np.stack([clr_c[:, self.owner == f].min(-1) <= cfg.contact_tol + 0.001 for f in range(5)], -1)
        palm_touch = clr_c[:, self.owner == -1].min(-1) <= cfg.contact_tol + 0.002
        table_c = self.table_clear(pts_c, b.scale)

        # --- pre-contact frame: backed off along -d, fingers re-opened toward the pre-shape.
        backoff = cfg.approach_speed * cfg.pre_contact_time
        frac = 1.0 - cfg.pre_contact_time / cfg.closing_time
        t_pre = t_fin * frac
        th_p = gr.synergy(t_pre, b.amp)
        W_p = W - backoff * b.d
        kp_p = np.einsum("cij,ckj->cki", R, self.local(th_p, b.left, b.scale)) + W_p[:, None]
        pts_p = self.points(kp_p)
        clr_p = self.clearance(pts_p, b.scale)
        table_p = self.table_clear(pts_p, b.scale)

        b.debug = dict(contact=contact, t_fin=t_fin, alpha=alpha, palm_touch=palm_touch, clr_c=clr_c.min(-1),
                       clr_p=clr_p.min(-1), table_c=table_c, table_p=table_p, kp_c=kp_c, kp_p=kp_p)
        required = gr.required if b.required is None else b.required
        min_contacts = gr.min_contacts if b.min_contacts is None else b.min_contacts
        out: list[dict | None] = []
        for c in range(C):
            if b.reason[c] is None:
                names = [FINGER_NAMES[f] for f in range(5) if contact[c, f]]
                n_contacts = len(names) + int(palm_touch[c] and gr.placement == "palm")
                if clr_c[c].min() < -cfg.contact_tol:
                    b.reason[c] = "penetration"
                elif not all(r in names for r in required) or n_contacts < min_contacts:
                    b.reason[c] = "missing_contacts"
                elif not table_c[c]:
                    b.reason[c] = "table"
                elif clr_p[c].min() < 0.0:
                    b.reason[c] = "precontact_collision"
                elif not table_p[c]:
                    b.reason[c] = "precontact_table"
            if b.reason[c] is not None:
                out.append(None)
                continue
            out.append(dict(
                R=R[c], W_contact=W[c], theta_contact=th_c[c], kp_contact=kp_c[c], pts_contact=pts_c[c],
                W_pre=W_p[c], theta_pre=th_p[c], kp_pre=kp_p[c],
                contacts=[FINGER_NAMES[f] for f in range(5) if contact[c, f]] + (["palm"] if palm_touch[c] else []),
                min_clearance_pre=float(clr_p[c].min()), backoff=backoff, approach_alpha=float(alpha[c]),
            ))
        return out

    @staticmethod
    def grasp_of(b: _Batch) -> GraspType:
        return b.grasp


# ----------------------------------------------------------------------------------------------
# candidate generation
# ----------------------------------------------------------------------------------------------
def _tilt(d: np.ndarray, max_deg: float, rng: np.random.Generator) -> np.ndarray:
    """``d`` (3,) tilted by a random angle up to ``max_deg`` in a random direction."""
    e1, e2 = _perp_basis(d)
    a = np.deg2rad(max_deg) * np.sqrt(rng.uniform())
    phi = rng.uniform(0, 2 * np.pi)
    return _unit(np.cos(a) * d + np.sin(a) * (np.cos(phi) * e1 + np.sin(phi) * e2))


def _roll(u: np.ndarray, d: np.ndarray, max_deg: float, rng: np.random.Generator) -> np.ndarray:
    """Grip axis ``u`` turned about ``d`` by a random angle up to +-max_deg."""
    a = np.deg2rad(rng.uniform(-max_deg, max_deg))
    u = _unit(u - (u @ d) * d)
    return _unit(np.cos(a) * u + np.sin(a) * np.cross(d, u))


def _approach_perp(axis: np.ndarray, up: np.ndarray, cfg: CorpusConfig, rng: np.random.Generator,
                   around: np.ndarray | None = None, spread_deg: float = 180.0) -> np.ndarray | None:
    """Random approach direction perpendicular to ``axis`` that does not come from under the table
    (d . up <= max_approach_up); ``around``: stay within ``spread_deg`` of it."""
    e1, e2 = _perp_basis(axis)
    for _ in range(20):
        if around is None:
            phi = rng.uniform(0, 2 * np.pi)
        else:
            a = _unit(around - (around @ axis) * axis)
            phi = np.arctan2(a @ e2, a @ e1) + np.deg2rad(rng.uniform(-spread_deg, spread_deg))
        d = np.cos(phi) * e1 + np.sin(phi) * e2
        if d @ up <= cfg.max_approach_up:
            return d
    return None


class _Sampler:
    """Draws candidate (grasp centre, approach, grip axis) triples for one object."""

    def __init__(self, geom: ObjectGeometry, cfg: CorpusConfig, rng: np.random.Generator):
        self.geom, self.cfg, self.rng = geom, cfg, rng
        self.top_ok = np.flatnonzero(geom.normals @ geom.up >= -0.3)  # surface not facing the table
        self._handle = geom.handle() if geom.class_name in HANDLE_CLASSES else None

    def axis_site(self, gr: GraspType, s: float | None = None, around: np.ndarray | None = None,
                  spread: float = 180.0, max_chord: float | None = None, axis: int | None = None):
        """Wrap/bar-hook site on a principal axis (default ``gr.object_axis``): (g, d, u) or a rejection reason."""
        geom, rng = self.geom, self.rng
        axis = gr.object_axis if axis is None else axis
        a = geom.axes[:, axis]
        if s is None:
            s = rng.uniform(-0.3, 0.3) * geom.extents[axis]
        g = geom.slab_centre(a, s)
        if g is None:
            return "no_section"
        d = _approach_perp(a, geom.up, self.cfg, rng, around, spread)
        if d is None:
            return "no_approach"
        d = _tilt(d, 0.5 * self.cfg.approach_tilt_deg, rng)
        if max_chord is not None:
            w = max(geom.full_chord(g, d), geom.full_chord(g, _unit(np.cross(a, d))))
            if w > max_chord:
                return "too_wide"
        # Thumb side (the hand's radial axis maps onto u) mostly up: an upright bottle is taken thumb
        # up; a thumb pointing down at a low site would go under the table.
        up_first = a if a @ geom.up >= 0 else -a
        u = up_first if rng.uniform() < self.cfg.thumb_up_fraction else -up_first
        return g, d, _roll(u, d, 0.5 * self.cfg.roll_jitter_deg, rng)

    def handle_site(self):
        if self._handle is None:
            return "no_handle"
        p, h = self._handle
        d = _tilt(-h, self.cfg.approach_tilt_deg * 0.5, self.rng)
        u = self.geom.up if self.rng.uniform() < self.cfg.thumb_up_fraction else -self.geom.up
        # A vertical bar puts the little finger ~8 cm below the handle: tilt the grip up to 45 deg so
        # mid-height handles of table-top mugs stay reachable.
        return p, d, _roll(u, d, 45.0, self.rng)

    def chord_site(self, gr: GraspType, pool: np.ndarray | None = None):
        """Precision-grasp site: a surface point, approach against its normal, the narrowest local chord."""
        geom, rng, cfg = self.geom, self.rng, self.cfg
        pool = self.top_ok if pool is None else pool
        if len(pool) == 0:
            return "no_surface"
        i = int(pool[rng.integers(len(pool))])
        s, n = geom.samples[i], geom.normals[i]
        d = _tilt(-n, cfg.approach_tilt_deg, rng)
        if d @ geom.up > cfg.max_approach_up:
            return "no_approach"
        depth = rng.uniform(*gr.depth)
        q = None
        for dd in (depth, 0.5 * depth, 0.003):
            cand = s + dd * d
            if geom.sdf(cand[None])[0] < 0:
                q = cand
                break
        if q is None:
            return "no_section"
        e1, e2 = _perp_basis(d)
        phis = np.linspace(0, np.pi, 12, endpoint=False) + rng.uniform(0, np.pi / 12)
        dirs = np.cos(phis)[:, None] * e1 + np.sin(phis)[:, None] * e2
        widths, mids = geom.local_chord(q, dirs)
        k = int(np.argmin(widths))
        if not np.isfinite(widths[k]):
            return "no_section"
        if gr.size.max_chord is not None and widths[k] > gr.size.max_chord:
            return "too_wide"
        u = dirs[k] if rng.uniform() < 0.5 else -dirs[k]
        return mids[k], d, _roll(u, d, cfg.roll_jitter_deg, rng), float(widths[k])

    def single(self, gr: GraspType):
        if gr.grip_from == "chord":
            return self.chord_site(gr)
        if gr.name == "hook" and self._handle is not None and (
                not gr.size.admits(self.geom.extents) or self.rng.uniform() < 0.7):
            return self.handle_site()
        if gr.name == "power_wrap":
            # Mostly around the longest axis; sometimes around a shorter one (a palm-on-top wrap of a
            # short can or a ball), which the chord limit admits only when the section fits the hand.
            axis = int(self.rng.choice(3, p=self.cfg.wrap_axis_weights))
            return self.axis_site(gr, max_chord=gr.size.max_chord, axis=axis)
        return self.axis_site(gr, max_chord=gr.size.max_chord)


def _new_batch(grasp: GraspType, role: str, sites: list, left: list[bool], cfg: CorpusConfig,
               rng: np.random.Generator, amp_range: tuple[float, float] | None = None,
               min_contacts: int | None = None, required: tuple[str, ...] | None = None) -> _Batch:
    C = len(sites)
    amp_range = amp_range or cfg.amplitude_range
    g = np.array([s[0] for s in sites]).reshape(C, 3)
    d = np.array([s[1] for s in sites]).reshape(C, 3)
    u = np.array([s[2] for s in sites]).reshape(C, 3)
    width = np.array([s[3] if len(s) > 3 else 0.0 for s in sites], dtype=np.float64).reshape(C)
    return _Batch(grasp=grasp, role=role, g=g, d=d, u=u, width=width, left=np.asarray(left, dtype=bool).reshape(C),
                  scale=rng.uniform(*cfg.scale_range, size=C), amp=rng.uniform(*amp_range, size=C),
                  blend=rng.uniform(*grasp.approach_blend, size=C), min_contacts=min_contacts, required=required)


def _record(geom: ObjectGeometry, b: _Batch, c: int, res: dict, side: str, pair_id: int = -1,
            bimanual: str | None = None) -> HumanPreGrasp:
    meta = {
        "contact_wrist_pos": [round(float(x), 6) for x in res["W_contact"]],
        "contact_theta": [round(float(x), 6) for x in res["theta_contact"]],
        "contacts": res["contacts"],
        "backoff_m": float(res["backoff"]),
        "min_clearance_m": round(res["min_clearance_pre"], 5),
        "grip_axis": [round(float(x), 5) for x in b.u[c]],
        "class_name": geom.class_name,
    }
    if bimanual is not None:
        meta["bimanual"] = bimanual
    return HumanPreGrasp(
        object_id=geom.object_id, side=side, grasp_type=b.grasp.name, hand_role=b.role,
        approach_dir=b.d[c], wrist_pos=res["W_pre"], wrist_rot=res["R"], theta=res["theta_pre"],
        keypoints=res["kp_pre"], source="taxonomy", scale=float(b.scale[c]), pair_id=pair_id, meta=meta,
    )


def _object_seed(seed: int, object_id: str) -> int:
    # The generator's one per-object seed rule (synmandex_data.runner.object_seed).
    from synmandex_data.runner import object_seed

    return object_seed(seed, object_id)


def synthesize_object_with_stats(asset: Any, cfg: Any | None = None, rng: np.random.Generator | int | None = None,
                                 model: HandModel | None = None) -> tuple[list[HumanPreGrasp], dict]:
    """:func:`synthesize_object` plus statistics: candidates, accepted and rejection reasons per grasp
    type and bimanual role, and the grasp types/roles the object suits."""
    cfg = CorpusConfig.from_any(cfg)
    if rng is None or isinstance(rng, (int, np.integer)):
        rng = np.random.default_rng(_object_seed(0 if rng is None else int(rng), asset.object_id))
    model = model or HandModel(device=cfg.device)
    geom = ObjectGeometry.from_asset(asset, cfg.n_surface_samples, seed=int(rng.integers(2**31)))
    engine = _Engine(geom, cfg, model)
    sampler = _Sampler(geom, cfg, rng)
    types = suitable_grasps(geom.extents, geom.class_name)
    roles = suitable_roles(geom.extents, geom.class_name)
    stats: dict[str, Any] = {"object_id": geom.object_id, "class_name": geom.class_name,
                             "extents": [round(float(e), 4) for e in geom.extents],
                             "grasp_types": types, "roles": roles, "candidates": {}, "accepted": {}, "rejected": {}}
    records: list[HumanPreGrasp] = []
    accepted: list[tuple[np.ndarray, float]] = []

    def reject(key: str, reason: str) -> None:
        stats["rejected"].setdefault(key, Counter())[reason] += 1

    # ---- one-hand grasps
    for name in types:
        gr = GRASPS[name]
        sites, left = [], []
        for _ in range(cfg.candidates_per_type):
            site = sampler.single(gr)
            if isinstance(site, str):
                reject(name, site)
                continue
            sites.append(site)
            left.append(bool(rng.uniform() < cfg.left_fraction))
        stats["candidates"][name] = cfg.candidates_per_type
        n_ok = 0
        if sites:
            b = _new_batch(gr, "single", sites, left, cfg, rng)
            for c, res in enumerate(engine.run(b)):
                if res is None:
                    reject(name, b.reason[c])
                elif n_ok < cfg.singles_per_type:
                    records.append(_record(geom, b, c, res, "left" if b.left[c] else "right"))
                    accepted.append((res["kp_contact"], name))
                    n_ok += 1
        stats["accepted"][name] = n_ok

    # ---- bimanual pairs
    pair_id = 0
    for name in roles:
        role = BIMANUAL_ROLES[name]
        sites_a, sites_b = [], []
        for _ in range(cfg.candidates_per_role):
            pair = _pair_sites(sampler, role, rng)
            if isinstance(pair, str):
                reject(name, pair)
                continue
            sites_a.append(pair[0])
            sites_b.append(pair[1])
        stats["candidates"][name] = cfg.candidates_per_role
        n_ok = 0
        if sites_a:
            # The left hand takes the site with the larger world y (left arm at +y).
            ya = geom.world(np.array([s[0] for s in sites_a]))[:, 1]
            yb = geom.world(np.array([s[0] for s in sites_b]))[:, 1]
            coin = rng.uniform(size=len(sites_a)) < 0.5
            a_left = np.where(np.abs(ya - yb) > 0.02, ya > yb, coin)
            # Support and cage hands hold rather than encircle: a partial closure (they still stop at
            # contact), which also keeps fingers from curling under the object into the table.
            amp = cfg.cage_amplitude_range
            pinch = role.layout == "ends_pinch"
            ba = _new_batch(GRASPS[role.grasps[0]], role.roles[0], sites_a, list(a_left), cfg, rng, amp,
                            role.min_contacts, ())
            bb = _new_batch(GRASPS[role.grasps[1]], role.roles[1], sites_b, list(~a_left), cfg, rng,
                            None if pinch else amp, None if pinch else role.min_contacts, None if pinch else ())
            ra, rb = engine.run(ba), engine.run(bb)
            for c in range(len(sites_a)):
                if ra[c] is None or rb[c] is None:
                    reject(name, ba.reason[c] or bb.reason[c])
                    continue
                gap = _hand_gap(ra[c]["pts_contact"], rb[c]["pts_contact"], engine.radii0, ba.scale[c], bb.scale[c])
                if gap < cfg.min_hand_gap:
                    reject(name, "hand_collision")
                    continue
                if n_ok >= cfg.pairs_per_role:
                    continue
                records.append(_record(geom, ba, c, ra[c], "left" if ba.left[c] else "right", pair_id, name))
                records.append(_record(geom, bb, c, rb[c], "left" if bb.left[c] else "right", pair_id, name))
                pair_id += 1
                n_ok += 1
        stats["accepted"][name] = n_ok

    # ---- final exact check: no keypoint of either frame inside the mesh
    records = _exact_filter(geom, records, stats, model)
    stats["rejected"] = {k: dict(v) for k, v in stats["rejected"].items()}
    stats["n_records"] = len(records)
    return records, stats


def _pair_sites(sampler: _Sampler, role: BimanualRole, rng: np.random.Generator):
    geom, cfg = sampler.geom, sampler.cfg
    wrap = GRASPS["power_wrap"]
    # A lying long object is supported from above (fingers curled under it would meet the table).
    lying = abs(float(geom.axes[:, 0] @ geom.up)) < 0.5
    if role.layout == "ends":
        s = rng.uniform(*role.span) * geom.extents[0]
        a = sampler.axis_site(wrap, s=s, around=-geom.up if lying else None, spread=60.0 if lying else 180.0)
        if isinstance(a, str):
            return a
        b = sampler.axis_site(wrap, s=-rng.uniform(*role.span) * geom.extents[0], around=a[1], spread=20.0)
        return b if isinstance(b, str) else (a, b)
    if role.layout == "ends_pinch":
        sign = 1.0 if rng.uniform() < 0.5 else -1.0
        # The support hand holds the body without encircling it: no chord limit.
        a = sampler.axis_site(wrap, s=-sign * rng.uniform(*role.span) * geom.extents[0],
                              around=-geom.up if lying else None, spread=60.0 if lying else 180.0)
        if isinstance(a, str):
            return a
        proj = (geom.samples[sampler.top_ok] - geom.centre) @ geom.axes[:, 0] * sign
        pool = sampler.top_ok[proj >= 0.3 * geom.extents[0]]
        b = sampler.chord_site(GRASPS["precision_pinch"], pool)
        return b if isinstance(b, str) else (a, b)
    # opposite sides: horizontal axis through the centre
    e1, e2 = _perp_basis(geom.up)
    phi = rng.uniform(0, 2 * np.pi)
    h = np.cos(phi) * e1 + np.sin(phi) * e2
    # Upper half, hands coming slightly from above: a hand flat on the side of a low object would
    # put its little finger (or a wrist below the palm) under the table.
    height = float(np.ptp(geom.samples @ geom.up))
    g = geom.centre + geom.up * rng.uniform(0.0, 0.25) * height
    out = []
    for dsign in (1.0, -1.0):
        d = _unit(dsign * h - geom.up * np.tan(np.deg2rad(rng.uniform(0.0, 30.0))))
        u = geom.up if rng.uniform() < cfg.thumb_up_fraction else _unit(np.cross(d, geom.up))
        out.append((g, d, _roll(u, d, 30.0, rng)))
    return tuple(out)


def _hand_gap(pa: np.ndarray, pb: np.ndarray, radii: np.ndarray, sa: float, sb: float) -> float:
    """Smallest skin-to-skin distance (m) between two hands' points."""
    d = np.linalg.norm(pa[:, None] - pb[None], axis=-1) - radii[:, None] * sa - radii[None] * sb
    return float(d.min())


def _exact_filter(geom: ObjectGeometry, records: list[HumanPreGrasp], stats: dict, model: HandModel) -> list[HumanPreGrasp]:
    """Drop records (and their bimanual partners) with a pre-contact or contact keypoint inside the
    mesh by the exact point-triangle signed distance."""
    if not records:
        return records
    from synmandex_data.grasp.sdf import exact_signed_distance_np

    kc = contact_keypoints(records, model)
    pts = np.concatenate([np.stack([r.keypoints for r in records]), kc], axis=0).reshape(-1, 3)
    sdf, _ = exact_signed_distance_np(geom.mesh, pts, require_watertight=False)
    sdf = sdf.reshape(2, len(records), 21).min(axis=(0, 2))
    bad = sdf <= 0.0
    bad_pairs = {r.pair_id for r, x in zip(records, bad) if x and r.pair_id >= 0}
    out = []
    for r, x in zip(records, bad):
        if r.pair_id >= 0 and r.pair_id in bad_pairs:
            if r.side == "left":  # count each pair once
                key = r.meta["bimanual"]
                stats["rejected"].setdefault(key, Counter())["exact_penetration"] += 1
                stats["accepted"][key] -= 1
            continue
        if x:
            stats["rejected"].setdefault(r.grasp_type, Counter())["exact_penetration"] += 1
            stats["accepted"][r.grasp_type] -= 1
            continue
        out.append(r)
    return out


def synthesize_object(asset: Any, cfg: Any | None = None, rng: np.random.Generator | int | None = None,
                      model: HandModel | None = None) -> list[HumanPreGrasp]:
    """Taxonomy pre-grasps of one object (see the module docstring).

    ``asset``: an ``ObjectAsset`` (``object_id``, ``class_name``, ``mesh`` in the object frame,
    ``rest_pose``). ``cfg``: :class:`CorpusConfig`, a dict or the ``synth`` node of the corpus config.
    ``rng``: a Generator, or an int seed mixed with the object id (None: seed 0), so each object's
    records do not depend on which other objects are processed. Returns one-hand records first
    (taxonomy order), then bimanual pairs (left and right record of each pair adjacent).
    """
    return synthesize_object_with_stats(asset, cfg, rng, model)[0]


def contact_keypoints(records: HumanPreGrasp | Sequence[HumanPreGrasp], model: HandModel | None = None) -> np.ndarray:
    """Keypoints (N,21,3) (or (21,3) for one record) of the contact frame stored in ``meta``."""
    single = isinstance(records, HumanPreGrasp)
    recs = [records] if single else list(records)
    model = model or HandModel()
    out = np.empty((len(recs), 21, 3))
    for side in ("left", "right"):
        idx = [i for i, r in enumerate(recs) if r.side == side]
        if not idx:
            continue
        if any("contact_theta" not in recs[i].meta for i in idx):
            raise CorpusError("record has no contact frame in meta (not a taxonomy corpus record)")
        th = torch.tensor(np.array([recs[i].meta["contact_theta"] for i in idx]), dtype=torch.float32)
        W = torch.tensor(np.array([recs[i].meta["contact_wrist_pos"] for i in idx]), dtype=torch.float32)
        R = torch.tensor(np.array([recs[i].wrist_rot for i in idx]), dtype=torch.float32)
        s = torch.tensor([recs[i].scale for i in idx], dtype=torch.float32)
        with torch.no_grad():
            out[idx] = model.keypoints(th, W, R, s, side=side).numpy()
    return out[0] if single else out


# ----------------------------------------------------------------------------------------------
# corpus over the manifest
# ----------------------------------------------------------------------------------------------
def load_corpus(directory: str | Path, object_ids: Sequence[str] | None = None) -> list[HumanPreGrasp]:
    """All records of a corpus directory (one ``<object_id>.npz`` per object), sorted by object id."""
    directory = Path(directory)
    if not directory.is_dir():
        raise CorpusError(f"corpus directory {directory} does not exist")
    wanted = None if object_ids is None else set(object_ids)
    out: list[HumanPreGrasp] = []
    for p in sorted(directory.glob("*.npz")):
        if p.name.endswith(".tmp.npz") or (wanted is not None and p.stem not in wanted):
            continue
        out.extend(load_records(p))
    return out


def summarize(directory: str | Path) -> dict:
    """Aggregate the per-object ``<id>.json`` statistics of a corpus directory."""
    directory = Path(directory)
    per_type, per_role, per_class = Counter(), Counter(), Counter()
    cand, rej = Counter(), {}
    n_obj, n_rec, secs = 0, 0, []
    for p in sorted(directory.glob("*.json")):
        if p.name == "summary.json":
            continue
        st = json.loads(p.read_text())
        n_obj += 1
        n_rec += st["n_records"]
        per_class[st["class_name"]] += st["n_records"]
        secs.append(st.get("seconds", 0.0))
        for k, v in st["accepted"].items():
            (per_role if k in BIMANUAL_ROLES else per_type)[k] += v
        for k, v in st["candidates"].items():
            cand[k] += v
        for k, reasons in st["rejected"].items():
            agg = rej.setdefault(k, Counter())
            agg.update(reasons)
    rejected = {k: dict(v) for k, v in rej.items()}
    rate = {k: round(sum(rej.get(k, {}).values()) / cand[k], 3) for k in cand if cand[k]}
    return {
        "objects": n_obj, "records": n_rec,
        "records_per_grasp_type": dict(per_type), "pairs_per_role": dict(per_role),
        "records_per_class": dict(per_class), "candidates": dict(cand),
        "rejected": rejected, "rejection_rate": rate,
        "seconds_per_object_mean": round(float(np.mean(secs)), 3) if secs else 0.0,
        "seconds_per_object_max": round(float(np.max(secs)), 3) if secs else 0.0,
    }


@functools.lru_cache(maxsize=2)
def _hand_model(device: str) -> HandModel:
    return HandModel(device=device)


@dataclass
class CorpusJob:
    """The corpus command's per-object job (picklable, see :func:`synmandex_data.runner.run_objects`):
    synthesize one object's records with the runner's per-object seed, write ``<id>.npz`` (when any
    record survives) and then ``<id>.json`` (statistics; marks the object finished)."""

    synth: CorpusConfig
    out_dir: str

    def __call__(self, ref: Any, seed: int) -> int:
        from synmandex_data.runner import write_json

        t0 = time.perf_counter()
        asset = ref.load()
        records, stats = synthesize_object_with_stats(asset, self.synth, np.random.default_rng(seed),
                                                      _hand_model(self.synth.device))
        stats["seconds"] = round(time.perf_counter() - t0, 3)
        out = Path(self.out_dir)
        if records:
            save_records(out / f"{asset.object_id}.npz", records)
        write_json(out / f"{asset.object_id}.json", stats, indent=1, sort_keys=True)  # last: marks it finished
        return len(records)


def run_corpus(cfg: Any) -> dict:
    """Synthesize the corpus described by a ``configs/data/corpus.yaml`` config (a DictConfig or a
    plain dict); returns the summary. Objects: manifest ``split`` / ``n_objects`` / ``object_ids`` or
    a mesh folder ``object_dir`` (:class:`synmandex_data.runner.ObjectSelection`)."""
    from synmandex_data.config import plain
    from synmandex_data.runner import FilesDone, ObjectSelection, RunConfig, run_objects, write_json

    c = plain(cfg)
    synth = CorpusConfig.from_any(c.get("synth") or {})
    out_dir = Path(c.get("out_dir", "outputs/corpus"))
    out_dir.mkdir(parents=True, exist_ok=True)
    refs, skipped = ObjectSelection.from_config(c).resolve()
    report = run_objects(CorpusJob(synth, str(out_dir)), refs, RunConfig.from_config(c), is_done=FilesDone(str(out_dir)),
                         skipped=skipped, desc="corpus")
    summary = summarize(out_dir)
    summary["run"] = report.to_dict()
    write_json(out_dir / "summary.json", summary, indent=1, sort_keys=True)
    print(json.dumps({k: v for k, v in summary.items() if k != "run"}, indent=1), flush=True)
    gal = c.get("gallery")
    if gal and gal.get("enabled", True) and summary["records"]:
        from synmandex_data.human_prior.gallery import write_gallery
        from synmandex_envs.objects.source import load_object

        object_dir = c.get("object_dir")
        path = write_gallery(out_dir, out_dir / gal.get("file", "gallery.png"), per_type=int(gal.get("per_type", 3)),
                             seed=int(c.get("seed", 0)), mesh_of=lambda oid: load_object(oid, object_dir).mesh)
        print(f"gallery: {path}", flush=True)
    return summary


def main(cfg: Any) -> None:
    """``python -m synmandex_data corpus`` entry point."""
    run_corpus(cfg)
