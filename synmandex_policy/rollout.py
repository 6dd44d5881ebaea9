"""Episodes in parallel gym envs: closed-loop receding-horizon policy rollouts and open-loop demo replay.

One round runs up to ``num_envs`` episodes at once in a ``synmandex_envs.vector.make_vec_env`` env
(one process per env on ``physx_cpu``). An episode ends at the env's own termination (success) or
truncation, or after ``max_steps`` control steps; success is ``info["success"]`` (the env's
``evaluate()["success"]``) at any step. Joint quantities are rad, in the 36-D order.

Manifest objects are chosen per worker by the episode seed (the Lift env loads
``object_for_seed(pool, seed)`` when built without ``object_id``), so one set of worker processes
serves every object of a split; the loaded ids are checked after each reset.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import torch

from synmandex_policy.model import POINTS_KEY, SEGMENT_KEY, STATE_KEY

ActFn = Callable[[dict, int, np.ndarray], np.ndarray]
"""(observation batch, control step t, active mask) -> actions (num_envs, m, 36) for the next m steps"""


@dataclass
class Demo:
    """One reference episode: actions and states ``(T, 36)`` rad, its object, table yaw (rad) and index."""

    episode_index: int
    object_id: str
    object_yaw: float
    actions: np.ndarray
    states: np.ndarray


@dataclass
class EpisodeJob:
    """An episode to run: object, table yaw (rad), env seed, and (optionally) the demo it is compared with."""

    object_id: str
    object_yaw: float = 0.0
    seed: int = 0
    demo: Demo | None = None
    render: bool = False


@dataclass
class EpisodeResult:
    """Outcome of one episode (rad for joint errors, m for lift)."""

    object_id: str
    object_yaw: float
    seed: int
    success: bool
    steps: int
    max_lift_m: float
    l2_action_rad: float | None
    drift_rad: float | None
    demo_episode: int | None
    frames: list[np.ndarray] = field(default_factory=list, repr=False)


def obs_to_batch(obs: dict, device: torch.device | str = "cpu") -> dict[str, torch.Tensor]:
    """A vector env's point-cloud observation -> the policy's input dict (world-frame points, m)."""
    pc = obs["pointcloud"]
    return {POINTS_KEY: torch.as_tensor(np.asarray(pc["xyz"]), dtype=torch.float32, device=device),
            SEGMENT_KEY: torch.as_tensor(np.asarray(pc["segmentation"]), dtype=torch.long, device=device),
            STATE_KEY: torch.as_tensor(np.asarray(obs["agent"]["qpos"]), dtype=torch.float32, device=device)}


def seeds_for_objects(objects: Sequence[str], pool: Sequence[str], start: int = 0) -> list[int]:
    """Distinct env seeds ``>= start`` whose episode object (``object_for_seed``) is each of ``objects``."""
    from synmandex_envs.tasks.scene_objects import object_for_seed

    missing = sorted(set(objects) - set(pool))
    if missing:
        raise ValueError(f"objects {missing[:5]} are not in the env's object pool ({len(pool)} objects)")
    seeds, used, s = [], set(), int(start)
    for obj in objects:
        while s in used or object_for_seed(pool, s) != obj:
            s += 1
        seeds.append(s)
        used.add(s)
        s = int(start)
    return seeds


def plan_rounds(jobs: Sequence[EpisodeJob], num_envs: int) -> list[list[EpisodeJob]]:
    """Group jobs into rounds of at most ``num_envs``; a round shares one table yaw (reset options are
    common to all workers of a vector env)."""
    rounds: list[list[EpisodeJob]] = []
    by_yaw: dict[float, list[EpisodeJob]] = {}
    for job in jobs:
        by_yaw.setdefault(round(float(job.object_yaw), 6), []).append(job)
    for group in by_yaw.values():
        rounds += [group[i : i + num_envs] for i in range(0, len(group), num_envs)]
    return rounds


def demo_errors(executed: np.ndarray, final_q: np.ndarray, demo: Demo | None) -> tuple[float | None, float | None]:
    """Mean per-step L2 between executed and demo actions (step t vs demo step min(t, T-1)), and the drift:
    L2 between the final joint state and the demo's state at the same step."""
    if demo is None or len(executed) == 0:
        return None, None
    t = np.minimum(np.arange(len(executed)), len(demo.actions) - 1)
    l2 = float(np.linalg.norm(executed - demo.actions[t], axis=1).mean())
    drift = float(np.linalg.norm(final_q - demo.states[min(len(executed), len(demo.states) - 1)]))
    return l2, drift


