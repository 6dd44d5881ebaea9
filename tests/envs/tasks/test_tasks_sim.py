"""Handover / PickPlace / InGrasp on physx_cpu: gymnasium's checker, holding still, NaN errors,
possession starts (real contacts: the object carried on the back of a hand), and each task's
success / failure-category logic.

The logic tests drive the object pose by teleporting it (gravity off where it must hover) and script
the hand-contact sensor (``env._contact``): the real sensor is exercised by the possession tests
here and by the Lift tests; what is checked is the task's latch / streak / first-violated logic."""
from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
import trimesh

import synmandex_envs  # noqa: F401
from mani_skill.utils.structs.pose import Pose
from synmandex_envs.observations import Segment, shape_to_mesh
from synmandex_envs.tasks import Possession, SimulationError, TaskEnvError

OBJECT = "mug_000"
MAKE = dict(sim_backend="physx_cpu", render_backend="cpu", obs_mode="state", control_mode="pd_joint_pos")
TASKS = [("SynManDex-Handover-v0", {}), ("SynManDex-PickPlace-v0", {}),
         ("SynManDex-PickPlace-v0", {"protocol": "bin_drop", "num_clutter": 2}), ("SynManDex-InGrasp-v0", {})]
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def envs():
    made = {}

    def get(env_id: str, **kwargs):
        key = (env_id, tuple(sorted(kwargs.items())))
        if key not in made:
            made[key] = gym.make(env_id, object_id=OBJECT, **MAKE, **kwargs)
        return made[key]

    yield get
    for env in made.values():
        env.close()


class ScriptedContact:
    """Stands in for the env's contact sensor: returns the flags set on it."""

    def __init__(self):
        self.left = self.right = False

    def touching(self):
        return {"left": torch.tensor([self.left]), "right": torch.tensor([self.right]), "robot": torch.tensor([False])}


def _place(u, xyz, hover: bool = True):
    p = u.obj.pose.raw_pose.clone()
    p[0, :3] = torch.as_tensor(xyz, dtype=torch.float32)
    u.obj.set_pose(Pose.create(p))
    u.obj.set_linear_velocity(torch.zeros(1, 3))
    u.obj.set_angular_velocity(torch.zeros(1, 3))
    u.obj._bodies[0].disable_gravity = hover


def _palm_point(u, side: str, offset) -> np.ndarray:
    palm = u.agent.palm_links[side].pose.raw_pose[0]
    from synmandex_envs.observations import quat_apply

    return (palm[:3] + quat_apply(palm[3:][None], torch.tensor([offset], dtype=torch.float32))[0]).numpy()


def _hold(u):
    return u.agent.get_qpos_ordered()[0].clone()


@pytest.mark.parametrize("env_id, kwargs", TASKS)
def test_gymnasium_checker_passes_and_seeding_is_reproducible(env_id, kwargs):
    from gymnasium.utils.env_checker import check_env
    from mani_skill.utils.wrappers.gymnasium import CPUGymWrapper

    env = CPUGymWrapper(gym.make(env_id, object_id=OBJECT, robot_init_qpos_noise=0.02, object_yaw_noise=0.5,
                                 **MAKE, **kwargs))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_env(env, skip_render_check=True, skip_close_check=True)
        a, _ = env.reset(seed=3)
        b, _ = env.reset(seed=3)
        c, _ = env.reset(seed=4)
        assert np.array_equal(a, b) and not np.allclose(a, c)
    finally:
        env.close()


@pytest.mark.parametrize("env_id, kwargs", TASKS)
def test_holds_still_without_drift_and_names_the_first_failure(envs, env_id, kwargs):
    env = envs(env_id, **kwargs)
    env.reset(seed=0)
    u = env.unwrapped
    q0 = _hold(u)
    p0 = u.obj.pose.p.clone()
    clutter0 = [c.pose.p.clone() for c in getattr(u, "clutter", [])]
    for _ in range(100):
        obs, reward, _, _, info = env.step(q0)
    assert torch.isfinite(obs).all() and 0.0 <= float(reward) <= 1.0
    assert float(torch.linalg.norm(u.obj.pose.p - p0)) < 1e-3
    assert all(float(torch.linalg.norm(c.pose.p - c0)) < 1e-3 for c, c0 in zip(u.clutter, clutter0)) if clutter0 else True
    assert float((_hold(u) - q0).abs().max()) < 5e-3
    assert not bool(info["success"])
    assert u.failure_names(info) == ["pick_failed" if "PickPlace" in env_id else "no_possession"]


