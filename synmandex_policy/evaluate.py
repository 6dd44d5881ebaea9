"""Closed-loop evaluation of a policy checkpoint in ``SynManDex-Lift-v0`` (paper Tables 5 and 11).

Receding horizon (App. J.3): predict a 16-step chunk from the current point cloud, execute its first
``execute_steps`` actions, re-observe, replan. Episodes run in parallel worker envs
(``synmandex_envs.vector.make_vec_env``, ``obs_mode="pointcloud"``, ``control_mode="pd_joint_pos"``,
``num_points`` of the checkpoint's dataset). Success is the env's ``evaluate()["success"]``.

With a ``reference_dataset`` (episodes with object ids and table yaws), each episode of an object at
a yaw that has a demo is compared with it: average L2 action error (rad, executed step t vs demo step
t) and terminal drift (rad, joint state at the episode's last step vs the demo's at that step); and
``open_loop=True`` replays those demos' actions (the open-loop diagnostic row of Table 11).
Outputs under ``out_dir``: ``eval.json``, ``eval.md`` and PNG frame strips of sampled episodes.
"""
from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from synmandex_policy.rollout import (Demo, EpisodeJob, EpisodeResult, plan_rounds, policy_actor, replay_actor,
                                      run_round, seeds_for_objects)

SPLITS = {"seen": "train", "train": "train", "heldout": "heldout"}


class EvaluationError(ValueError):
    """An evaluation that cannot run as configured (the message names the setting)."""


@dataclass
class EvalConfig:
    """Evaluation settings (rad, m, control steps at the env's 20 Hz)."""

    checkpoint: str
    out_dir: str
    split: str = "heldout"
    """"seen"/"train" or "heldout": manifest objects of that split"""
    object_ids: list[str] | None = None
    num_objects: int | None = None
    """first N objects (of the reference demos' objects in the split when a reference is given, else of the
    split; None: all)"""
    object_dir: str | None = None
    """a mesh folder: evaluate its entries (with ``object_ids``, those entries) instead of manifest objects"""
    yaws: list[float] | None = None
    """table yaws (rad) per object; None: the reference demos' yaws of that object, else [0.0]"""
    episodes_per_yaw: int = 1
    num_envs: int = 2
    execute_steps: int = 8
    max_steps: int = 200
    action_mode: str = "mode"
    weights: str = "auto"
    """which weights of the checkpoint: "auto" (the EMA ones when it has them, else the trained ones), "raw" or "ema"."""
    reference_dataset: str | None = None
    open_loop: bool = False
    closed_loop: bool = True
    """False: skip the policy rollouts and run the open-loop replay only (needs ``open_loop``)"""
    open_loop_hold_steps: int = 20
    """steps the last demo action is held after the demo ends (the env's success needs a held streak)"""
    object_xy_noise: float = 0.0
    object_yaw_noise: float = 0.0
    robot_init_qpos_noise: float = 0.0
    seed: int = 0
    device: str = "auto"
    num_threads: int | str | None = "auto"
    """torch CPU threads for the policy (auto: half the cores; the env workers use the rest)"""
    strips: int = 2
    """PNG frame strips of up to this many successful and this many failed episodes"""
    strip_every: int = 10
    env_id: str = "SynManDex-Lift-v0"
    env_kwargs: dict[str, Any] = field(default_factory=dict)


def load_demos(root: str | Path, joint_names: Sequence[str]) -> dict[str, list[Demo]]:
    """Reference episodes of a dataset by object id (actions/states read column-wise, rad)."""
    from synmandex_policy.data import (DatasetMismatchError, _column, open_dataset, read_dataset_info)

    info = read_dataset_info(root)
    if list(info.joint_names) != list(joint_names):
        raise DatasetMismatchError(f"reference dataset {root}: joint_names differ from the checkpoint's")
    rows = _episode_rows(root)
    ds, _ = open_dataset(root, horizon=1)
    table = ds.hf_dataset.with_format("arrow").select_columns(["action", "observation.state", "episode_index"])[:]
    actions, states = _column(table, "action"), _column(table, "observation.state")
    episode = _column(table, "episode_index").reshape(-1)
    demos: dict[str, list[Demo]] = defaultdict(list)
    for row in rows:
        sel = episode == row["episode_index"]
        yaw = float(row.get("extras", {}).get("object_yaw", row.get("object_yaw", 0.0)))
        demos[row["object_id"]].append(Demo(int(row["episode_index"]), row["object_id"], yaw,
                                            actions[sel].astype(np.float64), states[sel].astype(np.float64)))
    return dict(demos)


