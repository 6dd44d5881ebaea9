"""The shared object-on-table task: robot, table, one library object, contact sensing, observations.

Every SynManDex task (Lift, Handover, PickPlace, InGrasp) is an :class:`ObjectTableEnv`:

**Scene** (world frame, metres, z up): the table top is the plane z = 0 (``table_scene``); the robot
(``bimanual_ur5e_xhand``, one articulation, 36 actuated joints) stands at the world origin; the task
object (``self.obj``) from the object library starts at its rest pose translated to ``object_xy``.
Tasks add their own actors in :meth:`_load_task_scene` (zone markers, bins, clutter).

**Object choice**: ``object_id`` when given (with ``object_dir``: an entry of that mesh folder);
otherwise, per env, a manifest object of ``split`` drawn with that env's episode seed (``reset(seed=s)``
picks the object of ``s``; the env reconfigures when the object changes).

**Episode start** (``reset(options=...)``): from the table: robot at its ``rest`` keyframe (+ Gaussian
``robot_init_qpos_noise`` rad), object at its rest pose (+ uniform ``object_xy_noise`` m and
``object_yaw_noise`` rad), turned by ``options["object_yaw"]`` rad about the world z axis. From a
possession state: ``options["possession"]`` (a :class:`~.possession.Possession`, its dict or a JSON
file) sets the robot joints and the object's world pose; ``self.possession_targets`` (B, 36) is then
the ``pd_joint_pos`` action that keeps the grasp closed (the squeezed finger targets).
``self.start_height`` is always the object's REST height on the table (the reference of every lift
and drop check), whatever the start.

**Info** (every task's ``evaluate()``): ``success``, ``failure`` (int code into ``self.FAILURES``,
0 = ``"none"``; the first violated condition; :meth:`failure_names` turns codes into names),
``lift_height`` (m above the rest height), ``is_lifted`` (>= ``lift_height``), ``left_touching``,
``right_touching``, ``is_touching`` (any robot link), plus task keys.

**Observations**: ``state`` (qpos/qvel in the 36-D order + extras with the object pose) or
``pointcloud`` (``{"agent", "extra", "pointcloud": {"xyz", "segmentation"}}``, synthetic by default;
scene actors such as bins and clutter count as ``Segment.TABLE``; no object pose in the extras).

**Backends**: ``physx_cpu`` (one env per process) and ``physx_cuda``. **Seeding**: ``reset(seed=s)``
reseeds gymnasium's ``np_random`` and ManiSkill's RNGs; ``enhanced_determinism`` makes
``reset(seed=s); reset()`` reproducible. **Divergence**: non-finite state raises :class:`SimulationError`.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import sapien
import torch
from gymnasium.utils import seeding

from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.structs import Actor
from mani_skill.utils.structs.pose import Pose
from mani_skill.utils.structs.types import DefaultMaterialsConfig, GPUMemoryConfig, SceneConfig, SimConfig

from synmandex_envs.agents.bimanual_ur5e_xhand import BimanualUR5eXHand
from synmandex_envs.observations import Segment, split_budget
from synmandex_envs.tasks.clouds import DEFAULT_POINT_FRACTIONS, HAND_AREA_WEIGHT, TaskPointClouds  # noqa: F401
from synmandex_envs.tasks.contact import RobotObjectContact
from synmandex_envs.tasks.possession import Possession
from synmandex_envs.tasks.scene_objects import (
    ObjectPool,
    TaskEnvError,
    build_object_actor,
    episode_seeds,
    object_for_seed,
    quat_mul,
    yaw_quat,
)
from synmandex_envs.tasks.table_scene import TableScene, TableSpec

OBJECT_XY = (0.0, 0.0)
"""World xy (m) of the object's rest position: centred between the two arms."""
POSSESSION_LIMIT_TOL = 0.05
"""rad: a possession qpos may lie this far past a joint limit (recorded from a squeezing hand); farther is an error"""
CAMERA_TARGET = (-0.1, 0.0, 0.15)


class SimulationError(RuntimeError):
    """The simulation produced non-finite state."""


