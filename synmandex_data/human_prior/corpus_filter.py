"""The ``filter-corpus`` command: keep the corpus records the robot finishes in force closure.

The taxonomy corpus (:mod:`.corpus`) is synthesized from human-hand heuristics and never checked on
the robot. This stage takes each record's human pre-grasp through exactly what the full pipeline
does with a prior sample (``benchmarks/seed_quality.py``'s prior row, ``generate
source=human_prior``): retargeted to the XHand of its side (:func:`~synmandex_data.retarget.commands.retarget_object`,
``configs/data/retarget.yaml``), checked / repaired by the robot seed filter
(:func:`~synmandex_data.retarget.commands.filter_retargeted`) and refined as a given seed
(:func:`~synmandex_data.grasp.refine.refine_object`, ``configs/data/refine.yaml``, no SAPIEN check),
and keeps it when the refined grasp is in force closure (Q1 > ``keep.min_g1``), the seed passed the
filter (``keep.seed_filter``) and refinement moved the palm centre at most ``keep.max_palm_move`` m.

Command: ``python -m synmandex_data filter-corpus corpus=<corpus dir> out_dir=<dir>`` (config
``configs/data/filter-corpus.yaml``). Objects are the corpus's (``<id>.npz``), narrowed by
``object_ids`` / ``n_objects``; an object of the held-out split is refused (:class:`CorpusFilterError`)
so that a prior trained on the output never saw an evaluation object. Run by
:func:`synmandex_data.runner.run_objects` (per-object seed ``object_seed(seed, object_id)``, the rule
refine uses): per object ``<out_dir>/<id>.npz`` (the kept records, unchanged; absent when none is
kept) and then ``<id>.json`` (every record's outcome, written last: it marks the object done, so a
rerun resumes), and ``summary.json`` (kept / total per grasp type, role, side and class; wall time;
objects skipped and why). ``train-prior corpus=<out_dir>`` reads the folder like any corpus.

Re-keeping: ``filter-corpus corpus=<corpus> rekeep_from=<finished out_dir> out_dir=<new dir>
filter.keep.min_g1=...`` refines nothing: it applies ``filter.keep`` (:class:`KeepRule`, through
:func:`outcome_kept`, the rule a full run applies) to the finished run's per-record outcomes and
writes the same three outputs from the original corpus's records (:func:`rekeep_corpus`). Only the
keep rule may differ from the finished run's config (:class:`CorpusFilterError` otherwise).

Frames and units: records are in the object frame (m, rad); outcomes are reported in mm / deg / rad.
"""
from __future__ import annotations

import json
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from synmandex_data.config import known_fields, plain

__all__ = ["CorpusFilterError", "KeepRule", "CorpusFilterConfig", "RecordOutcome", "outcome_kept", "record_outcomes",
           "FilterJob", "summarize_filter", "rekeep_corpus", "filter_corpus", "main"]

PAIR_POLICIES = ("one_hand", "keep", "drop")


class CorpusFilterError(ValueError):
    """A filter-corpus run that cannot start (unknown keys, a held-out object, no corpus)."""


@dataclass
class KeepRule:
    """When a record is kept: its refined grasp has Q1 > ``min_g1`` and the force-closure flag
    (Q1 > 0 is force closure), its seed passed the robot seed filter as given or after repair
    (``seed_filter``; False ignores it), and the refined palm centre is at most ``max_palm_move`` m
    from where the retargeted human pose put it (seed-filter repair and refinement together; None:
    no limit). Default ``min_g1`` 0.02: the prior of the 250-object corpus kept so refines better on all 62
    held-out objects than the one kept at Q1 > 0 (configs/data/filter-corpus.yaml)."""

    min_g1: float = 0.02
    max_palm_move: float | None = None
    seed_filter: bool = True

    @classmethod
    def from_dict(cls, d: dict | None) -> "KeepRule":
        return cls(**known_fields(cls, d, CorpusFilterError, "filter-corpus keep keys"))

    def keeps(self, fc: bool, g1: float, palm_move_m: float, seed_passed: bool) -> bool:
        """Whether one record's outcome (FC flag, G1 = max(Q1, 0), palm move from the human pose m,
        seed filter passed) is kept."""
        if not fc or g1 <= float(self.min_g1):
            return False
        if self.seed_filter and not seed_passed:
            return False
        return self.max_palm_move is None or palm_move_m <= float(self.max_palm_move)


