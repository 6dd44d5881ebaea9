"""Policy speed: FPS back ends, inference latency per 16-step chunk, training samples/s; and a learnability check.

    python benchmarks/policy.py [--policy pointnet] [--points 2048] [--device cpu|cuda] [--threads N]
                                [--train-batch 32] [--train-steps 5] [--reps 20]
    python benchmarks/policy.py --tf CKPT [CKPT ...] --tf-dataset DATASET [--frames 128]
    python benchmarks/policy.py --overfit DATASET [--policy pointnet] [--frames 128] [--steps 400]
                                [--train-batch 32] [--lr 1e-3] [--lr-schedule cosine --warmup 20]
                                [--set key=value ...]

``--tf``: teacher-forced L2 (the same measure) of trained checkpoints on any dataset's frames, e.g. held-out demos.
``--overfit``: trains on ``--frames`` frames of a dataset (evenly spaced) and prints the teacher-forced L2
(36-D norm, rad, per chunk step, TN mode) on exactly those frames every 50 steps, next to two baselines:
holding the current joint state and the mean training action. A learnable parameterization drives it
far below both.

Inputs are synthetic clouds with the dataset's segment shares (object 50 %, robot 40 %, table 10 %),
so no dataset is needed; the model is the registered config (``configs/policy/<name>.yaml`` defaults).
Prints medians over ``--reps`` timed calls after a warm-up, as wall time and as this thread's CPU
time (on a machine shared with other jobs the wall time includes waiting for a core; CPU time does
not). Training: forward + backward + AdamW step on batches of ``--train-batch``.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from synmandex_policy.config import make_config
from synmandex_policy.model import ChunkPolicy
from synmandex_policy.pointnet2 import farthest_point_sample, fpsample_available
from synmandex_policy.processor import compute_stats


def synthetic_batch(b: int, n: int, device: str, seed: int = 0) -> dict[str, torch.Tensor]:
    """Clouds of ``n`` points (m): table patch, an object blob, a robot blob, with segment ids."""
    g = torch.Generator().manual_seed(seed)
    n_obj, n_rob = n // 2, (2 * n) // 5
    n_tab = n - n_obj - n_rob
    table = torch.cat([torch.rand(b, n_tab, 2, generator=g) * torch.tensor([0.8, 1.0]) - torch.tensor([0.4, 0.5]),
                       torch.zeros(b, n_tab, 1)], dim=2)
    obj = torch.randn(b, n_obj, 3, generator=g) * 0.04 + torch.tensor([0.0, 0.0, 0.05])
    robot = torch.randn(b, n_rob, 3, generator=g) * torch.tensor([0.3, 0.3, 0.15]) + torch.tensor([-0.3, 0.0, 0.3])
    seg = torch.cat([torch.zeros(n_tab), torch.ones(n_obj), torch.full((n_rob,), 2.0)]).long().expand(b, n)
    return {"observation.pointcloud": torch.cat([table, obj, robot], 1).to(device),
            "observation.pointcloud_segment": seg.contiguous().to(device),
            "observation.state": torch.zeros(b, 36, device=device),
            "action": torch.zeros(b, 16, 36, device=device),
            "action_is_pad": torch.zeros(b, 16, dtype=torch.bool, device=device)}


def timed(fn, reps: int, device: str) -> tuple[float, float]:
    """(median wall ms, median thread-CPU ms) of ``fn()`` over ``reps`` calls after one warm-up."""
    fn()
    walls, cpus = [], []
    for _ in range(reps):
        if device == "cuda":
            torch.cuda.synchronize()
        w, c = time.perf_counter(), time.thread_time()
        fn()
        if device == "cuda":
            torch.cuda.synchronize()
        walls.append(1e3 * (time.perf_counter() - w))
        cpus.append(1e3 * (time.thread_time() - c))
    return statistics.median(walls), statistics.median(cpus)


def toy_stats(n: int):
    limits = np.tile([-6.3, 6.3], (36, 1))
    return compute_stats(np.zeros((4, 36)), np.random.default_rng(0).normal(size=(4, 36)),
                         np.random.default_rng(0).uniform(-0.5, 0.5, size=(2, n, 3)), limits)


def bench_fps(n: int, npoint: int, device: str, reps: int) -> None:
    for b in (1, 64):
        xyz = synthetic_batch(b, n, device)["observation.pointcloud"]
        backends = ["torch"] + (["fpsample"] if fpsample_available() and device == "cpu" else [])
        for backend in backends:
            wall, cpu = timed(lambda: farthest_point_sample(xyz, npoint, backend), max(3, reps // (4 if b > 1 else 1)),
                              device)
            print(f"  FPS {n}->{npoint} batch {b:3d} {backend:9s}: {wall:8.2f} ms wall, {cpu:8.2f} ms CPU")


def frames_batch(root: str, frames: int, horizon: int = 16) -> tuple[dict[str, torch.Tensor], object, object]:
    """``frames`` evenly spaced frames of the dataset at ``root`` as one batch (with ``H``-step chunks),
    and the opened ``(LeRobotDataset, InMemoryChunks)``."""
    from synmandex_policy.data import InMemoryChunks, collate, open_dataset

    ds, info = open_dataset(root, horizon)
    mem = InMemoryChunks(ds, horizon)
    idx = np.linspace(0, len(mem) - 1, min(frames, len(mem))).astype(int)
    return collate([mem[int(j)] for j in idx]), (ds, info), (mem, idx)


def chunk_l2(pred: torch.Tensor, batch: dict[str, torch.Tensor]) -> float:
    """Mean over valid chunk steps of the 36-D L2 (rad) between ``pred (B, H, 36)`` and the demo chunk."""
    valid = ~batch["action_is_pad"]
    return float(torch.linalg.norm(pred - batch["action"], dim=-1)[valid].mean())


def hold_l2(batch: dict[str, torch.Tensor]) -> float:
    """The hold-the-current-state baseline (``a_{t+k} = q_t``) of :func:`chunk_l2`."""
    return chunk_l2(batch["observation.state"].unsqueeze(1).expand_as(batch["action"]), batch)


def teacher_forced(args) -> int:
    """Teacher-forced L2 (TN mode, rad) of checkpoint(s) on ``--frames`` frames of ``--tf-dataset``."""
    from synmandex_policy.checkpoint import load_policy

    full, _, _ = frames_batch(args.tf_dataset, args.frames)
    print(f"teacher-forced L2 on {len(full['action'])} frames of {args.tf_dataset}: hold state {hold_l2(full):.3f} rad")
    for ckpt in args.tf:
        policy, _, trainer = load_policy(ckpt, weights=args.weights)
        policy.eval()
        print(f"  {ckpt} (step {trainer.get('step')}, {trainer['weights']} weights): {chunk_l2(policy.predict_chunk(full), full):.3f} rad", flush=True)
    return 0


def overfit(args) -> int:
    """Fit ``args.frames`` dataset frames; print teacher-forced L2 (rad) every 50 steps."""
    from synmandex_policy.data import collate
    from synmandex_policy.trainer import TrainConfig, build_policy, lr_factor

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    overrides = {k: eval(v, {}) if v[:1] in "0123456789-[{(" or v in ("True", "False") else v  # noqa: S307
                 for k, v in (kv.split("=", 1) for kv in args.set)}
    full, (ds, info), (mem, idx) = frames_batch(args.overfit, args.frames)
    policy = build_policy(make_config(args.policy, **overrides), ds, info, TrainConfig(args.overfit, "unused"))
    print(f"overfit {args.policy} {overrides} on {len(idx)} frames of {args.overfit}: lr {args.lr} "
          f"({args.lr_schedule}, warm-up {args.warmup}), batch "
          f"{args.train_batch}; baselines: hold state {hold_l2(full):.3f} rad, mean action "
          f"{chunk_l2(policy.normalizer.action_mean.expand_as(full['action']), full):.3f} rad", flush=True)
    opt = torch.optim.AdamW(policy.parameters(), lr=args.lr, weight_decay=1e-4)
    t0 = time.perf_counter()
    for step in range(1, args.steps + 1):
        for group in opt.param_groups:
            group["lr"] = args.lr * lr_factor(step - 1, args.steps, args.lr_schedule, args.warmup)
        policy.train()
        loss, _ = policy.loss(collate([mem[int(j)] for j in rng.choice(idx, args.train_batch)]))
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), 1.0)
        opt.step()
        if step % 50 == 0 or step == args.steps:
            policy.eval()
            print(f"  step {step:4d}: loss {float(loss.detach()):9.1f}, teacher-forced L2 "
                  f"{chunk_l2(policy.predict_chunk(full), full):.3f} rad ({time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", default="pointnet")
    p.add_argument("--points", type=int, default=2048)
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (1 is fastest on 2 shared cores)")
    p.add_argument("--train-batch", type=int, default=32)
    p.add_argument("--train-steps", type=int, default=5)
    p.add_argument("--reps", type=int, default=20)
    p.add_argument("--overfit", metavar="DATASET", help="learnability check on a dataset folder instead of timings")
    p.add_argument("--tf", nargs="*", metavar="CKPT", help="teacher-forced L2 of these checkpoints (needs --tf-dataset)")
    p.add_argument("--tf-dataset", metavar="DATASET")
    p.add_argument("--weights", default="auto", choices=["auto", "raw", "ema"], help="--tf: which checkpoint weights")
    p.add_argument("--frames", type=int, default=128)
    p.add_argument("--steps", type=int, default=400)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--lr-schedule", default="constant", choices=["constant", "cosine"],
                   help="overfit: the trainer's schedule (cosine decays to 0.1 lr at the last step)")
    p.add_argument("--warmup", type=int, default=0, help="overfit: linear warm-up steps")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="policy config overrides")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    if args.overfit:
        return overfit(args)
    if args.tf:
        if not args.tf_dataset:
            p.error("--tf needs --tf-dataset")
        return teacher_forced(args)
    dev = args.device
    name = torch.cuda.get_device_name() if dev == "cuda" else f"CPU, {torch.get_num_threads()} thread(s)"
    cfg = make_config(args.policy, num_points=args.points)
    policy = ChunkPolicy(cfg, toy_stats(args.points)).to(dev)
    print(f"policy {args.policy}: {sum(q.numel() for q in policy.parameters()) / 1e6:.2f} M parameters, "
          f"{args.points} points, levels {[(lv.npoint, lv.radius, lv.nsample) for lv in cfg.levels]}, on {name}")
    print("farthest-point sampling (first set-abstraction level):")
    bench_fps(args.points, cfg.levels[0].npoint, dev, args.reps)
    policy.eval()
    print("inference, one 16 x 36 chunk per sample (predict_chunk, mode):")
    for b in (1, 64):
        batch = synthetic_batch(b, args.points, dev)
        with torch.inference_mode():
            wall, cpu = timed(lambda: policy.predict_chunk(batch), args.reps if b == 1 else max(3, args.reps // 5), dev)
        print(f"  batch {b:3d}: {wall:8.2f} ms wall, {cpu:8.2f} ms CPU per call; {wall / b:7.2f} ms wall per chunk")
    policy.train()
    opt = torch.optim.AdamW(policy.parameters(), lr=1e-4, weight_decay=1e-4)
    batch = synthetic_batch(args.train_batch, args.points, dev)
    use_amp = dev == "cuda"

    def step():
        with torch.autocast(dev, dtype=torch.bfloat16, enabled=use_amp):
            loss, _ = policy.loss(batch)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), 1.0)
        opt.step()

    wall, cpu = timed(step, args.train_steps, dev)
    print(f"training, batch {args.train_batch}{' (bf16 autocast)' if use_amp else ''}: {wall:8.1f} ms wall per step "
          f"-> {1e3 * args.train_batch / wall:7.1f} samples/s wall ({1e3 * args.train_batch / cpu:7.1f} per CPU-second)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