def replayable_reset_options(options: dict | None = None) -> dict:
    """``env.reset`` options that rebuild the scene first (ManiSkill's ``reconfigure``; a caller's own
    ``reconfigure`` wins), so the episode that follows replays exactly in a fresh env. A plain reset
    of a reused scene keeps PhysX contact state from earlier episodes: replays of recorded lifts
    departed 1e-5 rad at the first finger contact and 0.01-0.1 rad by the lift. The rebuild costs
    ~0.4 s (Lift env, 2-core CPU)."""
    return {"reconfigure": True, **(options or {})}


class ObjectTableEnv(TaskPointClouds, BaseEnv):
    """Base of the SynManDex tasks (see the module docstring). Subclasses implement
    :meth:`_evaluate_task` and may add actors (:meth:`_load_task_scene`), per-episode state
    (:meth:`_initialize_task`) and point sources for their actors (:meth:`_scene_point_sources`)."""

    SUPPORTED_ROBOTS = ["bimanual_ur5e_xhand"]
    SUPPORTED_REWARD_MODES = ("normalized_dense", "dense", "sparse", "none")
    FAILURES: tuple[str, ...] = ("none",)
    """failure category names; ``info["failure"]`` indexes this tuple (0 = no failure)."""
    MAX_DENSE_REWARD = 5.0
    agent: BimanualUR5eXHand

    def __init__(self, *args, robot_uids: str = "bimanual_ur5e_xhand", object_id: str | None = None,
                 object_dir: str | None = None, split: str = "train", pointcloud_source: str = "synthetic",
                 num_points: int = 1024, point_fractions: dict | None = None, pointcloud_seed: int = 0,
                 camera_resolution: int = 128, lift_height: float = 0.10, hold_steps: int = 10,
                 object_xy: tuple[float, float] = OBJECT_XY, object_xy_noise: float = 0.0,
                 object_yaw_noise: float = 0.0, robot_init_qpos_noise: float = 0.0, table: TableSpec | None = None,
                 **kwargs):
        if pointcloud_source not in ("synthetic", "rendered"):
            raise TaskEnvError(f"pointcloud_source must be 'synthetic' or 'rendered', got {pointcloud_source!r}")
        if split not in ("train", "heldout"):
            raise TaskEnvError(f"split must be 'train' or 'heldout', got {split!r}")
        if int(num_points) <= 0:
            raise TaskEnvError(f"num_points must be positive, got {num_points}")
        if lift_height <= 0 or int(hold_steps) < 1:
            raise TaskEnvError(f"need lift_height > 0 and hold_steps >= 1, got {lift_height}, {hold_steps}")
        for name, value in (("object_xy_noise", object_xy_noise), ("object_yaw_noise", object_yaw_noise),
                            ("robot_init_qpos_noise", robot_init_qpos_noise)):
            if value < 0:
                raise TaskEnvError(f"{name} must be >= 0, got {value}")
        if object_dir is not None and object_id is None:
            raise TaskEnvError(f"object_dir={object_dir!r} needs object_id= (the folder entry to load)")
        self.object_id = object_id
        self.object_dir = None if object_dir is None else str(object_dir)
        self.split = split
        self.pointcloud_source = pointcloud_source
        self.num_points = int(num_points)
        fractions = dict(point_fractions or DEFAULT_POINT_FRACTIONS)
        self.point_fractions = {Segment(k) if not isinstance(k, str) else Segment[k.upper()]: float(v)
                                for k, v in fractions.items()}
        split_budget(self.num_points, self.point_fractions)  # validates early
        self.pointcloud_seed = int(pointcloud_seed)
        self.camera_resolution = int(camera_resolution)
        self.lift_height = float(lift_height)
        self.hold_steps = int(hold_steps)
        self.object_xy = tuple(float(v) for v in object_xy)
        self.object_xy_noise = float(object_xy_noise)
        self.object_yaw_noise = float(object_yaw_noise)
        self.robot_init_qpos_noise = float(robot_init_qpos_noise)
        self.table_spec = table or TableSpec()
        if object_id is not None:
            ObjectPool.get(object_id, self.object_dir)  # fail early, with the library's message, on an unknown id
            self._pool = [object_id]
        else:
            self._pool = ObjectPool.ids(split)
        self.loaded_object_ids: list[str] | None = None
        self.possession_targets: torch.Tensor | None = None
        kwargs.setdefault("enhanced_determinism", True)
        super().__init__(*args, robot_uids=robot_uids, **kwargs)

    # ------------------------------------------------------------------------------------------ #
    # configuration
    # ------------------------------------------------------------------------------------------ #
    @property
    def _default_sim_config(self):
        return SimConfig(
            sim_freq=100,
            control_freq=20,
            scene_config=SceneConfig(solver_position_iterations=20, contact_offset=0.005),
            default_materials_config=DefaultMaterialsConfig(static_friction=1.0, dynamic_friction=0.8),
            # GPU buffers grow with the env count (two 20-link hands per env), as in ManiSkill's hand tasks
            gpu_memory_config=GPUMemoryConfig(
                max_rigid_contact_count=self.num_envs * max(1024, self.num_envs) * 8,
                max_rigid_patch_count=self.num_envs * max(1024, self.num_envs) * 2,
                found_lost_pairs_capacity=2**26,
            ),
        )

    @property
    def _default_sensor_configs(self):
        # cameras only where an observation needs them (rendered clouds, rgb/depth/sensor_data modes)
        if self.obs_mode in ("state", "state_dict", "none") or (
                self.obs_mode == "pointcloud" and self.pointcloud_source == "synthetic"):
            return []
        r = self.camera_resolution
        eye_front, eye_side = (0.9, 0.0, 0.7), (0.2, 0.9, 0.6)
        return [
            CameraConfig("front_camera", sapien_utils.look_at(eye_front, CAMERA_TARGET), r, r, np.pi / 3, 0.01, 5.0),
            CameraConfig("side_camera", sapien_utils.look_at(eye_side, CAMERA_TARGET), r, r, np.pi / 3, 0.01, 5.0),
        ]

    @property
    def _default_human_render_camera_configs(self):
        pose = sapien_utils.look_at((0.75, 0.65, 0.75), CAMERA_TARGET)
        return CameraConfig("render_camera", pose, 640, 480, 1.0, 0.01, 10.0)

    # ------------------------------------------------------------------------------------------ #
    # reset / seeding / scene
    # ------------------------------------------------------------------------------------------ #
    def reset(self, seed=None, options=None):
        options = dict(options or {})
        if seed is not None:
            first = int(np.atleast_1d(np.asarray(seed))[0])
            self._np_random, self._np_random_seed = seeding.np_random(first)
            if (self.object_id is None and self.loaded_object_ids is not None and "env_idx" not in options
                    and not options.get("reconfigure", False)):
                wanted = [object_for_seed(self._pool, s) for s in episode_seeds(seed, self.num_envs)]
                if wanted != self.loaded_object_ids:
                    options["reconfigure"] = True
        return super().reset(seed=seed, options=options)

    def _load_agent(self, options: dict):
        super()._load_agent(options, sapien.Pose())

    def _load_lighting(self, options: dict):
        TableScene.load_lighting(self.scene, shadow=self.enable_shadow)

    def _load_scene(self, options: dict):
        self.table_scene = TableScene(self.scene, self.table_spec)
        self.table_scene.build()
        if self.object_id is not None:
            ids = [self.object_id] * self.num_envs
        else:
            ids = [object_for_seed(self._pool, s) for s in episode_seeds(self._episode_seed, self.num_envs)]
        self.loaded_object_ids = ids
        self.assets = [ObjectPool.get(i, self.object_dir if i == self.object_id else None) for i in ids]
        if len(set(ids)) == 1:
            self.obj = build_object_actor(self.scene, self.assets[0], list(range(self.num_envs)), "object",
                                          self.object_xy)
        else:
            # one actor per env, merged in env order so row i of every batched query is env i
            self.obj = Actor.merge([build_object_actor(self.scene, a, [i], f"object-{i}", self.object_xy)
                                    for i, a in enumerate(self.assets)], name="object")
        rest = np.stack([np.asarray(a.rest_pose.position, dtype=np.float64) for a in self.assets])
        rest_q = np.stack([np.asarray(a.rest_pose.quaternion, dtype=np.float64) for a in self.assets])
        self._rest_p = torch.as_tensor(rest, dtype=torch.float32, device=self.device)
        self._rest_q = torch.as_tensor(rest_q, dtype=torch.float32, device=self.device)
        self.start_height = torch.as_tensor(rest[:, 2], dtype=torch.float32, device=self.device).clone()
        """object centre height (m) resting on the table: the reference of every lift / drop check."""
        self.scene_actor_names: set[str] = set()
        """names of task actors that count as scene (``Segment.TABLE``) in point clouds"""
        self._load_task_scene(options)

    def _load_task_scene(self, options: dict) -> None:
        """Subclass hook: build task actors (add their names to ``scene_actor_names``)."""

    def _after_reconfigure(self, options):
        self._contact = RobotObjectContact(self)
        self._pc_generator = None
        if self.obs_mode == "pointcloud" and self.pointcloud_source == "synthetic":
            self._synthetic_pc = self._build_synthetic_pointcloud()
        if self.obs_mode == "pointcloud" and self.pointcloud_source == "rendered":
            self._segment_lut = self._build_segment_lut()

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        with torch.device(self.device):
            b = len(env_idx)
            possession = options.get("possession")
            if possession is not None:
                self._start_from_possession(env_idx, Possession.coerce(possession))
            else:
                self._start_from_table(env_idx, options)
            self.obj.set_linear_velocity(torch.zeros(b, 3))
            self.obj.set_angular_velocity(torch.zeros(b, 3))
            if self.obs_mode == "pointcloud" and self.pointcloud_source == "rendered":
                gen_seed = int(self._episode_seed[0]) if self._episode_seed is not None else 0
                self._pc_generator = torch.Generator(device=self.device).manual_seed(gen_seed)
            self._initialize_task(env_idx, options)

    def _start_from_table(self, env_idx: torch.Tensor, options: dict) -> None:
        b = len(env_idx)
        rest36 = torch.as_tensor(self.agent.keyframes["rest"].qpos, dtype=torch.float32,
                                 device=self.device).expand(b, -1).clone()
        if self.robot_init_qpos_noise > 0:
            rest36 = rest36 + torch.randn(b, 36) * self.robot_init_qpos_noise
            lim = self.agent.get_qlimits_ordered()
            rest36 = torch.clamp(rest36, lim[:, 0], lim[:, 1])
        self.agent.reset(self.agent.ordered_to_articulation(rest36))
        self.agent.robot.set_pose(sapien.Pose())
        p = self._rest_p[env_idx].clone()
        p[:, 0] += self.object_xy[0]
        p[:, 1] += self.object_xy[1]
        q = self._rest_q[env_idx].clone()
        if self.object_xy_noise > 0:
            p[:, :2] += (torch.rand(b, 2) * 2 - 1) * self.object_xy_noise
        yaw = torch.full((b,), float(options.get("object_yaw", 0.0)))
        if self.object_yaw_noise > 0:
            yaw = yaw + (torch.rand(b) * 2 - 1) * self.object_yaw_noise
        if bool((yaw != 0).any()):
            q = quat_mul(yaw_quat(yaw), q)
        self.obj.set_pose(Pose.create_from_pq(p, q))
        self.possession_targets = None

    def _start_from_possession(self, env_idx: torch.Tensor, state: Possession) -> None:
        if state.object_id is not None and any(self.loaded_object_ids[int(i)] != state.object_id for i in env_idx):
            raise TaskEnvError(f"possession state is for object {state.object_id!r}, the env holds "
                               f"{sorted(set(self.loaded_object_ids))}")
        b = len(env_idx)
        qpos = torch.as_tensor(state.qpos, dtype=torch.float32, device=self.device).expand(b, -1).clone()
        lim = self.agent.get_qlimits_ordered()
        outside = torch.maximum(lim[:, 0] - qpos, qpos - lim[:, 1]).amax()
        if float(outside) > POSSESSION_LIMIT_TOL:
            raise TaskEnvError(f"possession qpos lies {float(outside):.3f} rad outside the robot's joint limits")
        # a squeezed finger rests a few mrad past its (soft) PhysX limit: put it back on the limit
        qpos = torch.clamp(qpos, lim[:, 0], lim[:, 1])
        self.agent.reset(self.agent.ordered_to_articulation(qpos))
        self.agent.robot.set_pose(sapien.Pose())
        pose = torch.as_tensor(state.object_pose, dtype=torch.float32, device=self.device).expand(b, -1)
        self.obj.set_pose(Pose.create_from_pq(pose[:, :3], pose[:, 3:]))
        targets = torch.as_tensor(state.targets, dtype=torch.float32, device=self.device)
        self.possession_targets = targets.expand(self.num_envs, -1).clone()

    def _initialize_task(self, env_idx: torch.Tensor, options: dict) -> None:
        """Subclass hook: reset per-episode task state (streaks, latches) of ``env_idx``."""

    # ------------------------------------------------------------------------------------------ #
    # evaluation
    # ------------------------------------------------------------------------------------------ #
    def _check_finite(self, obj_pose: torch.Tensor, qpos: torch.Tensor) -> None:
        bad_obj = ~torch.isfinite(obj_pose).all(dim=1)
        bad_q = ~torch.isfinite(qpos).all(dim=1)
        if bool((bad_obj | bad_q).any()):
            envs = torch.nonzero(bad_obj | bad_q).flatten().tolist()
            what = ("object pose" if bool(bad_obj.any()) else "") + (" robot qpos" if bool(bad_q.any()) else "")
            raise SimulationError(f"simulation diverged (non-finite {what.strip()}) in env(s) {envs} at step "
                                  f"{self.elapsed_steps.tolist()}; object(s) {self.loaded_object_ids}")

    def evaluate(self) -> dict:
        obj_pose = self.obj.pose.raw_pose
        self._check_finite(obj_pose, self.agent.robot.get_qpos())
        height = obj_pose[:, 2] - self.start_height
        touch = self._contact.touching()
        common = {
            "lift_height": height,
            "is_lifted": height >= self.lift_height,
            "is_touching": touch["left"] | touch["right"] | touch["robot"],
            "left_touching": touch["left"],
            "right_touching": touch["right"],
        }
        return {**common, **self._evaluate_task(obj_pose, common)}

    def _evaluate_task(self, obj_pose: torch.Tensor, common: dict) -> dict:
        """Subclass hook: ``{"success": (B,) bool, "failure": (B,) int, ...}`` from the common info."""
        raise NotImplementedError

    def failure_code(self, conditions: Sequence[tuple[str, torch.Tensor]]) -> torch.Tensor:
        """``(B,)`` code of the FIRST violated condition: ``conditions`` = [(failure name, (B,) bool
        violated)] in the task's order; 0 (``"none"``) where none is violated."""
        code = torch.zeros(self.num_envs, dtype=torch.int64, device=self.device)
        for name, violated in reversed(list(conditions)):
            code = torch.where(violated, torch.full_like(code, self.FAILURES.index(name)), code)
        return code

    def failure_names(self, info: dict) -> list[str]:
        """Failure category names of ``info["failure"]`` (one per env)."""
        codes = np.asarray(info["failure"].cpu() if torch.is_tensor(info["failure"]) else info["failure"]).reshape(-1)
        return [self.FAILURES[int(c)] for c in codes]

    def compute_normalized_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        return self.compute_dense_reward(obs=obs, action=action, info=info) / self.MAX_DENSE_REWARD

    def _palm_poses(self) -> tuple[torch.Tensor, torch.Tensor]:
        return self.agent.palm_links["left"].pose.raw_pose, self.agent.palm_links["right"].pose.raw_pose

    def _reach_reward(self, sides: Sequence[str] = ("left", "right")) -> torch.Tensor:
        """1 - tanh(5 d), d the mean palm-to-object distance (m) of ``sides``."""
        p = self.obj.pose.p
        d = torch.stack([torch.linalg.norm(p - self.agent.palm_links[s].pose.p, dim=1) for s in sides]).mean(0)
        return 1 - torch.tanh(5 * d)

    # ------------------------------------------------------------------------------------------ #
    # observations
    # ------------------------------------------------------------------------------------------ #
    def _get_obs_extra(self, info: dict):
        left, right = self._palm_poses()
        obs = dict(left_palm_pose=left, right_palm_pose=right, **self._task_obs())
        if self.obs_mode in ("state", "state_dict"):
            pose = self.obj.pose.raw_pose
            obs.update(
                obj_pose=pose,
                obj_lin_vel=self.obj.get_linear_velocity(),
                obj_ang_vel=self.obj.get_angular_velocity(),
                obj_height=(pose[:, 2] - self.start_height)[:, None],
                left_palm_to_obj=pose[:, :3] - left[:, :3],
                right_palm_to_obj=pose[:, :3] - right[:, :3],
            )
            obs.update(self._task_state_obs())
        return obs

    def _task_obs(self) -> dict:
        """Subclass hook: task conditioning extras of every obs mode (e.g. which hand releases)."""
        return {}

    def _task_state_obs(self) -> dict:
        """Subclass hook: privileged task extras of ``state`` mode (e.g. a target position)."""
        return {}