@dataclass
class CorpusFilterConfig:
    """How a record is judged: ``hands`` (side -> built-in XHand spec its record is retargeted to and
    refined with, one hand); ``pairs``: hands of bimanual pairs judged alone like one-hand records
    (``one_hand``), kept untested (``keep``) or dropped (``drop``); ``refine`` / ``retarget``: Hydra
    overrides of ``configs/data/refine.yaml`` / ``retarget.yaml`` (empty: the defaults the full
    pipeline uses); ``keep``: :class:`KeepRule`."""

    hands: dict[str, str] = field(default_factory=lambda: {"left": "xhand_left", "right": "xhand_right"})
    pairs: str = "one_hand"
    refine: list[str] = field(default_factory=list)
    retarget: list[str] = field(default_factory=list)
    keep: KeepRule = field(default_factory=KeepRule)
    device: str = "cpu"

    def __post_init__(self) -> None:
        if self.pairs not in PAIR_POLICIES:
            raise CorpusFilterError(f"pairs must be one of {PAIR_POLICIES}, got {self.pairs!r}")
        bad = set(self.hands) - {"left", "right"}
        if bad:
            raise CorpusFilterError(f"hands keys must be sides (left / right), got {sorted(bad)}")

    @classmethod
    def from_dict(cls, d: dict | None) -> "CorpusFilterConfig":
        d = known_fields(cls, d, CorpusFilterError, "filter-corpus filter keys")
        d["hands"] = {str(k): str(v) for k, v in dict(d.get("hands") or cls().hands).items()}
        d["refine"] = [str(o) for o in d.get("refine") or []]
        d["retarget"] = [str(o) for o in d.get("retarget") or []]
        d["keep"] = KeepRule.from_dict(d.get("keep"))
        return cls(**d)

    def stage_configs(self, side: str):
        """(RefineConfig, RetargetConfig) for ``side``'s hand, composed exactly as
        ``benchmarks/seed_quality.py`` does for its rows (one hand, no SAPIEN check, one Q1 worker)."""
        from synmandex_data.cli import load_config
        from synmandex_data.grasp.refine import RefineConfig
        from synmandex_data.retarget.commands import RetargetConfig

        hand = self.hands[side]
        rc = plain(load_config("refine", [f"hands=[{hand}]", "stability.enabled=false", *self.refine]))
        rt = plain(load_config("retarget", [f"hands=[{hand}]", "bimanual=false", *self.retarget]))
        rcfg = RefineConfig.from_dict(rc)
        rcfg.metrics.workers = 1
        return rcfg, RetargetConfig.from_dict({**rt, "device": self.device})


@dataclass
class RecordOutcome:
    """One corpus record's robot outcome. ``index``: position in its object's npz; labels of the
    record; ``tested``: False for pair hands passed or dropped untested (``pairs`` keep / drop);
    seed filter: ``seed_passed``, ``seed_shift_mm`` (repair applied); refined grasp: ``fc``, ``g1``
    (max(Q1, 0)), ``contact``, ``pen_mm`` (max penetration), ``admitted`` (refine's admission);
    moves from the filtered seed to the refined grasp: ``palm_move_mm`` (palm centre), ``wrist_rot_deg``,
    ``dq_rad`` (mean |joint change|), and ``palm_from_human_mm``: the refined palm centre from the
    retargeted seed's before any repair (what :class:`KeepRule` ``max_palm_move`` bounds); ``kept``."""

    index: int
    side: str
    grasp_type: str
    hand_role: str
    pair_id: int
    tested: bool
    kept: bool
    seed_passed: bool = False
    seed_shift_mm: float = float("nan")
    fc: bool = False
    g1: float = float("nan")
    contact: bool = False
    pen_mm: float = float("nan")
    admitted: bool = False
    palm_move_mm: float = float("nan")
    wrist_rot_deg: float = float("nan")
    dq_rad: float = float("nan")
    palm_from_human_mm: float = float("nan")


