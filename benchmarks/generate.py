"""Generator throughput: objects per hour, admitted episodes per hour, time per stage, peak memory.

Runs ``python -m synmandex_data generate`` in-process (fresh output folder, so nothing is skipped)
on the given objects with the given overrides, and prints the figures from its summary:

    python benchmarks/generate.py [--workers 2] [--objects can_000,apple_000,...] [key=value ...]

Per-stage seconds are summed over objects inside the jobs (seeds, refine, IK, execute = planning +
rollouts + local IK); with several workers they add up to more than the wall time. Peak memory is
the largest resident set of this process and of its worker processes (``ru_maxrss``).
Target (issue 9): >= 500 admitted episodes per hour on 2 cores.
"""
from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DEFAULT_OBJECTS = "can_000,apple_000,box_000,mug_000"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", default=DEFAULT_OBJECTS, help="comma-separated manifest ids")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("overrides", nargs="*", help="Hydra overrides of configs/data/generate.yaml")
    args = ap.parse_args()

    import torch

    from synmandex_data.cli import load_config
    from synmandex_data.pipeline import main as generate

    with tempfile.TemporaryDirectory() as tmp:
        cfg = load_config("generate", [f"out_dir={tmp}/out", f"objects.object_ids=[{args.objects}]",
                                       f"workers={args.workers}", "strips=0", *args.overrides])
        t0 = time.perf_counter()
        summary = generate(cfg)
        wall = time.perf_counter() - t0
    n_obj = summary["objects"]
    eps = summary["episodes"]
    funnel = summary["funnel"]
    stages = summary["stage_seconds"]
    rss_self = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    rss_children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    device = "cuda" if torch.cuda.is_available() else "cpu"
    print(f"generate benchmark: {n_obj} objects, workers={args.workers}, device={device}, overrides={args.overrides}")
    print(f"wall time                 {wall:8.1f} s (dataset build and summary included)")
    print(f"objects per hour          {3600 * n_obj / wall:8.1f}")
    print(f"admitted episodes         {eps:8d}  of {funnel['counts']['candidates']} candidates, "
          f"{funnel['counts']['executed']} executed")
    print(f"admitted episodes / hour  {3600 * eps / wall:8.1f}   (target >= 500 on 2 cores)")
    total = sum(v for k, v in stages.items() if k != "object_s") or 1.0
    for k, v in sorted(stages.items()):
        if k != "object_s":
            print(f"  {k:22s} {v:8.1f} s  ({100 * v / total:4.1f} % of stage time)")
    print(f"peak RSS                  {rss_self:8.0f} MiB (main), {rss_children:.0f} MiB (largest worker)")


if __name__ == "__main__":
    main()