@pytest.mark.parametrize("env_id, kwargs", TASKS[:2] + TASKS[3:])
def test_non_finite_state_raises_a_named_error(envs, env_id, kwargs):
    env = envs(env_id, **kwargs)
    env.reset(seed=0)
    u = env.unwrapped
    p = u.obj.pose.raw_pose.clone()
    p[0, 2] = float("nan")
    u.obj.set_pose(Pose.create(p))
    with pytest.raises(SimulationError, match="non-finite object pose"):
        u.evaluate()
    env.reset(seed=0)
    assert torch.isfinite(u.obj.pose.raw_pose).all()


def _on_left_hand_back(u) -> np.ndarray:
    """World pose (7,) of the object resting on top of the left palm link at the rest keyframe."""
    palm = u.agent.palm_links["left"]
    mesh = trimesh.util.concatenate([m for m in (shape_to_mesh(s) for s in palm._bodies[0].get_collision_shapes())
                                     if m is not None])
    mesh.apply_transform(palm.pose.to_transformation_matrix()[0].numpy())
    lo, hi = mesh.bounds
    pose = u.obj.pose.raw_pose[0].clone().numpy()
    pose[:3] = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2] + float(u.start_height[0]) + 0.002]
    return pose


def test_possession_start_sets_robot_and_object_and_holds(envs):
    env = envs("SynManDex-InGrasp-v0")
    env.reset(seed=0)
    u = env.unwrapped
    rest = _hold(u).numpy()
    state = Possession(qpos=rest, object_pose=_on_left_hand_back(u), targets=rest, object_id=OBJECT)
    obs, info = env.reset(seed=0, options={"possession": state.to_dict()})
    assert np.allclose(u.obj.pose.raw_pose[0].numpy(), state.object_pose, atol=1e-5)
    assert torch.allclose(u.possession_targets[0], torch.as_tensor(rest, dtype=torch.float32))
    p0 = u.obj.pose.p.clone()
    for _ in range(60):
        _, _, _, _, info = env.step(u.possession_targets)
    # carried by the (real) left-hand contact, 0.25 m over the table, without sliding off
    assert bool(info["left_touching"]) and not bool(info["right_touching"]) and bool(info["is_lifted"])
    assert float(torch.linalg.norm(u.obj.pose.p - p0)) < 5e-3
    assert bool(info["possessed"]) and float(info["slip"]) < 5e-3
    # the contact points are where the object sits on the hand, normals pointing out of the object (down)
    pts, nrm, imp = u._contact.contact_points("left")
    assert len(pts) >= 3 and (imp > 0).all() and np.allclose(np.linalg.norm(nrm, axis=1), 1.0)
    bottom = float(u.obj.pose.p[0, 2]) - float(u.start_height[0])  # the object's base (it rests at start_height)
    assert np.abs(pts[:, 2] - bottom).max() < 0.01 and (nrm[:, 2] < -0.9).all()
    assert len(u._contact.contact_points("right")[0]) == 0
    assert u.failure_names(info) == ["no_transition"]  # the right hand never pushed
    env.reset(seed=0)  # a table reset clears the possession targets
    assert u.possession_targets is None
    with pytest.raises(TaskEnvError, match="possession state is for object"):
        env.reset(seed=0, options={"possession": Possession(rest, state.object_pose, object_id="can_000")})
    # a finger recorded a few mrad past its limit is put back on it; far outside is an error
    lim = u.agent.get_qlimits_ordered().numpy()
    past = rest.copy()
    past[30] = lim[30, 1] + 0.01
    env.reset(seed=0, options={"possession": Possession(past, state.object_pose)})
    assert abs(float(u.agent.get_qpos_ordered()[0, 30]) - lim[30, 1]) < 1e-4
    past[30] = lim[30, 1] + 0.2
    with pytest.raises(TaskEnvError, match="outside the robot's joint limits"):
        env.reset(seed=0, options={"possession": Possession(past, state.object_pose)})


