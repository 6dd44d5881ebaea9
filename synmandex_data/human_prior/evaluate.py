"""Held-out evaluation of SynManDex-Human against a nearest-neighbour-from-corpus baseline.

For each held-out object, the reference is that object's own synthesized corpus (the taxonomy
synthesizer run on it; never seen in training). A method proposes ``n`` pre-grasps for the object:

* ``prior``: DDIM / DDPM samples of the trained model conditioned on the object's BPS code;
* ``nn``: the corpus records of the training object whose BPS code is nearest (L2), used unchanged in
  the held-out object's frame (the classic retrieval baseline).

Measures (per object, then averaged over objects):

* ``wrist_w1_mm``: 1-D Wasserstein distance between the wrist-to-surface signed distances of the
  proposals and of the reference (do the hands sit at the right distance from *this* object?);
* ``approach_chamfer_deg``: symmetric mean angular distance from each proposal's approach direction
  to the nearest reference one and back (coverage and precision of approach directions);
* ``penetration_rate``: fraction of proposals with a keypoint more than 5 mm inside the object;
* ``diversity_mm``: mean pairwise wrist distance of the proposals (a collapse to one mode gives ~0),
  reported next to the reference's own value.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch

from .diffusion import PreGraspDiffusion, labels_for, vectors_to_records
from .records import HumanPreGrasp

__all__ = ["ObjectScores", "SurfaceDistance", "score_proposals", "evaluate_heldout"]


class SurfaceDistance:
    """Untruncated approximate signed distance (m, negative inside) to a mesh from dense surface samples:
    distance to the nearest sample, inside when behind each of the four nearest samples' outward normals."""

    def __init__(self, mesh, n_surface: int = 8000, seed: int = 0) -> None:
        import trimesh
        from scipy.spatial import cKDTree

        pts, face = trimesh.sample.sample_surface(mesh, n_surface, seed=seed)
        self.points = np.asarray(pts)
        self.normals = np.asarray(mesh.face_normals)[face]
        self.tree = cKDTree(self.points)

    def signed_distance(self, p: np.ndarray) -> np.ndarray:
        flat = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        d, i = self.tree.query(flat, k=4)
        dots = np.einsum("ikj,ikj->ik", flat[:, None] - self.points[i], self.normals[i])
        return (d[:, 0] * np.where(dots.max(1) >= 0, 1.0, -1.0)).reshape(np.shape(p)[:-1])


@dataclass
class ObjectScores:
    wrist_w1_mm: float
    approach_chamfer_deg: float
    penetration_rate: float
    diversity_mm: float


def _w1(a: np.ndarray, b: np.ndarray) -> float:
    """1-D Wasserstein-1 distance between two empirical distributions (quantile matching)."""
    q = np.linspace(0.0, 1.0, 101)
    return float(np.abs(np.quantile(a, q) - np.quantile(b, q)).mean())


def _chamfer_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = np.clip(a @ b.T, -1.0, 1.0)
    ang = np.degrees(np.arccos(cos))
    return float(0.5 * (ang.min(1).mean() + ang.min(0).mean()))


def _diversity(w: np.ndarray) -> float:
    if len(w) < 2:
        return 0.0
    d = np.linalg.norm(w[:, None] - w[None], axis=-1)
    return float(d[np.triu_indices(len(w), 1)].mean() * 1000.0)


def score_proposals(props: Sequence[HumanPreGrasp], ref: Sequence[HumanPreGrasp], geo: SurfaceDistance) -> ObjectScores:
    """Scores of proposals against the reference records of the same object (object frame)."""
    pw = np.stack([p.wrist_pos for p in props])
    rw = np.stack([r.wrist_pos for r in ref])
    kp = np.stack([p.keypoints for p in props])
    return ObjectScores(
        wrist_w1_mm=_w1(geo.signed_distance(pw), geo.signed_distance(rw)) * 1000.0,
        approach_chamfer_deg=_chamfer_deg(np.stack([p.approach_dir for p in props]), np.stack([r.approach_dir for r in ref])),
        penetration_rate=float((geo.signed_distance(kp).min(1) < -0.005).mean()),
        diversity_mm=_diversity(pw),
    )


def evaluate_heldout(
    model: PreGraspDiffusion,
    meshes: dict[str, object],
    reference: Sequence[HumanPreGrasp],
    train_records: Sequence[HumanPreGrasp],
    bps_codes: dict[str, np.ndarray],
    n: int = 32,
    ddim_steps: int | None = 20,
    seed: int = 0,
    prior_frames: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
) -> dict[str, dict[str, float]]:
    """Mean scores over held-out objects for "prior", "nn" and (for scale) "reference" (its own diversity).

    ``bps_codes``: object-frame codes (the nn retrieval, and the prior's condition by default).
    ``prior_frames``: per held-out object (code, T) for a prior trained in another frame (table):
    it is conditioned on ``code`` and its samples are carried back to the object frame by T^-1
    (T: 4x4 object frame -> that frame)."""
    from .frames import inverse, transform_vectors

    train_ids = sorted({r.object_id for r in train_records})
    train_codes = np.stack([bps_codes[i] for i in train_ids])
    gen = torch.Generator(device=model.device).manual_seed(seed)
    rng = np.random.default_rng(seed)
    per: dict[str, list[ObjectScores]] = {"prior": [], "nn": [], "reference": []}
    for oid, mesh in meshes.items():
        ref = [r for r in reference if r.object_id == oid]
        if not ref:
            continue
        geo = SurfaceDistance(mesh, seed=seed)
        code, T = (prior_frames or {}).get(oid, (bps_codes[oid], np.eye(4)))
        code = torch.as_tensor(code, dtype=torch.float32)
        # Labels drawn from the reference's mix, so both methods answer the same request distribution.
        pick = rng.integers(0, len(ref), n)
        lab = torch.tensor(np.stack([labels_for(ref[i].side, ref[i].grasp_type, ref[i].hand_role) for i in pick]))
        if ddim_steps:
            h = model.sample_ddim(code, lab, n, steps=ddim_steps, generator=gen)
        else:
            h = model.sample(code, lab, n, generator=gen)
        props = vectors_to_records(transform_vectors(h.cpu().numpy(), inverse(T)), lab.numpy(), object_id=oid)
        per["prior"].append(score_proposals(props, ref, geo))
        nn_id = train_ids[int(np.argmin(np.linalg.norm(train_codes - bps_codes[oid], axis=1)))]
        nn_recs = [r for r in train_records if r.object_id == nn_id]
        nn_recs = [nn_recs[i] for i in rng.integers(0, len(nn_recs), n)]
        per["nn"].append(score_proposals(nn_recs, ref, geo))
        per["reference"].append(score_proposals(ref, ref, geo))
    return {
        k: {f: float(np.mean([getattr(s, f) for s in v])) for f in ObjectScores.__dataclass_fields__}
        for k, v in per.items()
        if v
    } | {"n_objects": {"value": float(len(per["prior"]))}}
