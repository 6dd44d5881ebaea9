"""Diversity metrics of paper App. H.2: joint-angle entropy, plausibility weights (Eq. 25),
human-manifold coverage HMC (Eq. 26), weighted DPP distinctness (Eq. 27) and PCD = HMC * DPP (Eq. 28).

All functions take plain numpy arrays: descriptors phi (N, D) of the evaluated grasps, anchors
r (M, D) (held-out human pre-grasps retargeted to the robot, never outputs of the evaluated
methods), weights w (N,) in [0, 1]. Hyper-parameters come from
:class:`~synmandex_data.metrics.config.DiversityConfig`.
"""
from __future__ import annotations

import numpy as np

__all__ = ["DiversityError", "dpp_distinctness", "hmc", "joint_entropy", "pcd", "plausibility_weights"]


class DiversityError(ValueError):
    """Inputs of mismatched shapes or out-of-range values."""


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))  # overflow-free logistic


def joint_entropy(joints: np.ndarray, lower: np.ndarray, upper: np.ndarray, bins: int = 100) -> float:
    """DexGraspNet's diversity: the mean over joints of the entropy (nats) of the joint's angle
    histogram, ``bins`` equal bins spanning its limits [lower, upper] (angles outside are put in the
    end bins). ``joints`` (N, n) rad; NaN for N = 0."""
    q = np.asarray(joints, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(lower) or len(lower) != len(upper):
        raise DiversityError(f"joints must be (N, {len(lower)}), got {q.shape}")
    if len(q) == 0:
        return float("nan")
    span = np.where(upper > lower, upper - lower, 1.0)
    idx = np.clip(((q - lower) / span * bins).astype(np.int64), 0, bins - 1)
    ent = []
    for j in range(q.shape[1]):
        p = np.bincount(idx[:, j], minlength=bins) / len(q)
        p = p[p > 0]
        ent.append(float(-(p * np.log(p)).sum()))
    return float(np.mean(ent))


def plausibility_weights(q: np.ndarray, h: np.ndarray, tau_q: float, temperature_q: float, tau_h: float,
                         temperature_h: float, gate: np.ndarray | None = None) -> np.ndarray:
    """Eq. 25, ``w_i = sigma((Q_i - tau_Q) / T_Q) sigma((H_i - tau_H) / T_H)``, times ``gate`` (N,)
    bool (False: the grasp failed a static physical check, w = 0)."""
    q, h = np.asarray(q, dtype=np.float64), np.asarray(h, dtype=np.float64)
    if q.shape != h.shape or q.ndim != 1:
        raise DiversityError(f"Q and H must be (N,) alike, got {q.shape} and {h.shape}")
    w = _sigmoid((q - tau_q) / temperature_q) * _sigmoid((h - tau_h) / temperature_h)
    if gate is not None:
        w = w * np.asarray(gate, dtype=bool)
    return w


def _sq_dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d2 = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    return np.maximum(d2, 0.0)


def _check(phi: np.ndarray, w: np.ndarray, anchors: np.ndarray | None = None) -> None:
    if phi.ndim != 2 or w.shape != (len(phi),):
        raise DiversityError(f"phi must be (N, D) and w (N,), got {phi.shape} and {w.shape}")
    if len(w) and (w.min() < 0 or w.max() > 1):
        raise DiversityError("weights must lie in [0, 1]")
    if anchors is not None and (anchors.ndim != 2 or anchors.shape[1] != phi.shape[1]):
        raise DiversityError(f"anchors must be (M, {phi.shape[1]}), got {anchors.shape}")


def hmc(phi: np.ndarray, w: np.ndarray, anchors: np.ndarray, sigma_r: float) -> float:
    """Eq. 26: mean over anchors of ``1 - prod_i (1 - w_i exp(-|phi_i - r_m|^2 / (2 sigma_R^2)))``,
    the probability that some plausible grasp lies near each human anchor; in [0, 1]."""
    phi, w, anchors = (np.asarray(x, dtype=np.float64) for x in (phi, w, anchors))
    _check(phi, w, anchors)
    if len(anchors) == 0:
        raise DiversityError("HMC needs at least one anchor")
    if len(phi) == 0:
        return 0.0
    k = np.exp(-_sq_dist(anchors, phi) / (2.0 * sigma_r**2))  # (M, N)
    # prod_i (1 - w_i k_mi) in log space: many factors near 1 underflow nothing this way.
    log_miss = np.log1p(-np.minimum(w[None, :] * k, 1.0 - 1e-15)).sum(axis=1)
    return float(np.mean(1.0 - np.exp(log_miss)))


def dpp_distinctness(phi: np.ndarray, w: np.ndarray, sigma: float, normalize: bool = True) -> float:
    """Eq. 27: ``(1/N) log det(I + W^1/2 K W^1/2)`` with the Gaussian kernel K of bandwidth
    ``sigma``. ``normalize`` divides by log 2, its value for N distinct grasps of weight 1, so the
    result lies in [0, 1]. 0 for N = 0."""
    phi, w = np.asarray(phi, dtype=np.float64), np.asarray(w, dtype=np.float64)
    _check(phi, w)
    if len(phi) == 0:
        return 0.0
    k = np.exp(-_sq_dist(phi, phi) / (2.0 * sigma**2))
    s = np.sqrt(w)
    m = np.eye(len(w)) + s[:, None] * k * s[None, :]
    sign, logdet = np.linalg.slogdet(m)
    if sign <= 0:  # I + PSD is positive definite; a failure here is numerical
        raise DiversityError("I + W^1/2 K W^1/2 is not positive definite (numerical trouble)")
    value = logdet / len(w)
    return float(value / np.log(2.0) if normalize else value)


def pcd(hmc_value: float, dpp_value: float) -> float:
    """Eq. 28: plausibility-constrained diversity ``PCD = HMC * DPP``."""
    return float(hmc_value * dpp_value)
