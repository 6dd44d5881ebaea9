"""Exact Ferrari-Canny Q1 of a 6-D wrench set without building its whole convex hull.

``Q1`` (see :mod:`synmandex_data.grasp.metrics`) is the minimum over the facets of ``P = conv(W)``
of the origin's signed distance to the facet plane. A full Qhull of 60-130 friction-cone edge
wrenches in 6-D has 4k-10k (triangulated) facets and costs tens of ms; almost every input point is a
hull vertex, so dropping interior points does not help. Two exact reductions do:

* **Origin inside P** (force closure). ``Q1`` is then the radius of the largest origin-centred ball
  in ``P``, which equals ``min_{|u|=1} h(u)`` with ``h(u) = max_i w_i . u`` the support function.
  For any subset ``S``, ``conv(S)`` lies in ``P``, so if the origin is inside ``conv(S)`` its
  facet-minimum ``Q1(S) <= Q1(P)``; and if the facet of ``conv(S)`` attaining ``Q1(S)`` has every
  point of ``W`` on its inner side it is a facet of ``P`` too, so ``Q1(P) <= Q1(S)``. We start
  from the points that support the directions minimising ``h`` (a cheap local search), hull that
  small set, and add the violators of the low facets until the minimum facet is verified.
* **Origin outside P**. Only the facets visible from the origin have negative distance, so ``Q1``
  is the minimum over them. Those facets depend only on the "front" vertices: a point ``w`` whose
  segment ``[0, w)`` already meets ``P`` (certified here with the hull of a small subset, which lies
  in ``P``) is on no visible facet, and removing it leaves the visible facets unchanged (the set
  ``{t x : t >= 1, x in P}`` is the same). The remaining points are hulled with Qhull's
  ``QGn Qg`` (build only the facets visible from point ``n``, here the appended origin).

A local search direction with ``h(u) <= 0`` proves the origin is not interior, which picks the
second route. Anything unusual (Qhull precision errors on a subset, no verified facet within the
iteration budget, no visible facet found) falls back to the full hull, so the value is always the
reference one up to floating-point rounding (tested against :func:`q1_reference_value`).

numpy + scipy only (no torch), like :mod:`synmandex_data.grasp.metrics`.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

__all__ = ["min_support_search", "min_support_search_batch", "q1_exact_value", "q1_reference_value"]

_AXES = np.vstack([np.eye(6), -np.eye(6)])
# 12 axis directions + 64 fixed pseudo-random ones: the start set of the support-function search.
_DIRECTIONS = np.vstack([_AXES, np.random.default_rng(0).normal(size=(64, 6))])
_DIRECTIONS /= np.linalg.norm(_DIRECTIONS, axis=1, keepdims=True)

_VERIFY_TOL = 1e-12  # a point this far beyond a facet plane (relative to the wrench scale) violates it
_MAX_ITERS = 16
# Past this share of the points in the subset, one full hull is cheaper than more subset hulls.
_GIVE_UP_FRACTION = 0.7


def q1_reference_value(w: np.ndarray) -> float:
    """Min over all facets of ``conv(w)`` of the origin's signed distance (full Qhull; may raise)."""
    return float((-ConvexHull(w).equations[:, -1]).min())


