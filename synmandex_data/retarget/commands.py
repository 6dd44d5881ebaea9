"""``python -m synmandex_data retarget``: human pre-grasps -> RobotSeed json per object.

Reads HumanPreGrasp records (a corpus directory of per-object npz, such as the ``corpus`` and
``sample-prior`` outputs, or one records npz), retargets each object's records with g_psi + Eq. 3 +
the open-pose relaxation (:func:`retarget_object`, via :func:`.seeds.retarget_pregrasps`) and
writes ``<out_dir>/<object_id>.json``: a list of :meth:`RobotSeed.to_dict` rows, the layout that
``python -m synmandex_data refine init=seeds seeds_dir=<out_dir>`` reads back. ``summary.json``
counts records, seeds, time per hand and seed self-collision, and lists the objects skipped and
why. Objects are those of the records, narrowed by ``object_ids`` or to the entries of a mesh
folder ``object_dir``; objects whose json exists are skipped unless ``overwrite=true``
(resumable). Runs on :func:`synmandex_data.runner.run_objects`. Config: ``configs/data/retarget.yaml``.

Refinement takes seeds holding exactly its hands, so the command writes one layout per run:
``bimanual=false`` (default): one seed per hand, for the sides in ``hands`` (other sides' records are
dropped), e.g. ``hands=[xhand_right]`` as for ``refine hands=[xhand_right]``; ``bimanual=true``:
only complete left + right pairs, one two-hand seed each, for ``hands=[xhand_left,xhand_right]``.
"""
from __future__ import annotations

import functools
import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from synmandex_data.config import known_fields, plain
from synmandex_data.records import RobotSeed
from synmandex_data.runner import FilesDone, ObjectRef, RunConfig, SkipObject, run_objects, set_threads, write_json
from synmandex_envs.robots.spec import HandSpec, load_builtin

from .align import AlignConfig
from .geort import GeoRTConfig, GeoRTRetargeter, find_real_motion, load_motion, load_or_train
from .seedfilter import FilterResult, SeedFilterConfig, filter_geometry, filter_seeds
from .seeds import retarget_pregrasps
from .selfcollision import SelfCollisionModel


class RetargetCommandError(RuntimeError):
    """Bad command configuration (missing records, unknown hands)."""


@dataclass
class RetargetConfig:
    """Retargeting of one object's pre-grasps: ``hands`` (built-in specs, one per side),
    ``bimanual`` (only complete left + right pairs, as two-hand seeds), provenance ``source``,
    ``device``, g_psi cache folder (None: ``$SYNMANDEX_CACHE_DIR/retarget``), ``real_motion``
    (None: the ../shared human motion when present; False: synthesized only; or a path),
    ``collision_tol`` (m, seed self-collision depth counted in the summary), g_psi and Eq. 3 settings,
    and the robot-side ``seed_filter`` (:mod:`.seedfilter`: penetration / table check and repair)."""

    hands: list[str] = field(default_factory=lambda: ["xhand_right"])
    bimanual: bool = False
    source: str = "human_prior"
    device: str = "cpu"
    cache_dir: str | None = None
    real_motion: str | bool | None = None
    collision_tol: float = 0.005
    geort: GeoRTConfig = field(default_factory=GeoRTConfig)
    align: AlignConfig = field(default_factory=AlignConfig)
    seed_filter: SeedFilterConfig = field(default_factory=SeedFilterConfig)

    @classmethod
    def from_dict(cls, d: dict) -> "RetargetConfig":
        """From the plain retarget config (command keys such as ``records`` / ``out_dir`` are ignored)."""
        d = {k: v for k, v in d.items() if k in cls.__dataclass_fields__}
        d = known_fields(cls, d, RetargetCommandError, "retarget keys")
        d["hands"] = [str(h) for h in d.get("hands", ["xhand_right"])]
        d["geort"] = GeoRTConfig.from_dict(d.get("geort"))
        d["align"] = AlignConfig.from_dict(d.get("align"))
        d["seed_filter"] = SeedFilterConfig.from_dict(d.get("seed_filter"))
        return cls(**d)

    def specs(self) -> dict[str, HandSpec]:
        """side -> spec of ``hands``; raises when two share a side or ``bimanual`` lacks one."""
        specs: dict[str, HandSpec] = {}
        for name in self.hands:
            spec = load_builtin(name)
            side = spec.side or "right"
            if side in specs:
                raise RetargetCommandError(f"hands {self.hands}: two {side} hands")
            specs[side] = spec
        if self.bimanual and set(specs) != {"left", "right"}:
            raise RetargetCommandError(f"bimanual=true needs a left and a right hand, got hands={self.hands}")
        return specs


