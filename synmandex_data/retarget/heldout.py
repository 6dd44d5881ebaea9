"""Retargeting scored as a new user would: wrist-fixed fingertip metric on frames g_psi never saw.

:func:`heldout_rows` retargets the held-out frames of a real human motion (:func:`.tipmetric.heldout_split`;
g_psi trains on the other frames only, or on none of them) with each method and scores every row
with both metrics:

- the fingertip metric of :mod:`.tipmetric` (dex-retargeting's convention: MCP wrist frame, fixed
  rotation and scale, wrist fixed; residual mean / max over fingertips and frames, frames whose
  worst tip exceeds ``limit_mm``, self-colliding frames, batched frames/s);
- the project's 21-keypoint residual after the best per-frame similarity (:func:`.frames.similarity_residual`).

Methods: g_psi alone, g_psi + wrist-fixed Eq. 3 (:mod:`.tiprefine`), the project's per-frame
position baseline (:mod:`.position_retarget`, sequential), and the best achievable per frame
(the same solver from many starts, keeping each finger's best: a floor, not a method).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from .frames import FINGERTIPS, similarity_residual
from .geort import GeoRTRetargeter
from .selfcollision import SelfCollisionModel
from .tipmetric import TipScore, tip_residuals
from .tiprefine import TipRefineConfig, TipRefiner, retarget_wrist_fixed


@dataclass
class HeldoutRow:
    """One method on the scored frames: the fingertip :class:`TipScore`, the 21-keypoint
    similarity residual ``resid21_mm`` (mean, mm) and each frame's worst fingertip ``worst_mm`` (T,)."""

    tip: TipScore
    resid21_mm: float
    worst_mm: np.ndarray


def _timed(fn, min_seconds: float = 0.3) -> tuple[object, float]:
    """``fn()``'s result and its wall time per call (repeated until ``min_seconds`` have passed)."""
    out, n, t0 = fn(), 1, time.perf_counter()
    while time.perf_counter() - t0 < min_seconds:
        fn()
        n += 1
    return out, (time.perf_counter() - t0) / max(n - 1, 1)


def score_rows(method: str, human_kp: torch.Tensor, q: torch.Tensor, g: GeoRTRetargeter, selfcol: SelfCollisionModel,
               seconds: float, limit_mm: float, collision_tol: float) -> HeldoutRow:
    """Both metrics of joints ``q`` (T, n) retargeted from ``human_kp`` (T, 21, 3) m."""
    kin = g.kin
    q = torch.as_tensor(q, dtype=kin.dtype, device=kin.device)
    d = 1000.0 * tip_residuals(kin, q, g.tipmap.targets(human_kp))
    with torch.no_grad():
        r21 = similarity_residual(kin.keypoints(q).double(), human_kp.double()).mean()
        coll = int((selfcol.max_depth(q) > collision_tol).sum())
    tip = TipScore(method, len(q), float(d.mean()), float(d.max()), int((d.max(1).values > limit_mm).sum()),
                   limit_mm, coll, len(q) / max(seconds, 1e-12))
    return HeldoutRow(tip, 1000.0 * float(r21), d.max(1).values.cpu().numpy())


def best_per_frame(refiner: TipRefiner, targets: torch.Tensor, starts: int = 12, seed: int = 0) -> torch.Tensor:
    """Joints (T, n) closest to the fingertip targets (T, F, 3) over ``starts`` LM runs from random
    joints (no pull toward any guess), each finger taken from its best start: the floor of the
    fingertip metric for this hand (self-collision ignored)."""
    kin = refiner.kin
    free = TipRefiner(kin, TipRefineConfig(iters=40, lambda_psi=0.0, repair_iters=0), refiner.selfcol,
                      lower=refiner.lower, upper=refiner.upper)
    gen = torch.Generator().manual_seed(seed)
    lo, hi = refiner.lower, refiner.upper
    best_q, best_d = None, None
    for k in range(starts):
        u = torch.full((len(targets), kin.num_dofs), 0.2) if k == 0 else torch.rand(len(targets), kin.num_dofs,
                                                                                     generator=gen)
        q = free.refine(targets, lo + (hi - lo) * u.to(lo))
        d = (free.tips_and_jacobian(q)[0] - targets).norm(dim=-1)  # (T, F)
        if best_q is None:
            best_q, best_d = q, d
            continue
        better = d < best_d
        per_joint = (better.to(q.dtype) @ free._mask) > 0  # the joints of the improved fingers
        best_q = torch.where(per_joint, q, best_q)
        best_d = torch.minimum(d, best_d)
    return best_q


