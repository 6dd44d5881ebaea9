"""``python -m synmandex_data refine``: force-closure refinement over a set of objects (Table 2).

Per object (:func:`refine_object`, an ``ObjectAsset`` + :class:`RefineConfig`): build the SDF
and surface samples, draw (``init=random``) or read (``init=seeds``, :func:`load_seeds`) the
seeds, optimize them all at once, evaluate the Table-2 metrics, assign a FailureReason per
candidate (optionally the SAPIEN floating-hand check for the best admitted ones). The command
runs :class:`RefineJob` over the selected objects (manifest split / count / ids, or a mesh
folder ``object_dir=PATH``) with :func:`synmandex_data.runner.run_objects` and writes
``<out_dir>/<tag>/<object_id>.npz`` + ``.json`` atomically; finished objects are skipped
(resumable), unusable ones are listed with their reason in ``<out_dir>/run_<tag>.json``. At the
end ``summary.json`` / ``summary.md`` hold, per hand tag, the FC rate, contact rate, mean max
penetration (mm) and mean G1 over all candidates, and ``gallery/<object_id>.png`` shows the best
grasps. Config: ``configs/data/refine.yaml``.
"""
from __future__ import annotations

import functools
import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from synmandex_data.config import known_fields, plain
from synmandex_data.records import FailureReason, RefinedGrasp, RobotSeed
from synmandex_data.runner import (FilesDone, ObjectRef, ObjectSelection, RunConfig, SkipObject, atomic_write,
                                   object_seed, run_objects, write_json)
from synmandex_envs.robots.spec import load_builtin

from .energies import EnergyOptions, EnergyWeights, HandModel, ObjectGeometry
from .init import RandomInitConfig, SeedPrepConfig, prepare_seeds, random_seeds, seeds_to_tensors, tensors_to_seeds
from .optimizer import GraspOptimizer, MetricsConfig, OptimizerConfig, candidate_metrics
from .stability import StabilityConfig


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


# ----------------------------------------------------------------------------------------- config
# Keys of configs/data/refine.yaml that belong to the command (objects, output, processes), not to
# the refinement of one object; RefineConfig.from_dict ignores them so the whole yaml converts.
COMMAND_KEYS = frozenset({"split", "n_objects", "object_ids", "object_dir", "out_dir", "workers", "threads",
                          "executor", "overwrite", "device", "seeds_dir", "gallery"})


