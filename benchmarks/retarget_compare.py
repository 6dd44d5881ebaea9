"""Retargeting side by side: GeoRT g_psi (+ Eq. 3) vs plain per-frame position retargeting.

    python benchmarks/retarget_compare.py                       # held-out fingertip table, XHand right
    python benchmarks/retarget_compare.py --real-frames none    # g_psi trained on synthesized hands only
    python benchmarks/retarget_compare.py --legacy              # + the v1 tables (all frames, 21 keypoints)

Held-out table (default): g_psi is trained (or loaded from the cache) on synthesized human hands
(:mod:`synmandex_data.retarget.synmotion`) plus the *training* frames of the real human motion
(``../shared/data/human_hand_keypoints_mediapipe_right.npy``, split by
:func:`synmandex_data.retarget.tipmetric.heldout_split`; ``--real-frames none`` uses none of them),
and every method is scored on the held-out frames only, with both metrics: the wrist-fixed fingertip
metric as dex-retargeting measures it (human tips in the MCP wrist frame, rotated into the root frame
by R = [[0,1,0],[1,0,0],[0,0,-1]] and scaled x1.2, wrist fixed: mean / max mm over tips and frames,
frames whose worst tip exceeds 70 mm, self-colliding frames (> 5 mm sphere penetration), batched
frames/s) and the 21-keypoint residual after the best per-frame similarity (mm).

``--legacy`` also prints the first version's tables: residual after the best similarity over all
frames, pinch preservation, self-collision, time per frame and jitter, on the real and on smooth
synthesized motion (note: g_psi has seen the training frames among those).

With ``--objects bottle_000 mug_000 ...`` it also retargets the taxonomy pre-grasp corpus of those
library objects to XHand seeds (left + right) and prints, per object, the time per hand and the
"Retarget-only" quality of the seeds as they are: penetration into the object (robot collision
surface points vs the exact mesh SDF) and self-collision.
"""
from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import torch

from synmandex_data.retarget.compare import compare_methods, format_table, synthesize_human_sequence
from synmandex_data.retarget.geort import GeoRTConfig, find_real_motion, load_motion, load_or_train
from synmandex_data.retarget.heldout import format_rows, heldout_rows
from synmandex_data.retarget.tipmetric import heldout_split
from synmandex_envs.robots.spec import load_builtin


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--specs", nargs="*", default=None, help="built-in hand specs (default xhand_right)")
    ap.add_argument("--real-frames", default="train", choices=["train", "none"],
                    help="real frames g_psi trains on (the held-out frames never)")
    ap.add_argument("--steps", type=int, default=None, help="g_psi training steps (default: GeoRTConfig)")
    ap.add_argument("--score-all", action="store_true",
                    help="with --real-frames none: score every real frame (g_psi has seen none of them)")
    ap.add_argument("--no-position", action="store_true", help="skip the (slow, sequential) position baseline")
    ap.add_argument("--legacy", action="store_true", help="also the v1 tables (all frames, 21 keypoints)")
    ap.add_argument("--frames", type=int, default=0, help="legacy tables: only the first N real frames (0: all)")
    ap.add_argument("--synthetic-frames", type=int, default=300)
    ap.add_argument("--plot", default=None, help="write a PNG of each frame's worst fingertip residual here")
    ap.add_argument("--cache-dir", default=None)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--objects", nargs="*", default=[], help="library object ids: retarget their corpus to seeds")
    ap.add_argument("--skip-motion", action="store_true", help="only the --objects seed check")
    args = ap.parse_args()
    if args.score_all and args.real_frames != "none":
        ap.error("--score-all needs --real-frames none (otherwise g_psi has trained on some of the frames)")
    torch.set_num_threads(args.threads)
    names = args.specs or ["xhand_right"]
    over = {"real_frames": args.real_frames} | ({} if args.steps is None else {"steps": args.steps})
    cfg = GeoRTConfig(**over)
    path = find_real_motion()
    for name in [] if args.skip_motion else names:
        spec = load_builtin(name)
        side = spec.side or "right"
        real = None if path is None else load_motion(path, side=side)
        t0 = time.perf_counter()
        model = load_or_train(spec, cfg, real_motion=real, cache_dir=args.cache_dir)
        last = model.history[-1] if model.history else {}
        print(f"\n== {name}: g_psi ready in {time.perf_counter() - t0:.1f} s "
              f"(trained {last.get('step', -1) + 1} steps in {last.get('seconds', float('nan')):.1f} s; final losses "
              + ", ".join(f"{k}={last[k]:.4g}" for k in ('tip', 'dir', 'cov', 'flat', 'pinch', 'self') if k in last)
              + ")")
        print(f"   config {dataclasses.asdict(cfg)}")
        if real is None:
            print("   (real human motion not found: no held-out table)")
        else:
            train, held = heldout_split(len(real))
            if args.score_all:
                held = np.arange(len(real))
            rows = heldout_rows(real[held], model, include_position=not args.no_position)
            kind = "all real frames, none seen" if args.score_all else "held-out real frames"
            print(format_rows(rows, f"-- {name}: {len(held)} {kind} (g_psi trained on synthesized hands"
                              + (f" + {len(train)} other real frames)" if args.real_frames == "train" else " only)")
                              + f"; fingertip metric: R={model.tipmap.rot.int().tolist()}, x{model.tipmap.scale}, "
                              "wrist fixed; tip mm over tips x frames; >lim: frames with a tip > 70 mm"))
            if args.plot:
                plot_worst(rows, held, args.plot, f"{name}: worst fingertip per held-out frame")
        if args.legacy:
            legacy_tables(name, model, real, args)
    if args.objects:
        seed_check(args.objects, cfg, args.cache_dir)