def _seed_filter_in_order(seeds: list, geometry: tuple, rtcfg) -> tuple[list, np.ndarray, np.ndarray]:
    """``rtcfg.seed_filter`` on every seed, none dropped: (seeds as repaired, in input order; passed
    (bool per seed); repair shift applied (mm)). The filter returns its seeds passing first
    (``FilterResult.order``); they are put back in input order here. Off: the seeds as given."""
    from synmandex_data.retarget.commands import filter_retargeted

    if not rtcfg.seed_filter.enabled:
        return list(seeds), np.ones(len(seeds), bool), np.zeros(len(seeds))
    res = filter_retargeted(seeds, geometry, rtcfg, None)
    back = np.empty(len(seeds), dtype=int)
    back[res.order] = np.arange(len(seeds))  # input index -> position among the filtered seeds
    return [res.seeds[back[i]] for i in range(len(seeds))], res.passed, res.shift_mm


def _judge_side(asset, records: Sequence, cfg: CorpusFilterConfig, side: str, rng_seed: int) -> list[dict]:
    """Outcome fields (dicts, record order) of one side's records of one object: retarget, seed
    filter (every seed checked and repaired, none dropped), refine as given seeds."""
    from synmandex_data.grasp.init import seed_moves, seeds_to_tensors
    from synmandex_data.grasp.refine import cached_hand_models, object_geometry, refine_object
    from synmandex_data.records import RobotSeed
    from synmandex_data.retarget.commands import retarget_models, retarget_object

    rcfg, rtcfg = cfg.stage_configs(side)
    models = cached_hand_models(rcfg.hands, cfg.device)
    device = torch.device(cfg.device)
    seeds = retarget_object(records, retarget_models(rtcfg), rtcfg, rng_seed)  # one seed per record, in order
    if len(seeds) != len(records):
        raise CorpusFilterError(f"{asset.object_id}: {len(records)} {side} records gave {len(seeds)} seeds")
    human = seeds_to_tensors(list(seeds), models)  # the robot hand at the human pose, before any repair
    obj = object_geometry(asset, rcfg, device)
    seeds, passed, shift = _seed_filter_in_order(seeds, (obj, models), rtcfg)
    out = refine_object(asset, models, rcfg, device, seeds=list(seeds), rng_seed=rng_seed, obj=obj)
    final = seeds_to_tensors([RobotSeed(g.poses, g.provenance) for g in out.grasps], models)
    start = seeds_to_tensors(list(seeds), models)
    mv = seed_moves(models[side], start[side], final[side])
    from_human_mm = seed_moves(models[side], human[side], final[side])["dpos_mm"]
    rows = []
    for i, g in enumerate(out.grasps):
        m = g.metrics
        rows.append({"seed_passed": bool(passed[i]), "seed_shift_mm": float(shift[i]), "fc": bool(m.force_closure),
                     "g1": max(float(m.q1), 0.0), "contact": bool(m.contact_success),
                     "pen_mm": 1e3 * float(m.max_penetration_m), "admitted": bool(g.admitted),
                     "palm_move_mm": float(mv["dpos_mm"][i]), "wrist_rot_deg": float(mv["drot_deg"][i]),
                     "dq_rad": float(mv["dq_rad"][i]), "palm_from_human_mm": float(from_human_mm[i])})
    return rows


