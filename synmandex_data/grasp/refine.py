"""``python -m synmandex_data refine``: force-closure refinement over a manifest subset (Table 2).

Per object: build the SDF and surface samples, draw (``init=random``) or read (``init=seeds``)
the seeds, optimize them all at once, evaluate the Table-2 metrics, assign a FailureReason per
candidate (optionally the SAPIEN floating-hand check for the best admitted ones), and write
``<out_dir>/<tag>/<object_id>.npz`` + ``.json`` atomically. Objects whose result file exists
are skipped (resumable). At the end ``summary.json`` / ``summary.md`` hold, per hand tag, the FC
rate, contact rate, mean max penetration (mm) and mean G1 over all candidates, and
``gallery/<object_id>.png`` shows the best grasps. Config: ``configs/data/refine.yaml``.
"""
from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from synmandex_data.records import FailureReason, RefinedGrasp, RobotSeed
from synmandex_envs.robots.spec import load_builtin

from .energies import EnergyOptions, EnergyWeights, HandModel, ObjectGeometry
from .init import RandomInitConfig, random_seeds, seeds_to_tensors, tensors_to_seeds
from .optimizer import GraspOptimizer, MetricsConfig, OptimizerConfig, candidate_metrics


class RefineError(RuntimeError):
    """A refinement run that cannot proceed (bad config, missing seeds)."""


@dataclass
class Admission:
    """Admission thresholds (config ``admission``), metres of overlap / depth."""

    max_penetration: float = 0.002
    max_table: float = 0.001
    max_self: float = 0.001


def failure_reason(m, terms: dict[str, float], adm: Admission) -> FailureReason | None:
    """The first failed check, in chain order (table, penetration, self-collision, contacts, FC)."""
    if terms.get("table", 0.0) > adm.max_table:
        return FailureReason.table_collision
    if m.max_penetration_m > adm.max_penetration:
        return FailureReason.penetration
    if terms.get("self_collision", 0.0) + terms.get("inter_hand", 0.0) > adm.max_self:
        return FailureReason.self_collision
    if not m.contact_success:
        return FailureReason.too_few_contacts
    if not m.force_closure:
        return FailureReason.no_force_closure
    return None