def run_round(venv, jobs: Sequence[EpisodeJob], act: ActFn, max_steps: int, render_every: int = 0,
              check_objects: bool = True) -> list[EpisodeResult]:
    """Run ``jobs`` (len <= venv.num_envs, one shared yaw) to the end; returns one result per job."""
    n = venv.num_envs
    if not 0 < len(jobs) <= n or len({round(j.object_yaw, 6) for j in jobs}) != 1:
        raise ValueError(f"a round needs 1..{n} jobs with one yaw, got {len(jobs)}")
    padded = list(jobs) + [jobs[-1]] * (n - len(jobs))  # idle workers repeat the last job, ignored
    obs, _ = venv.reset(seed=[int(j.seed) for j in padded], options={"object_yaw": float(jobs[0].object_yaw)})
    if check_objects:
        loaded = [ids[0] for ids in venv.get_attr("loaded_object_ids")]
        wrong = [(j.object_id, got) for j, got in zip(padded, loaded) if j.object_id != got]
        if wrong:
            raise RuntimeError(f"env loaded other objects than planned (wanted, got): {wrong}")
    active = np.ones(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    steps = np.zeros(n, dtype=int)
    max_lift = np.zeros(n)
    final_q = np.asarray(obs["agent"]["qpos"], dtype=np.float64).copy()
    executed: list[list[np.ndarray]] = [[] for _ in range(n)]
    frames: list[list[np.ndarray]] = [[] for _ in range(n)]
    rendering = render_every > 0 and any(j.render for j in jobs)
    if rendering:
        _grab(venv, frames, active, padded)
    t = 0
    while t < max_steps and active.any():
        actions = np.asarray(act(obs, t, active), dtype=np.float32)
        for j in range(actions.shape[1]):
            obs, _, term, trunc, info = venv.step(actions[:, j])
            for i in np.nonzero(active)[0]:
                executed[i].append(actions[i, j].astype(np.float64))
            steps[active] += 1
            max_lift[active] = np.maximum(max_lift[active], np.asarray(info["lift_height"], dtype=float)[active])
            success |= active & np.asarray(info["success"], dtype=bool)
            final_q[active] = np.asarray(obs["agent"]["qpos"], dtype=np.float64)[active]
            t += 1
            ended = active & (np.asarray(term, dtype=bool) | np.asarray(trunc, dtype=bool) | (t >= max_steps))
            if rendering and (t % render_every == 0 or ended.any()):
                # the frame of an episode's last step is taken before its worker auto-resets
                _grab(venv, frames, ended | (active if t % render_every == 0 else ended), padded)
            active &= ~ended
            if not active.any():
                break
    results = []
    for i, job in enumerate(jobs):
        l2, drift = demo_errors(np.asarray(executed[i]), final_q[i], job.demo)
        results.append(EpisodeResult(job.object_id, float(job.object_yaw), int(job.seed), bool(success[i]),
                                     int(steps[i]), float(max_lift[i]), l2, drift,
                                     None if job.demo is None else job.demo.episode_index, frames[i]))
    return results


def _grab(venv, frames, which: np.ndarray, jobs) -> None:
    """Append the current rendered frame of each worker in ``which`` whose job asked for frames."""
    images = venv.call("render")
    for i, img in enumerate(images):
        if which[i] and jobs[i].render:
            arr = img.cpu().numpy() if hasattr(img, "cpu") else np.asarray(img)
            frames[i].append(arr.reshape(arr.shape[-3:]).astype(np.uint8))


def policy_actor(policy, execute_steps: int, mode: str = "mode", device: torch.device | str = "cpu") -> ActFn:
    """Closed loop: predict a chunk from the current observation, return its first ``execute_steps`` actions."""
    horizon = policy.config.horizon
    if not 1 <= execute_steps <= horizon:
        raise ValueError(f"execute_steps must be in [1, {horizon}], got {execute_steps}")

    def act(obs: dict, t: int, active: np.ndarray) -> np.ndarray:
        chunk = policy.predict_chunk(obs_to_batch(obs, device), mode=mode)
        return chunk[:, :execute_steps].cpu().numpy()

    return act


def replay_actor(jobs: Sequence[EpisodeJob], num_envs: int, block: int = 8) -> ActFn:
    """Open loop: each env replays its job's demo actions; past the demo's end it holds the last one."""
    demos = [j.demo for j in jobs] + [jobs[-1].demo] * (num_envs - len(jobs))
    if any(d is None for d in demos):
        raise ValueError("open-loop replay needs a demo for every job")

    def act(obs: dict, t: int, active: np.ndarray) -> np.ndarray:
        idx = np.arange(t, t + block)
        return np.stack([d.actions[np.minimum(idx, len(d.actions) - 1)] for d in demos])

    return act