def _run(env, script):
    """Step through ``script``: (left touching, right touching, object xyz or None, hover) per step."""
    u = env.unwrapped
    hold = _hold(u)
    infos = []
    for left, right, xyz, hover in script:
        u._contact.left, u._contact.right = left, right
        if xyz is not None:
            _place(u, xyz, hover)
        infos.append(env.step(hold)[4])
    return infos


def _scripted(env, seed=0, **options):
    env.reset(seed=seed, options=options)
    env.unwrapped._contact = ScriptedContact()
    return env.unwrapped


@pytest.mark.parametrize("release", ["left", "right"])
def test_handover_success_and_failure_categories(envs, release):
    env = envs("SynManDex-Handover-v0")
    u = _scripted(env, release_side=release)
    receiver = "right" if release == "left" else "left"
    n = u.hold_steps
    z = float(u.start_height[0]) + 0.12  # below the palm (the hands are 0.3 m up): touching nothing
    at = lambda dx=0.0: _palm_point(u, receiver, [0.0, 0.0, 0.0])[:2].tolist() + [z + dx]  # noqa: E731
    both = (True, True)
    only = (release == "left" and (False, True)) or (True, False)   # receiver only
    keep = [(*both, at(), True)] * 3 + [(*only, at(), True)] * n
    infos = _run(env, keep)
    assert bool(infos[0]["two_hand_possession"]) and u.failure_names(infos[2]) == ["not_released"]
    assert bool(infos[3]["released"]) and not bool(infos[-2]["success"]) and bool(infos[-1]["success"])
    assert float(infos[-1]["slip"]) < 1e-3
    # slip: after release the object moves 3 cm in the receiver's palm frame
    _scripted(env, release_side=release)
    infos = _run(env, [(*both, at(), True)] * 3 + [(*only, at(0.03), True)] * (n + 1))
    assert u.failure_names(infos[-1]) == ["release_slip"] and float(infos[-1]["slip"]) > 0.029
    # drop: nobody holds it after the release
    _scripted(env, release_side=release)
    infos = _run(env, [(*both, at(), True)] * 3 + [(False, False, None, False)] * 4)
    assert u.failure_names(infos[-1]) == ["release_drop"]
    # asymmetric contact: lifted by one hand only, never by both
    _scripted(env, release_side=release)
    infos = _run(env, [(*only, at(), True)] * 4)
    assert u.failure_names(infos[-1]) == ["asymmetric_contact"]
    u.obj._bodies[0].disable_gravity = False


def _rest_at(u, xy) -> list[float]:
    return [xy[0], xy[1], float(u.start_height[0])]


def test_pick_place_zone_success_overshoot_and_drop(envs):
    env = envs("SynManDex-PickPlace-v0")
    u = _scripted(env)
    n = u.hold_steps
    up = [0.0, 0.0, float(u.start_height[0]) + 0.2]
    target = list(u.target_xy)
    carry = [(False, True, up, True)] * 2
    place = [(False, True, _rest_at(u, target), False)] + [(False, False, None, False)] * (n + 2)
    infos = _run(env, carry + place)
    assert u.failure_names(infos[0]) == ["not_placed"] and bool(infos[0]["was_lifted"])
    assert bool(infos[2]["landed"]) and u.failure_names(infos[2]) == ["not_released"]
    assert bool(infos[-1]["success"]) and float(infos[-1]["target_distance"]) < 1e-3
    # placed (hand in contact at touch-down) but 12 cm off: overshoot
    u = _scripted(env)
    off = [target[0], target[1] + 0.12]
    infos = _run(env, carry + [(False, True, _rest_at(u, off), False)] + [(False, False, None, False)] * 3)
    assert u.failure_names(infos[-1]) == ["placement_overshoot"]
    # let go in the air far from the zone: dropped
    u = _scripted(env)
    infos = _run(env, carry + [(False, False, _rest_at(u, [0.2, 0.2]), False)] + [(False, False, None, False)] * 2)
    assert u.failure_names(infos[-1]) == ["dropped"]
    u = _scripted(env)
    assert u.failure_names(_run(env, [(False, False, None, False)])[0]) == ["pick_failed"]


