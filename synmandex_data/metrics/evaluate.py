"""Table 10-style rows: diversity (entropy, HMC, DPP, PCD) and the human-likeness proxy of refine
result folders, with the Table 2 physical columns of the same candidates.

A *row* is one folder that ``refine`` wrote (``<out_dir>/<tag>/<object_id>.json``, each holding
the object's RefinedGrasp dicts under ``grasps``). Per object, with the object's mesh SDF:

* descriptors phi_i of every candidate (:mod:`.descriptors`);
* H_i = -(mean keypoint distance to the nearest human pre-grasp of the object's corpus records,
  same side, after the retargeting resize) (:mod:`.human_likeness`); bimanual: mean of the hands;
* w_i of Eq. 25 from Q_i = G1 (Q1) and H_i, zero for candidates that failed a gated static check;
  without corpus records for the object the H factor is left out (counted in ``objects_without_corpus``);
* HMC against the object's anchors (retargeted held-out human pre-grasps, a RobotSeed list per
  object, never outputs of the rows), DPP and PCD; entropy over the gated candidates' joints.

Row values are means over objects (objects without anchors are left out of HMC / PCD and counted);
the human-likeness proxy is the mean over all candidates (mm) and over the admitted ones.
"""
from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from synmandex_data.records import RefinedGrasp, RobotSeed

from .config import DiversityConfig
from .descriptors import DescriptorError, descriptors, hand_batch, object_radius
from .diversity import dpp_distinctness, hmc, joint_entropy, pcd, plausibility_weights
from .human_likeness import nearest_human_distance, robot_palm_scale, scaled_human_keypoints

__all__ = ["ObjectScores", "RowResult", "evaluate_object", "evaluate_row", "object_surface"]


@dataclass
class ObjectScores:
    """One object of one row: candidates, Table-2 columns, entropy, HMC (None without anchors),
    DPP, PCD (None without anchors), per-candidate human distances (m; None without corpus)."""

    object_id: str
    n: int
    fc_pct: float
    contact_pct: float
    penetration_mm: float
    g1: float
    entropy: float
    hmc: float | None
    dpp: float
    pcd: float | None
    human_m: np.ndarray | None
    admitted: np.ndarray
    mean_weight: float


@dataclass
class RowResult:
    """A row: its label, folder and per-object scores; :meth:`summary` pools them."""

    label: str
    folder: str
    objects: list[ObjectScores] = field(default_factory=list)

    def summary(self) -> dict:
        obj = self.objects
        if not obj:
            return {"row": self.label, "objects": 0}
        n = np.array([o.n for o in obj], dtype=float)

        def wmean(key: str) -> float:
            return float((np.array([getattr(o, key) for o in obj]) * n).sum() / n.sum())

        def omean(vals) -> float | None:
            vals = [v for v in vals if v is not None and np.isfinite(v)]
            return float(np.mean(vals)) if vals else None

        human = [o.human_m for o in obj if o.human_m is not None]
        human_adm = [o.human_m[o.admitted] for o in obj if o.human_m is not None]
        all_h = np.concatenate(human) if human else np.zeros(0)
        adm_h = np.concatenate(human_adm) if human_adm else np.zeros(0)
        return {"row": self.label, "folder": self.folder, "objects": len(obj), "candidates": int(n.sum()),
                "fc_pct": wmean("fc_pct"), "contact_pct": wmean("contact_pct"),
                "penetration_mm_mean": wmean("penetration_mm"), "g1_mean": wmean("g1"),
                "entropy": omean([o.entropy for o in obj]), "hmc": omean([o.hmc for o in obj]),
                "dpp": omean([o.dpp for o in obj]), "pcd": omean([o.pcd for o in obj]),
                "mean_weight": omean([o.mean_weight for o in obj]),
                "human_mm": 1e3 * float(all_h.mean()) if len(all_h) else None,
                "human_mm_admitted": 1e3 * float(adm_h.mean()) if len(adm_h) else None,
                "objects_without_anchors": sum(o.hmc is None for o in obj),
                "objects_without_corpus": sum(o.human_m is None for o in obj)}


def _hands(pose_lists: list[list]) -> list:
    """One HandBatch per side of grasps given as lists of HandPose (all with the same sides)."""
    sides = sorted(p.side for p in pose_lists[0])
    if any(sorted(p.side for p in poses) != sides for poses in pose_lists):
        raise DescriptorError("grasps of one row and object must all hold the same hands")
    return [hand_batch([next(p for p in poses if p.side == s) for poses in pose_lists]) for s in sides]


def _human_distance(hands: list, corpus: list, anchor: str) -> np.ndarray | None:
    """(B,) mean over hands of the nearest-human keypoint distance (m); None when a side has no record."""
    per_hand = []
    for b in hands:
        kp = [r.keypoints for r in corpus if r.side == b.side]
        if not kp:
            return None
        human = scaled_human_keypoints(np.stack(kp), robot_palm_scale(b.hand), anchor)
        per_hand.append(nearest_human_distance(b.keypoints, human))
    return np.mean(per_hand, axis=0)