class RetargetModels:
    """Specs, g_psi retargeters and self-collision models per side, each built on first use
    (g_psi loaded from its cache or trained and cached, see :func:`.geort.load_or_train`)."""

    def __init__(self, cfg: RetargetConfig):
        self.cfg = cfg
        self.specs = cfg.specs()
        self._g: dict[str, GeoRTRetargeter] = {}
        self._selfcol: dict[str, SelfCollisionModel] = {}

    def retargeter(self, side: str) -> GeoRTRetargeter:
        if side not in self._g:
            path = None if self.cfg.real_motion is False else (self.cfg.real_motion or find_real_motion())
            real = None if path is None else load_motion(path, side=side)
            self._g[side] = load_or_train(self.specs[side], self.cfg.geort, real, self.cfg.cache_dir, self.cfg.device)
        return self._g[side]

    def selfcol(self, side: str) -> SelfCollisionModel:
        if side not in self._selfcol:
            self._selfcol[side] = SelfCollisionModel(self.retargeter(side).kin)
        return self._selfcol[side]


_MODELS: dict[str, RetargetModels] = {}


def retarget_models(cfg: RetargetConfig) -> RetargetModels:
    """The :class:`RetargetModels` of ``cfg``, one per process and config (g_psi is loaded once)."""
    key = json.dumps(asdict(cfg), sort_keys=True, default=str)
    if key not in _MODELS:
        _MODELS[key] = RetargetModels(cfg)
    return _MODELS[key]


def usable_records(records: Sequence, sides: Sequence[str], bimanual: bool) -> list:
    """The records refinement can take for these hands: those of ``sides`` (unimanual), or, for
    ``bimanual``, only the two hands of complete left + right pairs."""
    records = [r for r in records if r.side in set(sides)]
    if not bimanual:
        return records
    sides_of: dict[tuple[str, int], set[str]] = {}
    for r in records:
        sides_of.setdefault((r.object_id, r.pair_id), set()).add(r.side)
    return [r for r in records if r.pair_id >= 0 and sides_of[(r.object_id, r.pair_id)] == {"left", "right"}]


def retarget_object(records: Sequence, models: RetargetModels, cfg: RetargetConfig, rng_seed: int,
                    geometry: tuple | None = None, n: int | None = None) -> list[RobotSeed]:
    """One object's HumanPreGrasp records (object frame) -> RobotSeeds for ``cfg.hands`` (object
    frame, m, wxyz, rad), after :func:`usable_records`; [] when none is usable. ``rng_seed`` goes
    into the provenance (retargeting is deterministic). ``geometry``: (``ObjectGeometry``, grasp
    hand models) of the object (:func:`.seedfilter.filter_geometry`): the seeds then pass
    ``cfg.seed_filter`` (checked, repaired, passing first; see :func:`filter_retargeted`). ``n``:
    keep the first n (None: all)."""
    seeds = _retarget_all(records, models, cfg, rng_seed)
    if geometry is None or not cfg.seed_filter.enabled:
        return seeds if n is None else seeds[: int(n)]
    return filter_retargeted(seeds, geometry, cfg, n).seeds


def _retarget_all(records: Sequence, models: RetargetModels, cfg: RetargetConfig, rng_seed: int) -> list[RobotSeed]:
    recs = usable_records(records, list(models.specs), cfg.bimanual)
    if not recs:
        return []
    retargeters = {side: models.retargeter(side) for side in sorted({r.side for r in recs})}
    return retarget_pregrasps(recs, models.specs, retargeters=retargeters, align_cfg=cfg.align, source=cfg.source,
                              rng_seed=int(rng_seed), pair_bimanual=cfg.bimanual, device=cfg.device)