@dataclass
class RefineConfig:
    """Refinement of one object (``configs/data/refine.yaml`` minus :data:`COMMAND_KEYS`).

    ``hands``: built-in spec names, one per side (one: unimanual; left + right: bimanual);
    ``n_seeds`` random seeds (``init=random``) or at most that many read seeds (``init=seeds``);
    ``seed``: base seed of the surface samples, mixed with the object id for the per-object RNG
    (:func:`synmandex_data.runner.object_seed`); ``table``: False floats the object at its rest
    pose (no table term); ``object_points`` surface samples; ``sdf``: ``ObjectSDF.from_mesh``
    keywords; ``stability``: the SAPIEN floating-hand check on the ``stability_top_k`` best
    admitted grasps (None: off). Units: m, rad."""

    hands: list[str] = field(default_factory=lambda: ["xhand_right"])
    n_seeds: int = 240
    init: str = "random"
    seed: int = 0
    table: bool = True
    object_points: int = 256
    sdf: dict = field(default_factory=lambda: {"resolution": 40, "padding": 0.03, "tolerance": 1.0})
    init_random: RandomInitConfig = field(default_factory=RandomInitConfig)
    init_seeds: SeedPrepConfig = field(default_factory=SeedPrepConfig)
    weights: EnergyWeights = field(default_factory=EnergyWeights)
    options: EnergyOptions = field(default_factory=EnergyOptions)
    optimizer: OptimizerConfig = field(default_factory=OptimizerConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    admission: Admission = field(default_factory=Admission)
    stability: StabilityConfig | None = None
    stability_top_k: int = 3

    def __post_init__(self):
        if self.init not in ("random", "seeds"):
            raise RefineError(f"init must be 'random' or 'seeds', got {self.init!r}")

    @property
    def tag(self) -> str:
        """Result folder name: hands, init and ``_notable`` without the table (``xhand_right_random``)."""
        return "+".join(self.hands) + f"_{self.init}" + ("" if self.table else "_notable")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "RefineConfig":
        """From the plain refine config (the yaml layout: ``energy.weights`` / ``energy.options``,
        ``stability.enabled`` / ``top_k``); command keys are ignored, unknown keys raise."""
        d = {k: v for k, v in dict(d).items() if k not in COMMAND_KEYS}
        energy = known_fields(_Energy, d.pop("energy", None), RefineError, "energy keys")
        stab = dict(d.pop("stability", None) or {})
        enabled, top_k = bool(stab.pop("enabled", False)), int(stab.pop("top_k", 3))
        d = known_fields(cls, d, RefineError, "refine keys")
        nested = {"init_random": RandomInitConfig, "init_seeds": SeedPrepConfig, "optimizer": OptimizerConfig,
                  "metrics": MetricsConfig, "admission": Admission}
        for key, kind in nested.items():
            if key in d:
                d[key] = kind.from_dict(d[key]) if hasattr(kind, "from_dict") else kind(**d[key])
        return cls(**d, weights=EnergyWeights.from_dict(energy.get("weights")),
                   options=EnergyOptions(**(energy.get("options") or {})),
                   stability=StabilityConfig(**stab) if enabled else None, stability_top_k=top_k)


@dataclass
class _Energy:
    weights: dict | None = None
    options: dict | None = None


def as_refine_config(cfg: "RefineConfig | Mapping[str, Any]") -> RefineConfig:
    """``cfg`` itself, or a RefineConfig from a refine config mapping (a DictConfig is converted)."""
    if isinstance(cfg, RefineConfig):
        return cfg
    return RefineConfig.from_dict(plain(cfg))


# ----------------------------------------------------------------------------------------- pieces
def hand_models(hands: Sequence[str], device) -> dict[str, HandModel]:
    """side -> HandModel for the built-in specs ``hands`` (one for unimanual, left + right for
    bimanual). A refine config (anything with ``.hands``) is accepted too."""
    names = [str(h) for h in getattr(hands, "hands", hands)]
    models = {}
    for name in names:
        spec = load_builtin(name)
        if spec.side in models:
            raise RefineError(f"two hands of side {spec.side!r} in hands={names}")
        models[spec.side] = HandModel(spec, device=device)
    return models


@functools.lru_cache(maxsize=4)
def _cached_models(hands: tuple[str, ...], device: str) -> dict[str, HandModel]:
    return hand_models(hands, torch.device(device))


def cached_hand_models(hands: Sequence[str], device: str | torch.device = "cpu") -> dict[str, HandModel]:
    """:func:`hand_models`, built once per process for each (hands, device): per-object jobs reuse them."""
    return _cached_models(tuple(str(h) for h in hands), str(device))


def object_geometry(asset, cfg: "RefineConfig | Mapping[str, Any]", device) -> ObjectGeometry:
    """SDF + seeded surface samples of ``asset`` (table plane at its rest pose when ``cfg.table``)."""
    from .sdf import ObjectSDF, SDFError

    cfg = as_refine_config(cfg)
    try:
        sdf = ObjectSDF.from_mesh(asset.mesh, device=device, **cfg.sdf)
    except SDFError as err:  # a mesh that trimesh calls open after vertex merging: sign by pseudo-normals
        print(f"[refine] {asset.object_id}: {err}; building the SDF with require_watertight=False", flush=True)
        sdf = ObjectSDF.from_mesh(asset.mesh, device=device, require_watertight=False, **cfg.sdf)
    # Without the table the object floats at its rest pose (DexGraspNet's setting): no table
    # term, and random seeds may approach from below.
    rest = asset.rest_pose.matrix() if cfg.table else None
    return ObjectGeometry.from_mesh(asset.mesh, sdf, rest, n_points=int(cfg.object_points),
                                    seed=int(cfg.seed), device=device)


class SeedsMissing(SkipObject):
    """No seed file for an object (e.g. retarget found no usable pre-grasp for it): skip the object."""


def load_seeds(seeds_dir: str | Path, object_id: str, n_seeds: int | None = None) -> list[RobotSeed]:
    """The first ``n_seeds`` (None: all) RobotSeeds of ``<seeds_dir>/<object_id>.json``, the list
    the retarget command writes (:meth:`RobotSeed.to_dict` rows)."""
    path = Path(seeds_dir) / f"{object_id}.json"
    if not path.is_file():
        raise SeedsMissing(f"no seeds for {object_id}: {path} is missing")
    seeds = [RobotSeed.from_dict(r) for r in json.loads(path.read_text())]
    return seeds if n_seeds is None else seeds[: int(n_seeds)]


# ----------------------------------------------------------------------------------------- one object
@dataclass
class RefineResult:
    """One object's refined candidates (``grasps``, in seed order), optimizer wall time (s),
    metric wall time (s), optimizer steps run, and the object geometry it used."""

    grasps: list[RefinedGrasp]
    opt_seconds: float
    metric_seconds: float
    steps: int
    obj: ObjectGeometry


def refine_object(asset, models: dict[str, HandModel], cfg: RefineConfig, device,
                  seeds: list[RobotSeed] | None = None, rng_seed: int | None = None,
                  prepare: bool | None = None, obj: ObjectGeometry | None = None) -> RefineResult:
    """Refine and evaluate seeds on one object (``asset``: an ObjectAsset, object frame).

    ``seeds``: RobotSeeds holding exactly the hands of ``models`` (e.g. :func:`load_seeds`), first
    prepared by ``cfg.init_seeds`` (:func:`.init.prepare_seeds`); None draws ``cfg.n_seeds`` random
    ones (``cfg.init`` must be ``random`` then), which are never prepared. ``rng_seed``:
    the per-object RNG seed (random seeds, contact resampling); None:
    ``object_seed(cfg.seed, asset.object_id)``, what the refine command uses. ``prepare``: whether
    given seeds are prepared (None: yes, as retargeted human pre-grasps; False for given random seeds,
    e.g. chosen from a larger random draw, so they start as random seeds always do). Prepared seeds
    also refine with ``cfg.optimizer.seeded`` (:meth:`OptimizerConfig.for_seeds`) and the
    regularizer weight ``cfg.init_seeds.reg``. ``obj``: the object's :func:`object_geometry` for this
    ``cfg`` and ``device`` when the caller already built it (None: built here)."""
    cfg = as_refine_config(cfg)
    object_id = asset.object_id
    obj = object_geometry(asset, cfg, device) if obj is None else obj
    rng_seed = object_seed(cfg.seed, object_id) if rng_seed is None else int(rng_seed)
    prepared = seeds is not None if prepare is None else bool(prepare)
    if seeds is None:
        if cfg.init != "random":
            raise RefineError(f"{object_id}: init={cfg.init!r} needs seeds (see load_seeds)")
        seeds = random_seeds(models, asset.mesh, obj, object_id, int(cfg.n_seeds), rng_seed, cfg.init_random)
    init = seeds_to_tensors(seeds, models)
    if prepared:  # retargeted human pre-grasps: opened and set at a stand-off (cfg.init_seeds)
        init = prepare_seeds(init, models, obj, cfg.init_seeds)
    # Prepared seeds refine with the optimizer's ``seeded`` overrides (e.g. the contact set they bring)
    # and their own pull toward the seed (init_seeds.reg).
    ocfg = replace(cfg.optimizer.for_seeds() if prepared else cfg.optimizer, seed=rng_seed)
    weights = cfg.weights
    if prepared and cfg.init_seeds.reg is not None:
        weights = replace(weights, reg=float(cfg.init_seeds.reg))
    opt = GraspOptimizer(models, obj, weights, ocfg, cfg.options)
    res = opt.run(init)
    t0 = time.perf_counter()
    metrics = candidate_metrics(obj, models, res.roots, res.joints, cfg.metrics)
    metric_s = time.perf_counter() - t0
    terms = {k: v.detach().cpu().numpy() for k, v in res.terms.items()}
    finals = tensors_to_seeds({s: (res.roots[s], res.joints[s]) for s in models}, models, object_id, "random", 0)
    grasps = []
    for i, (m, seed) in enumerate(zip(metrics, seeds)):
        t_i = {k: float(v[i]) for k, v in terms.items()}
        grasps.append(RefinedGrasp(finals[i].poses, m, failure_reason(m, t_i, cfg.admission), seed.provenance,
                                   {"energy": float(res.energy[i]), **t_i}))
    # The SAPIEN check simulates one floating XHand (the floating URDF is built for XHand).
    if cfg.stability is not None and len(models) == 1 and all(m.spec.name.startswith("xhand") for m in models.values()):
        _stability(grasps, asset, cfg.stability, cfg.stability_top_k)
    return RefineResult(grasps, res.seconds, metric_s, res.steps, obj)


def _stability(grasps: list[RefinedGrasp], asset, scfg: StabilityConfig, top_k: int) -> None:
    """SAPIEN floating-hand check on the ``top_k`` admitted grasps by G1 (others keep their status)."""
    from .stability import floating_stability

    admitted = sorted([g for g in grasps if g.admitted], key=lambda g: -g.metrics.q1)[: int(top_k)]
    for g in admitted:
        report = floating_stability(g, asset, scfg)
        g.extras["stability"] = report.as_dict()
        if not report.stable:
            g.failure = FailureReason.floating_unstable


def write_object(out: Path, asset, result: RefineResult) -> None:
    """``<object_id>.npz`` (poses, metrics, failure codes) and ``<object_id>.json`` (records), atomically;
    the json (written last) marks the object finished."""
    grasps = result.grasps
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
    meta = {"object_id": asset.object_id, "class_name": asset.class_name, "opt_seconds": result.opt_seconds,
            "metric_seconds": result.metric_seconds, "steps": result.steps, "summary": summarize_grasps(grasps),
            "grasps": [g.to_dict() for g in grasps]}
    atomic_write(out / f"{asset.object_id}.npz", lambda f: np.savez(f, **arrays))
    write_json(out / f"{asset.object_id}.json", meta)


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
    """Table-2 columns per object class (the row's ``class_name``, else the manifest's; other ids
    are grouped under their name without the trailing ``_NNN``), best FC first; ``rows`` are the
    per-object result records of one hand-tag folder."""
    from synmandex_envs.objects import list_objects

    classes = {r.object_id: r.class_name for r in list_objects()}
    groups: dict[str, list[dict]] = {}
    for r in rows:
        oid = r["object_id"]
        name = r.get("class_name") or classes.get(oid, oid.rsplit("_", 1)[0])
        groups.setdefault(name, []).append(r["summary"])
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
    write_json(root / "summary.json", table, indent=2)
    atomic_write(root / "summary.md", "\n".join(lines) + "\n")
    from .gallery import summary_chart

    summary_chart(table, root / "summary.png")
    return table


# ----------------------------------------------------------------------------------------- command
@dataclass
class RefineJob:
    """The refine command's per-object job (picklable; see :func:`synmandex_data.runner.run_objects`):
    refine, write ``<out_dir>/<id>.npz|json`` and the gallery; returns the object's Table-2 summary."""

    cfg: RefineConfig
    out_dir: str
    device: str = "cpu"
    seeds_dir: str | None = None
    gallery_top_k: int | None = 4

    def __call__(self, ref: ObjectRef, seed: int) -> dict:
        from .sdf import SDFError

        models = cached_hand_models(self.cfg.hands, self.device)
        asset = ref.load()
        seeds = None if self.cfg.init == "random" else load_seeds(self.seeds_dir, ref.object_id, self.cfg.n_seeds)
        try:
            result = refine_object(asset, models, self.cfg, torch.device(self.device), seeds, rng_seed=seed)
        except SDFError as err:
            raise SkipObject(f"no usable SDF: {err}") from err
        write_object(Path(self.out_dir), asset, result)
        if self.gallery_top_k:
            from .gallery import grasp_gallery

            grasp_gallery(asset, result.grasps, models, Path(self.out_dir) / "gallery" / f"{ref.object_id}.png",
                          top_k=int(self.gallery_top_k))
        return summarize_grasps(result.grasps)


def main(cfg) -> dict:
    """Entry point of ``python -m synmandex_data refine`` (see module docstring); returns the summary table.

    ``workers > 1`` refines that many objects at once in spawned processes (each with ``threads``
    torch threads and a Q1 pool of one); every finished object is on disk before the next starts,
    so an interrupted run resumes where it stopped."""
    c = plain(cfg)
    run = RunConfig.from_config(c)
    rcfg = RefineConfig.from_dict(c)
    if run.workers > 1:
        rcfg.metrics = replace(rcfg.metrics, workers=1)  # no process pool inside a pool worker
    if rcfg.init == "seeds" and not c.get("seeds_dir"):
        raise RefineError("init=seeds needs seeds_dir=<folder with <object_id>.json seed lists>")
    hand_models(rcfg.hands, "cpu")  # a bad hands list fails here, before any worker starts
    root = Path(c.get("out_dir", "outputs/refine"))
    out = root / rcfg.tag
    refs, skipped = ObjectSelection.from_config(c).resolve()
    gallery = c.get("gallery") or {}
    job = RefineJob(rcfg, str(out), str(c.get("device", "cpu")), c.get("seeds_dir"),
                    int(gallery.get("top_k", 4)) if gallery.get("enabled", True) else None)
    report = run_objects(job, refs, run, is_done=FilesDone(str(out), (".npz", ".json")), skipped=skipped,
                         desc=f"refine {rcfg.tag}")
    root.mkdir(parents=True, exist_ok=True)
    write_json(root / f"run_{rcfg.tag}.json", report.to_dict(), indent=1)
    # Summarize every hand folder of this out_dir (runs of other hands into the same folder stay listed).
    tags = sorted({rcfg.tag} | {p.name for p in root.iterdir() if p.is_dir() and any(p.glob("*.json"))})
    return write_summary(root, tags)
