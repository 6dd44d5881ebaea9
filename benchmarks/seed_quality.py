"""Seed quality by source and class, and the three Table-2 rows on the same objects and budget.

    python benchmarks/seed_quality.py [--n-objects 8] [--n-seeds 48] [--sources random,taxonomy,prior]
        [--checkpoint /work/runs/prior/prior.pt] [--hand xhand_right] [--out seed_quality.json]
        [--refine KEY=VALUE ...] [--retarget KEY=VALUE ...] [--taxonomy JSON] [--sample JSON]
        [--raw-samples 64]   (with --sources '': only the share of raw prior samples under the table)

Objects: the held-out split, ``--n-objects`` spread evenly over it (``ObjectSelection``, as
``refine n_objects=8``). Per object and source, ``--n-seeds`` seeds:

- ``random``: ``init=random`` of the refine command (the Optimization-only baseline; the same seeds
  and results as ``python -m synmandex_data refine n_objects=8 n_seeds=48``);
- ``taxonomy``: the taxonomy synthesizer's pre-grasps of the object (``generate source=taxonomy``),
  retargeted, at most ``--n-seeds``;
- ``prior``: ``--n-seeds`` SynManDex-Human samples (side of ``--hand``), retargeted
  (``generate source=human_prior``); the checkpoint's frame (object / table) is honoured by
  ``sample_object``, and printed.

Each seed is scored unrefined (``pipeline.score_unrefined``: the Retarget-only row for the prior)
and refined (``refine_object``: Optimization-only for random, the full pipeline for the prior),
with the refine config of ``configs/data/refine.yaml`` (+ ``--refine`` overrides). Printed:
the Table-2 rows (FC %, contact %, pen. mm, G1) and, per source and object class, the seed
geometry (what refinement starts from) and how far refinement moves it:

- ``palm`` signed distance of the palm centre to the surface (mm), ``pen`` max sphere depth of the
  unrefined seed (mm), ``pen>2`` share of seeds deeper than 2 mm, ``tbl`` share with a sphere
  below the table (all of the seed as it reaches refinement, after the robot seed filter);
- ``rep`` % of the kept seeds the robot seed filter (``retarget.seed_filter``, ``--retarget
  seed_filter.enabled=false`` turns it off) moved, ``fail`` % kept although failing it (too few
  passing among the ``oversample`` x n drawn); nan for random seeds or with the filter off;
- ``narrow`` angle (deg) between the palm normal and the object's narrow principal axis (0: the
  palm faces the thinnest side), ``miss`` distance (mm) from the palm-normal ray to the nearest
  surface sample in front of the palm (~0: the palm aims at the object; large: it aims past it);
- ``open`` mean over the five fingers of the farthest pad's distance from the palm centre (mm;
  the spec's open pose gives ``open_ref``), ``spread`` mean pairwise angle between an object's
  palm normals (deg);
- after refinement: ``dpos`` palm-centre move (mm), ``drot`` wrist rotation (deg), ``dq`` mean
  |joint change| (rad).
"""
from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

SOURCES = ("random", "taxonomy", "taxonomy+prep", "taxonomy+near", "prior", "prior+prep", "prior+near")


# ----------------------------------------------------------------------------------------- seeds
def make_seeds(source: str, asset, models, obj, rcfg, rng_seed: int, n: int, retarget_cfg, prior=None,
               taxonomy: dict | None = None, sample: dict | None = None) -> tuple[list, dict]:
    """``n`` RobotSeeds of ``source`` for one object (fewer for taxonomy when it has fewer records),
    and per kept seed the robot seed filter's figures (``retarget.seed_filter``: ``shift_mm`` applied,
    ``passed``; empty for random seeds or with the filter off). The prior draws
    ``seed_filter.oversample`` x n pre-grasps (``draw_count``), as ``generate`` does."""
    from synmandex_data.grasp.init import random_seeds

    if source == "random":
        return random_seeds(models, asset.mesh, obj, asset.object_id, n, rng_seed, rcfg.init_random), {}
    from synmandex_data.retarget.commands import filter_retargeted, retarget_models, retarget_object
    from synmandex_data.retarget.seedfilter import draw_count

    sides = sorted(models)  # side -> hand model
    if source == "taxonomy":
        from synmandex_data.human_prior.synthesize import synthesize_object

        records = synthesize_object(asset, taxonomy or None, rng=rng_seed)
    elif source == "prior":
        from synmandex_data.human_prior.commands import SampleConfig, sample_object

        m = draw_count(n, retarget_cfg.seed_filter)
        if len(sides) == 2:  # bimanual: paired one-hand samples, as generate does
            from synmandex_data.seed_choice import paired_samples

            records = paired_samples(prior, asset, {**(sample or {}), "n": m}, rng_seed)
        else:
            records = sample_object(prior, asset, SampleConfig.from_dict({**(sample or {}), "n": m, "side": sides[0]}),
                                    rng_seed)
    else:
        raise ValueError(f"source must be one of {SOURCES}, got {source!r}")
    seeds = retarget_object(records, retarget_models(retarget_cfg), retarget_cfg, rng_seed)
    if not retarget_cfg.seed_filter.enabled or not seeds:
        return seeds[:n], {}
    res = filter_retargeted(seeds, (obj, models), retarget_cfg, n)
    return res.seeds, {"filter_shift_mm": res.shift_mm[res.order], "filter_passed": res.passed[res.order],
                       "filter_depth_mm": res.depth_mm[res.order], "filter_below_mm": res.below_mm[res.order]}