def outcome_kept(cfg: CorpusFilterConfig, side: str, pair_id: int, judged: dict | None) -> bool:
    """Whether a record is kept: ``judged`` (its tested outcome fields, :class:`RecordOutcome` names)
    under ``cfg.keep``; None (untested: a pair hand under ``pairs`` keep / drop, or a side without a
    hand) kept only when it is a pair hand of a hand side under ``pairs=keep``."""
    if judged is None:
        return side in cfg.hands and pair_id >= 0 and cfg.pairs == "keep"
    move = judged.get("palm_from_human_mm")
    if cfg.keep.max_palm_move is not None and (move is None or not np.isfinite(move)):
        raise CorpusFilterError("keep.max_palm_move needs palm_from_human_mm, which this outcome lacks "
                                "(an outcome file from before the figure existed)")
    return cfg.keep.keeps(judged["fc"], judged["g1"], 1e-3 * float(move if move is not None else np.nan),
                          judged["seed_passed"])


def record_outcomes(asset, records: Sequence, cfg: CorpusFilterConfig, rng_seed: int) -> list[RecordOutcome]:
    """Every record of one object (``asset``, object frame) judged on the robot (see the module
    docstring), in record order. Records of a side without a hand in ``cfg.hands`` are dropped untested."""
    outcomes: list[RecordOutcome | None] = [None] * len(records)
    for side in sorted({r.side for r in records}):
        idx = [i for i, r in enumerate(records) if r.side == side]
        test = [i for i in idx if side in cfg.hands and (records[i].pair_id < 0 or cfg.pairs == "one_hand")]
        fields = _judge_side(asset, [records[i] for i in test], cfg, side, rng_seed) if test else []
        judged = dict(zip(test, fields))
        for i in idx:
            r = records[i]
            base = dict(index=i, side=r.side, grasp_type=r.grasp_type, hand_role=r.hand_role, pair_id=int(r.pair_id))
            if i in judged:
                f = judged[i]
                outcomes[i] = RecordOutcome(**base, tested=True, kept=outcome_kept(cfg, side, r.pair_id, f), **f)
            else:  # a pair hand under pairs=keep / drop, or a side without a hand
                outcomes[i] = RecordOutcome(**base, tested=False, kept=outcome_kept(cfg, side, r.pair_id, None))
    return [o for o in outcomes if o is not None]


@dataclass
class FilterJob:
    """filter-corpus's per-object job (picklable, :func:`synmandex_data.runner.run_objects`): judge the
    object's records of ``<corpus>/<id>.npz``, write the kept ones to ``<out_dir>/<id>.npz`` (when
    any) and then the outcomes to ``<out_dir>/<id>.json`` (marks the object done). Returns
    (records, kept)."""

    corpus: str
    out_dir: str
    cfg: CorpusFilterConfig

    def __call__(self, ref: Any, seed: int) -> tuple[int, int]:
        from synmandex_data.runner import SkipObject, write_json

        from .records import load_records, save_records

        path = Path(self.corpus) / f"{ref.object_id}.npz"
        if not path.is_file():
            raise SkipObject(f"no corpus records ({path})")
        t0 = time.perf_counter()
        asset = ref.load()
        records = load_records(path)
        outcomes = record_outcomes(asset, records, self.cfg, seed)
        kept = [r for r, o in zip(records, outcomes) if o.kept]
        out = Path(self.out_dir)
        if kept:
            save_records(out / f"{ref.object_id}.npz", kept)
        write_json(out / f"{ref.object_id}.json", {
            "object_id": ref.object_id, "class_name": asset.class_name, "records": len(records), "kept": len(kept),
            "seconds": round(time.perf_counter() - t0, 3), "outcomes": [asdict(o) for o in outcomes]}, indent=1)
        return len(records), len(kept)


def _share(c_kept: Counter, c_all: Counter) -> dict[str, list]:
    """key -> [kept, total, kept %]."""
    return {k: [c_kept[k], n, round(100.0 * c_kept[k] / n, 1)] for k, n in sorted(c_all.items())}


