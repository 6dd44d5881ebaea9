"""Static grasp-quality metrics as used for Table 2 (paper Sec. 4.2, App. B.3 and H.1).

* **G1 / Q1** -- the L1 Ferrari-Canny wrench-space margin: the radius of the largest origin-centred
  ball inside the convex hull of the union of all contacts' friction-cone edge wrenches, each edge
  carrying a unit *normal* force (``f = -n + mu * t``; the cone is discretised into ``n_edges`` = 8
  edges, App. B.3). Q1 > 0 certifies force closure under that contact model; Q1 <= 0 (origin on
  or outside the hull) means not force closure. Computed exactly with scipy's Qhull, on small
  subsets of the hull (:mod:`synmandex_data.metrics.wrench_hull`); :func:`q1_reference` builds
  the whole hull and is the reference the fast path is tested against.
* **Torque scale** -- torques are divided by a length so forces (N) and torques (N m) are
  comparable. The choice here: the object's maximum radius from its centre (``torque_scale``,
  m). With that choice a wrench ball of radius Q1 means "resists any unit-norm force, or any
  torque of Q1 * radius N m". If no scale is given, the largest contact distance from ``center``
  is used (documented fallback; pass the object's radius for comparable numbers across grasps).
* **Penetration** -- maximum hand-object interpenetration depth (m internally; mm only in reports).
* **Contact** -- at least ``min_regions`` (3) distinct hand contact regions are active.
* **FC** -- Q1 > 0 (``fc_threshold``).

Normals convention: ``normals`` are the object's **outward** surface normals at the contacts (as
:class:`synmandex_data.grasp.sdf.ObjectSDF` returns them); the contact force pushes along the
inward normal ``-n``. Pass ``outward=False`` for inward normals.

This module stays free of torch so that process-pool workers start fast.
"""
from __future__ import annotations

import os
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import asdict, dataclass
from multiprocessing import get_all_start_methods, get_context
from typing import Iterable, Sequence

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from synmandex_data.metrics.wrench_hull import min_support_search_batch, q1_exact_value

__all__ = [
    "GraspMetrics",
    "MetricsError",
    "Q1Result",
    "ferrari_canny_q1",
    "friction_cone_wrenches",
    "grasp_metrics",
    "q1_batch",
    "q1_from_wrenches",
    "q1_reference",
    "summarize",
]

WRENCH_DIM = 6


class MetricsError(ValueError):
    """Raised for malformed metric inputs (shapes, negative friction, bad thresholds)."""


@dataclass(frozen=True)
class Q1Result:
    """Ferrari-Canny Q1 and, when it is 0 for a structural reason, why."""

    q1: float
    reason: str = ""  # empty when the hull was computed; else e.g. "degenerate: wrench rank 5 < 6"

    @property
    def force_closure(self) -> bool:
        return self.q1 > 0.0


