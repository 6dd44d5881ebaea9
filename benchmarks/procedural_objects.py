"""Generation time of the procedural object library (``synmandex_envs.objects.procedural``).

For each of the 25 classes, ``procedural.generate`` is timed on ``--runs`` seeds; prints the median
and the maximum seconds per mesh per class, and the median over all meshes against the 0.5 s per
mesh budget the manifest build assumes. (Timing lives here, not in the tests.)

    python benchmarks/procedural_objects.py [--runs 5] [--classes mug bowl ...]
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from synmandex_envs.objects import procedural

BUDGET_S = 0.5  # s per mesh


def time_class(class_name: str, runs: int) -> list[float]:
    """Seconds per ``procedural.generate`` call of ``class_name`` for seeds 0 .. runs - 1."""
    out = []
    for seed in range(runs):
        t0 = time.perf_counter()
        procedural.generate(class_name, np.random.default_rng(seed))
        out.append(time.perf_counter() - t0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--classes", nargs="*", default=list(procedural.CLASS_NAMES))
    args = ap.parse_args()
    unknown = sorted(set(args.classes) - set(procedural.CLASS_NAMES))
    if unknown:
        raise SystemExit(f"unknown classes {unknown}; known: {list(procedural.CLASS_NAMES)}")
    every = []
    print("| class | median s | max s |\n|---|---|---|")
    for name in args.classes:
        t = time_class(name, args.runs)
        every += t
        print(f"| {name} | {statistics.median(t):.3f} | {max(t):.3f} |")
    print(f"\nall {len(every)} meshes: median {statistics.median(every):.3f} s, max {max(every):.3f} s "
          f"(budget {BUDGET_S} s per mesh; {sum(x > BUDGET_S for x in every)} over)")


if __name__ == "__main__":
    main()
