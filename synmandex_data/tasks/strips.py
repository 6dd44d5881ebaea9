"""PNG frame strips of task trials, replayed from their saved episodes (``<out_dir>/episodes/*.npz``).

A saved episode holds the grasp-and-lift plan, the possession state it ended in and the transition
rows; the replay runs both in a rendering env of the protocol (deterministic physics: the same
trajectory as the trial) and keeps a frame at each phase / transition segment start and the end.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .protocols import get_protocol

LIFT_MARKS = ("pregrasp", "close", "lift", "hold")
STRIP_EYE, STRIP_TARGET = (0.6, -0.5, 0.5), (-0.05, -0.12, 0.18)
"""strip camera (world, m): in front of the table, right of centre, so zone and bin are in view"""
STRIP_SIZE = (360, 270)


def load_episode(path: str | Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        out = {k: z[k] for k in z.files if k != "meta"}
        out["meta"] = json.loads(z["meta"].tobytes().decode())
    return out


def render_episode(path: str | Path, object_dir: str | None = None, env_kwargs: dict | None = None) -> tuple[list, list]:
    """(frames, labels) of one saved episode (RGB (H, W, 3) uint8)."""
    import gymnasium as gym
    import torch
    from mani_skill.utils import sapien_utils

    import synmandex_envs  # noqa: F401

    ep = load_episode(path)
    meta = ep["meta"]
    p = get_protocol(meta["protocol"])
    env = gym.make(p.env_id, object_id=meta["object_id"], object_dir=object_dir, obs_mode="state",
                   control_mode="pd_joint_pos", render_mode="rgb_array", max_episode_steps=100_000,
                   human_render_camera_configs=dict(pose=sapien_utils.look_at(STRIP_EYE, STRIP_TARGET),
                                                    width=STRIP_SIZE[0], height=STRIP_SIZE[1], fov=0.9),
                   **{**(env_kwargs or {}), **p.env_kwargs})
    frames, labels = [], []

    def snap(label: str) -> None:
        frames.append(np.asarray(env.render()[0].cpu().numpy()))
        labels.append(label)

    try:
        env.reset(seed=int(meta["seed"]), options={"object_yaw": float(meta["object_yaw"])})
        snap("start")
        marks = {int(v): k for k, v in meta["lift_bounds"].items() if k in LIFT_MARKS}
        for t, a in enumerate(ep["lift_actions"]):
            if t in marks:
                snap(marks[t])
            env.step(torch.as_tensor(a[None], dtype=torch.float32))
        snap("possession")
        env.reset(seed=int(meta["seed"]), options={"possession": meta["possession"]})
        marks = {int(v): k for k, v in meta["bounds"].items()}
        for t, a in enumerate(ep["transition_actions"]):
            if t in marks and t > 0:
                snap(marks[t])
            env.step(torch.as_tensor(a[None], dtype=torch.float32))
        snap("end")
    finally:
        env.close()
    return frames, labels


def write_protocol_strips(out_dir: str | Path, protocols: list[str], object_dir: str | None = None,
                          env_kwargs: dict | None = None, protocol_env: dict | None = None) -> list[Path]:
    """One strip per protocol in ``<out_dir>/strips/``: its first saved episode of a successful trial
    (by object id), else its first saved episode; the paths written."""
    from synmandex_data.report import frame_strip

    out_dir = Path(out_dir)
    wins = set()
    for path in (out_dir / "objects").glob("*.json"):
        for r in json.loads(path.read_text())["rows"]:
            if r["success"]:
                wins.add(f"{r['object_id']}__{r['protocol']}__{r['trial']}.npz")
    paths = []
    for name in protocols:
        found = sorted((out_dir / "episodes").glob(f"*__{name}__*.npz"), key=lambda p: (p.name not in wins, p.name))
        if not found:
            continue
        kwargs = {**(env_kwargs or {}), **dict((protocol_env or {}).get(name, {}))}
        frames, labels = render_episode(found[0], object_dir, kwargs)
        obj = found[0].name.split("__")[0]
        paths.append(frame_strip(frames, labels, out_dir / "strips" / f"{name}_{obj}.png"))
    return paths
