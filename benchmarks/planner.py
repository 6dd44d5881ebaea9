"""Cost of the OMPL joint-space planner (``synmandex_data.execute.planner``).

Prints, on this machine:

1. the OMPL -> Python per-state validity callback: calls/s with a trivial callback, measured as one
   ``checkMotion`` of OMPL's own discrete validator over a long segment (C++ loops, Python answers);
2. the robot checker batched vs one state per call: states/s of a torch sphere checker (right UR5e +
   XHand spheres vs table, a box and the left arm, 36-joint FK) at K = 1, 16, 64, 256 states;
3. a synthetic 6-D problem (joint-space box between start and goal; near-free checker): median plan
   time, ``is_valid`` calls and states over seeds, with batched edges and with OMPL's own validator;
4. the right arm's 6 joints from home past a pillar on the table (hands and left arm held at home),
   with the torch checker: median plan time, calls, states, share of one-state calls, time in the
   checker, waypoints and 20 Hz trajectory length; the same without simplification, and with OMPL's
   own validator (fewer seeds);
   and the straight-line fast path (pillar moved away).

    python benchmarks/planner.py [--seeds 10] [--slow-seeds 3] [--time-limit 10] [--device cpu]
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from ompl import base as ob

from synmandex_data.execute.planner import PlannerConfig, path_is_valid, plan_joint_path, retime
from synmandex_envs.robots.bimanual import ARM_JOINTS, BIMANUAL_JOINT_NAMES, arm_home_pose, bimanual_spec
from synmandex_envs.robots.kinematics import HandKinematics

ARM_PAN_MOVE = -0.65  # rad on the right shoulder pan: the hand sweeps ~0.4 m along -y at 0.3 m height
PILLAR_HALF = (0.03, 0.03, 0.125)  # m: a 6 x 6 x 25 cm box on the table in the middle of that sweep


def callback_rate(as_numpy: bool, n_states: int = 20000) -> tuple[float, int]:
    """(callbacks/s, calls) of OMPL's discrete motion validator calling a trivial Python callable;
    ``as_numpy``: the callable also turns the state into a (1, 6) array and calls a trivial batched
    ``is_valid`` on it, as the planner's per-state callback does."""
    space = ob.RealVectorStateSpace(6)
    space.setBounds(-1.0, 1.0)
    si = ob.SpaceInformation(space)
    calls = [0]

    def is_valid(q: np.ndarray) -> np.ndarray:
        return np.ones(len(q), bool)

    def valid(state) -> bool:
        calls[0] += 1
        return bool(is_valid(np.asarray(state[0:6], float)[None])[0]) if as_numpy else True
    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(1.0 / n_states)
    si.setup()
    a, b = space.allocState(), space.allocState()
    a[0:6], b[0:6] = [-1.0] * 6, [1.0] * 6  # the diagonal = the maximum extent
    t0 = time.perf_counter()
    si.checkMotion(a, b)
    return calls[0] / (time.perf_counter() - t0), calls[0]


