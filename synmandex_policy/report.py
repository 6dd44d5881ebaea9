"""Evaluation reports: per-object and overall success %, L2 action error, drift; JSON, markdown, PNG strips."""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from synmandex_policy.rollout import EpisodeResult


def _mean(values: Sequence[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.mean(kept)) if kept else None


def _row(name: str, results: Sequence[EpisodeResult]) -> dict[str, Any]:
    n = len(results)
    wins = sum(r.success for r in results)
    return {"object_id": name, "episodes": n, "successes": wins, "success_pct": 100.0 * wins / n if n else None,
            "avg_l2_rad": _mean([r.l2_action_rad for r in results]), "drift_rad": _mean([r.drift_rad for r in results]),
            "avg_steps": float(np.mean([r.steps for r in results])) if n else None,
            "max_lift_m": max((r.max_lift_m for r in results), default=None)}


def summarize(results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """``{"overall": row, "per_object": [rows], "episodes": [...]}`` (episode records without frames).

    Overall success % pools episodes; L2 and drift average over episodes that had a demo."""
    by_object: dict[str, list[EpisodeResult]] = {}
    for r in results:
        by_object.setdefault(r.object_id, []).append(r)
    episodes = [{k: v for k, v in asdict(r).items() if k != "frames"} for r in results]
    return {"overall": _row("overall", results), "per_object": [_row(o, rs) for o, rs in by_object.items()],
            "episodes": episodes}


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "-"
    return f"{v:.{digits}f}" if isinstance(v, float) else str(v)


def markdown(report: dict[str, Any]) -> str:
    """The report as markdown: overall rows (closed loop, open loop) and the per-object table."""
    cfg = report["config"]
    where = f"objects of {cfg['object_dir']}" if cfg.get("object_dir") else f"{cfg['split']} split"
    lines = [f"# Evaluation: policy `{report['policy']}` ({where})", "",
             f"checkpoint `{report['config']['checkpoint']}`, trained epochs {report.get('trained_epochs')}, weights {report.get('weights', 'raw')}, "
             f"execute {report['config']['execute_steps']} of each 16-step chunk, max {report['config']['max_steps']} "
             f"steps", "", "| protocol | episodes | success % | avg L2 (rad) | drift (rad) |", "|---|---|---|---|---|"]
    for key, label in (("closed_loop", "closed loop (receding horizon)"), ("open_loop", "open-loop demo replay")):
        if key in report:
            o = report[key]["overall"]
            lines.append(f"| {label} | {o['episodes']} | {_fmt(o['success_pct'], 1)} | {_fmt(o['avg_l2_rad'])} | "
                         f"{_fmt(o['drift_rad'])} |")
    key = "closed_loop" if "closed_loop" in report else "open_loop"
    lines += ["", f"## Per object ({key.replace('_', ' ')})", "", "| object | episodes | success % | avg L2 (rad) | "
              "drift (rad) | max lift (m) |", "|---|---|---|---|---|---|"]
    for r in report[key]["per_object"]:
        lines.append(f"| {r['object_id']} | {r['episodes']} | {_fmt(r['success_pct'], 1)} | {_fmt(r['avg_l2_rad'])} | "
                     f"{_fmt(r['drift_rad'])} | {_fmt(r['max_lift_m'])} |")
    if report.get("strips"):
        lines += ["", "## Frame strips", ""] + [f"- `{p}`" for p in report["strips"]]
    return "\n".join(lines) + "\n"


def frame_strip(frames: Sequence[np.ndarray], title: str, path: Path, max_frames: int = 8,
                height: int = 200) -> Path:
    """Up to ``max_frames`` evenly spaced frames side by side, titled, saved as PNG."""
    from PIL import Image, ImageDraw

    idx = np.unique(np.linspace(0, len(frames) - 1, min(max_frames, len(frames))).round().astype(int))
    tiles = []
    for i in idx:
        img = Image.fromarray(np.asarray(frames[i], dtype=np.uint8))
        tiles.append(img.resize((int(img.width * height / img.height), height)))
    strip = Image.new("RGB", (sum(t.width for t in tiles), height + 22), "white")
    x = 0
    for t in tiles:
        strip.paste(t, (x, 22))
        x += t.width
    ImageDraw.Draw(strip).text((6, 4), title, fill=(0, 0, 0))
    path.parent.mkdir(parents=True, exist_ok=True)
    strip.save(path)
    return path


def write_strips(results: Sequence[EpisodeResult], out_dir: Path, count: int) -> list[str]:
    """Strips of up to ``count`` successful and ``count`` failed episodes that recorded frames."""
    paths, kept = [], {True: 0, False: 0}
    for k, r in enumerate(results):
        if not r.frames or kept[r.success] >= count:
            continue
        kept[r.success] += 1
        label = "success" if r.success else "failure"
        title = f"{r.object_id}  yaw {r.object_yaw:+.2f} rad  {label} after {r.steps} steps  max lift {r.max_lift_m:.3f} m"
        paths.append(str(frame_strip(r.frames, title, out_dir / f"strip_{k:03d}_{r.object_id}_{label}.png")))
    return paths


def write_reports(report: dict[str, Any], episodes: dict[str, list[EpisodeResult]], out_dir: Path,
                  strips: int) -> dict[str, Any]:
    """Write ``eval.json``, ``eval.md`` and strips; print the markdown; return the report (with paths)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    shown = episodes["closed_loop"] if "closed_loop" in episodes else episodes["open_loop"]
    report["strips"] = write_strips(shown, out_dir / "strips", strips)
    text = markdown(report)
    (out_dir / "eval.json").write_text(json.dumps(report, indent=2))
    (out_dir / "eval.md").write_text(text)
    print(text, flush=True)
    return report
