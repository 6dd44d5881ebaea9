"""Fast tests of the task suite's parts: registration, possession records, scene geometry helpers,
frame maths, streaks and the first-violated-condition rule (no simulation)."""
from __future__ import annotations

import json
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

import synmandex_envs  # noqa: F401  (registers the envs)
from mani_skill.utils.registration import REGISTERED_ENVS
from synmandex_envs.tasks import Possession, TaskEnvError, load_possession, save_possession
from synmandex_envs.tasks.base import ObjectTableEnv, replayable_reset_options
from synmandex_envs.tasks.contact import StepStreak
from synmandex_envs.tasks.pick_place import footprint_radius
from synmandex_envs.tasks.scene_objects import bin_boxes, others_for_seed, pose_in_frame, quat_angle

MAKE = dict(sim_backend="physx_cpu", render_backend="cpu")
TASKS = {"SynManDex-Handover-v0": 300, "SynManDex-PickPlace-v0": 400, "SynManDex-InGrasp-v0": 400,
         "SynManDex-Lift-v0": 200}


def _wxyz(rot: Rotation) -> np.ndarray:
    x, y, z, w = rot.as_quat()
    return np.array([w, x, y, z])


def test_tasks_are_registered_with_gym_and_maniskill():
    for env_id, steps in TASKS.items():
        assert env_id in gym.registry and REGISTERED_ENVS[env_id].max_episode_steps == steps


def _state(**kw) -> dict:
    d = {"qpos": np.linspace(-0.1, 0.1, 36), "object_pose": [0.1, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0]}
    d.update(kw)
    return d


def test_replayable_reset_rebuilds_the_scene_and_keeps_the_callers_options():
    assert replayable_reset_options() == {"reconfigure": True}
    assert replayable_reset_options({"object_yaw": 0.5}) == {"reconfigure": True, "object_yaw": 0.5}
    assert replayable_reset_options({"reconfigure": False})["reconfigure"] is False  # the caller's choice wins


def test_possession_round_trips_through_a_keyframe_file(tmp_path):
    state = Possession.from_dict(_state(targets=np.full(36, 0.05), object_id="mug_000", extras={"seed": 3}))
    path = save_possession(state, tmp_path / "kf" / "mug.json")
    back = load_possession(path)
    assert np.allclose(back.qpos, state.qpos) and np.allclose(back.targets, 0.05)
    assert np.allclose(back.object_pose, state.object_pose) and back.object_id == "mug_000" and back.extras == {"seed": 3}
    assert Possession.coerce(str(path)).object_id == "mug_000" and Possession.coerce(state) is state
    assert json.loads(path.read_text())["format"] == "synmandex-possession-v1"
    # targets default to qpos (hold the joints where they are)
    assert np.allclose(Possession.from_dict(_state()).targets, np.linspace(-0.1, 0.1, 36))


@pytest.mark.parametrize("bad, match", [
    (dict(qpos=np.zeros(35)), "qpos must be 36"),
    (dict(object_pose=[0, 0, 0, 2.0, 0, 0, 0]), "unit"),
    (dict(targets=[np.nan] * 36), "targets must be 36 finite"),
    (dict(format="other-v9"), "format"),
])
def test_bad_possession_states_are_rejected_by_name(bad, match):
    with pytest.raises(TaskEnvError, match=match):
        Possession.from_dict(_state(**bad))


def test_missing_possession_file_and_keys_are_named(tmp_path):
    with pytest.raises(TaskEnvError, match="does not exist"):
        load_possession(tmp_path / "nope.json")
    with pytest.raises(TaskEnvError, match="object_pose"):
        Possession.from_dict({"qpos": [0.0] * 36})


