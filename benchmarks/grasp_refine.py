"""Throughput of grasp refinement: optimized candidates/s (240 seeds, the default schedule of
``configs/data/refine.yaml``), Q1 evaluations/s on the refined candidates, and peak memory.

Per object: SDF + surface samples are built first (not timed: cached per object in a real run),
random seeds are drawn, ``GraspOptimizer.run`` is timed (``--repeats`` runs, median), then the
Table-2 metrics of the refined batch (exact SDF near the surface + Q1 of the active contacts)
are timed and printed (FC %, contact %, pen. mm = mean over candidates of the max sphere depth
against the exact SDF, as refine reports them), with the SDF build (or cache load) time.
Peak memory is the process's maximum resident set size.

``--workers 2`` runs the same object list in two spawned processes at once (one per core, as
``refine workers=2`` does) and adds their rates: the machine's throughput with both cores busy.

    python benchmarks/grasp_refine.py [--objects ball_000 box_003] [--seeds 240] [--threads 1] [--workers 1] \
        [refine config overrides, e.g. optimizer.steps=500]
"""
from __future__ import annotations

import argparse
import resource
import statistics
import time

import torch
from omegaconf import OmegaConf

from synmandex_data.cli import load_config
from synmandex_data.grasp.energies import EnergyOptions, EnergyWeights
from synmandex_data.grasp.init import RandomInitConfig, random_seeds, seeds_to_tensors
from synmandex_data.grasp.metrics import q1_batch
from synmandex_data.grasp.optimizer import (GraspOptimizer, MetricsConfig, OptimizerConfig, candidate_metrics,
                                            hand_contacts)
from synmandex_data.grasp.refine import hand_models, object_geometry
from synmandex_envs.objects import get_object


def bench_object(object_id: str, cfg, models, device, repeats: int) -> dict:
    asset = get_object(object_id)
    t0 = time.perf_counter()
    obj = object_geometry(asset, cfg, device)
    build_s = time.perf_counter() - t0  # SDF build (or cache load) + surface samples
    seeds = random_seeds(models, asset.mesh, obj, object_id, int(cfg.n_seeds), 0,
                         RandomInitConfig(**OmegaConf.to_container(cfg.init_random)))
    init = seeds_to_tensors(seeds, models)
    opt = GraspOptimizer(models, obj, EnergyWeights.from_dict(OmegaConf.to_container(cfg.energy.weights)),
                         OptimizerConfig.from_dict(OmegaConf.to_container(cfg.optimizer)),
                         EnergyOptions(**OmegaConf.to_container(cfg.energy.options)))
    runs = []
    for _ in range(repeats):
        if device.type == "cuda":
            torch.cuda.synchronize()
        res = opt.run(init)
        runs.append(res.seconds)
    mcfg = MetricsConfig(**OmegaConf.to_container(cfg.metrics))
    t0 = time.perf_counter()
    metrics = candidate_metrics(obj, models, res.roots, res.joints, mcfg)
    metric_s = time.perf_counter() - t0
    _, pts, nrm, dist, _ = hand_contacts(obj, models, res.roots, res.joints, mcfg)
    sets = [(p[abs(d) <= mcfg.contact_threshold], n[abs(d) <= mcfg.contact_threshold]) for p, n, d in zip(pts, nrm, dist)]
    sets = [s for s in sets if len(s[0])]
    t0 = time.perf_counter()
    q1_batch(sets, mcfg.mu, workers=1, torque_scale=obj.scale)
    q1_s = time.perf_counter() - t0
    n = int(cfg.n_seeds)
    return {"object": object_id, "steps": res.steps, "opt_s": statistics.median(runs),
            "grasps_per_s": n / statistics.median(runs), "metrics_s": metric_s,
            "q1_per_s": len(sets) / max(q1_s, 1e-9), "fc_pct": 100 * sum(m.force_closure for m in metrics) / n,
            "contact_pct": 100 * sum(m.contact_success for m in metrics) / n,
            "pen_mm": 1e3 * statistics.fmean(m.max_penetration_m for m in metrics), "build_s": build_s}


def run_objects(objects: list[str], seeds: int, threads: int, device_name: str, repeats: int,
                overrides: tuple[str, ...] = ()) -> tuple[list[dict], float, float | None]:
    """bench_object over ``objects`` in this process; rows, peak RSS (MB) and peak CUDA memory
    allocated (MB; None off CUDA)."""
    torch.set_num_threads(threads)
    cfg = load_config("refine", [f"n_seeds={seeds}", f"device={device_name}", *overrides])
    device = torch.device(device_name)
    models = hand_models(cfg, device)
    rows = [bench_object(o, cfg, models, device, repeats) for o in objects]
    cuda_mb = torch.cuda.max_memory_allocated(device) / 2**20 if device.type == "cuda" else None
    return rows, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, cuda_mb


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", nargs="+", default=["ball_000", "box_003"])
    ap.add_argument("--seeds", type=int, default=240)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("overrides", nargs="*", help="refine config overrides (key=value); none: the default schedule")
    args = ap.parse_args()
    overrides = tuple(args.overrides)
    cfg = load_config("refine", [f"n_seeds={args.seeds}", *overrides])
    print(f"device={args.device} threads={args.threads} workers={args.workers} seeds={args.seeds} "
          f"steps={cfg.optimizer.steps} " + (f"overrides {list(overrides)}" if overrides else "(default schedule)"))
    job = (args.objects, args.seeds, args.threads, args.device, args.repeats, overrides)
    if args.workers == 1:
        results = [run_objects(*job)]
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(args.workers, mp_context=mp.get_context("spawn")) as pool:
            results = list(pool.map(run_objects, *[[x] * args.workers for x in job]))
    rates = []
    for w, (rows, peak_mb, cuda_mb) in enumerate(results):
        for r in rows:
            print(f"[worker {w}] {r['object']:12s} steps {r['steps']:4d}  optimize {r['opt_s']:7.2f} s  "
                  f"{r['grasps_per_s']:7.1f} grasps/s  metrics {r['metrics_s']:6.2f} s  Q1 {r['q1_per_s']:7.1f} /s  "
                  f"FC {r['fc_pct']:.1f} %  contact {r['contact_pct']:.1f} %  pen. {r['pen_mm']:.2f} mm  "
                  f"SDF build/load {r['build_s']:.1f} s")
        rate = len(rows) * args.seeds / sum(r["opt_s"] for r in rows)
        rates.append(rate)
        print(f"[worker {w}] {rate:.1f} optimized grasps/s; peak RSS {peak_mb:.0f} MB"
              + (f"; peak CUDA {cuda_mb:.0f} MB" if cuda_mb is not None else ""))
    q1 = statistics.median(r["q1_per_s"] for rows, _, _ in results for r in rows)
    print(f"overall {sum(rates):.1f} optimized grasps/s with {args.workers} process(es) at once "
          f"(median per process {statistics.median(rates):.1f}); Q1 median {q1:.1f} evaluations/s per process")


if __name__ == "__main__":
    main()