def summarize_filter(out_dir: str | Path) -> dict:
    """Kept / total records per grasp type, hand role, side and class, and over all; the mean of the
    outcome figures over tested records (kept and all); seconds per object (mean, sum)."""
    per: dict[str, tuple[Counter, Counter]] = {k: (Counter(), Counter()) for k in ("grasp_type", "hand_role", "side",
                                                                                    "class_name")}
    tested, kept_rows, secs, n_obj = [], [], [], 0
    for p in sorted(Path(out_dir).glob("*.json")):
        if p.name == "summary.json":
            continue
        st = json.loads(p.read_text())
        n_obj += 1
        secs.append(float(st["seconds"]))
        for o in st["outcomes"]:
            o = {**o, "class_name": st["class_name"]}
            for k, (ck, ca) in per.items():
                ca[o[k]] += 1
                ck[o[k]] += int(o["kept"])
            if o["tested"]:
                tested.append(o)
            if o["kept"]:
                kept_rows.append(o)

    def means(rows: list[dict]) -> dict[str, float]:
        keys = ("fc", "g1", "contact", "pen_mm", "seed_passed", "seed_shift_mm", "palm_move_mm", "palm_from_human_mm",
                "wrist_rot_deg", "dq_rad")
        # Outcome files from before a figure existed lack it: each mean is over the rows that have it.
        vals = {k: [float(r[k]) for r in rows if k in r] for k in keys}
        return {k: round(float(np.mean(v)), 4) for k, v in vals.items() if v}

    total = sum(per["side"][1].values())
    return {"objects": n_obj, "records": total, "kept": sum(per["side"][0].values()), "tested": len(tested),
            **{f"per_{k}": _share(ck, ca) for k, (ck, ca) in per.items()},
            "mean_tested": means(tested), "mean_kept": means(kept_rows),
            "seconds_per_object_mean": round(float(np.mean(secs)), 3) if secs else 0.0,
            "seconds_total": round(float(np.sum(secs)), 1)}


def _heldout_ids() -> set[str]:
    from synmandex_envs.objects.source import select_objects

    return set(select_objects("heldout")[0])


def _rekeep_object(corpus: Path, src: Path, out: Path, cfg: CorpusFilterConfig, object_id: str) -> tuple[int, int]:
    """One object of :func:`rekeep_corpus`: ``<src>/<id>.json``'s outcomes judged again under
    ``cfg`` and the kept records of ``<corpus>/<id>.npz`` written to ``<out>/<id>.npz`` (when any),
    then the outcomes with the new flags to ``<out>/<id>.json``. Returns (records, kept)."""
    from synmandex_data.runner import write_json

    from .records import load_records, save_records

    st = json.loads((src / f"{object_id}.json").read_text())
    records = load_records(corpus / f"{object_id}.npz")
    outcomes = st["outcomes"]
    if len(records) != len(outcomes) or any(o["index"] != i or o["grasp_type"] != r.grasp_type or o["side"] != r.side
                                            for i, (r, o) in enumerate(zip(records, outcomes))):
        raise CorpusFilterError(f"{object_id}: the outcomes in {src} are not of the records in {corpus}")
    for o in outcomes:
        o["kept"] = outcome_kept(cfg, o["side"], int(o["pair_id"]), o if o["tested"] else None)
    kept = [r for r, o in zip(records, outcomes) if o["kept"]]
    (out / f"{object_id}.npz").unlink(missing_ok=True)
    if kept:
        save_records(out / f"{object_id}.npz", kept)
    write_json(out / f"{object_id}.json", {**st, "kept": len(kept), "rekept_from": str(src)}, indent=1)
    return len(records), len(kept)