def _tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents per unit normal (K, 3), deterministic."""
    # Cross with the world axis least aligned with n: never parallel, so never degenerate.
    axis = np.eye(3)[np.argmin(np.abs(n), axis=-1)]
    t1 = np.cross(n, axis)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(n, t1)
    return t1, t2


def _check_contacts(points, normals) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or n.shape != p.shape:
        raise MetricsError(
            f"contact points and normals must both be (K, 3); got {p.shape} and {n.shape}"
        )
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    if len(n) and norm.min() < 1e-9:
        raise MetricsError("a contact normal has zero length")
    return p, n / np.where(norm > 0, norm, 1.0)


def friction_cone_wrenches(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float,
    n_edges: int = 8,
    torque_scale: float | None = None,
    center: np.ndarray | None = None,
    outward: bool = True,
) -> np.ndarray:
    """Edge wrenches (K * n_edges, 6) = [f, (p - c) x f / torque_scale] of discretised friction cones.

    Each edge force is ``d + mu * (cos a t1 + sin a t2)`` with ``d`` the unit inward normal, i.e. a
    unit normal component (forces in N per unit normal force, points in m, object frame).
    With ``mu == 0`` every cone collapses to its normal, one wrench per contact.
    """
    p, n = _check_contacts(points, normals)
    if mu < 0:
        raise MetricsError(f"friction coefficient must be >= 0, got {mu}")
    if n_edges < 3:
        raise MetricsError(f"a friction cone needs >= 3 edges, got {n_edges}")
    c = np.zeros(3) if center is None else np.asarray(center, dtype=np.float64)
    r = p - c
    scale = _torque_scale(r, torque_scale)
    d = -n if outward else n
    if mu == 0:
        forces = d[:, None, :]
    else:
        t1, t2 = _tangent_basis(d)
        ang = 2 * np.pi * np.arange(n_edges) / n_edges
        forces = d[:, None, :] + mu * (
            np.cos(ang)[None, :, None] * t1[:, None, :] + np.sin(ang)[None, :, None] * t2[:, None, :]
        )
    torques = np.cross(r[:, None, :], forces) / scale
    return np.concatenate([forces, torques], axis=-1).reshape(-1, WRENCH_DIM)


def _torque_scale(r: np.ndarray, torque_scale: float | None) -> float:
    if torque_scale is None:
        scale = float(np.linalg.norm(r, axis=-1).max()) if len(r) else 0.0
        return scale if scale > 0 else 1.0
    if torque_scale <= 0:
        raise MetricsError(f"torque_scale must be > 0 (m), got {torque_scale}")
    return float(torque_scale)


def _degenerate(w: np.ndarray, rank_tol: float) -> Q1Result | None:
    """Q1 = 0 with a reason when the wrench set cannot hold a 6-D ball; None when it can."""
    if len(w) <= WRENCH_DIM:
        return Q1Result(0.0, f"degenerate: {len(w)} wrenches cannot span a 6-D hull")
    s = np.linalg.svd(w, compute_uv=False)
    rank = int((s > rank_tol * max(1.0, s[0])).sum())
    if rank < WRENCH_DIM:
        return Q1Result(0.0, f"degenerate: wrench rank {rank} < 6 (some wrench direction unresistable)")
    centred = w - w.mean(axis=0)
    s_aff = np.linalg.svd(centred, compute_uv=False)
    if (s_aff > rank_tol * max(1.0, s_aff[0])).sum() < WRENCH_DIM:
        # Full linear span but flat hull: an affine hyperplane that misses the origin.
        return Q1Result(0.0, "degenerate: wrenches lie on a 5-D hyperplane (hull is flat)")
    return None


def _wrench_array(wrenches: np.ndarray) -> np.ndarray:
    w = np.asarray(wrenches, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != WRENCH_DIM:
        raise MetricsError(f"wrenches must be (N, 6), got {w.shape}")
    return w


def q1_reference(wrenches: np.ndarray, rank_tol: float = 1e-9) -> Q1Result:
    """Q1 of a wrench set (N, 6) from the full convex hull: min over hull facets of the origin's
    signed distance to the facet plane (the original implementation, kept as the reference that
    :func:`q1_from_wrenches` is tested against).

    Positive when the origin is strictly inside the hull, <= 0 otherwise. A set whose linear span
    is below 6-D cannot contain a 6-D ball, so Q1 = 0 with the reason given.
    """
    w = _wrench_array(wrenches)
    bad = _degenerate(w, rank_tol)
    if bad is not None:
        return bad
    try:
        hull = ConvexHull(w)
    except QhullError as exc:  # precision trouble on nearly flat sets
        return Q1Result(0.0, f"degenerate: qhull failed ({str(exc).splitlines()[0]})")
    # equations: [normal (unit), offset]; interior satisfies normal.x + offset <= 0, so the origin's
    # distance to each facet plane is -offset (negative for facets the origin lies beyond).
    return Q1Result(float((-hull.equations[:, -1]).min()))


def q1_from_wrenches(wrenches: np.ndarray, rank_tol: float = 1e-9, search=None) -> Q1Result:
    """Q1 of a wrench set (N, 6), the same value as :func:`q1_reference` (up to rounding), computed
    on small subsets of the hull (:func:`synmandex_data.metrics.wrench_hull.q1_exact_value`).

    Positive when the origin is strictly inside the hull, <= 0 otherwise (the most violated facet
    plane); Q1 = 0 with a reason for sets spanning less than 6-D. ``search``: precomputed
    support-function search of this set (``q1_batch`` runs it for all sets at once).
    """
    w = _wrench_array(wrenches)
    bad = _degenerate(w, rank_tol)
    if bad is not None:
        return bad
    try:
        return Q1Result(q1_exact_value(w, search))
    except QhullError as exc:  # the full-hull fallback failed too: as the reference reports it
        return Q1Result(0.0, f"degenerate: qhull failed ({str(exc).splitlines()[0]})")


def ferrari_canny_q1(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float,
    n_edges: int = 8,
    torque_scale: float | None = None,
    center: np.ndarray | None = None,
    outward: bool = True,
    reference: bool = False,
) -> Q1Result:
    """L1 Ferrari-Canny Q1 of point contacts with Coulomb friction (see module docstring).

    Args:
        points: (K, 3) contact positions, m, object frame.
        normals: (K, 3) object surface normals at the contacts, outward unless ``outward=False``.
        mu: Coulomb friction coefficient (>= 0).
        n_edges: friction-cone edges (8 in the paper).
        torque_scale: length (m) dividing torques; use the object's max radius from its centre.
        center: torque reference point (object centre of mass), default the frame origin.
        reference: compute with the full hull (:func:`q1_reference`) instead of the subset method.
    """
    w = friction_cone_wrenches(points, normals, mu, n_edges, torque_scale, center, outward)
    return q1_reference(w) if reference else q1_from_wrenches(w)


# ----------------------------------------------------------------------------------------------
# Per-grasp record and Table-2 style summaries.
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GraspMetrics:
    """Static quality of one refined grasp (SI units; mm only in the report helpers).

    Attributes:
        q1: L1 Ferrari-Canny margin of the active contacts (dimensionless with the torque scale).
        max_penetration_m: maximum hand-object interpenetration depth, m (>= 0).
        n_contact_regions: distinct hand contact regions (finger pads, palm) in contact.
        force_closure: ``q1 > fc_threshold`` (Q_FC > 0 in the paper).
        contact_success: ``n_contact_regions >= min_regions`` (3 in the paper).
        q1_reason: why q1 is 0 when it is structurally degenerate ("" otherwise).
    """

    q1: float
    max_penetration_m: float
    n_contact_regions: int
    force_closure: bool
    contact_success: bool
    q1_reason: str = ""

    @property
    def max_penetration_mm(self) -> float:
        return 1000.0 * self.max_penetration_m

    def report(self) -> dict:
        """A flat dict for logs/summaries with penetration in mm."""
        d = asdict(self)
        d["max_penetration_mm"] = self.max_penetration_mm
        del d["max_penetration_m"]
        return d


def grasp_metrics(
    points: np.ndarray,
    normals: np.ndarray,
    distances: np.ndarray,
    region_ids: np.ndarray,
    max_penetration_m: float,
    mu: float,
    torque_scale: float,
    contact_threshold: float = 0.005,
    min_regions: int = 3,
    fc_threshold: float = 0.0,
    n_edges: int = 8,
    center: np.ndarray | None = None,
) -> GraspMetrics:
    """Metrics of one grasp from its candidate contacts.

    Args:
        points: (K, 3) candidate contact points on the hand (object frame, m), typically projected
            onto the object surface by the caller.
        normals: (K, 3) outward object normals at those points.
        distances: (K,) signed distance of each candidate to the object surface, m; a candidate is
            *active* when ``|distance| <= contact_threshold``.
        region_ids: (K,) integer hand region (pad/link) of each candidate.
        max_penetration_m: max penetration depth of the whole hand (m, >= 0), from the caller's
            hand surface points (e.g. ``-min(ObjectSDF.query_exact(points))``).
        mu, torque_scale, n_edges, center: as in :func:`ferrari_canny_q1`.
    """
    p, n = _check_contacts(points, normals)
    dist = np.asarray(distances, dtype=np.float64).reshape(-1)
    reg = np.asarray(region_ids).reshape(-1)
    if len(dist) != len(p) or len(reg) != len(p):
        raise MetricsError(
            f"distances ({len(dist)}) and region_ids ({len(reg)}) must match {len(p)} contacts"
        )
    if contact_threshold < 0 or min_regions < 1:
        raise MetricsError("contact_threshold must be >= 0 and min_regions >= 1")
    active = np.abs(dist) <= contact_threshold
    n_regions = int(len(np.unique(reg[active])))
    if active.any():
        res = ferrari_canny_q1(p[active], n[active], mu, n_edges, torque_scale, center)
    else:
        res = Q1Result(0.0, "no active contacts")
    return GraspMetrics(
        q1=res.q1,
        max_penetration_m=max(0.0, float(max_penetration_m)),
        n_contact_regions=n_regions,
        force_closure=res.q1 > fc_threshold,
        contact_success=n_regions >= min_regions,
        q1_reason=res.reason,
    )


def summarize(metrics: Sequence[GraspMetrics]) -> dict:
    """Table-2 physical columns over grasps: mean G1 (Q1), mean penetration (mm), Contact %, FC %."""
    if not metrics:
        raise MetricsError("summarize() needs at least one GraspMetrics")
    return {
        "n": len(metrics),
        "g1_mean": float(np.mean([m.q1 for m in metrics])),
        "penetration_mm_mean": float(np.mean([m.max_penetration_mm for m in metrics])),
        "contact_pct": 100.0 * float(np.mean([m.contact_success for m in metrics])),
        "fc_pct": 100.0 * float(np.mean([m.force_closure for m in metrics])),
    }


# ----------------------------------------------------------------------------------------------
# Process-pool batch evaluation (Q1 is an admission metric, computed off the optimizer's path).
# ----------------------------------------------------------------------------------------------
def _q1_task(args) -> Q1Result:
    wrenches, search, reference = args
    return q1_reference(wrenches) if reference else q1_from_wrenches(wrenches, search=search)


def _batched_searches(wrenches: list[np.ndarray], block: int = 64) -> list:
    """Support-function searches of the sets that can hold a 6-D ball, ``block`` sets at a time."""
    out: list = [None] * len(wrenches)
    idx = [i for i, w in enumerate(wrenches) if len(w) > WRENCH_DIM]
    for start in range(0, len(idx), block):
        part = idx[start:start + block]
        u, h = min_support_search_batch([wrenches[i] for i in part])
        for j, i in enumerate(part):
            out[i] = (u[j], h[j])
    return out


def q1_batch(
    contact_sets: Iterable[tuple[np.ndarray, np.ndarray]],
    mu: float,
    workers: int | None = None,
    n_edges: int = 8,
    torque_scale: float | Sequence[float] | None = None,
    center: np.ndarray | None = None,
    chunksize: int = 8,
    executor: Executor | None = None,
    start_method: str | None = None,
    reference: bool = False,
) -> list[Q1Result]:
    """Q1 of many contact sets ``[(points (K, 3), normals (K, 3)), ...]``, in input order.

    The wrenches and the support-function search of the subset method are computed here for all
    sets at once (vectorised); the per-set hull work runs inline or in the pool.

    Args:
        workers: processes (default: CPU count); 1 runs inline.
        executor: an existing executor to reuse (its start-up then costs nothing here);
            ``workers`` and ``start_method`` are ignored when given.
        start_method: multiprocessing start method for a new pool. Default ``"fork"`` where the
            platform has it: workers only run numpy/scipy (no torch/OpenMP), and fork avoids
            ``spawn`` re-importing the caller's ``__main__`` (and torch) in every worker, which
            costs seconds per pool. Pass ``"spawn"`` if the caller holds locks in threads.
        reference: use the full-hull :func:`q1_reference` (for comparisons and benchmarks).
    """
    sets = list(contact_sets)
    if isinstance(torque_scale, (list, tuple, np.ndarray)):
        if len(torque_scale) != len(sets):
            raise MetricsError(f"{len(torque_scale)} torque scales for {len(sets)} contact sets")
        scales = [float(s) for s in torque_scale]
    else:
        scales = [torque_scale] * len(sets)
    wrenches = [friction_cone_wrenches(p, n, mu, n_edges, s, center) for (p, n), s in zip(sets, scales)]
    searches = [None] * len(sets) if reference else _batched_searches(wrenches)
    tasks = [(w, h, reference) for w, h in zip(wrenches, searches)]
    if executor is not None:
        return list(executor.map(_q1_task, tasks, chunksize=max(1, chunksize)))
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers <= 1 or len(tasks) <= 1:
        return [_q1_task(t) for t in tasks]
    if start_method is None:
        start_method = "fork" if "fork" in get_all_start_methods() else "spawn"
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context(start_method)) as pool:
        return list(pool.map(_q1_task, tasks, chunksize=max(1, chunksize)))
