"""Candidate grasp sites of the taxonomy synthesizer: per grasp type (:mod:`.taxonomy`) a grasp
centre ``g``, an approach direction ``d`` (never from under the table) and an object grip axis ``u``.

The principal axis for wraps and bar hooks (the palm's radial axis along it), a detected handle bar
for mugs/pitchers, the narrowest local chord across ``d`` for precision grasps; :func:`pair_sites`
places the two hands of a bimanual role. Seeded random draws (position along the axis, approach
azimuth/tilt, roll) give diversity. A draw that finds no site returns its reason (a string).
Object frame, metres.
"""
from __future__ import annotations

import numpy as np

from synmandex_data.human_prior.corpus_config import CorpusConfig
from synmandex_data.human_prior.surface_geometry import SurfaceGeometry, perp_basis, unit
from synmandex_data.human_prior.taxonomy import GRASPS, HANDLE_CLASSES, BimanualRole, GraspType

__all__ = ["SiteSampler", "pair_sites"]


def _tilt(d: np.ndarray, max_deg: float, rng: np.random.Generator) -> np.ndarray:
    """``d`` (3,) tilted by a random angle up to ``max_deg`` in a random direction."""
    e1, e2 = perp_basis(d)
    a = np.deg2rad(max_deg) * np.sqrt(rng.uniform())
    phi = rng.uniform(0, 2 * np.pi)
    return unit(np.cos(a) * d + np.sin(a) * (np.cos(phi) * e1 + np.sin(phi) * e2))


def _roll(u: np.ndarray, d: np.ndarray, max_deg: float, rng: np.random.Generator) -> np.ndarray:
    """Grip axis ``u`` turned about ``d`` by a random angle up to +-max_deg."""
    a = np.deg2rad(rng.uniform(-max_deg, max_deg))
    u = unit(u - (u @ d) * d)
    return unit(np.cos(a) * u + np.sin(a) * np.cross(d, u))


def _approach_perp(axis: np.ndarray, up: np.ndarray, cfg: CorpusConfig, rng: np.random.Generator,
                   around: np.ndarray | None = None, spread_deg: float = 180.0) -> np.ndarray | None:
    """Random approach direction perpendicular to ``axis`` that does not come from under the table
    (d . up <= max_approach_up); ``around``: stay within ``spread_deg`` of it."""
    e1, e2 = perp_basis(axis)
    for _ in range(20):
        if around is None:
            phi = rng.uniform(0, 2 * np.pi)
        else:
            a = unit(around - (around @ axis) * axis)
            phi = np.arctan2(a @ e2, a @ e1) + np.deg2rad(rng.uniform(-spread_deg, spread_deg))
        d = np.cos(phi) * e1 + np.sin(phi) * e2
        if d @ up <= cfg.max_approach_up:
            return d
    return None


class SiteSampler:
    """Draws candidate (grasp centre, approach, grip axis) triples for one object."""

    def __init__(self, geom: SurfaceGeometry, cfg: CorpusConfig, rng: np.random.Generator):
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
            w = max(geom.full_chord(g, d), geom.full_chord(g, unit(np.cross(a, d))))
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
        e1, e2 = perp_basis(d)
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


def pair_sites(sampler: SiteSampler, role: BimanualRole, rng: np.random.Generator):
    """The two hands' sites of a bimanual ``role`` (by its layout: both ends, an end and a pinch, or
    opposite sides), or the reason none was found."""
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
    e1, e2 = perp_basis(geom.up)
    phi = rng.uniform(0, 2 * np.pi)
    h = np.cos(phi) * e1 + np.sin(phi) * e2
    # Upper half, hands coming slightly from above: a hand flat on the side of a low object would
    # put its little finger (or a wrist below the palm) under the table.
    height = float(np.ptp(geom.samples @ geom.up))
    g = geom.centre + geom.up * rng.uniform(0.0, 0.25) * height
    out = []
    for dsign in (1.0, -1.0):
        d = unit(dsign * h - geom.up * np.tan(np.deg2rad(rng.uniform(0.0, 30.0))))
        u = geom.up if rng.uniform() < cfg.thumb_up_fraction else unit(np.cross(d, geom.up))
        out.append((g, d, _roll(u, d, 30.0, rng)))
    return tuple(out)