def filter_retargeted(seeds: Sequence[RobotSeed], geometry: tuple, cfg: RetargetConfig, n: int | None = None
                      ) -> FilterResult:
    """``cfg.seed_filter`` on retargeted seeds; ``geometry`` = (``ObjectGeometry``, side -> grasp
    ``HandModel``) (the models of ``cfg.hands``)."""
    obj, hand_models = geometry
    return filter_seeds(seeds, hand_models, obj, cfg.seed_filter, n)


def count_self_colliding(seeds: Sequence[RobotSeed], models: RetargetModels, tol: float) -> int:
    """Hands of ``seeds`` whose self-collision depth exceeds ``tol`` (m)."""
    n = 0
    for hand in (h for s in seeds for h in s.poses):
        q = torch.as_tensor(hand.joints, dtype=models.retargeter(hand.side).kin.dtype)[None]
        n += int(float(models.selfcol(hand.side).max_depth(q)[0]) > float(tol))
    return n


# ----------------------------------------------------------------------------------------- records I/O
def _records(path: str | Path, object_ids: list[str] | None) -> list:
    from synmandex_data.human_prior.records import load_records

    path = Path(path)
    if path.is_dir():
        from synmandex_data.human_prior.corpus import load_corpus

        return load_corpus(path, object_ids)
    if not path.is_file():
        raise RetargetCommandError(f"no pre-grasp records at {path} (a corpus directory or a records .npz)")
    recs = load_records(path)
    return recs if object_ids is None else [r for r in recs if r.object_id in set(object_ids)]


@functools.lru_cache(maxsize=1)
def _records_by_object(path: str) -> dict[str, list]:
    out: dict[str, list] = {}
    for r in _records(path, None):
        out.setdefault(r.object_id, []).append(r)
    return out


def object_records(path: str | Path, object_id: str) -> list:
    """The records of one object: its ``<object_id>.npz`` of a corpus directory, or its rows of a
    records npz (the file is read once per process)."""
    path = Path(path)
    if path.is_dir():
        return _records(path, [object_id])
    return list(_records_by_object(str(path)).get(object_id, []))


@dataclass
class RetargetJob:
    """The retarget command's per-object job (picklable): records -> seeds -> ``<out_dir>/<id>.json``."""

    records: str
    cfg: RetargetConfig
    out_dir: str

    def __call__(self, ref: ObjectRef, seed: int) -> dict:
        recs = object_records(self.records, ref.object_id)
        models = retarget_models(self.cfg)
        for side in sorted({r.side for r in recs} & set(models.specs)):
            models.retargeter(side)  # loaded once per process: not part of the per-hand time
        t0 = time.perf_counter()
        seeds = _retarget_all(recs, models, self.cfg, seed)
        seconds = time.perf_counter() - t0
        if not seeds:
            raise SkipObject(f"no pre-grasp records usable for hands {self.cfg.hands} (bimanual={self.cfg.bimanual})")
        # Every seed is written, those passing the seed filter first: `refine init=seeds n_seeds=N`
        # reads the first N (sample N x seed_filter.oversample pre-grasps for N passing ones).
        report = {}
        if self.cfg.seed_filter.enabled:
            res = filter_retargeted(seeds, filter_geometry(ref.load(), hands=self.cfg.hands, device=self.cfg.device),
                                    self.cfg)
            seeds, report = res.seeds, res.report()
        hands = sum(len(s.poses) for s in seeds)
        colliding = count_self_colliding(seeds, models, self.cfg.collision_tol)
        write_json(Path(self.out_dir) / f"{ref.object_id}.json", [s.to_dict() for s in seeds])
        return {"records": hands, "seeds": len(seeds), "seconds": seconds, "colliding": colliding, "filter": report}


