"""The synthesizer's batched placement engine: hand points with skin radii, and the approach /
closing / back-off of a batch of candidate hands on one object (:class:`PlacementEngine`).

Approach: the open hand (synergy pre-shape) moves along the approach direction ``d`` and stops at
first contact (palm placements) or when the point between the opposing fingertips reaches the grasp
centre (tip placements). Closing (batched over candidates and closure levels): every moving finger
follows its synergy ``open + t (close - open)`` and stops at the first level where one of its points
touches the surface (signed distance <= its radius + ``contact_tol``) or reaches the table top,
refined by bisection. Pre-contact frame: ``pre_contact_time`` earlier, the hand was
``approach_speed * pre_contact_time`` back along ``-d`` and each finger a fraction
``pre_contact_time / closing_time`` back toward the open pre-shape. Candidates that penetrate, miss
the grasp's required contacts or touch the table (in either frame) are rejected with a reason.
Object frame, metres; the candidates come from :mod:`.grasp_sites`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from synmandex_data.human_prior.corpus_config import CorpusConfig
from synmandex_data.human_prior.hand_model import FINGER_NAMES, HandModel
from synmandex_data.human_prior.surface_geometry import SurfaceGeometry, unit
from synmandex_data.human_prior.taxonomy import GraspType

__all__ = ["hand_point_table", "hand_points", "CandidateBatch", "new_batch", "PlacementEngine"]


def hand_point_table(finger_radius: float, palm_radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    m, owner, radii = hand_point_table(finger_radius, palm_radius)
    pts = np.einsum("pk,...kc->...pc", m, keypoints)
    s = np.asarray(scale, dtype=np.float64)
    return pts, owner, radii * s[..., None] if s.ndim else radii * float(s)


@dataclass
class CandidateBatch:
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


def new_batch(grasp: GraspType, role: str, sites: list, left: list[bool], cfg: CorpusConfig,
              rng: np.random.Generator, amp_range: tuple[float, float] | None = None,
              min_contacts: int | None = None, required: tuple[str, ...] | None = None) -> CandidateBatch:
    """A batch of the ``sites`` ((g, d, u) or (g, d, u, chord width) of :mod:`.grasp_sites`, object
    frame, m) with their hands' sides and seeded draws of hand scale, synergy amplitude
    (``amp_range``, default ``cfg.amplitude_range``) and approach blend."""
    C = len(sites)
    amp_range = amp_range or cfg.amplitude_range
    g = np.array([s[0] for s in sites]).reshape(C, 3)
    d = np.array([s[1] for s in sites]).reshape(C, 3)
    u = np.array([s[2] for s in sites]).reshape(C, 3)
    width = np.array([s[3] if len(s) > 3 else 0.0 for s in sites], dtype=np.float64).reshape(C)
    return CandidateBatch(grasp=grasp, role=role, g=g, d=d, u=u, width=width,
                          left=np.asarray(left, dtype=bool).reshape(C),
                          scale=rng.uniform(*cfg.scale_range, size=C), amp=rng.uniform(*amp_range, size=C),
                          blend=rng.uniform(*grasp.approach_blend, size=C), min_contacts=min_contacts,
                          required=required)


class PlacementEngine:
    """Batched forward kinematics + approximate signed distance for one object."""

    def __init__(self, geom: SurfaceGeometry, cfg: CorpusConfig, model: HandModel):
        self.geom, self.cfg, self.model = geom, cfg, model
        self.M, self.owner, self.radii0 = hand_point_table(cfg.finger_radius, cfg.palm_radius)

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
    def orient(self, b: CandidateBatch) -> tuple[np.ndarray, np.ndarray]:
        """Wrist rotations (C,3,3) (hand -> object) and hand-frame reference points (C,3)."""
        gr = b.grasp
        meet = np.asarray(gr.synergy(1.0 / 1.15 if gr.placement == "palm" else 1.0 / 1.3, 1.0))
        open_ = np.asarray(gr.open)
        C = len(b.g)
        kp_meet = self.local(np.broadcast_to(meet, (C, 20)).copy(), b.left, b.scale)
        kp_open = self.local(np.broadcast_to(open_, (C, 20)).copy(), b.left, b.scale)
        ref = kp_meet[:, list(gr.ref_keypoints)].mean(1)
        x = np.array([1.0, 0.0, 0.0])
        a_h = unit((1 - b.blend)[:, None] * x + b.blend[:, None] * unit(ref))
        if gr.grip_axis is not None:
            g_h = np.broadcast_to(np.asarray(gr.grip_axis, dtype=np.float64), (C, 3)).copy()
            g_h[:, 1] *= np.where(b.left, -1.0, 1.0)  # mirrored hand: the radial axis flips
        else:
            opp = list(gr.opposition)
            g_h = kp_open[:, opp[1:]].mean(1) - kp_open[:, opp[0]]
        g_h = unit(g_h - (g_h * a_h).sum(-1, keepdims=True) * a_h)
        if gr.ref_toward is not None:
            # Beside the (nearly still) digit, across the grip: skin radius + half the part + 2 mm.
            toward = np.sign(((kp_open[:, gr.ref_toward] - ref) * g_h).sum(-1, keepdims=True)) * g_h
            ref = ref + toward * (self.cfg.finger_radius * b.scale + 0.5 * b.width + 0.002)[:, None]
        H = np.stack([a_h, g_h, np.cross(a_h, g_h)], axis=-1)
        u = unit(b.u - (b.u * b.d).sum(-1, keepdims=True) * b.d)
        O = np.stack([b.d, u, np.cross(b.d, u)], axis=-1)
        R = O @ np.swapaxes(H, -1, -2)
        if b.fingers_up:
            # Symmetric roles (cage): turn the hand half a turn about d when its fingers point down.
            flip = (R[:, :, 2] @ self.geom.up) < 0
            Rd = 2.0 * b.d[:, :, None] * b.d[:, None, :] - np.eye(3)  # rotation by pi about d
            R = np.where(flip[:, None, None], Rd @ R, R)
        return R, ref

    # ------------------------------------------------------------------ run
    def run(self, b: CandidateBatch) -> list[dict | None]:
        """Place, close and back off every candidate; returns per candidate a result dict or None
        (``b.reason`` says why)."""
        cfg, geom, gr = self.cfg, self.geom, b.grasp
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