@pytest.mark.parametrize("env_id, kwargs, match", [
    ("SynManDex-Handover-v0", dict(release_side="up"), "side"),
    ("SynManDex-Handover-v0", dict(slip_threshold=0.0), "slip_threshold"),
    ("SynManDex-PickPlace-v0", dict(protocol="juggle"), "protocol"),
    ("SynManDex-PickPlace-v0", dict(zone_radius=-0.1), "zone_radius"),
    ("SynManDex-InGrasp-v0", dict(stabilizing_side="both"), "side"),
    ("SynManDex-InGrasp-v0", dict(transition_steps=0), "transition_steps"),
    ("SynManDex-InGrasp-v0", dict(hold_steps=0), "hold_steps"),
])
def test_bad_task_arguments_are_rejected_before_simulation(env_id, kwargs, match):
    with pytest.raises(TaskEnvError, match=match):
        gym.make(env_id, object_id="mug_000", **MAKE, **kwargs)


def test_bin_boxes_enclose_the_inner_floor():
    inner, height, wall = (0.2, 0.16), 0.06, 0.01
    boxes = bin_boxes(inner, height, wall)
    assert len(boxes) == 5
    lo = np.array([c - h for c, h in boxes])
    hi = np.array([c + h for c, h in boxes])
    # no box intrudes into the open inner volume
    for l, h in zip(lo, hi):
        overlap = (np.minimum(h[:2], [0.1, 0.08]) - np.maximum(l[:2], [-0.1, -0.08]))
        assert (overlap <= 1e-9).any() or h[2] <= 1e-9
    # the walls close the inner rectangle on all four sides and reach the rim
    assert np.isclose(hi[:, 2].max(), height) and np.isclose(lo[:, 2].min(), -wall)
    assert np.isclose(lo[:, 0].min(), -0.1 - wall) and np.isclose(hi[:, 1].max(), 0.08 + wall)


def test_clutter_choice_is_deterministic_and_excludes_the_object():
    pool = [f"o{i}" for i in range(20)]
    a = others_for_seed(pool, 5, 3, "o4")
    assert a == others_for_seed(pool, 5, 3, "o4") and len(set(a)) == 3 and "o4" not in a
    assert others_for_seed(pool, 6, 3, "o4") != a
    with pytest.raises(TaskEnvError, match="clutter"):
        others_for_seed(pool[:3], 0, 3, "o0")


def test_footprint_radius_covers_the_xy_extent():
    asset = SimpleNamespace(extents=np.array([0.3, 0.4, 0.05]))  # lying: the two largest are xy
    assert np.isclose(footprint_radius(asset), 0.25)


def test_pose_in_frame_matches_scipy():
    r_f, r_p = Rotation.random(2, random_state=4)
    frame = torch.tensor([[0.1, -0.2, 0.3, *_wxyz(r_f)]])
    pose = torch.tensor([[0.4, 0.1, 0.0, *_wxyz(r_p)]])
    p, q = pose_in_frame(frame, pose)
    want_p = r_f.inv().apply(np.array([0.3, 0.3, -0.3]))
    assert np.allclose(p[0].numpy(), want_p, atol=1e-6)
    assert float(quat_angle(q, torch.tensor(_wxyz(r_f.inv() * r_p))[None].float())) < 1e-3


def test_step_streak_counts_each_control_step_once():
    s = StepStreak(2, "cpu")
    s.reset(torch.arange(2))
    yes, no = torch.tensor([True, True]), torch.tensor([True, False])
    assert s.update(yes, torch.tensor([0, 0])).tolist() == [0, 0]  # the reset-time evaluate: not a step
    for t in (1, 1, 1, 2):  # step 1 evaluated three times
        out = s.update(yes, torch.tensor([t, t]))
    assert out.tolist() == [2, 2]
    assert s.update(no, torch.tensor([3, 3])).tolist() == [3, 0]


def test_failure_code_is_the_first_violated_condition():
    fake = SimpleNamespace(FAILURES=("none", "a", "b", "c"), num_envs=3, device="cpu")
    conds = [("a", torch.tensor([False, False, True])), ("b", torch.tensor([True, False, True])),
             ("c", torch.tensor([True, False, False]))]
    code = ObjectTableEnv.failure_code(fake, conds)
    assert code.tolist() == [2, 0, 1]
    assert ObjectTableEnv.failure_names(fake, {"failure": code}) == ["b", "none", "a"]
