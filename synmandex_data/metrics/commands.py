"""``python -m synmandex_data diversity rows=[<refine tag folder>, ...] anchors_dir=... corpus_dir=...``

Prints and writes the Table 10-style columns (entropy, HMC, DPP, PCD, human-likeness proxy) with
the Table 2 physical columns (FC %, contact %, penetration mm, G1) for each row, one row per refine
result folder (``<refine out_dir>/<tag>``). Config: ``configs/data/diversity.yaml`` (command
options), its ``metrics`` section from ``configs/data/metrics.yaml`` (the hyper-parameters,
:class:`~synmandex_data.metrics.config.DiversityConfig`).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from synmandex_data.config import plain

from .anchors import CorpusReferences, load_seed_anchors
from .config import DiversityConfig, MetricsConfigError
from .evaluate import evaluate_row

__all__ = ["format_table", "main", "run_diversity"]

COLUMNS = (("objects", "objects", "{:d}"), ("candidates", "candidates", "{:d}"), ("fc_pct", "FC %", "{:.1f}"),
           ("contact_pct", "contact %", "{:.1f}"), ("penetration_mm_mean", "pen. mm", "{:.2f}"),
           ("g1_mean", "G1", "{:.4f}"), ("entropy", "entropy", "{:.2f}"), ("hmc", "HMC", "{:.3f}"),
           ("dpp", "DPP", "{:.3f}"), ("pcd", "PCD", "{:.3f}"), ("human_mm", "human mm", "{:.1f}"),
           ("human_mm_admitted", "human mm (adm.)", "{:.1f}"))


def _rows(spec: Any) -> list[tuple[str, str]]:
    """(label, folder) pairs from a list of folders or a {label: folder} mapping."""
    if isinstance(spec, dict):
        return [(str(k), str(v)) for k, v in spec.items()]
    if isinstance(spec, (list, tuple)) and spec:
        return [(Path(str(v)).name, str(v)) for v in spec]
    raise MetricsConfigError("rows must be a non-empty list of refine result folders or a {label: folder} map")


def format_table(summaries: list[dict]) -> str:
    """A markdown table of row summaries (``RowResult.summary`` dicts); missing values print as -."""
    head = "| row | " + " | ".join(name for _, name, _ in COLUMNS) + " |"
    lines = [head, "|" + "---|" * (len(COLUMNS) + 1)]
    for s in summaries:
        cells = []
        for key, _, fmt in COLUMNS:
            v = s.get(key)
            cells.append("-" if v is None else fmt.format(v))
        lines.append(f"| {s['row']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_diversity(c: dict) -> dict:
    """Evaluate every row of the plain command config ``c``; returns {"rows": [...], "config": ...}."""
    cfg = DiversityConfig.from_dict(c.get("metrics"))
    rows = _rows(c.get("rows"))
    for label, folder in rows:
        if not Path(folder).is_dir():
            raise MetricsConfigError(f"row {label!r}: {folder} is not a folder of refine results")
    refs = None
    if c.get("corpus_dir"):
        refs = CorpusReferences(c["corpus_dir"], cfg.human_frame, tuple(c.get("retarget_overrides") or ()))
    if c.get("anchors_dir"):
        anchors_for = lambda oid, hands: load_seed_anchors(c["anchors_dir"], oid)  # noqa: E731
    else:
        anchors_for = None if refs is None else refs.anchors
    surfaces: dict = {}
    summaries, per_object = [], {}
    for label, folder in rows:
        row = evaluate_row(folder, cfg, anchors_for, None if refs is None else refs.records, c.get("object_ids"),
                           label, c.get("sdf"), surfaces)
        summaries.append(row.summary())
        per_object[label] = [{"object_id": o.object_id, "n": o.n, "fc_pct": o.fc_pct, "entropy": o.entropy,
                              "hmc": o.hmc, "dpp": o.dpp, "pcd": o.pcd, "mean_weight": o.mean_weight,
                              "human_mm": None if o.human_m is None else 1e3 * float(o.human_m.mean())}
                             for o in row.objects]
        print(f"[diversity] {label}: {len(row.objects)} objects", flush=True)
    return {"rows": summaries, "per_object": per_object, "config": cfg.to_dict(),
            "anchors_dir": c.get("anchors_dir"), "corpus_dir": c.get("corpus_dir")}


def main(cfg: Any) -> dict:
    """Entry point of ``python -m synmandex_data diversity``: prints the table and writes
    ``<out>.json`` and ``<out>.md`` (``out`` default: ``diversity`` beside the first row's folder)."""
    c = plain(cfg)
    result = run_diversity(c)
    table = format_table(result["rows"])
    print(table, flush=True)
    out = Path(c.get("out") or Path(_rows(c.get("rows"))[0][1]).parent / "diversity")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(result, indent=1, default=float))
    out.with_suffix(".md").write_text(table + "\n")
    print(f"[diversity] wrote {out.with_suffix('.json')} and {out.with_suffix('.md')}", flush=True)
    return result