# ----------------------------------------------------------------------------------------- geometry
def principal_axes(obj) -> tuple[np.ndarray, np.ndarray]:
    """(narrow, long) unit principal axes of the object's surface samples (object frame)."""
    p = obj.points.double().cpu().numpy()
    _, vec = np.linalg.eigh(np.cov((p - p.mean(0)).T))
    return vec[:, 0], vec[:, 2]


def _open_reach(model, q: torch.Tensor) -> torch.Tensor:
    """(B,) mean over the five fingers of the farthest pad's distance (m) from the palm centre, root frame."""
    eye = torch.eye(4, dtype=model.dtype, device=model.device).expand(q.shape[0], 4, 4)
    pads = model.geometry(eye, q)["pads"]
    d = (pads - model.palm_center).norm(dim=-1)
    reach = [d[:, model.pad_regions == r].max(1).values for r in range(5) if bool((model.pad_regions == r).any())]
    return torch.stack(reach, 1).mean(1)


def seed_geometry(model, obj, root: torch.Tensor, q: torch.Tensor) -> dict[str, np.ndarray]:
    """Per-seed figures (see the module docstring) of one hand's seeds (B root poses, B joints)."""
    with torch.no_grad():
        g = model.geometry(root, q)
        rot, pos = root[:, :3, :3], root[:, :3, 3]
        palm = (rot @ model.palm_center) + pos
        normal = rot @ model.palm_normal
        palm_d = obj.sdf.distance(palm)
        below = (obj.height(g["spheres"]) - model.radii).min(1).values < -1e-3 if np.isfinite(obj.table_offset) \
            else torch.zeros(len(q), dtype=torch.bool)
        rel = obj.points[None] - palm[:, None]  # (B, N, 3)
        along = (rel * normal[:, None]).sum(-1)
        off = (rel - along[..., None] * normal[:, None]).norm(dim=-1)
        miss = torch.where(along > 0, off, torch.full_like(off, 1.0)).min(1).values
        narrow, long = principal_axes(obj)
        n_np = normal.double().cpu().numpy()
        return {"palm_mm": 1e3 * palm_d.cpu().numpy(), "below_table": below.cpu().numpy(),
                "narrow_deg": np.degrees(np.arccos(np.clip(np.abs(n_np @ narrow), 0, 1))),
                "long_deg": np.degrees(np.arccos(np.clip(np.abs(n_np @ long), 0, 1))),
                "miss_mm": 1e3 * miss.cpu().numpy(), "open_mm": 1e3 * _open_reach(model, q).cpu().numpy(),
                "normal": n_np, "palm": palm.double().cpu().numpy()}


def spread_deg(normals: np.ndarray) -> float:
    """Mean pairwise angle (deg) between unit vectors (N, 3); nan for fewer than two."""
    if len(normals) < 2:
        return float("nan")
    c = np.clip(normals @ normals.T, -1, 1)
    iu = np.triu_indices(len(normals), 1)
    return float(np.degrees(np.arccos(c[iu])).mean())