def _episode_rows(root: str | Path) -> list[dict]:
    from synmandex_policy.data import EPISODES_RELPATH, read_episode_objects

    read_episode_objects(root)  # validates order and object ids
    text = (Path(root) / EPISODES_RELPATH).read_text()
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def select_objects(cfg: EvalConfig, demos: dict[str, list[Demo]] | None = None) -> tuple[list[str], list[str] | None]:
    """(objects to evaluate, the env's object pool or None for mesh-folder objects).

    Explicit ``object_ids`` win; else, with reference demos, the demo objects of the split (e.g. a
    training set's objects for ``split=seen``); else the split's first ``num_objects`` (or all)."""
    if cfg.object_dir:
        from synmandex_envs.objects.source import folder_entries

        entries = folder_entries(cfg.object_dir)
        for oid, _, reason in entries:
            if reason:
                print(f"[eval] skipping {oid}: {reason}", flush=True)
        usable = [oid for oid, _, reason in entries if not reason]
        objects = list(cfg.object_ids) if cfg.object_ids else usable[: cfg.num_objects] if cfg.num_objects else usable
        unknown = sorted(set(objects) - set(usable))
        if unknown or not objects:
            raise EvaluationError(f"object_dir {cfg.object_dir}: no usable entries {unknown[:5] or ''}")
        return objects, None
    if cfg.split not in SPLITS:
        raise EvaluationError(f"split must be one of {sorted(SPLITS)}, got {cfg.split!r}")
    from synmandex_envs.objects import list_objects

    pool = [r.object_id for r in list_objects(SPLITS[cfg.split])]
    in_split = set(pool)
    with_demos = [o for o in (demos or {}) if o in in_split]
    default = with_demos or pool
    objects = list(cfg.object_ids) if cfg.object_ids else default[: cfg.num_objects] if cfg.num_objects else default
    missing = sorted(set(objects) - set(pool))
    if missing:
        raise EvaluationError(f"object_ids {missing[:5]} are not in split {cfg.split!r}")
    return objects, pool


def closed_loop_jobs(cfg: EvalConfig, objects: Sequence[str], pool: list[str] | None,
                     demos: dict[str, list[Demo]]) -> list[EpisodeJob]:
    """One job per (object, yaw, repeat); each matched to the object's demo at that yaw, if any."""
    jobs = []
    for obj in objects:
        yaws = list(cfg.yaws) if cfg.yaws is not None else sorted({d.object_yaw for d in demos.get(obj, [])}) or [0.0]
        for yaw in yaws:
            demo = next((d for d in demos.get(obj, []) if abs(d.object_yaw - yaw) < 1e-3), None)
            jobs += [EpisodeJob(obj, float(yaw), 0, demo) for _ in range(cfg.episodes_per_yaw)]
    return _with_seeds(jobs, pool, cfg.seed)


def _with_seeds(jobs: list[EpisodeJob], pool: list[str] | None, start: int) -> list[EpisodeJob]:
    if pool is None:
        for i, job in enumerate(jobs):
            job.seed = start + i
        return jobs
    seeds = seeds_for_objects([j.object_id for j in jobs], pool, start)
    for job, seed in zip(jobs, seeds):
        job.seed = seed
    return jobs


def make_env(cfg: EvalConfig, num_points: int, object_id: str | None, pool: list[str] | None, max_steps: int):
    """The worker envs of a run (manifest objects: one pool env per worker; a mesh-folder object: its own)."""
    from synmandex_envs.vector import make_vec_env

    kwargs = dict(obs_mode="pointcloud", control_mode="pd_joint_pos", num_points=int(num_points),
                  render_mode="rgb_array", render_backend="cpu", max_episode_steps=int(max_steps) + 1,
                  object_xy_noise=cfg.object_xy_noise, object_yaw_noise=cfg.object_yaw_noise,
                  robot_init_qpos_noise=cfg.robot_init_qpos_noise, **cfg.env_kwargs)
    if pool is not None:
        kwargs["split"] = SPLITS[cfg.split]
    else:
        kwargs.update(object_id=object_id, object_dir=cfg.object_dir)
    return make_vec_env(cfg.env_id, cfg.num_envs, **kwargs)


