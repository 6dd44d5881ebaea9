"""Throughput of the grasp-quality metrics: exact Ferrari-Canny Q1 and the batched DFC energy.

* Q1 of 8-edge friction-cone wrenches (``synmandex_data.grasp.metrics``): the full-hull reference
  (``q1_reference``: one scipy ConvexHull of all wrenches) against the subset method
  (``q1_batch`` / ``q1_from_wrenches``, ``synmandex_data.metrics.wrench_hull``), timed
  alternately on the same sets in the same process, with the largest |difference| of the values.
  Sets: 4, 5 and 12 contacts on a sphere (random directions, mu = 0.5); with ``--refined`` also
  the active pads of refined XHand candidates (``GraspOptimizer`` on those objects, 240 random
  seeds, default schedule: the sets ``benchmarks/grasp_refine.py`` times). The subset method is
  also run with a ``--workers`` process pool: a new pool per call (start-up included, what a
  one-off caller pays) and a warm pool passed as ``executor``.
* DFC energy ``||G c||^2`` (``synmandex_data.grasp.force_closure.dfc_energy``) at several batch
  sizes, forward only and forward + backward, on ``--device``.
* ``ObjectSDF`` (``synmandex_data.grasp.sdf``) on procedural meshes: grid build time (no cache) and
  query + backward throughput for points within 2 cm of the surface (``--sdf-points``), with the
  max error against the exact mesh distance.

Prints evaluations/s (median of ``--runs``). Set ``OMP_NUM_THREADS`` to control torch threads.

    python benchmarks/q1_throughput.py [--grasps 200] [--workers 2] [--runs 3] [--device cpu]
        [--sdf-points 27000] [--sdf-resolution 48] [--refined ball_000 box_003] [--skip-dfc-sdf]
"""
from __future__ import annotations

import argparse
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np
import torch

from synmandex_data.grasp.force_closure import dfc_energy
from synmandex_data.grasp.metrics import q1_batch
from synmandex_data.grasp.sdf import ObjectSDF, exact_signed_distance_np

RADIUS = 0.05  # m
MU = 0.5


