"""Possession states from generator dataset episodes (a task can start where an admitted lift ended).

A dataset episode stores joint states and actions but not the object's pose, so the state is
recovered by replaying the episode's actions from the table in ``SynManDex-Lift-v0`` (the episode's
object and table yaw; the simulation is deterministic) and reading the robot joints, the last drive
targets and the object pose at the end. The replay is checked against the recorded joint states.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


class PossessionReplayError(RuntimeError):
    """The replayed episode does not reproduce the recorded joint states."""


def possession_from_episode(frames, meta, *, object_dir: str | None = None, upto: int | None = None,
                            max_joint_error: float = 0.02, env_kwargs: dict | None = None):
    """:class:`~synmandex_envs.tasks.Possession` after the first ``upto`` actions (default all) of one
    episode (``frames``: :class:`~synmandex_data.dataset.EpisodeFrames`, ``meta``: its EpisodeMeta).

    Raises :class:`PossessionReplayError` when a replayed joint state departs from the recorded one
    by more than ``max_joint_error`` rad (another scene, another robot, another object)."""
    import gymnasium as gym
    import torch

    import synmandex_envs  # noqa: F401
    from synmandex_envs.tasks import Possession

    n = len(frames.action) if upto is None else int(upto)
    if not 1 <= n <= len(frames.action):
        raise ValueError(f"upto must be in [1, {len(frames.action)}], got {upto}")
    env = gym.make("SynManDex-Lift-v0", object_id=meta.object_id, object_dir=object_dir, obs_mode="state",
                   control_mode="pd_joint_pos", max_episode_steps=100_000, **(env_kwargs or {}))
    try:
        env.reset(seed=0, options={"object_yaw": float(meta.extras.get("object_yaw", 0.0))})
        u = env.unwrapped
        worst = 0.0
        for t in range(n):
            if t > 0:  # frame t is the observation before action t
                q = u.agent.get_qpos_ordered()[0].cpu().numpy()
                worst = max(worst, float(np.abs(q - frames.state[t]).max()))
            env.step(torch.as_tensor(frames.action[t][None], dtype=torch.float32))
        if worst > max_joint_error:
            raise PossessionReplayError(f"replay of {meta.object_id} departs {worst:.3f} rad from the recorded states")
        return Possession(qpos=u.agent.get_qpos_ordered()[0].cpu().numpy(),
                          object_pose=u.obj.pose.raw_pose[0].cpu().numpy(), targets=frames.action[n - 1],
                          object_id=meta.object_id,
                          extras={"replayed_steps": n, "max_joint_error": worst,
                                  "object_yaw": float(meta.extras.get("object_yaw", 0.0))})
    finally:
        env.close()


def possessions_from_shard(shard: str | Path, out_dir: str | Path, object_dir: str | None = None) -> list[Path]:
    """A possession keyframe file ``<out_dir>/<object>_<k>.json`` for every episode of a generator shard."""
    from synmandex_data.dataset import iter_shard_episodes
    from synmandex_envs.tasks import save_possession

    paths = []
    for k, (frames, meta) in enumerate(iter_shard_episodes(shard)):
        state = possession_from_episode(frames, meta, object_dir=object_dir)
        paths.append(save_possession(state, Path(out_dir) / f"{meta.object_id}_{k:03d}.json"))
    return paths