def min_support_search(w: np.ndarray, keep: int = 4, steps: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """Approximate minimisers of the support function ``h(u) = max_i w_i . u`` on the unit sphere.

    Returns ``keep`` unit directions (keep, 6) and their exact ``h`` values (keep,). Each value is
    an upper bound on Q1 when the origin is inside the hull, and a value <= 0 proves it is not.
    See :func:`min_support_search_batch`.
    """
    u, h = min_support_search_batch([w], keep, steps)
    return u[0], h[0]


def min_support_search_batch(
    sets: list[np.ndarray], keep: int = 4, steps: int = 30
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`min_support_search` for many wrench sets at once: (B, keep, 6) and (B, keep).

    The best of fixed start directions are improved by projected steps along the gradient of a
    softmax-smoothed ``h``; a step is kept only if it lowers the exact ``h``. Ragged sets are padded
    with copies of their first wrench, which changes no maximum.
    """
    n_max = max(len(w) for w in sets)
    w = np.stack([np.vstack([x, np.repeat(x[:1], n_max - len(x), axis=0)]) for x in sets])  # (B, N, 6)
    h0 = (w @ _DIRECTIONS.T).max(axis=1)  # (B, D)
    u = _DIRECTIONS[np.argsort(h0, axis=1)[:, :keep]]  # (B, keep, 6)
    scale = np.maximum(np.linalg.norm(w, axis=2).max(axis=1), 1e-12)[:, None, None]  # (B, 1, 1)
    wt = w.transpose(0, 2, 1)
    s = u @ wt  # (B, keep, N)
    for step in range(steps):
        tau = scale * 0.05 * 0.4 ** (step / max(1, steps - 1))  # smoothing anneals 0.05 -> 0.02
        p = np.exp((s - s.max(axis=2, keepdims=True)) / tau)
        grad = (p / p.sum(axis=2, keepdims=True)) @ w
        grad -= (grad * u).sum(axis=2, keepdims=True) * u  # tangent to the sphere
        cand = u - 0.3 * (1 - step / steps) * grad / scale
        cand /= np.linalg.norm(cand, axis=2, keepdims=True)
        s_cand = cand @ wt
        better = s_cand.max(axis=2) < s.max(axis=2)
        u = np.where(better[..., None], cand, u)
        s = np.where(better[..., None], s_cand, s)
    return u, s.max(axis=2)


def _seed_subset(w: np.ndarray, u: np.ndarray, per_direction: int) -> set[int]:
    """Axis-extreme points (so the subset tends to surround the origin) and the points supporting
    each search direction (the candidates for the facet nearest to the origin)."""
    s = set(np.argmax(w @ _AXES.T, axis=0).tolist())
    for uj in u:
        s.update(np.argsort(-(w @ uj))[:per_direction].tolist())
    return s


def _hull(points: np.ndarray, options: str | None = None) -> ConvexHull | None:
    try:
        return ConvexHull(points, qhull_options=options)
    except (QhullError, ValueError):
        return None


class _GiveUp(Exception):
    """The subset method is not paying off for this set: use the full hull."""


def _q1_inside(w: np.ndarray, u: np.ndarray, upper: float, tol: float, per_direction: int) -> float | None:
    """Q1 when the origin is inside ``conv(w)`` (see module docstring); None when a verified facet
    puts the origin outside. Raises :class:`_GiveUp` when the subset grows past ``_GIVE_UP_FRACTION``
    of the points or the iterations run out. ``upper``: a known value of h (an upper bound on Q1)."""
    subset = _seed_subset(w, u, per_direction)
    grow = 4
    for it in range(_MAX_ITERS):
        if len(subset) > _GIVE_UP_FRACTION * len(w):
            raise _GiveUp
        idx = np.fromiter(sorted(subset), dtype=np.int64)
        hull = _hull(w[idx])
        if hull is None:
            raise _GiveUp
        eq = hull.equations
        d = -eq[:, -1]
        order = np.argsort(d)
        low = order[d[order] < upper + tol][:64]  # facets that could still be the minimum
        if len(low) == 0:
            low = order[:1]
        support = w @ eq[low, :6].T  # (N, len(low))
        viol = support + eq[low, -1]  # > 0: beyond the facet plane
        ok = viol.max(axis=0) <= tol
        if ok[0]:
            return float(d[low[0]]) if d[low[0]] > 0 else None
        # Every facet normal is a direction whose h bounds Q1 from above: tighten the bound.
        upper = min(upper, float(support.max(axis=0).min()))
        # The farthest violator of each of the lowest unverified facets, 4 facets for 5 rounds and
        # then twice as many each round: small steps keep the subset (and each hull) small where a
        # few points settle it (hand contacts), doubling bounds the rounds where many are needed
        # (e.g. 12 contacts spread over a sphere). Measured on refined XHand contact sets.
        added = set(np.argmax(viol[:, np.flatnonzero(~ok)[:grow]], axis=0).tolist())
        if added <= subset:
            raise _GiveUp
        subset |= added
        if it >= 4:
            grow *= 2
    raise _GiveUp


def _not_hidden(w: np.ndarray, eq: np.ndarray, rest: np.ndarray, tol: float) -> np.ndarray:
    """Mask over ``rest``: True unless the segment from the origin to the point provably enters
    the polytope ``eq`` (normal . x + offset <= 0) at a parameter t < 1."""
    g = eq[:, :6] @ w[rest].T  # (F, R): normal . w_j
    b = eq[:, -1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -b / g
    lo = np.maximum(np.where(g < -tol, t, -np.inf).max(axis=0), 0.0)
    hi = np.where(g > tol, t, np.inf).min(axis=0)
    parallel_outside = ((np.abs(g) <= tol) & (b > -tol)).any(axis=0)
    hidden = (lo <= hi - 1e-9) & (lo < 1.0 - 1e-9) & ~parallel_outside
    return ~hidden


def _q1_outside(w: np.ndarray, u: np.ndarray, tol: float, per_direction: int) -> float | None:
    """Q1 (< 0) when the origin is outside ``conv(w)``: the most violated visible facet, or None."""
    subset = np.fromiter(sorted(_seed_subset(w, u, per_direction)), dtype=np.int64)
    keep = np.arange(len(w))
    inner = _hull(w[subset])
    if inner is not None:  # drop every point the inner hull proves hidden (its own ones too)
        keep = keep[_not_hidden(w, inner.equations, keep, tol)]
    if len(keep) <= 6:
        return None
    hull = _hull(np.vstack([w[keep], np.zeros((1, 6))]), f"QG{len(keep)} Qg")
    if hull is None or not hull.good.any():
        return None
    value = float((-hull.equations[hull.good, -1]).min())
    return value if value < 0 else None


def q1_exact_value(
    w: np.ndarray, search: tuple[np.ndarray, np.ndarray] | None = None,
    inside_per_direction: int = 1, outside_per_direction: int = 12,
) -> float:
    """Q1 of a full-rank, non-flat wrench set (N, 6): the value of :func:`q1_reference_value`,
    computed on small subsets (module docstring). The caller has done the degeneracy checks.

    ``search``: this set's ``(directions, h values)`` from :func:`min_support_search_batch` when
    the caller ran it for many sets at once. ``*_per_direction``: points taken per search direction
    into the start subset (speed only: the value does not depend on them).
    """
    tol = _VERIFY_TOL * max(1.0, float(np.abs(w).max()))
    u, hu = min_support_search(w) if search is None else search
    value = None
    if hu.min() > 0:
        try:
            value = _q1_inside(w, u, float(hu.min()), tol, inside_per_direction)
        except _GiveUp:
            return q1_reference_value(w)
    if value is None:
        value = _q1_outside(w, u[np.argsort(hu)], tol, outside_per_direction)
    return q1_reference_value(w) if value is None else value