def _combine(per_hand: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Per-seed figures of one or two hands: the mean over hands (``below_table``: any; vectors
    such as ``normal`` / ``palm``: the first hand's)."""
    if len(per_hand) == 1:
        return per_hand[0]
    out = {}
    for k, v in per_hand[0].items():
        if k == "below_table":
            out[k] = np.any([h[k] for h in per_hand], axis=0)
        elif v.ndim > 1:
            out[k] = v
        else:
            out[k] = np.mean([h[k] for h in per_hand], axis=0)
    return out


# ----------------------------------------------------------------------------------------- one object
PREPS = {"prep": {}, "near": {"slide": "nearest"}}  # variant suffix -> init_seeds overrides (enabled)


def evaluate_seeds(asset, source: str, seeds: list, models, rcfg, obj, rng_seed: int, prep: str,
                   raw: list | None = None, info: dict | None = None) -> list[dict]:
    """Per-seed rows (geometry of what refinement starts from, unrefined and refined metrics,
    moves) for one object; ``prep`` ("", or a key of :data:`PREPS`) enables ``rcfg.init_seeds``
    with those overrides ("": the seeds refine as given);
    random seeds are drawn again inside ``refine_object`` (the same ones), as the command does."""
    from dataclasses import replace

    from synmandex_data.grasp.init import prepare_seeds, seed_moves, seeds_to_tensors
    from synmandex_data.grasp.refine import refine_object
    from synmandex_data.pipeline import score_unrefined
    from synmandex_data.records import RobotSeed

    cfg = replace(rcfg, init_seeds=replace(rcfg.init_seeds, enabled=bool(prep), **PREPS.get(prep, {})))
    init = prepare_seeds(seeds_to_tensors(seeds, models), models, obj, cfg.init_seeds)
    raw = raw if raw is not None else score_unrefined(asset, models, rcfg, "cpu", seeds)
    res = refine_object(asset, models, cfg, torch.device("cpu"), seeds=None if source == "random" else seeds,
                        rng_seed=rng_seed, obj=obj)  # obj: built once per object (evaluate_object), not again here
    final = seeds_to_tensors([RobotSeed(g.poses, g.provenance) for g in res.grasps], models)
    # Two hands: per-seed figures averaged over the hands (below_table: either hand), normals of the first.
    geo = _combine([seed_geometry(models[s], obj, *init[s]) for s in models])
    mv = _combine([seed_moves(models[s], init[s], final[s]) for s in models])
    rows = []
    for i, (u, g) in enumerate(zip(raw, res.grasps)):
        row = {"object_id": asset.object_id, "class_name": asset.class_name, "source": source + (f"+{prep}" if prep else ""),
               **{k: (v[i].tolist() if v.ndim > 1 else float(v[i])) for k, v in geo.items()},
               **{k: float(v[i]) for k, v in mv.items()}, **{k: float(v[i]) for k, v in (info or {}).items()}}
        for tag, m in (("raw", u.metrics), ("ref", g.metrics)):
            row.update({f"{tag}_fc": bool(m.force_closure), f"{tag}_contact": bool(m.contact_success),
                        f"{tag}_pen_mm": 1e3 * float(m.max_penetration_m), f"{tag}_g1": max(float(m.q1), 0.0)})
        rows.append(row)
    return rows


def evaluate_object(asset, variants: list[str], models, rcfg, retarget_cfg, n: int, prior=None,
                    taxonomy=None, sample=None) -> list[dict]:
    """Rows of every variant (``random``, ``taxonomy``, ``prior``, each optionally ``+prep``) of one
    object; a source's seeds are made once and shared by its variants."""
    from synmandex_data.grasp.refine import object_geometry
    from synmandex_data.pipeline import score_unrefined
    from synmandex_data.runner import object_seed

    obj = object_geometry(asset, rcfg, torch.device("cpu"))
    rng_seed = object_seed(rcfg.seed, asset.object_id)
    rows, made = [], {}
    for v in variants:
        src, _, prep = v.partition("+")
        if src not in made:
            seeds, info = make_seeds(src, asset, models, obj, rcfg, rng_seed, n, retarget_cfg, prior, taxonomy, sample)
            made[src] = (seeds, score_unrefined(asset, models, rcfg, "cpu", seeds) if seeds else [], info)
        seeds, raw, info = made[src]
        if seeds:
            rows += evaluate_seeds(asset, src, seeds, models, rcfg, obj, rng_seed, prep if src != "random" else "", raw,
                                   info)
    return rows


def raw_below_table(prior, assets: list, n: int, side: str = "right") -> str:
    """One line: the share (%) of ``n`` raw prior samples per object (no table filter, one frame:
    ``oversample=1 frames=1``) with a keypoint below the table / within 8 mm of it at the rest pose,
    and per object the share below."""
    from synmandex_data.human_prior.commands import SampleConfig, keypoint_heights, sample_object
    from synmandex_data.runner import object_seed

    low = {a.object_id: keypoint_heights(sample_object(prior, a, SampleConfig(n=n, oversample=1, frames=1, side=side),
                                                       object_seed(0, a.object_id)), a) for a in assets}
    every = np.concatenate(list(low.values()))
    return (f"raw samples ({prior.frame} frame, {n}/object): under the table {100 * np.mean(every < 0):.1f} %, "
            f"< 8 mm {100 * np.mean(every < 0.008):.1f} % | "
            + " ".join(f"{k}:{100 * np.mean(v < 0):.0f}" for k, v in low.items()))


# ----------------------------------------------------------------------------------------- tables
def table2(rows: list[dict]) -> list[str]:
    """The Table-2 rows: per source, unrefined and refined (FC %, contact %, pen. mm, G1)."""
    names = {("prior", "raw"): "Retarget-only (prior seeds, unrefined)",
             ("random", "ref"): "Optimization-only (random seeds, refined)",
             ("prior", "ref"): "full, seeds as given (prior -> retarget -> refine)",
             ("prior+prep", "ref"): "full, seeds prepared (init_seeds: open + stand-off)",
             ("taxonomy", "raw"): "taxonomy seeds, unrefined", ("taxonomy", "ref"): "taxonomy -> retarget -> refine",
             ("prior+near", "ref"): "full, seeds prepared (init_seeds slide=nearest)",
             ("taxonomy+prep", "ref"): "taxonomy -> retarget -> prepared -> refine",
             ("taxonomy+near", "ref"): "taxonomy -> retarget -> prepared (nearest) -> refine",
             ("random", "raw"): "random seeds, unrefined"}
    out = ["| row | objects | candidates | FC % | contact % | pen. mm | G1 |", "|---|---|---|---|---|---|---|"]
    for (src, tag), name in names.items():
        r = [x for x in rows if x["source"] == src]
        if not r:
            continue
        out.append(f"| {name} | {len({x['object_id'] for x in r})} | {len(r)} | "
                   f"{100 * np.mean([x[tag + '_fc'] for x in r]):.1f} | {100 * np.mean([x[tag + '_contact'] for x in r]):.1f} | "
                   f"{np.mean([x[tag + '_pen_mm'] for x in r]):.2f} | {np.mean([x[tag + '_g1'] for x in r]):.4f} |")
    return out


COLUMNS = ("seeds/obj", "palm", "pen", "pen>2", "tbl", "rep", "fail", "narrow", "miss", "open", "spread", "FC raw",
           "FC ref", "cont ref", "dpos", "drot", "dq")


def _share(r: list[dict], test) -> float:
    """% of rows with the seed-filter keys for which ``test(row)`` holds; nan when none has them."""
    r = [x for x in r if "filter_shift_mm" in x]
    return 100 * float(np.mean([bool(test(x)) for x in r])) if r else float("nan")


def _group_line(name: str, r: list[dict]) -> str:
    objs = defaultdict(list)
    for x in r:
        objs[x["object_id"]].append(np.asarray(x["normal"]))
    vals = [len(r) / len(objs), np.mean([x["palm_mm"] for x in r]), np.mean([x["raw_pen_mm"] for x in r]),
            100 * np.mean([x["raw_pen_mm"] > 2 for x in r]), 100 * np.mean([x["below_table"] for x in r]),
            _share(r, lambda x: x["filter_shift_mm"] > 0), _share(r, lambda x: not x["filter_passed"]),
            np.mean([x["narrow_deg"] for x in r]), np.mean([x["miss_mm"] for x in r]),
            np.mean([x["open_mm"] for x in r]), np.nanmean([spread_deg(np.stack(v)) for v in objs.values()]),
            100 * np.mean([x["raw_fc"] for x in r]), 100 * np.mean([x["ref_fc"] for x in r]),
            100 * np.mean([x["ref_contact"] for x in r]), np.mean([x["dpos_mm"] for x in r]),
            np.mean([x["drot_deg"] for x in r]), np.mean([x["dq_rad"] for x in r])]
    return f"| {name} | " + " | ".join(f"{v:.2f}" if i == len(vals) - 1 else f"{v:.1f}" for i, v in enumerate(vals)) + " |"


def diagnosis(rows: list[dict]) -> list[str]:
    """Per source (all objects, then per class) the seed figures of the module docstring."""
    out = ["| source / class | " + " | ".join(COLUMNS) + " |", "|---" * (len(COLUMNS) + 1) + "|"]
    for src in SOURCES:
        r = [x for x in rows if x["source"] == src]
        if not r:
            continue
        out.append(_group_line(f"**{src}** (all)", r))
        for cls in sorted({x["class_name"] for x in r}):
            out.append(_group_line(f"{src} / {cls}", [x for x in r if x["class_name"] == cls]))
    return out


# ----------------------------------------------------------------------------------------- main
def _configs(hand: str, n: int, refine_over: list[str], retarget_over: list[str]):
    from synmandex_data.cli import load_config
    from synmandex_data.config import plain
    from synmandex_data.grasp.refine import RefineConfig
    from synmandex_data.retarget.commands import RetargetConfig

    bimanual = str(len(hand.split(",")) == 2).lower()  # "xhand_left,xhand_right": two-hand seeds and pairs
    rc = plain(load_config("refine", [f"hands=[{hand}]", f"n_seeds={n}", "stability.enabled=false", *refine_over]))
    rt = plain(load_config("retarget", [f"hands=[{hand}]", f"bimanual={bimanual}", *retarget_over]))
    rcfg = RefineConfig.from_dict(rc)
    rcfg.metrics.workers = 1
    return rcfg, RetargetConfig.from_dict(rt)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n-objects", type=int, default=8)
    ap.add_argument("--object-ids", default=None, help="comma-separated ids (overrides --n-objects)")
    ap.add_argument("--n-seeds", type=int, default=48)
    ap.add_argument("--sources", default="random,taxonomy,taxonomy+prep,prior,prior+prep")
    ap.add_argument("--checkpoint", default="/work/runs/prior/prior.pt")
    ap.add_argument("--hand", default="xhand_right", help="one hand, or xhand_left,xhand_right (bimanual rows)")
    ap.add_argument("--refine", nargs="*", default=[], help="refine config overrides (key=value)")
    ap.add_argument("--retarget", nargs="*", default=[], help="retarget config overrides (key=value)")
    ap.add_argument("--taxonomy", default="{}", help="corpus synth overrides as JSON")
    ap.add_argument("--sample", default="{}", help="SampleConfig overrides as JSON, e.g. '{\"frames\": 1, \"oversample\": 1}'")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--raw-samples", type=int, default=0,
                    help="> 0: first print the share of that many raw prior samples per object under the table")
    ap.add_argument("--out", type=Path, default=None, help="per-seed rows (json)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    from synmandex_data.grasp.refine import cached_hand_models
    from synmandex_data.runner import ObjectSelection

    sel = {"split": "heldout", "n_objects": args.n_objects,
           "object_ids": args.object_ids.split(",") if args.object_ids else None}
    refs, _ = ObjectSelection.from_config(sel).resolve()
    rcfg, rtcfg = _configs(args.hand, args.n_seeds, args.refine, args.retarget)
    models = cached_hand_models(rcfg.hands, "cpu")
    sources = [s for s in args.sources.split(",") if s]
    prior = None
    if any(s.startswith("prior") for s in sources) or args.raw_samples > 0:
        from synmandex_data.human_prior.commands import load_prior

        prior = load_prior(args.checkpoint)
    if args.raw_samples > 0:
        print(raw_below_table(prior, [r.load() for r in refs], args.raw_samples, args.hand.split(",")[-1].split("_")[-1]),
              flush=True)
        if not sources:
            return
    rows, t0 = [], time.perf_counter()
    for ref in refs:
        asset = ref.load()
        rows += evaluate_object(asset, sources, models, rcfg, rtcfg, args.n_seeds, prior, json.loads(args.taxonomy),
                                json.loads(args.sample))
        print(f"[seed_quality] {asset.object_id} done ({time.perf_counter() - t0:.0f}s)", flush=True)
    model = models[next(iter(models))]
    ref_open = float(_open_reach(model, model.open_pose[None])[0]) * 1e3
    frame = f"; prior {args.checkpoint} ({prior.frame} frame)" if prior is not None else ""
    print(f"\n{len(refs)} held-out objects x <= {args.n_seeds} seeds, {args.hand}, "
          f"{rcfg.optimizer.steps} steps; open_ref {ref_open:.1f} mm{frame}\n")
    print("\n".join(table2(rows)) + "\n")
    print("\n".join(diagnosis(rows)))
    if args.out:
        args.out.write_text(json.dumps(rows))


if __name__ == "__main__":
    main()