class RobotChecker:
    """Batched validity of the right arm's 6 joints (others at home): right arm/hand spheres above
    the table (where the table is, x > -0.5), outside an axis-aligned box, and apart from the left
    arm/hand spheres. Counts calls by batch size and the seconds spent."""

    def __init__(self, device: str, box_center, box_half):
        spec = bimanual_spec()
        self.kin = HandKinematics(spec, device=device)
        self.home = arm_home_pose()
        names = list(BIMANUAL_JOINT_NAMES)
        self.idx = [names.index(f"right_{j}") for j in ARM_JOINTS]
        lo, hi = spec.joint_limits()
        self.lower, self.upper = np.asarray(lo)[self.idx], np.asarray(hi)[self.idx]
        links = [self.kin.link_names[i] for i in self.kin.sphere_link_ids.tolist()]
        # the base and shoulder spheres sit behind the table and never reach the pillar
        self.right = torch.tensor([n.startswith("right") and "base" not in n and "shoulder" not in n for n in links])
        self.left = torch.tensor([n.startswith("left") for n in links])
        self.box_c = torch.tensor(box_center, dtype=torch.float32, device=device)
        self.box_h = torch.tensor(box_half, dtype=torch.float32, device=device)
        self.single_calls = self.calls = 0
        self.seconds = 0.0

    def __call__(self, q: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        full = np.repeat(self.home[None], len(q), axis=0)
        full[:, self.idx] = q
        with torch.no_grad():
            c, r = self.kin.collision_spheres(torch.as_tensor(full, dtype=torch.float32))
            cr, rr, cl, rl = c[:, self.right], r[self.right], c[:, self.left], r[self.left]
            table = ((cr[..., 2] > rr) | (cr[..., 0] < -0.5)).all(dim=1)
            box = (torch.clamp((cr - self.box_c).abs() - self.box_h, min=0).norm(dim=-1) > rr).all(dim=1)
            arms = ((torch.cdist(cr, cl) - rr[:, None] - rl[None]) > 0).flatten(1).all(dim=1)
            out = (table & box & arms).cpu().numpy()
        self.calls += 1
        self.single_calls += len(q) == 1
        self.seconds += time.perf_counter() - t0
        return out


def batch_rates(checker: RobotChecker, q: np.ndarray) -> dict[int, float]:
    rates = {}
    for k in (1, 16, 64, 256):
        batch = np.repeat(q[None], k, axis=0)
        checker(batch)  # warm-up
        reps = max(3, 2000 // k)
        t0 = time.perf_counter()
        for _ in range(reps):
            checker(batch)
        rates[k] = k * reps / (time.perf_counter() - t0)
    return rates


def med(xs) -> float:
    return float(statistics.median(xs))


def synthetic(seeds: int, time_limit: float) -> None:
    half = np.array([0.3, 0.6, 0.6, 0.6, 0.6, 0.6]) + 0.02
    start, goal = np.r_[-1.0, np.zeros(5)], np.r_[1.0, np.zeros(5)]

    def is_valid(q: np.ndarray) -> np.ndarray:
        return ~np.all(np.abs(q) < half, axis=1)
    for batch in (True, False):
        runs = [plan_joint_path(start, goal, -np.pi * np.ones(6), np.pi * np.ones(6), is_valid,
                                PlannerConfig(seed=s, time_limit_s=time_limit, batch_edges=batch))
                for s in range(1, seeds + 1)]
        ok = [r for r in runs if r.solved]
        print(f"6-D joint box, batch_edges={batch}: solved {len(ok)}/{len(runs)}, median "
              f"{med([r.plan_time_s for r in ok]) * 1e3:.1f} ms, calls {med([r.n_validity_calls for r in ok]):.0f}, "
              f"states {med([r.n_states_checked for r in ok]):.0f}, waypoints {med([len(r.path) for r in ok]):.0f}; "
              f"failures {sorted(r.reason for r in runs if not r.solved)}")


def robot(seeds: int, slow_seeds: int, time_limit: float, device: str) -> None:
    probe = RobotChecker(device, (5.0, 5.0, 5.0), (0.01, 0.01, 0.01))
    start = probe.home[probe.idx].copy()
    goal = start.copy()
    goal[0] += ARM_PAN_MOVE
    print("robot checker states/s by batch size K:",
          {k: round(v) for k, v in batch_rates(probe, start).items()})
    # the pillar stands under the palm where the straight sweep passes half way
    mid = probe.home.copy()
    mid[probe.idx] = (start + goal) / 2
    centers, _ = probe.kin.collision_spheres(torch.as_tensor(mid[None], dtype=torch.float32))
    hand = [i for i, n in enumerate(probe.kin.sphere_link_ids.tolist()) if "right_hand" in probe.kin.link_names[n]]
    cx, cy = centers[0, hand, :2].mean(dim=0).tolist()
    pillar = (cx, cy, PILLAR_HALF[2])
    check = RobotChecker(device, pillar, PILLAR_HALF)
    assert check(np.stack([start, goal])).all(), "start or goal collides"
    assert not path_is_valid(np.stack([start, goal]), check, 0.01), "the straight sweep should hit the pillar"
    for batch, simplify, n_seeds in ((True, "full", seeds), (True, "reduce", seeds), (True, "none", seeds),
                                    (False, "full", slow_seeds)):
        rows = []
        for s in range(1, n_seeds + 1):
            check.calls = check.single_calls = 0
            check.seconds = 0.0
            cfg = PlannerConfig(seed=s, time_limit_s=time_limit, batch_edges=batch, simplify=simplify)
            r = plan_joint_path(start, goal, check.lower, check.upper, check, cfg)
            traj = retime(r.path, 0.05, cfg.max_joint_vel, cfg.max_joint_acc) if r.solved else np.zeros((0, 6))
            rows.append((r, check.single_calls / max(1, check.calls), check.seconds, len(traj)))
        ok = [row for row in rows if row[0].solved]
        if not ok:
            print(f"batch_edges={batch}, simplify={simplify}: nothing solved: {[row[0].reason for row in rows]}")
            continue
        if batch and simplify == "full":
            first = rows[0][0]
            again = plan_joint_path(start, goal, check.lower, check.upper, check,
                                    PlannerConfig(seed=1, time_limit_s=time_limit))
            same = again.path.shape == first.path.shape and np.allclose(again.path, first.path, rtol=0, atol=1e-12)
            print(f"UR5e seed 1 (simplify=full) planned again in this process: same path {same}")
        times = [o[0].plan_time_s for o in ok]
        print(f"UR5e right arm past a pillar, batch_edges={batch}, simplify={simplify}: "
              f"solved {len(ok)}/{len(rows)}, median {med(times):.3f} s (min {min(times):.3f}, max {max(times):.3f}), "
              f"calls {med([o[0].n_validity_calls for o in ok]):.0f}, "
              f"states {med([o[0].n_states_checked for o in ok]):.0f}, one-state calls {med([o[1] for o in ok]):.0%}, "
              f"in checker {med([o[2] / o[0].plan_time_s for o in ok]):.0%}, waypoints "
              f"{med([len(o[0].path) for o in ok]):.0f}, 20 Hz steps {med([o[3] for o in ok]):.0f}; "
              f"failures {sorted(row[0].reason for row in rows if not row[0].solved)}")
    free = RobotChecker(device, (cx, cy, 2.0), PILLAR_HALF)  # pillar lifted out of the way
    times = [plan_joint_path(start, goal, free.lower, free.upper, free).plan_time_s for _ in range(5)]
    print(f"straight-line fast path (same move, no pillar): median {med(times) * 1e3:.1f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--slow-seeds", type=int, default=3, help="seeds for OMPL's own (per-state) validator")
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    for as_numpy in (False, True):
        rate, calls = callback_rate(as_numpy)
        what = "state -> (1, 6) array -> is_valid" if as_numpy else "returns True"
        print(f"OMPL per-state Python callback ({what}): {rate:,.0f} calls/s ({calls} calls)")
    synthetic(args.seeds, args.time_limit)
    robot(args.seeds, args.slow_seeds, args.time_limit, args.device)


if __name__ == "__main__":
    main()