def _selected(all_ids: list[str], c: dict) -> tuple[list[str], dict[str, str]]:
    """Objects of the records, narrowed to ``object_ids`` or to the entries of ``object_dir``."""
    from synmandex_envs.objects.source import folder_entries, spread

    ids, skipped = list(all_ids), {}
    if c.get("object_dir"):
        entries = {oid for oid, mesh, _ in folder_entries(c["object_dir"]) if mesh is not None}
        ids = [o for o in ids if o in entries]
    if c.get("object_ids") is not None:
        wanted = [str(o) for o in c["object_ids"]]
        skipped = {o: "no pre-grasp records for this object" for o in wanted if o not in ids}
        return [o for o in wanted if o in ids], skipped
    return spread(ids, c.get("n_objects")), skipped


def main(cfg: Any) -> dict:
    """Entry point; returns the summary dict it also writes to ``<out_dir>/summary.json``."""
    c = plain(cfg)
    rcfg = RetargetConfig.from_dict(c)
    run = RunConfig.from_config(c)
    set_threads(run.threads)
    models = retarget_models(rcfg)  # checks hands; g_psi is trained (and cached) here, before any worker
    object_ids = None if c.get("object_ids") is None else [str(o) for o in c["object_ids"]]
    all_records = _records(c["records"], object_ids)
    records = usable_records(all_records, list(models.specs), rcfg.bimanual)
    if not records:
        raise RetargetCommandError(f"no usable pre-grasp records in {c['records']} for hands {sorted(models.specs)} "
                                   f"(bimanual={rcfg.bimanual}; {len(all_records)} records in all)")
    for side in sorted({r.side for r in records}):
        models.retargeter(side)
    # Every object of the records runs: one without usable records is reported as skipped, with why.
    ids, skipped = _selected(sorted({r.object_id for r in all_records}), c)
    out = Path(c.get("out_dir", "outputs/seeds"))
    out.mkdir(parents=True, exist_ok=True)
    report = run_objects(RetargetJob(str(c["records"]), rcfg, str(out)), [ObjectRef(o, c.get("object_dir")) for o in ids], run,
                         is_done=FilesDone(str(out)), skipped=skipped, desc="retarget")
    res = report.results
    hands_done = sum(r["records"] for r in res.values())
    seconds = sum(r["seconds"] for r in res.values())
    summary: dict[str, Any] = {
        "objects": {o: {"records": r["records"], "seeds": r["seeds"], "filter": r.get("filter", {})}
                    for o, r in res.items()},
        "seed_filter": {k: sum(r.get("filter", {}).get(k, 0) for r in res.values())
                        for k in ("seeds_in", "pass_as_given", "pass", "repaired")},
        "records": hands_done, "seeds": sum(r["seeds"] for r in res.values()), "bimanual": rcfg.bimanual,
        "records_dropped": len(all_records) - len(records), "done_before": len(report.done_before),
        "ms_per_hand": 1000.0 * seconds / hands_done if hands_done else float("nan"),
        "self_collision_rate": sum(r["colliding"] for r in res.values()) / hands_done if hands_done else float("nan"),
        "hands": rcfg.hands, "run": report.to_dict()}
    write_json(out / "summary.json", summary)
    print(f"[retarget] {summary['records']} pre-grasps -> {summary['seeds']} seeds over "
          f"{len(summary['objects'])} objects ({summary['done_before']} done before, {len(report.skipped)} skipped), "
          f"{summary['ms_per_hand']:.1f} ms/hand, self-collision {summary['self_collision_rate']:.3f}; wrote {out}")
    return summary


def as_arrays(path: str | Path) -> dict[str, np.ndarray]:
    """A written ``<object_id>.json`` as arrays per side: ``{side: (positions, quaternions, joints)}``."""
    rows = json.loads(Path(path).read_text())
    out: dict[str, list] = {}
    for r in rows:
        for p in r["poses"]:
            out.setdefault(p["side"], []).append(p)
    return {side: tuple(np.array([p[k] for p in ps]) for k in ("position", "quaternion", "joints"))
            for side, ps in out.items()}