def contact_sets(k: int, n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        d = rng.normal(size=(k, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        out.append((RADIUS * d, d))
    return out


def timed_pair(sets, scale, center, runs: int) -> tuple[float, float, float, float]:
    """(reference evals/s, subset-method evals/s, max |difference|, fraction FC) on one core,
    the two methods alternating ``runs`` times (median rates), so both see the same machine load."""
    ref_rates, fast_rates = [], []
    diff, fc = 0.0, 0.0
    for _ in range(runs):
        t = time.process_time()
        ref = q1_batch(sets, MU, workers=1, torque_scale=scale, center=center, reference=True)
        ref_rates.append(len(sets) / (time.process_time() - t))
        t = time.process_time()
        fast = q1_batch(sets, MU, workers=1, torque_scale=scale, center=center)
        fast_rates.append(len(sets) / (time.process_time() - t))
        diff = max(diff, max(abs(a.q1 - b.q1) for a, b in zip(ref, fast)))
        fc = float(np.mean([r.force_closure for r in ref]))
    return statistics.median(ref_rates), statistics.median(fast_rates), diff, fc


def pool_rates(sets, workers: int, runs: int) -> tuple[float, float]:
    """(new-pool evals/s incl. start-up, warm-pool evals/s) of the subset method (wall clock)."""
    chunk = max(1, len(sets) // (4 * workers))
    cold, warm = [], []
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("fork")) as pool:
        q1_batch(sets[:workers], MU, torque_scale=RADIUS, executor=pool, chunksize=1)  # start workers
        for _ in range(runs):
            t = time.perf_counter()
            q1_batch(sets, MU, workers=workers, torque_scale=RADIUS, chunksize=chunk)
            cold.append(len(sets) / (time.perf_counter() - t))
            t = time.perf_counter()
            q1_batch(sets, MU, torque_scale=RADIUS, executor=pool, chunksize=chunk)
            warm.append(len(sets) / (time.perf_counter() - t))
    return statistics.median(cold), statistics.median(warm)


def refined_sets(object_id: str) -> tuple[list, float, np.ndarray | None]:
    """Active-pad contact sets of 240 refined XHand candidates (random seeds, default schedule)."""
    from omegaconf import OmegaConf

    from synmandex_data.cli import load_config
    from synmandex_data.grasp.energies import EnergyOptions, EnergyWeights
    from synmandex_data.grasp.init import RandomInitConfig, random_seeds, seeds_to_tensors
    from synmandex_data.grasp.optimizer import GraspOptimizer, MetricsConfig, OptimizerConfig, hand_contacts
    from synmandex_data.grasp.refine import hand_models, object_geometry
    from synmandex_envs.objects import get_object

    cfg = load_config("refine", ["device=cpu"])
    device = torch.device("cpu")
    models = hand_models(cfg, device)
    asset = get_object(object_id)
    obj = object_geometry(asset, cfg, device)
    seeds = random_seeds(models, asset.mesh, obj, object_id, int(cfg.n_seeds), 0,
                         RandomInitConfig(**OmegaConf.to_container(cfg.init_random)))
    opt = GraspOptimizer(models, obj, EnergyWeights.from_dict(OmegaConf.to_container(cfg.energy.weights)),
                         OptimizerConfig.from_dict(OmegaConf.to_container(cfg.optimizer)),
                         EnergyOptions(**OmegaConf.to_container(cfg.energy.options)))
    res = opt.run(seeds_to_tensors(seeds, models))
    mcfg = MetricsConfig(**OmegaConf.to_container(cfg.metrics))
    _, pts, nrm, dist, _ = hand_contacts(obj, models, res.roots, res.joints, mcfg)
    active = np.abs(dist) <= mcfg.contact_threshold
    sets = [(p[a], n[a]) for p, n, a in zip(pts, nrm, active) if a.any()]
    center = None if obj.center is None else obj.center.cpu().double().numpy()
    return sets, float(obj.scale), center


def dfc_rates(batch: int, k: int, runs: int, device: str) -> tuple[float, float]:
    """(forward grasps/s, forward+backward grasps/s)."""
    g = torch.Generator().manual_seed(0)
    p = (torch.randn(batch, k, 3, generator=g) * RADIUS).to(device)
    n = torch.randn(batch, k, 3, generator=g).to(device)
    reps = max(3, 200_000 // batch)
    fwd, bwd = [], []
    for _ in range(runs):
        with torch.no_grad():
            dfc_energy(p, n, torque_scale=RADIUS)  # warm-up
            _sync(device)
            t = time.perf_counter()
            for _ in range(reps):
                dfc_energy(p, n, torque_scale=RADIUS)
            _sync(device)
            fwd.append(batch * reps / (time.perf_counter() - t))
        pg = p.clone().requires_grad_(True)
        t = time.perf_counter()
        for _ in range(reps):
            dfc_energy(pg, n, torque_scale=RADIUS).sum().backward()
        _sync(device)
        bwd.append(batch * reps / (time.perf_counter() - t))
    return statistics.median(fwd), statistics.median(bwd)


def sdf_rows(n_points: int, resolution: int, device: str):
    """(name, faces, build s, grid shape, exact cells, query+backward points/s, max err mm)."""
    import trimesh

    meshes = {
        "box 6x4x10 cm": trimesh.creation.box(extents=[0.06, 0.04, 0.10]),
        "capsule r2.5 h8 cm": trimesh.creation.capsule(height=0.08, radius=0.025, count=[24, 24]),
        "cylinder r3 h12 cm (fan caps)": trimesh.creation.cylinder(radius=0.03, height=0.12, sections=48),
    }
    rows = []
    for name, mesh in meshes.items():
        t = time.perf_counter()
        sdf = ObjectSDF.from_mesh(mesh, resolution=resolution, device=device, cache=False)
        build = time.perf_counter() - t
        pts, fid = trimesh.sample.sample_surface(mesh, n_points, seed=0)
        off = np.random.default_rng(0).uniform(-0.02, 0.02, size=(n_points, 1))
        pts = pts + off * mesh.face_normals[fid]
        ref, _ = exact_signed_distance_np(mesh, pts)
        p = torch.as_tensor(pts, dtype=torch.float32, device=device).requires_grad_(True)
        sdf.query(p)  # warm-up
        reps = 3
        _sync(device)
        t = time.perf_counter()
        for _ in range(reps):
            d, _ = sdf.query(p)
            d.sum().backward()
        _sync(device)
        rate = n_points * reps / (time.perf_counter() - t)
        err = float(np.abs(d.detach().cpu().numpy() - ref).max()) * 1e3
        rows.append((name, len(mesh.faces), build, sdf.shape, sdf.n_exact_cells, rate, err))
    return rows


def _sync(device: str) -> None:
    if device.startswith("cuda"):
        torch.cuda.synchronize()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", type=int, default=200, help="contact sets per Q1 measurement")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--contacts", type=int, default=5, help="contacts per grasp for the DFC energy")
    ap.add_argument("--sdf-points", type=int, default=27000, help="SDF query batch (240 seeds x ~114 points)")
    ap.add_argument("--sdf-resolution", type=int, default=48)
    ap.add_argument("--refined", nargs="*", default=[], help="objects whose refined XHand candidates to time Q1 on")
    ap.add_argument("--skip-dfc-sdf", action="store_true", help="only the Q1 table")
    args = ap.parse_args()

    print(f"Ferrari-Canny Q1 (8-edge cones, mu={MU}), one core (process CPU time), median of {args.runs} "
          "alternating runs: full-hull reference vs subset method")
    w = args.workers
    print(f"{'sets':>22} {'n':>5} {'reference /s':>13} {'subset /s':>10} {'speed-up':>9} {'max |diff|':>11} "
          f"{'FC %':>6} {f'{w}-proc new':>12} {f'{w}-proc warm':>13}")
    for k in (4, 5, 12):
        sets = contact_sets(k, args.grasps, seed=k)
        ref, fast, diff, fc = timed_pair(sets, RADIUS, None, args.runs)
        cold, warm = pool_rates(sets, w, args.runs)
        print(f"{f'sphere, {k} contacts':>22} {len(sets):>5} {ref:>13.1f} {fast:>10.1f} {fast / ref:>8.2f}x "
              f"{diff:>11.1e} {100 * fc:>6.1f} {cold:>12.1f} {warm:>13.1f}")
    for object_id in args.refined:
        sets, scale, center = refined_sets(object_id)
        ref, fast, diff, fc = timed_pair(sets, scale, center, args.runs)
        print(f"{f'refined {object_id}':>22} {len(sets):>5} {ref:>13.1f} {fast:>10.1f} {fast / ref:>8.2f}x "
              f"{diff:>11.1e} {100 * fc:>6.1f}")
    if args.skip_dfc_sdf:
        return

    print(f"\nDFC energy ||Gc||^2, {args.contacts} contacts, device={args.device}, "
          f"torch threads={torch.get_num_threads()}")
    print(f"{'batch':>8} {'fwd grasps/s':>14} {'fwd+bwd grasps/s':>18} {'us/grasp fwd':>13}")
    for b in (240, 1024, 16384):
        f, fb = dfc_rates(b, args.contacts, args.runs, args.device)
        print(f"{b:>8} {f:>14.3g} {fb:>18.3g} {1e6 / f:>13.3f}")

    print(f"\nObjectSDF, resolution {args.sdf_resolution}, {args.sdf_points} points within 2 cm, query + backward")
    print(f"{'mesh':>30} {'faces':>6} {'build s':>8} {'grid':>14} {'exact cells':>12} {'points/s':>10} {'max err mm':>11}")
    for name, nf, build, shape, cells, rate, err in sdf_rows(args.sdf_points, args.sdf_resolution, args.device):
        print(f"{name:>30} {nf:>6} {build:>8.1f} {str(shape):>14} {cells:>12} {rate:>10.3g} {err:>11.3f}")


if __name__ == "__main__":
    main()