def rekeep_corpus(corpus: Path, src: Path, out: Path, cfg: CorpusFilterConfig, ids: Sequence[str]) -> dict:
    """Re-keep a finished filter run ``src`` under ``cfg.keep`` without refining: per object of
    ``ids`` that ``src`` finished (``<id>.json``), :func:`_rekeep_object`; then ``summary.json``.
    ``cfg`` must equal the finished run's config but for ``keep``; ``out`` must not be ``src``."""
    from synmandex_data.runner import write_json

    if not (src / "summary.json").is_file():
        raise CorpusFilterError(f"rekeep_from {src} holds no summary.json (not a finished filter-corpus run)")
    if out.resolve() == src.resolve():
        raise CorpusFilterError("out_dir must differ from rekeep_from (the finished run's outcomes would be rewritten)")
    old = json.loads((src / "summary.json").read_text())["config"]
    new = asdict(cfg)
    diff = sorted(k for k in set(old) | set(new) if k != "keep" and old.get(k) != new.get(k))
    if diff:
        raise CorpusFilterError(f"rekeep changes only filter.keep; {diff} differ from the run in {src}: refilter instead")
    out.mkdir(parents=True, exist_ok=True)
    done = [o for o in ids if (src / f"{o}.json").is_file()]
    t0 = time.perf_counter()
    for o in done:
        _rekeep_object(corpus, src, out, cfg, o)
    summary = summarize_filter(out)
    summary.update(config=new, corpus=str(corpus), rekeep_from=str(src), rekeep_seconds=round(time.perf_counter() - t0, 2),
                   not_in_rekeep_from=sorted(set(ids) - set(done)))
    write_json(out / "summary.json", summary, indent=1, sort_keys=True)
    print(json.dumps({k: v for k, v in summary.items() if k not in {"per_class_name", "not_in_rekeep_from"}}, indent=1),
          flush=True)
    return summary


def filter_corpus(cfg: Any) -> dict:
    """Run the filter over a corpus (a ``configs/data/filter-corpus.yaml`` config, DictConfig or
    plain dict), or with ``rekeep_from`` re-keep a finished run (:func:`rekeep_corpus`); returns the
    summary (also ``<out_dir>/summary.json``)."""
    from synmandex_data.runner import FilesDone, ObjectSelection, RunConfig, run_objects, write_json

    c = plain(cfg)
    corpus = Path(str(c["corpus"]))
    if not corpus.is_dir():
        raise CorpusFilterError(f"corpus directory {corpus} does not exist")
    fcfg = CorpusFilterConfig.from_dict(c.get("filter"))
    ids = sorted(p.stem for p in corpus.glob("*.npz") if not p.name.endswith(".tmp.npz"))
    if c.get("object_ids"):
        ids = [o for o in ids if o in {str(x) for x in c["object_ids"]}]
    elif c.get("n_objects") is not None:
        from synmandex_envs.objects.source import spread

        ids = spread(ids, int(c["n_objects"]))
    leak = sorted(set(ids) & _heldout_ids()) if c.get("object_dir") is None else []
    if leak and not c.get("allow_heldout", False):
        raise CorpusFilterError(f"corpus {corpus} holds held-out objects {leak[:5]}{'...' if len(leak) > 5 else ''}: "
                                "a prior trained on the filtered corpus would see evaluation objects")
    out = Path(str(c["out_dir"]))
    if c.get("rekeep_from"):
        return rekeep_corpus(corpus, Path(str(c["rekeep_from"])), out, fcfg, ids)
    out.mkdir(parents=True, exist_ok=True)
    refs, skipped = ObjectSelection.from_config({"object_ids": ids, "object_dir": c.get("object_dir")}).resolve()
    report = run_objects(FilterJob(str(corpus), str(out), fcfg), refs, RunConfig.from_config(c),
                         is_done=FilesDone(str(out)), skipped=skipped, desc="filter-corpus")
    summary = summarize_filter(out)
    summary["config"] = asdict(fcfg)
    summary["corpus"] = str(corpus)
    summary["run"] = report.to_dict()
    write_json(out / "summary.json", summary, indent=1, sort_keys=True)
    print(json.dumps({k: v for k, v in summary.items() if k not in {"run", "per_class_name"}}, indent=1), flush=True)
    return summary


def main(cfg: Any) -> None:
    """``python -m synmandex_data filter-corpus`` entry point."""
    filter_corpus(cfg)