def plot_worst(rows, frames: np.ndarray, path: str, title: str) -> None:
    """PNG of each held-out frame's worst fingertip residual (mm) per method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 3.6), dpi=110)
    for r in rows:
        ax.plot(np.arange(len(frames)), r.worst_mm, lw=1.1, label=f"{r.tip.method} (mean tip {r.tip.mean_mm:.1f} mm)")
    ax.axhline(70.0, color="k", ls="--", lw=0.8)
    ax.set_xlabel("held-out frame (blocks of 30 consecutive frames, concatenated)")
    ax.set_ylabel("worst fingertip residual (mm)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path)
    print(f"   wrote {path}")


def legacy_tables(name: str, model, real: np.ndarray | None, args) -> None:
    """The first version's tables (all frames; 21-keypoint similarity residual, pinch, jitter)."""
    motions = []
    if real is not None:
        motions.append(("real human motion", real[: args.frames] if args.frames else real))
    if args.synthetic_frames:
        motions.append(("synthesized human motion",
                        synthesize_human_sequence(args.synthetic_frames, model.side, seed=1).numpy()))
    for label, motion in motions:
        rows = compare_methods(np.asarray(motion), model)
        print(format_table(rows, f"-- {name} on {label} ({len(motion)} frames)"))


def seed_check(object_ids: list[str], cfg: GeoRTConfig, cache_dir: str | None) -> None:
    """Corpus pre-grasps -> XHand seeds; print time per hand, penetration and self-collision."""
    from synmandex_data.grasp.sdf import exact_signed_distance_np
    from synmandex_data.human_prior.corpus_config import CorpusConfig
    from synmandex_data.human_prior.synthesize import synthesize_object_with_stats
    from synmandex_data.retarget.seeds import retarget_pregrasps
    from synmandex_data.retarget.selfcollision import SelfCollisionModel
    from synmandex_envs import objects
    from synmandex_envs.robots.kinematics import HandKinematics
    from synmandex_envs.robots.transforms import pose_from_pos_quat

    specs = {s: load_builtin(f"xhand_{s}") for s in ("left", "right")}
    path = find_real_motion()
    models = {s: load_or_train(spec, cfg, None if path is None else load_motion(path, side=s), cache_dir)
              for s, spec in specs.items()}
    kins = {s: models[s].kin for s in specs}
    selfcol = {s: SelfCollisionModel(kins[s]) for s in specs}
    corpus_cfg = CorpusConfig(singles_per_type=3, candidates_per_type=24, pairs_per_role=2, candidates_per_role=12)
    print(f"\n-- Retarget-only XHand seeds from the taxonomy corpus (penetration: collision-surface points vs mesh)")
    print(f"{'object':14s} {'records':>7s} {'seeds':>6s} {'ms/hand':>8s} {'pen-free':>9s} {'pen mm':>7s} "
          f"{'max pen mm':>10s} {'self-coll':>9s}")
    for oid in object_ids:
        asset = objects.get_object(oid)
        recs, _ = synthesize_object_with_stats(asset, corpus_cfg, 0)
        if not recs:
            print(f"{oid:14s} no corpus records")
            continue
        t0 = time.perf_counter()
        seeds = retarget_pregrasps(recs, specs, retargeters=models)
        ms = 1000.0 * (time.perf_counter() - t0) / len(recs)
        pen, coll = [], []
        for hand in (h for s in seeds for h in s.poses):
            root = pose_from_pos_quat(torch.as_tensor(hand.position, dtype=torch.float32)[None],
                                      torch.as_tensor(hand.quaternion, dtype=torch.float32)[None])
            q = torch.as_tensor(hand.joints, dtype=torch.float32)[None]
            with torch.no_grad():
                pts = kins[hand.side].surface_points(q, root)[0].numpy().astype(np.float64)
                coll.append(float(selfcol[hand.side].max_depth(q)[0]))
            sd, _ = exact_signed_distance_np(asset.mesh, pts, require_watertight=False)
            pen.append(max(0.0, -float(sd.min())))
        pen_a = np.array(pen)
        print(f"{oid:14s} {len(recs):7d} {len(seeds):6d} {ms:8.1f} {np.mean(pen_a < 1e-3):9.2f} "
              f"{1000 * pen_a.mean():7.2f} {1000 * pen_a.max():10.2f} {np.mean(np.array(coll) > 0.005):9.2f}")


if __name__ == "__main__":
    main()