def test_pick_place_offhand_must_release_before_touch_down(envs):
    env = envs("SynManDex-PickPlace-v0", protocol="offhand_support")
    u = _scripted(env)
    up = [0.0, 0.0, float(u.start_height[0]) + 0.2]
    infos = _run(env, [(True, True, up, True)] * 2 + [(True, True, _rest_at(u, u.target_xy), False)]
                 + [(False, False, None, False)] * 3)
    assert u.failure_names(infos[-1]) == ["late_offhand_release"]
    u = _scripted(env)
    infos = _run(env, [(True, True, up, True), (False, True, up, True), (False, True, _rest_at(u, u.target_xy), False)]
                 + [(False, False, None, False)] * (u.hold_steps + 2))
    assert bool(infos[-1]["success"])


def test_bin_drop_scene_clutter_and_success(envs):
    env = envs("SynManDex-PickPlace-v0", protocol="bin_drop", num_clutter=2)
    u = _scripted(env, seed=1)
    assert len(u.clutter) == 2 and u.bin is not None and "bin" in u.scene_actor_names
    start = u.obj.pose.p[0, :2]
    for k, c in enumerate(u.clutter):
        from synmandex_envs.tasks.pick_place import footprint_radius

        d = float(torch.linalg.norm(c.pose.p[0, :2] - start))
        assert d >= footprint_radius(u.assets[0]) + footprint_radius(u.clutter_assets[k][0]) - 1e-4
    up = [0.0, 0.0, float(u.start_height[0]) + 0.2]
    over = [u.target_xy[0], u.target_xy[1], float(u.start_height[0]) + 0.15]  # bottom above the rim
    infos = _run(env, [(False, True, up, True), (False, True, over, True), (False, False, over, False)]
                 + [(False, False, None, False)] * 30)
    assert bool(infos[-1]["landed"]) and bool(infos[-1]["in_target"]) and bool(infos[-1]["success"])
    u = _scripted(env, seed=1)
    infos = _run(env, [(False, True, up, True), (False, False, _rest_at(u, [0.25, 0.2]), False)]
                 + [(False, False, None, False)] * 3)
    assert u.failure_names(infos[-1]) == ["missed_bin"]


def test_bin_drop_pointcloud_counts_bin_and_clutter_as_scene():
    env = gym.make("SynManDex-PickPlace-v0", object_id=OBJECT, protocol="bin_drop", num_clutter=2, num_points=512,
                   **{**MAKE, "obs_mode": "pointcloud"})
    try:
        obs, _ = env.reset(seed=1)
        u = env.unwrapped
        seg = obs["pointcloud"]["segmentation"][0]
        xyz = obs["pointcloud"]["xyz"][0]
        table = xyz[seg == Segment.TABLE]
        assert [int((seg == s).sum()) for s in (Segment.OBJECT, Segment.ROBOT, Segment.TABLE)] == [256, 205, 51]
        assert int((table[:, 2] > 0.005).sum()) >= 20  # bin walls and clutter stand above the table plane
        assert torch.allclose(obs["extra"]["target_pos"][0, :2], torch.tensor(u.target_xy))
        assert "obj_pose" not in obs["extra"]
    finally:
        env.close()


def test_in_grasp_success_slip_and_contact_loss(envs):
    env = envs("SynManDex-InGrasp-v0")
    u = _scripted(env)
    n, m = u.hold_steps, u.transition_steps
    z = float(u.start_height[0]) + 0.12
    at = lambda dz=0.0: _palm_point(u, "left", [0.0, 0.0, 0.0])[:2].tolist() + [z + dz]  # noqa: E731
    script = [(True, False, at(), True)] * 2 + [(True, True, at(), True)] * m + [(True, False, at(), True)] * n
    infos = _run(env, script)
    assert bool(infos[0]["possessed"]) and u.failure_names(infos[0]) == ["no_transition"]
    assert u.failure_names(infos[2]) == ["no_transition"] and int(infos[2 + m - 1]["active_contact_steps"]) == m
    assert bool(infos[-1]["success"]) and not bool(infos[-2]["success"])
    u = _scripted(env)
    infos = _run(env, script[:2 + m] + [(True, False, at(0.03), True)] * 2)
    assert u.failure_names(infos[-1]) == ["slip"]
    u = _scripted(env)
    infos = _run(env, script[:2] + [(False, True, at(), True)] * 2 + script[2:])
    assert u.failure_names(infos[-1]) == ["contact_lost"] and bool(infos[-1]["contact_lost"])
    u.obj._bodies[0].disable_gravity = False