def heldout_rows(human_kp: np.ndarray | torch.Tensor, g: GeoRTRetargeter, refine_cfg: TipRefineConfig | None = None,
                 limit_mm: float = 70.0, collision_tol: float = 0.005, include_position: bool = True,
                 include_best: bool = True, throughput_batch: int = 1024) -> list[HeldoutRow]:
    """Score g_psi, g_psi + wrist-fixed Eq. 3, the position baseline and the per-frame floor on the
    (T, 21, 3) human frames ``human_kp`` (m, the spec's side; frames g_psi has not trained on).

    The batched methods' frames/s are timed on one batch of at least ``throughput_batch`` frames
    (the scored frames repeated), as a user retargeting a recording in one call would run them;
    the position baseline is sequential by construction and timed on the scored frames once."""
    kin = g.kin
    x = torch.as_tensor(np.asarray(human_kp), dtype=kin.dtype, device=kin.device)
    selfcol = SelfCollisionModel(kin)
    refiner = TipRefiner(kin, refine_cfg, selfcol, lower=g.palm.lower, upper=g.palm.upper)
    tips = list(FINGERTIPS)
    rows = []
    reps = max(1, -(-throughput_batch // len(x)))
    x_big = x.repeat(reps, 1, 1)
    per_frame = len(x) / len(x_big)  # seconds per batch of x_big -> seconds for len(x) frames
    q_g = g.joints(x)
    s_g = _timed(lambda: g.joints(x_big))[1] * per_frame
    rows.append(score_rows("GeoRT g_psi", x, q_g, g, selfcol, s_g, limit_mm, collision_tol))
    q_r = retarget_wrist_fixed(g, x, refiner)
    s_r = _timed(lambda: retarget_wrist_fixed(g, x_big, refiner))[1] * per_frame
    rows.append(score_rows("g_psi + Eq. 3 (wrist fixed)", x, q_r, g, selfcol, s_r, limit_mm, collision_tol))
    if include_position:
        from .position_retarget import PositionRetargeter

        pos = PositionRetargeter(g.spec)
        t0 = time.perf_counter()
        q_p = torch.as_tensor(pos.retarget(x.cpu().numpy()), dtype=kin.dtype)
        rows.append(score_rows("position baseline (per frame)", x, q_p, g, selfcol, time.perf_counter() - t0,
                               limit_mm, collision_tol))
    if include_best:
        t0 = time.perf_counter()
        q_b = best_per_frame(refiner, g.tipmap.targets(x)[:, tips])
        rows.append(score_rows("best per frame (12 starts)", x, q_b, g, selfcol, time.perf_counter() - t0,
                               limit_mm, collision_tol))
    return rows


def format_rows(rows: list[HeldoutRow], title: str = "") -> str:
    """Fixed-width table of :class:`HeldoutRow` rows."""
    head = (f"{'method':32s} {'frames':>6s} {'tip mean':>9s} {'tip max':>8s} {'>lim':>5s} {'self-coll':>9s} "
            f"{'frames/s':>10s} {'21-kp mm':>9s}")
    lines = ([title] if title else []) + [head, "-" * len(head)]
    for r in rows:
        t = r.tip
        lines.append(f"{t.method:32s} {t.frames:6d} {t.mean_mm:9.2f} {t.max_mm:8.1f} {t.frames_over:5d} "
                     f"{t.self_collision:9d} {t.frames_per_s:10.0f} {r.resid21_mm:9.2f}")
    return "\n".join(lines)