def evaluate_object(record: dict, distance, radius: float, anchors: list[RobotSeed], corpus: list,
                    cfg: DiversityConfig) -> ObjectScores:
    """Scores of one object's candidates (``record``: a refine ``<object_id>.json``).

    ``distance``: (N, 3) -> (N,) signed distance to the object surface (m); ``radius``: object
    radius (m); ``anchors``: its anchor seeds; ``corpus``: its HumanPreGrasp records."""
    grasps = [RefinedGrasp.from_dict(g) for g in record["grasps"]]
    hands = _hands([g.poses for g in grasps])
    phi = descriptors(hands, distance, radius, cfg.descriptor)
    m = [g.metrics for g in grasps]
    q1 = np.array([x.q1 for x in m])
    gated = set(cfg.weights.gate_failures)
    gate = np.array([g.failure is None or g.failure.value not in gated for g in grasps])
    human = _human_distance(hands, corpus, cfg.human_scale_anchor)
    wc = cfg.weights
    h_term = -human if human is not None else np.full(len(grasps), np.inf)  # no corpus: H factor 1
    w = plausibility_weights(q1, h_term, wc.tau_q, wc.temperature_q, wc.tau_h, wc.temperature_h, gate)
    pick = gate if cfg.entropy_candidates == "admitted" else np.ones(len(grasps), bool)
    joints = np.concatenate([b.joints for b in hands], axis=1)
    lower = np.concatenate([b.lower for b in hands])
    upper = np.concatenate([b.upper for b in hands])
    entropy = joint_entropy(joints[pick], lower, upper, cfg.entropy_bins)
    dpp = dpp_distinctness(phi, w, cfg.sigma, cfg.normalize_dpp)
    cover = None
    if anchors:
        r = descriptors(_hands([s.poses for s in anchors]), distance, radius, cfg.descriptor)
        if r.shape[1] != phi.shape[1]:
            raise DescriptorError(f"{record['object_id']}: anchors describe other hands than the grasps")
        cover = hmc(phi, w, r, cfg.sigma_r)
    return ObjectScores(
        object_id=record["object_id"], n=len(grasps),
        fc_pct=100.0 * float(np.mean([x.force_closure for x in m])),
        contact_pct=100.0 * float(np.mean([x.contact_success for x in m])),
        penetration_mm=float(np.mean([x.max_penetration_mm for x in m])),
        g1=float(np.mean(np.maximum(q1, 0.0))), entropy=entropy, hmc=cover, dpp=dpp,
        pcd=None if cover is None else pcd(cover, dpp), human_m=human,
        admitted=np.array([g.admitted for g in grasps]), mean_weight=float(w.mean()))


def object_surface(object_id: str, sdf_kwargs: dict, device: str = "cpu"):
    """(signed-distance callable on (N, 3) numpy points, object radius m) of a library object."""
    from synmandex_data.grasp.sdf import ObjectSDF, SDFError
    from synmandex_envs.objects import get_object

    mesh = get_object(object_id).mesh
    try:
        sdf = ObjectSDF.from_mesh(mesh, device=device, **sdf_kwargs)
    except SDFError:  # as refine does for meshes trimesh calls open after merging
        sdf = ObjectSDF.from_mesh(mesh, device=device, require_watertight=False, **sdf_kwargs)

    def distance(points: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return sdf.distance(torch.as_tensor(points, dtype=torch.float32, device=device)).double().cpu().numpy()

    return distance, object_radius(mesh)


def evaluate_row(folder: str | Path, cfg: DiversityConfig,
                 anchors_for: Callable[[str, list[str]], list[RobotSeed]] | None = None,
                 humans_for: Callable[[str], Sequence] | None = None, object_ids: list[str] | None = None,
                 label: str | None = None, sdf_kwargs: dict | None = None, surfaces: dict | None = None) -> RowResult:
    """Scores of every ``<object_id>.json`` of a refine result folder (``object_ids``: only those).

    ``anchors_for(object_id, hand names)``: the object's anchor seeds (e.g.
    :meth:`.anchors.CorpusReferences.anchors`); ``humans_for(object_id)``: its human records for
    the proxy (:meth:`.anchors.CorpusReferences.records`); None: no anchors / no proxy.
    ``surfaces``: a cache object_id -> :func:`object_surface` result shared between rows."""
    folder = Path(folder)
    files = sorted(p for p in folder.glob("*.json") if not p.name.startswith(("run_", "summary")))
    if object_ids is not None:
        files = [p for p in files if p.stem in set(object_ids)]
    surfaces = {} if surfaces is None else surfaces
    row = RowResult(label or folder.name, str(folder))
    for path in files:
        record = json.loads(path.read_text())
        if not record.get("grasps"):
            continue
        oid = record["object_id"]
        if oid not in surfaces:
            surfaces[oid] = object_surface(oid, dict(sdf_kwargs or {}))
        distance, radius = surfaces[oid]
        hands = sorted({p["hand"] for p in record["grasps"][0]["poses"]})
        anchors = anchors_for(oid, hands) if anchors_for is not None else []
        humans = list(humans_for(oid)) if humans_for is not None else []
        row.objects.append(evaluate_object(record, distance, radius, anchors, humans, cfg))
    return row
