"""Speed and quality of the batched arm-hand IK (``synmandex_data.execute.ik``) on this machine.

Targets: palm-down hand root poses (fingers +x) with the palm centre drawn uniformly in
x in [-0.1, 0.1], |y| in [0.02, 0.3] (each hand on its own side), z in [0.05, 0.3] m -- the reach
region of ``synmandex_envs.robots.bimanual`` -- hands at the XHand open pose; half of the keyframes
unimanual (right), half bimanual (left + right at mirrored y). Each variant is run once to warm up
(kinematic models are built and cached), then ``--repeats`` times over the same keyframes in ONE
batched call; the median wall time divided by the keyframe count is reported.

    python benchmarks/ik.py [--keyframes 8] [--seeds 240] [--threads 1] [--dtype float64] [--device cpu] [--repeats 3]
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from synmandex_data.execute.ik import HandTarget, IKConfig, solve_ik_batch
from synmandex_envs.robots.bimanual import hand_spec

PALM_DOWN = {"right": np.array([[0, 0, -1], [1, 0, 0], [0, -1, 0]], float),
             "left": np.array([[0, 0, -1], [-1, 0, 0], [0, 1, 0]], float)}
PALM_CENTRE = np.array([0.0, 0.0, 0.06])  # m, in the hand root frame (mid-palm)


def palm_down_target(side: str, centre: np.ndarray) -> HandTarget:
    pose = np.eye(4)
    pose[:3, :3] = PALM_DOWN[side]
    pose[:3, 3] = centre + PALM_DOWN[side] @ PALM_CENTRE
    return HandTarget(side, pose, hand_spec(side).open_pose_vector())


def keyframes(n: int, seed: int) -> list[list[HandTarget]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        x, y, z = rng.uniform(-0.1, 0.1), rng.uniform(0.02, 0.3), rng.uniform(0.05, 0.3)
        right = palm_down_target("right", np.array([x, -y, z]))
        out.append([right] if i % 2 == 0 else [palm_down_target("left", np.array([x, y, z])), right])
    return out


def run(variant: str, kfs, args) -> dict:
    cfg = IKConfig(variant=variant, num_seeds=args.seeds, dtype=args.dtype)
    solve_ik_batch(kfs, cfg=cfg, device=args.device, seed=0)  # warm-up: builds the models
    times, sols = [], None
    for r in range(args.repeats):
        start = time.perf_counter()
        sols = solve_ik_batch(kfs, cfg=cfg, device=args.device, seed=r)
        times.append(time.perf_counter() - start)
    ok = [s for s in sols if s.valid]
    pos = [v for s in ok for v in s.wrist_pos_err.values()]
    rot = [v for s in ok for v in s.wrist_rot_err.values()]
    margins = IKConfig().margins.as_dict()
    fails = [f"{s.failure.value}({','.join(k for k, v in s.clearances.items() if v < margins[k]) or 'residual'})"
             for s in sols if not s.valid]
    return dict(variant=variant, s_per_kf=statistics.median(times) / len(kfs), valid=100.0 * len(ok) / len(kfs),
                pos_mm=1e3 * float(np.mean(pos)) if ok else float("nan"),
                rot_deg=float(np.rad2deg(np.mean(rot))) if ok else float("nan"),
                kpt_mm=1e3 * float(np.mean([s.keypoint_err for s in ok])) if ok else float("nan"), fails=fails,
                seeds=sorted({s.seed_kind for s in sols}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keyframes", type=int, default=8)
    ap.add_argument("--seeds", type=int, default=240)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--dtype", default="float64", choices=("float32", "float64"))
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0, help="target sampling seed")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    kfs = keyframes(args.keyframes, args.seed)
    print(f"{args.keyframes} keyframes ({sum(len(k) == 2 for k in kfs)} bimanual), {args.seeds} seeds, "
          f"{args.dtype}, device {args.device}, {args.threads} thread(s)")
    for variant in ("wrist_only", "full"):
        r = run(variant, kfs, args)
        print(f"{r['variant']:>10}: {r['s_per_kf']:.3f} s/keyframe  valid {r['valid']:.0f} %  over valid: wrist err "
              f"{r['pos_mm']:.3f} mm / {r['rot_deg']:.3f} deg, keypoint err {r['kpt_mm']:.2f} mm;  "
              f"failures {r['fails']}  chosen seeds {r['seeds']}")


if __name__ == "__main__":
    main()
