"""Synthetic admitted episodes and rejected rows for the dataset tests."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_data.dataset import EpisodeFrames, EpisodeMeta, Phase, make_keyframe


def synthetic_episode(object_id: str, seed_index: int, num_frames: int, num_points: int = 64,
                      hands: str = "right", rng_seed: int = 0) -> tuple[EpisodeFrames, EpisodeMeta]:
    """A plausible episode: smooth joint ramps, points inside a 1.5 m box, all six phases in order."""
    rng = np.random.default_rng([rng_seed, seed_index, num_frames])
    T, N = num_frames, num_points
    t = np.linspace(0.0, 1.0, T)[:, None]
    state = (rng.uniform(-1, 1, 36) * t + rng.normal(0, 0.01, (T, 36))).astype(np.float64)
    action = state + 0.05
    points = rng.uniform([-0.6, -0.6, 0.0], [0.6, 0.6, 1.5], (T, N, 3))
    segments = rng.integers(0, 3, (T, N))
    bounds = np.linspace(0, T, len(Phase) + 1).astype(int)[:-1]
    phase = np.searchsorted(bounds, np.arange(T), side="right") - 1
    frames = EpisodeFrames(state=state, action=action, points=points, segments=segments, phase=phase,
                           task="lift the mug")
    sides = ("left", "right") if hands == "both" else (hands,)
    hand_poses = [{"side": s, "position": rng.normal(0, 0.1, 3).tolist(), "quaternion": [1.0, 0, 0, 0],
                   "joints": rng.uniform(0, 1, 12).tolist(), "hand": f"xhand_{s}"} for s in sides]
    prov = {"object_id": object_id, "source": "human_prior", "seed_index": seed_index, "rng_seed": rng_seed}
    meta = EpisodeMeta(object_id=object_id, class_name="mug", split="train", hands=hands,
                       roles={s: "power" for s in sides}, phase_boundaries=frames.phase_boundaries(),
                       keyframe=make_keyframe(hand_poses, [0.5, 0.0, 0.05], [1, 0, 0, 0]),
                       grasp_metrics={"q1": 0.012 + seed_index * 1e-3, "penetration_m": 0.0004, "fc": True},
                       ik_residuals={"wrist_m": 0.0007, "wrist_rad": 0.004, "keypoint_m": 0.003},
                       lift_height=0.12, held_at_end=seed_index % 2 == 0, seed_source="human_prior",
                       provenance=prov, extras={"dr": {"table_hsv": [0.1, 0.2, 0.3]}})
    return frames, meta


def rejected_row(object_id: str, seed_index: int, failure: str = "lift_failed") -> dict:
    return {"object_id": object_id, "failure": failure, "stage": "lift",
            "provenance": {"object_id": object_id, "source": "random", "seed_index": seed_index, "rng_seed": 7},
            "lift_height": 0.031, "ik_wrist_m": 0.002}


@pytest.fixture(scope="session")
def make_episode():
    """``make_episode(object_id, seed_index, num_frames, num_points=64, hands="right")``."""
    return synthetic_episode


@pytest.fixture(scope="session")
def make_rejected():
    """``make_rejected(object_id, seed_index, failure="lift_failed")``."""
    return rejected_row
