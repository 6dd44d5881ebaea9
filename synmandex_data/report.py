"""The generator's run summary: the admission funnel (JSON + markdown + PNG) and frame strips.

Funnel stages, each counted over ALL candidates and cumulative (a candidate counts at a stage only
when it passed every earlier one): ``candidates`` -> ``contact`` (>= 3 active contact regions) ->
``fc`` (every static check of refinement: table, penetration, self-collision, contacts, force
closure) -> ``floating`` (SAPIEN floating-hand check, when enabled; otherwise equal to ``fc``) ->
``executed`` (sent to IK: all of them unless ``max_rollouts`` caps the per-object count) -> ``ik``
(IK valid) -> ``lift`` (Eq. 8: admitted into the dataset) -> ``held`` (still held at the end).
Rates are percentages of all candidates; the ``*_of_executed`` rates divide by the executed count,
which is what a capped run can measure for IK and lift.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

FUNNEL = ("candidates", "contact", "fc", "floating", "executed", "ik", "lift", "held")


def candidate_stage_flags(row: dict) -> dict[str, bool]:
    """Per-candidate booleans of each funnel stage from a candidate row of a generate shard."""
    flags = {"candidates": True, "contact": bool(row.get("contact", False)), "fc": row.get("refine_failure") is None}
    flags["floating"] = flags["fc"] and row.get("floating_failure") is None
    flags["executed"] = flags["floating"] and bool(row.get("executed", False))
    flags["ik"] = flags["executed"] and row.get("ik_failure") is None
    flags["lift"] = flags["ik"] and bool(row.get("admitted", False))
    flags["held"] = flags["lift"] and bool(row.get("held_at_end", False))
    flags["contact"] = flags["contact"] or flags["fc"]
    return flags


def funnel_counts(rows: list[dict]) -> dict:
    """Stage counts, % of candidates, and IK / lift / held rates among executed candidates; plus the
    count of every failure label (first failed check of each candidate)."""
    counts = {k: 0 for k in FUNNEL}
    failures: dict[str, int] = {}
    for row in rows:
        for k, v in candidate_stage_flags(row).items():
            counts[k] += int(v)
        label = (row.get("refine_failure") or row.get("floating_failure") or row.get("ik_failure")
                 or row.get("rollout_failure") or ("admitted" if row.get("admitted") else "not_executed"))
        failures[label] = failures.get(label, 0) + 1
    n = max(counts["candidates"], 1)
    ex = max(counts["executed"], 1)
    return {"counts": counts, "pct": {k: 100.0 * v / n for k, v in counts.items()},
            "ik_pct_of_executed": 100.0 * counts["ik"] / ex, "lift_pct_of_executed": 100.0 * counts["lift"] / ex,
            "held_pct_of_executed": 100.0 * counts["held"] / ex, "failures": dict(sorted(failures.items()))}


def _ik_residuals(ex: list[dict], prefix: str) -> dict:
    pos = [v for r in ex for v in r["ik"]["wrist_pos_err"].values() if v is not None]
    rot = [v for r in ex for v in r["ik"]["wrist_rot_err"].values() if v is not None]
    kpt = [r["ik"]["keypoint_err"] for r in ex if r["ik"].get("keypoint_err") is not None]
    mean = (lambda x, k: float(k * np.mean(x)) if x else None)  # noqa: E731
    return {f"{prefix}wrist_err_cm": mean(pos, 100.0), f"{prefix}wrist_err_deg": mean(rot, 180.0 / np.pi),
            f"{prefix}keypoint_err_cm": mean(kpt, 100.0)}


def ik_table_row(rows: list[dict]) -> dict:
    """The Table 12 columns over the executed candidates: terminal wrist error (cm / deg, mean over
    hands) and keypoint error (cm), over all executed candidates and over the IK-valid ones
    (``valid_*``), IK valid %, lift %, IK seconds per candidate."""
    ex = [r for r in rows if r.get("executed") and r.get("ik")]
    if not ex:
        return {"executed": 0}
    valid = [r for r in ex if r.get("ik_failure") is None]
    sec = [r["ik"]["seconds"] for r in ex if r["ik"].get("seconds") is not None]
    return {"executed": len(ex), **_ik_residuals(ex, ""), **_ik_residuals(valid, "valid_"),
            "ik_valid_pct": float(100.0 * len(valid) / len(ex)),
            "lift_pct": float(100.0 * np.mean([bool(r.get("admitted")) for r in ex])),
            "ik_seconds_per_candidate": float(np.mean(sec)) if sec else None}


def funnel_markdown(title: str, funnel: dict, extra_lines: list[str] | None = None) -> str:
    c, p = funnel["counts"], funnel["pct"]
    lines = [f"## {title}", "", "| stage | count | % of candidates |", "|---|---|---|"]
    lines += [f"| {k} | {c[k]} | {p[k]:.1f} |" for k in FUNNEL]
    lines += ["", f"Of executed candidates: IK valid {funnel['ik_pct_of_executed']:.1f} %, "
              f"lift {funnel['lift_pct_of_executed']:.1f} %, held at end {funnel['held_pct_of_executed']:.1f} %.", "",
              "| outcome (first failed check) | count |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in funnel["failures"].items()]
    return "\n".join(lines + (extra_lines or [])) + "\n"


def funnel_png(funnel: dict, path: str | Path, title: str) -> Path:
    """Bar chart of the funnel counts (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = funnel["counts"]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    bars = ax.bar(list(FUNNEL), [c[k] for k in FUNNEL], color="#3b7dd8")
    for b, k in zip(bars, FUNNEL):
        ax.text(b.get_x() + b.get_width() / 2, b.get_height(), f"{funnel['pct'][k]:.0f}%", ha="center", va="bottom",
                fontsize=8)
    ax.set_ylabel("candidates")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def frame_strip(images: list[np.ndarray], labels: list[str], path: str | Path) -> Path:
    """Save RGB frames (H, W, 3 uint8) side by side with a label under each (PNG)."""
    from PIL import Image, ImageDraw

    if not images:
        raise ValueError("frame_strip needs at least one image")
    h, w = images[0].shape[:2]
    strip = Image.new("RGB", (w * len(images), h + 16), "white")
    draw = ImageDraw.Draw(strip)
    for i, (img, label) in enumerate(zip(images, labels)):
        strip.paste(Image.fromarray(np.asarray(img, dtype=np.uint8)[..., :3]), (i * w, 0))
        draw.text((i * w + 4, h + 2), label, fill="black")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    strip.save(path)
    return path


def write_summary(out_dir: str | Path, title: str, rows: list[dict], extra: dict | None = None) -> dict:
    """``summary.json`` / ``summary.md`` / ``funnel.png`` in ``out_dir`` from all candidate rows."""
    from synmandex_envs.runtime import atomic_write

    out_dir = Path(out_dir)
    funnel = funnel_counts(rows)
    ik = ik_table_row(rows)
    summary = {"title": title, "funnel": funnel, "ik_table": ik, **(extra or {})}
    extra_lines = [""] + [f"- {k}: {v}" for k, v in (extra or {}).items() if not isinstance(v, (dict, list))]
    atomic_write(out_dir / "summary.json", json.dumps(summary, indent=2))
    if ik.get("executed"):
        extra_lines += ["", "IK over executed candidates (Table 12 columns): " + ", ".join(
            f"{k} {v:.2f}" if isinstance(v, float) else f"{k} {v}" for k, v in ik.items())]
    atomic_write(out_dir / "summary.md", funnel_markdown(title, funnel, extra_lines))
    funnel_png(funnel, out_dir / "funnel.png", title)
    return summary