def _mark_strips(jobs: list[EpisodeJob], count: int) -> None:
    # outcomes are unknown up front: render the first 2*count episodes, keep count of each outcome
    for job in jobs[: 2 * count]:
        job.render = True


def run_jobs(cfg: EvalConfig, jobs: list[EpisodeJob], pool: list[str] | None, num_points: int, act_for,
             max_steps: int, progress: str) -> list[EpisodeResult]:
    """Run jobs round by round; ``act_for(round_jobs)`` gives the round's actor."""
    from tqdm.auto import tqdm

    results: list[EpisodeResult] = []
    groups = [jobs] if pool is not None else [[j for j in jobs if j.object_id == o] for o in dict.fromkeys(
        j.object_id for j in jobs)]
    with tqdm(total=len(jobs), desc=progress, leave=False) as bar:
        for group in groups:
            venv = make_env(cfg, num_points, group[0].object_id, pool, max_steps)
            try:
                for rnd in plan_rounds(group, cfg.num_envs):
                    results += run_round(venv, rnd, act_for(rnd), max_steps, cfg.strip_every, pool is not None)
                    bar.update(len(rnd))
            finally:
                venv.close()
    return results


def evaluate(cfg: EvalConfig) -> dict[str, Any]:
    """Run the evaluation; writes ``eval.json``/``eval.md``/strips under ``out_dir`` and returns the report."""
    from synmandex_policy.checkpoint import load_policy
    from synmandex_policy.report import summarize, write_reports

    device = torch.device("cuda" if cfg.device == "auto" and torch.cuda.is_available() else
                          ("cpu" if cfg.device == "auto" else cfg.device))
    if device.type == "cpu" and cfg.num_threads is not None:
        import os

        torch.set_num_threads(max(1, (os.cpu_count() or 2) // 2) if cfg.num_threads == "auto" else int(cfg.num_threads))
    if not (cfg.closed_loop or cfg.open_loop):
        raise EvaluationError("closed_loop=false needs open_loop=true: nothing would be evaluated")
    policy, info, trainer = load_policy(cfg.checkpoint, device, cfg.weights)
    _check_robot(info.joint_names)
    demos = load_demos(cfg.reference_dataset, info.joint_names) if cfg.reference_dataset else {}
    objects, pool = select_objects(cfg, demos)
    report: dict[str, Any] = {"config": asdict(cfg), "policy": policy.config.type,
                              "trained_epochs": trainer.get("epoch"), "weights": trainer["weights"]}
    episodes: dict[str, list[EpisodeResult]] = {}
    if cfg.closed_loop:
        jobs = closed_loop_jobs(cfg, objects, pool, demos)
        _mark_strips(jobs, cfg.strips)
        actor = policy_actor(policy, cfg.execute_steps, cfg.action_mode, device)
        episodes["closed_loop"] = run_jobs(cfg, jobs, pool, info.num_points, lambda rnd: actor, cfg.max_steps,
                                           "closed loop")
        report["closed_loop"] = summarize(episodes["closed_loop"])
    if cfg.open_loop:
        replay = [EpisodeJob(o, d.object_yaw, 0, d) for o in objects for d in demos.get(o, [])]
        if not replay:
            raise EvaluationError("open_loop=true needs reference_dataset episodes of the evaluated objects")
        replay = _with_seeds(replay, pool, cfg.seed)
        if not cfg.closed_loop:
            _mark_strips(replay, cfg.strips)
        steps = max(len(j.demo.actions) for j in replay) + cfg.open_loop_hold_steps
        episodes["open_loop"] = run_jobs(cfg, replay, pool, info.num_points,
                                         lambda rnd: replay_actor(rnd, cfg.num_envs), steps, "open loop")
        report["open_loop"] = summarize(episodes["open_loop"])
    return write_reports(report, episodes, Path(cfg.out_dir), cfg.strips)


def _check_robot(joint_names: Sequence[str]) -> None:
    from synmandex_envs.robots.bimanual import BIMANUAL_JOINT_NAMES

    if list(joint_names) != list(BIMANUAL_JOINT_NAMES):
        raise EvaluationError("checkpoint joint_names differ from the env robot's 36-D order "
                              f"(first: {list(joint_names)[:2]} vs {list(BIMANUAL_JOINT_NAMES)[:2]})")
