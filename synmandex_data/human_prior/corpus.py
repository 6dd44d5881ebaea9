"""The ``corpus`` command: the taxonomy pre-grasp corpus (:mod:`.synthesize`) over many objects.

Command: ``python -m synmandex_data corpus [n_objects=20] [out_dir=...] [object_dir=PATH]`` (config
``configs/data/corpus.yaml``; objects from the manifest or a mesh folder, run by
:func:`synmandex_data.runner.run_objects`, each with its own seed ``object_seed(seed, object_id)``)
writes ``<out_dir>/<object_id>.npz`` (:func:`records.save_records`, atomic) plus
``<object_id>.json`` (per-object statistics, written last: it marks the object done, so reruns
skip it), and ``summary.json`` (with the objects skipped and why under ``run``). Read the corpus
back with :func:`load_corpus`.
"""
from __future__ import annotations

import functools
import json
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from synmandex_data.human_prior.corpus_config import CorpusConfig, CorpusError
from synmandex_data.human_prior.hand_model import HandModel
from synmandex_data.human_prior.records import HumanPreGrasp, load_records, save_records
from synmandex_data.human_prior.synthesize import synthesize_object_with_stats
from synmandex_data.human_prior.taxonomy import BIMANUAL_ROLES

__all__ = ["CorpusJob", "load_corpus", "summarize", "run_corpus", "main"]


def load_corpus(directory: str | Path, object_ids: Sequence[str] | None = None) -> list[HumanPreGrasp]:
    """All records of a corpus directory (one ``<object_id>.npz`` per object), sorted by object id."""
    directory = Path(directory)
    if not directory.is_dir():
        raise CorpusError(f"corpus directory {directory} does not exist")
    wanted = None if object_ids is None else set(object_ids)
    out: list[HumanPreGrasp] = []
    for p in sorted(directory.glob("*.npz")):
        if p.name.endswith(".tmp.npz") or (wanted is not None and p.stem not in wanted):
            continue
        out.extend(load_records(p))
    return out


def summarize(directory: str | Path) -> dict:
    """Aggregate the per-object ``<id>.json`` statistics of a corpus directory."""
    directory = Path(directory)
    per_type, per_role, per_class = Counter(), Counter(), Counter()
    cand, rej = Counter(), {}
    n_obj, n_rec, secs = 0, 0, []
    for p in sorted(directory.glob("*.json")):
        if p.name == "summary.json":
            continue
        st = json.loads(p.read_text())
        n_obj += 1
        n_rec += st["n_records"]
        per_class[st["class_name"]] += st["n_records"]
        secs.append(st.get("seconds", 0.0))
        for k, v in st["accepted"].items():
            (per_role if k in BIMANUAL_ROLES else per_type)[k] += v
        for k, v in st["candidates"].items():
            cand[k] += v
        for k, reasons in st["rejected"].items():
            agg = rej.setdefault(k, Counter())
            agg.update(reasons)
    rejected = {k: dict(v) for k, v in rej.items()}
    rate = {k: round(sum(rej.get(k, {}).values()) / cand[k], 3) for k in cand if cand[k]}
    return {
        "objects": n_obj, "records": n_rec,
        "records_per_grasp_type": dict(per_type), "pairs_per_role": dict(per_role),
        "records_per_class": dict(per_class), "candidates": dict(cand),
        "rejected": rejected, "rejection_rate": rate,
        "seconds_per_object_mean": round(float(np.mean(secs)), 3) if secs else 0.0,
        "seconds_per_object_max": round(float(np.max(secs)), 3) if secs else 0.0,
    }


@functools.lru_cache(maxsize=2)
def _hand_model(device: str) -> HandModel:
    return HandModel(device=device)


@dataclass
class CorpusJob:
    """The corpus command's per-object job (picklable, see :func:`synmandex_data.runner.run_objects`):
    synthesize one object's records with the runner's per-object seed, write ``<id>.npz`` (when any
    record survives) and then ``<id>.json`` (statistics; marks the object finished)."""

    synth: CorpusConfig
    out_dir: str

    def __call__(self, ref: Any, seed: int) -> int:
        from synmandex_data.runner import write_json

        t0 = time.perf_counter()
        asset = ref.load()
        records, stats = synthesize_object_with_stats(asset, self.synth, np.random.default_rng(seed),
                                                      _hand_model(self.synth.device))
        stats["seconds"] = round(time.perf_counter() - t0, 3)
        out = Path(self.out_dir)
        if records:
            save_records(out / f"{asset.object_id}.npz", records)
        write_json(out / f"{asset.object_id}.json", stats, indent=1, sort_keys=True)  # last: marks it finished
        return len(records)


def run_corpus(cfg: Any) -> dict:
    """Synthesize the corpus described by a ``configs/data/corpus.yaml`` config (a DictConfig or a
    plain dict); returns the summary. Objects: manifest ``split`` / ``n_objects`` / ``object_ids`` or
    a mesh folder ``object_dir`` (:class:`synmandex_data.runner.ObjectSelection`)."""
    from synmandex_data.config import plain
    from synmandex_data.runner import FilesDone, ObjectSelection, RunConfig, run_objects, write_json

    c = plain(cfg)
    synth = CorpusConfig.from_any(c.get("synth") or {})
    out_dir = Path(c.get("out_dir", "outputs/corpus"))
    out_dir.mkdir(parents=True, exist_ok=True)
    refs, skipped = ObjectSelection.from_config(c).resolve()
    report = run_objects(CorpusJob(synth, str(out_dir)), refs, RunConfig.from_config(c), is_done=FilesDone(str(out_dir)),
                         skipped=skipped, desc="corpus")
    summary = summarize(out_dir)
    summary["run"] = report.to_dict()
    write_json(out_dir / "summary.json", summary, indent=1, sort_keys=True)
    print(json.dumps({k: v for k, v in summary.items() if k != "run"}, indent=1), flush=True)
    gal = c.get("gallery")
    if gal and gal.get("enabled", True) and summary["records"]:
        from synmandex_data.human_prior.gallery import write_gallery
        from synmandex_envs.objects.source import load_object

        object_dir = c.get("object_dir")
        path = write_gallery(out_dir, out_dir / gal.get("file", "gallery.png"), per_type=int(gal.get("per_type", 3)),
                             seed=int(c.get("seed", 0)), mesh_of=lambda oid: load_object(oid, object_dir).mesh)
        print(f"gallery: {path}", flush=True)
    return summary


def main(cfg: Any) -> None:
    """``python -m synmandex_data corpus`` entry point."""
    run_corpus(cfg)