# ----------------------------------------------------------------------------------------- helpers
def _atomic_write(path: Path, write) -> None:
    """Write via a temp file in the same folder + rename, so a crash never leaves a partial file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def select_objects(cfg: DictConfig) -> list[str]:
    """Object ids: ``object_ids`` if given, else ``n_objects`` spread evenly over ``split``."""
    from synmandex_envs.objects import list_objects

    if cfg.get("object_ids"):
        return [str(o) for o in cfg.object_ids]
    ids = [r.object_id for r in list_objects(cfg.split)]
    n = cfg.get("n_objects")
    if n is None or int(n) >= len(ids):
        return ids
    pick = np.unique(np.linspace(0, len(ids) - 1, int(n)).round().astype(int))
    return [ids[i] for i in pick]


def hand_models(cfg: DictConfig, device) -> dict[str, HandModel]:
    """side -> HandModel for the configured hands (one for unimanual, left + right for bimanual)."""
    models = {}
    for name in cfg.hands:
        spec = load_builtin(str(name))
        if spec.side in models:
            raise RefineError(f"two hands of side {spec.side!r} in hands={list(cfg.hands)}")
        models[spec.side] = HandModel(spec, device=device)
    return models


def object_geometry(asset, cfg: DictConfig, device) -> ObjectGeometry:
    from .sdf import ObjectSDF, SDFError

    kw = OmegaConf.to_container(cfg.sdf)
    try:
        sdf = ObjectSDF.from_mesh(asset.mesh, device=device, **kw)
    except SDFError as err:  # a mesh that trimesh calls open after vertex merging: sign by pseudo-normals
        print(f"[refine] {asset.object_id}: {err}; building the SDF with require_watertight=False", flush=True)
        sdf = ObjectSDF.from_mesh(asset.mesh, device=device, require_watertight=False, **kw)
    # Without the table the object floats at its rest pose (DexGraspNet's setting): no table
    # term, and random seeds may approach from below.
    rest = asset.rest_pose.matrix() if bool(cfg.table) else None
    return ObjectGeometry.from_mesh(asset.mesh, sdf, rest, n_points=int(cfg.object_points),
                                    seed=int(cfg.seed), device=device)


def load_seeds(cfg: DictConfig, object_id: str) -> list[RobotSeed]:
    """``<seeds_dir>/<object_id>.json``: a list of RobotSeed dicts (poses + provenance)."""
    from synmandex_data.records import HandPose, Provenance

    if not cfg.get("seeds_dir"):
        raise RefineError("init=seeds needs seeds_dir=<folder with <object_id>.json seed lists>")
    path = Path(cfg.seeds_dir) / f"{object_id}.json"
    if not path.is_file():
        raise RefineError(f"no seeds for {object_id}: {path} is missing")
    rows = json.loads(path.read_text())
    return [RobotSeed([HandPose(**p) for p in r["poses"]], Provenance(**r["provenance"])) for r in rows][: cfg.n_seeds]


# ----------------------------------------------------------------------------------------- one object
def refine_object(object_id: str, models: dict[str, HandModel], cfg: DictConfig, device) -> dict:
    """Refine and evaluate all seeds of one object; returns arrays + records for writing."""
    from synmandex_envs.objects import get_object

    asset = get_object(object_id)
    obj = object_geometry(asset, cfg, device)
    rng_seed = int(np.random.SeedSequence([int(cfg.seed), *object_id.encode()]).generate_state(1)[0])
    if cfg.init == "random":
        seeds = random_seeds(models, asset.mesh, obj, object_id, int(cfg.n_seeds), rng_seed,
                             RandomInitConfig(**OmegaConf.to_container(cfg.init_random)))
    elif cfg.init == "seeds":
        seeds = load_seeds(cfg, object_id)
    else:
        raise RefineError(f"init must be 'random' or 'seeds', got {cfg.init!r}")
    init = seeds_to_tensors(seeds, models)
    ocfg = OptimizerConfig.from_dict(OmegaConf.to_container(cfg.optimizer))
    ocfg.seed = rng_seed
    opt = GraspOptimizer(models, obj, EnergyWeights.from_dict(OmegaConf.to_container(cfg.energy.weights)), ocfg,
                         EnergyOptions(**OmegaConf.to_container(cfg.energy.options)))
    res = opt.run(init)
    t0 = time.perf_counter()
    mcfg = MetricsConfig(**OmegaConf.to_container(cfg.metrics))
    metrics = candidate_metrics(obj, models, res.roots, res.joints, mcfg)
    metric_s = time.perf_counter() - t0
    adm = Admission(**OmegaConf.to_container(cfg.admission))
    terms = {k: v.detach().cpu().numpy() for k, v in res.terms.items()}
    finals = tensors_to_seeds({s: (res.roots[s], res.joints[s]) for s in models}, models, object_id, "random", 0)
    grasps = []
    for i, (m, seed) in enumerate(zip(metrics, seeds)):
        t_i = {k: float(v[i]) for k, v in terms.items()}
        grasps.append(RefinedGrasp(finals[i].poses, m, failure_reason(m, t_i, adm), seed.provenance,
                                   {"energy": float(res.energy[i]), **t_i}))
    # The SAPIEN check simulates one floating XHand (the floating URDF is built for XHand).
    if cfg.stability.enabled and len(models) == 1 and all(m.spec.name.startswith("xhand") for m in models.values()):
        _stability(grasps, asset, cfg)
    return {"grasps": grasps, "asset": asset, "opt_seconds": res.seconds, "metric_seconds": metric_s,
            "steps": res.steps, "obj": obj}


def _stability(grasps: list[RefinedGrasp], asset, cfg: DictConfig) -> None:
    """SAPIEN floating-hand check on the ``top_k`` admitted grasps by G1 (others keep their status)."""
    from .stability import StabilityConfig, floating_stability

    scfg = StabilityConfig(**{k: v for k, v in OmegaConf.to_container(cfg.stability).items()
                              if k not in ("enabled", "top_k")})
    admitted = sorted([g for g in grasps if g.admitted], key=lambda g: -g.metrics.q1)[: int(cfg.stability.top_k)]
    for g in admitted:
        report = floating_stability(g, asset, scfg)
        g.extras["stability"] = report.as_dict()
        if not report.stable:
            g.failure = FailureReason.floating_unstable


def write_object(out: Path, object_id: str, result: dict) -> None:
    """``<object_id>.npz`` (poses, metrics, failure codes) and ``<object_id>.json`` (records)."""
    grasps = result["grasps"]
    arrays = {"q1": np.array([g.metrics.q1 for g in grasps]),
              "max_penetration_m": np.array([g.metrics.max_penetration_m for g in grasps]),
              "n_contact_regions": np.array([g.metrics.n_contact_regions for g in grasps]),
              "force_closure": np.array([g.metrics.force_closure for g in grasps]),
              "contact_success": np.array([g.metrics.contact_success for g in grasps]),
              "failure": np.array([g.failure.value if g.failure else "" for g in grasps])}
    for k, side in enumerate(p.side for p in grasps[0].poses):
        arrays[f"{side}_position"] = np.stack([g.poses[k].position for g in grasps])
        arrays[f"{side}_quaternion"] = np.stack([g.poses[k].quaternion for g in grasps])
        arrays[f"{side}_joints"] = np.stack([g.poses[k].joints for g in grasps])
    meta = {"object_id": object_id, "opt_seconds": result["opt_seconds"], "metric_seconds": result["metric_seconds"],
            "steps": result["steps"], "summary": summarize_grasps(grasps), "grasps": [g.to_dict() for g in grasps]}
    _atomic_write(out / f"{object_id}.json", lambda p: Path(p).write_text(json.dumps(meta)))
    _atomic_write(out / f"{object_id}.npz", lambda p: np.savez(open(p, "wb"), **arrays))


def summarize_grasps(grasps: list[RefinedGrasp]) -> dict:
    """Table-2 columns over all candidates: FC %, contact %, mean max penetration (mm), mean G1
    (G1 = max(Q1, 0): the Ferrari-Canny ball radius is 0 when the origin is outside the hull)."""
    m = [g.metrics for g in grasps]
    fails: dict[str, int] = {}
    for g in grasps:
        key = g.failure.value if g.failure else "admitted"
        fails[key] = fails.get(key, 0) + 1
    return {"n": len(m), "fc_pct": 100.0 * float(np.mean([x.force_closure for x in m])),
            "contact_pct": 100.0 * float(np.mean([x.contact_success for x in m])),
            "penetration_mm_mean": float(np.mean([x.max_penetration_mm for x in m])),
            "g1_mean": float(np.mean([max(x.q1, 0.0) for x in m])), "outcomes": fails}


TABLE2_KEYS = ("fc_pct", "contact_pct", "penetration_mm_mean", "g1_mean")


def _pool(summaries: list[dict]) -> dict:
    """Candidate-weighted Table-2 columns over per-object summaries (``summarize_grasps`` rows)."""
    n = sum(s["n"] for s in summaries)
    return {"objects": len(summaries), "candidates": n,
            **{k: sum(s[k] * s["n"] for s in summaries) / max(n, 1) for k in TABLE2_KEYS}}


def summarize_dir(out: Path) -> dict:
    """Pool every object's candidates of one hand-tag folder into one Table-2 row, with the
    outcome counts, the per-process optimization rate and a per-class breakdown (``classes``)."""
    rows = [json.loads(p.read_text()) for p in sorted(out.glob("*.json"))]
    if not rows:
        return {}
    outcomes: dict[str, int] = {}
    for r in rows:
        for k, v in r["summary"]["outcomes"].items():
            outcomes[k] = outcomes.get(k, 0) + v
    pooled = _pool([r["summary"] for r in rows])
    secs = sum(r["opt_seconds"] for r in rows)
    return {**pooled, "outcomes": outcomes, "optimized_per_s": pooled["candidates"] / max(secs, 1e-9),
            "classes": summarize_classes(rows)}


def summarize_classes(rows: list[dict]) -> dict[str, dict]:
    """Table-2 columns per object class (manifest ``class_name``; ids not in the manifest are
    grouped under their name without the trailing ``_NNN``), best FC first; ``rows`` are the
    per-object result records of one hand-tag folder."""
    from synmandex_envs.objects import list_objects

    classes = {r.object_id: r.class_name for r in list_objects()}
    groups: dict[str, list[dict]] = {}
    for r in rows:
        oid = r["object_id"]
        groups.setdefault(classes.get(oid, oid.rsplit("_", 1)[0]), []).append(r["summary"])
    pooled = {name: _pool(summaries) for name, summaries in groups.items()}
    return dict(sorted(pooled.items(), key=lambda kv: -kv[1]["fc_pct"]))


def _class_lines(tag: str, classes: dict[str, dict]) -> list[str]:
    lines = ["", f"### {tag} by object class", "", "| class | objects | FC % | Contact % | Pen. (mm) | G1 |",
             "|---|---|---|---|---|---|"]
    for name, r in classes.items():
        lines.append(f"| {name} | {r['objects']} | {r['fc_pct']:.1f} | {r['contact_pct']:.1f} | "
                     f"{r['penetration_mm_mean']:.2f} | {r['g1_mean']:.4f} |")
    return lines


def write_summary(root: Path, tags: list[str]) -> dict:
    table = {t: summarize_dir(root / t) for t in tags}
    lines = ["| hand | objects | candidates | FC % | Contact % | Pen. (mm) | G1 | opt. grasps/s |",
             "|---|---|---|---|---|---|---|---|"]
    for t, r in table.items():
        if r:
            lines.append(f"| {t} | {r['objects']} | {r['candidates']} | {r['fc_pct']:.1f} | {r['contact_pct']:.1f} | "
                         f"{r['penetration_mm_mean']:.2f} | {r['g1_mean']:.4f} | {r['optimized_per_s']:.1f} |")
    print("\n".join(lines), flush=True)
    for t, r in table.items():
        if r:
            lines += _class_lines(t, r["classes"])
    _atomic_write(root / "summary.json", lambda p: Path(p).write_text(json.dumps(table, indent=2)))
    _atomic_write(root / "summary.md", lambda p: Path(p).write_text("\n".join(lines) + "\n"))
    from .gallery import summary_chart

    summary_chart(table, root / "summary.png")
    return table


# ----------------------------------------------------------------------------------------- command
def _process_object(object_id: str, models: dict[str, HandModel], cfg: DictConfig, device, out: Path) -> str:
    """Refine one object, write its results and gallery; returns the object id."""
    result = refine_object(object_id, models, cfg, device)
    write_object(out, object_id, result)
    if cfg.gallery.enabled:
        from .gallery import grasp_gallery

        grasp_gallery(result["asset"], result["grasps"], models, out / "gallery" / f"{object_id}.png",
                      top_k=int(cfg.gallery.top_k))
    return object_id


_WORKER: dict = {}


def _setup_process(cfg: DictConfig) -> tuple[torch.device, dict[str, HandModel]]:
    """Torch threads of this process, the device and the hand models of ``cfg``."""
    torch.set_num_threads(int(cfg.threads))
    device = torch.device(cfg.device)
    return device, hand_models(cfg, device)


def _worker_init(cfg_dict: dict) -> None:
    """Per worker process: its config, torch threads and hand models (built once, reused)."""
    cfg = OmegaConf.create(cfg_dict)
    device, models = _setup_process(cfg)
    _WORKER.update(cfg=cfg, device=device, models=models)


def _worker_run(object_id: str, out: str) -> str:
    w = _WORKER
    return _process_object(object_id, w["models"], w["cfg"], w["device"], Path(out))


def main(cfg: DictConfig) -> dict:
    """Entry point of ``python -m synmandex_data refine`` (see module docstring).

    ``workers > 1`` refines that many objects at once in spawned processes (each with ``threads``
    torch threads and a Q1 pool of one); every finished object is on disk before the next starts,
    so an interrupted run resumes where it stopped."""
    from tqdm import tqdm

    workers = int(cfg.get("workers", 1))
    if workers < 1:
        raise RefineError(f"workers must be >= 1, got {workers}")
    tag = "+".join(str(h) for h in cfg.hands) + f"_{cfg.init}" + ("" if cfg.table else "_notable")
    out = Path(cfg.out_dir) / tag
    todo = [o for o in select_objects(cfg)
            if not ((out / f"{o}.npz").is_file() and (out / f"{o}.json").is_file())]  # resumable
    if workers == 1 or len(todo) <= 1:
        device, models = _setup_process(cfg)
        for object_id in tqdm(todo, desc=f"refine {tag}"):
            _process_object(object_id, models, cfg, device, out)
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        cfg_dict = OmegaConf.to_container(cfg, resolve=True)
        cfg_dict["metrics"]["workers"] = 1  # no process pool inside a pool worker
        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_worker_init,
                                 initargs=(cfg_dict,)) as pool:
            futures = [pool.submit(_worker_run, o, str(out)) for o in todo]
            for f in tqdm(as_completed(futures), total=len(futures), desc=f"refine {tag} ({workers} workers)"):
                f.result()  # re-raises a worker's error with its traceback
    # Summarize every hand folder of this out_dir (runs of other hands into the same folder stay listed).
    root = Path(cfg.out_dir)
    root.mkdir(parents=True, exist_ok=True)
    tags = sorted({tag} | {p.name for p in root.iterdir() if p.is_dir() and any(p.glob("*.json"))})
    return write_summary(root, tags)
