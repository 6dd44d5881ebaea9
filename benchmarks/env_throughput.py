"""Steps per second of the SynManDex tasks on the CPU: state, synthetic point cloud, rendered point cloud.

Each (task, mode): one env (``physx_cpu``, ``render_backend="cpu"``), reset, a few warm-up steps, then
``--runs`` timed runs of ``--steps`` hold steps (``pd_joint_pos`` target = the rest pose); prints the
median steps/s over the runs (and min-max). Env construction (shader compile, CoACD on a cold cache)
is not timed. The robot holds still, so this measures simulation + observation cost, not contacts.
Tasks: Lift, Handover, PickPlace (target zone; offhand support; bin drop with 3 clutter objects), InGrasp; the rendered
mode runs for Lift only unless ``--rendered-all``.

    python benchmarks/env_throughput.py [--object-id mug_000] [--steps 100] [--runs 3] [--num-points 1024]
                                        [--tasks lift,handover,pick_zone,pick_offhand,pick_bin,ingrasp] [--rendered-all]
"""
from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym

import synmandex_envs  # noqa: F401  (registers the envs, sets up CPU Vulkan)

TASKS = {
    "lift": ("SynManDex-Lift-v0", {}),
    "handover": ("SynManDex-Handover-v0", {}),
    "pick_zone": ("SynManDex-PickPlace-v0", {"protocol": "target_zone"}),
    "pick_offhand": ("SynManDex-PickPlace-v0", {"protocol": "offhand_support"}),
    "pick_bin": ("SynManDex-PickPlace-v0", {"protocol": "bin_drop", "num_clutter": 3}),
    "ingrasp": ("SynManDex-InGrasp-v0", {}),
}
MODES = {
    "state": dict(obs_mode="state"),
    "pointcloud (synthetic)": dict(obs_mode="pointcloud", pointcloud_source="synthetic"),
    "pointcloud (rendered)": dict(obs_mode="pointcloud", pointcloud_source="rendered"),
}


def measure(env_id: str, mode_kwargs: dict, object_id: str, steps: int, runs: int, num_points: int) -> list[float]:
    """steps/s of each timed run."""
    env = gym.make(env_id, object_id=object_id, num_points=num_points, sim_backend="physx_cpu",
                   render_backend="cpu", **mode_kwargs)
    try:
        env.reset(seed=0)
        hold = env.unwrapped.agent.get_qpos_ordered()[0].clone()
        for _ in range(3):
            env.step(hold)
        rates = []
        for _ in range(runs):
            start = time.perf_counter()
            for _ in range(steps):
                env.step(hold)
            rates.append(steps / (time.perf_counter() - start))
        return rates
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object-id", default="mug_000")
    parser.add_argument("--steps", type=int, default=100, help="steps per timed run (rendered mode: steps // 5)")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--num-points", type=int, default=1024)
    parser.add_argument("--tasks", default=",".join(TASKS), help=f"comma-separated, of {sorted(TASKS)}")
    parser.add_argument("--rendered-all", action="store_true", help="rendered point clouds for every task")
    args = parser.parse_args(argv)
    tasks = [t for t in args.tasks.split(",") if t]
    unknown = sorted(set(tasks) - set(TASKS))
    if args.steps < 5 or args.runs < 1 or unknown:
        parser.error(f"need --steps >= 5, --runs >= 1 and known tasks (unknown: {unknown})")
    print(f"object {args.object_id}, physx_cpu, {args.num_points} points, median of {args.runs} runs")
    for task in tasks:
        env_id, task_kwargs = TASKS[task]
        for name, kwargs in MODES.items():
            if "rendered" in name and task != "lift" and not args.rendered_all:
                continue
            steps = args.steps // 5 if "rendered" in name else args.steps  # rendering is ~10x slower
            rates = measure(env_id, {**task_kwargs, **kwargs}, args.object_id, steps, args.runs, args.num_points)
            print(f"{task:10s} {name:24s} {statistics.median(rates):8.1f} steps/s   (min {min(rates):.1f}, "
                  f"max {max(rates):.1f}, {steps} steps/run)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
