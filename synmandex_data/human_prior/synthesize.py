"""Taxonomy-driven pre-grasps of one object: place the human hand on an object from its geometry,
close the fingers to contact, and keep the frame 0.2 s before contact.

This is the training corpus of SynManDex-Human when no licensed hand-object data (GRAB, ContactPose)
is at hand (DESIGN.md, "The human prior without MANO files or licensed data"; paper Section 3.2).

Per object (:func:`synthesize_object`):

1. **Geometry** (:class:`~synmandex_data.human_prior.surface_geometry.SurfaceGeometry`): surface
   samples, principal axes, rest pose, approximate signed distance, local chords.
2. **Candidates** per taxonomy grasp (:mod:`.taxonomy`) that suits the object's size
   (:mod:`.grasp_sites`): grasp centre, approach direction ``d`` and object grip axis ``u``; seeded
   draws of the site, roll, synergy amplitude, hand scale and side give diversity.
3. **Approach, closing, pre-contact frame** (:mod:`.hand_placement`, batched over candidates): the
   open hand slides along ``d`` to contact, the fingers close to contact, and the record is the
   frame ``pre_contact_time`` (0.2 s) earlier (backed off along ``-d``, fingers re-opened).
4. **Rejection**: hand points inside the object or below the table plane (z < 0 in the rest pose)
   in the contact or the pre-contact frame, hands of a bimanual pair that overlap, and (final,
   exact point-triangle distance) any keypoint inside the mesh.

Records are :class:`~synmandex_data.human_prior.records.HumanPreGrasp` (object frame; ``wrist_pos`` is
the wrist keypoint, ``wrist_rot`` hand -> object). ``meta`` holds the contact frame
(``contact_wrist_pos``, ``contact_theta``; same ``wrist_rot``), the digits in contact, the back-off
distance and, for bimanual records, the role name (``bimanual``); :func:`contact_keypoints` rebuilds
the contact-frame keypoints. Bimanual pairs share ``pair_id`` (>= 0, unique per object), one left
and one right hand; the left hand takes the site with the larger world y (the left arm stands at
+y, see :mod:`synmandex_envs.robots.bimanual`). The corpus command over many objects is
:mod:`.corpus`.
"""
from __future__ import annotations

from collections import Counter
from typing import Any, Sequence

import numpy as np
import torch

from synmandex_data.human_prior.corpus_config import CorpusConfig, CorpusError
from synmandex_data.human_prior.grasp_sites import SiteSampler, pair_sites
from synmandex_data.human_prior.hand_model import HandModel
from synmandex_data.human_prior.hand_placement import CandidateBatch, PlacementEngine, new_batch
from synmandex_data.human_prior.records import HumanPreGrasp
from synmandex_data.human_prior.surface_geometry import SurfaceGeometry
from synmandex_data.human_prior.taxonomy import BIMANUAL_ROLES, GRASPS, suitable_grasps, suitable_roles

__all__ = ["synthesize_object", "synthesize_object_with_stats", "contact_keypoints"]


def _record(geom: SurfaceGeometry, b: CandidateBatch, c: int, res: dict, side: str, pair_id: int = -1,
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
    geom = SurfaceGeometry.from_asset(asset, cfg.n_surface_samples, seed=int(rng.integers(2**31)))
    engine = PlacementEngine(geom, cfg, model)
    sampler = SiteSampler(geom, cfg, rng)
    types = suitable_grasps(geom.extents, geom.class_name)
    roles = suitable_roles(geom.extents, geom.class_name)
    stats: dict[str, Any] = {"object_id": geom.object_id, "class_name": geom.class_name,
                             "extents": [round(float(e), 4) for e in geom.extents],
                             "grasp_types": types, "roles": roles, "candidates": {}, "accepted": {}, "rejected": {}}
    records: list[HumanPreGrasp] = []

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
            b = new_batch(gr, "single", sites, left, cfg, rng)
            for c, res in enumerate(engine.run(b)):
                if res is None:
                    reject(name, b.reason[c])
                elif n_ok < cfg.singles_per_type:
                    records.append(_record(geom, b, c, res, "left" if b.left[c] else "right"))
                    n_ok += 1
        stats["accepted"][name] = n_ok

    # ---- bimanual pairs
    pair_id = 0
    for name in roles:
        role = BIMANUAL_ROLES[name]
        sites_a, sites_b = [], []
        for _ in range(cfg.candidates_per_role):
            pair = pair_sites(sampler, role, rng)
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
            ba = new_batch(GRASPS[role.grasps[0]], role.roles[0], sites_a, list(a_left), cfg, rng, amp,
                           role.min_contacts, ())
            bb = new_batch(GRASPS[role.grasps[1]], role.roles[1], sites_b, list(~a_left), cfg, rng,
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


def _hand_gap(pa: np.ndarray, pb: np.ndarray, radii: np.ndarray, sa: float, sb: float) -> float:
    """Smallest skin-to-skin distance (m) between two hands' points."""
    d = np.linalg.norm(pa[:, None] - pb[None], axis=-1) - radii[:, None] * sa - radii[None] * sb
    return float(d.min())


def _exact_filter(geom: SurfaceGeometry, records: list[HumanPreGrasp], stats: dict, model: HandModel) -> list[HumanPreGrasp]:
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
