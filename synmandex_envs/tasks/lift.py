"""``SynManDex-Lift-v0``: lift one manifest object off the table with the bimanual UR5e + XHand.

**Scene** (world frame, metres, z up): the table top is the plane z = 0 (``table_scene``); the robot
(``bimanual_ur5e_xhand``, one articulation, 36 actuated joints) stands at the pose its description
gives (base at the world origin, see ``synmandex_envs/robots/bimanual.py``); one object from the
object library sits at its rest pose on the table, translated to ``object_xy``.

**Object choice**: ``object_id`` when given (the same in every parallel env; with ``object_dir`` it names
an entry of that external mesh folder, one object per sub-folder or mesh file, e.g. a YCB-style
``*/textured.obj`` tree, imported through ``synmandex_envs.objects.source.load_object``); otherwise, per
env, a manifest object of ``split`` drawn with that env's episode seed (``reset(seed=s)`` picks the object of
``s``; the env reconfigures when the object changes). Collision: the object's CoACD convex parts;
visual: its mesh; mass, centre of mass and inertia from the asset.

**Episode start**: robot at its ``rest`` keyframe (+ optional Gaussian ``robot_init_qpos_noise``, rad),
object at its rest pose (+ optional uniform ``object_xy_noise`` m and ``object_yaw_noise`` rad), turned
about the world z axis by ``reset(options={"object_yaw": rad})`` when given (the generator places
the object where its keyframe was solved).
The sampled noise comes from torch seeded by the episode seed.

**Success** (``evaluate()["success"]``): the object's centre is at least ``lift_height`` (0.10 m) above
its height at episode start AND (when ``require_contact``, the default) the object touches some robot
link, for ``hold_steps`` (10) consecutive control steps (0.5 s at 20 Hz). A thrown or teleported
object that no robot link touches never succeeds. ``held_steps`` counts the current streak.

**Dense reward** (max 5, ``normalized_dense`` = dense / 5): ``reach`` = 1 - tanh(5 d) with d the mean
palm-to-object distance of the two hands; ``grasp`` = fraction of hands touching the object;
``lift`` = 2 * clip(height / lift_height, 0, 1) while touching; ``hold`` = held_steps / hold_steps;
success gives 5.

**Observations**: ``state``: agent ``qpos``/``qvel`` (36-D order) + extras (palm poses, object pose,
velocities, height, palm-to-object vectors) flattened. ``pointcloud``: ``{"agent", "extra",
"pointcloud": {"xyz" (B, P, 3), "segmentation" (B, P)}}`` with ``P = num_points`` and segment ids of
:class:`synmandex_envs.observations.Segment`; ``pointcloud_source="synthetic"`` (default, points
on meshes moved by poses) or ``"rendered"`` (two depth cameras, cropped to the table patch around
the object and resampled to P points with the same expected per-segment shares; adds ``rgb``).
Extras in point-cloud mode hold only robot-side data (palm poses), never the object's pose.

**Backends**: ``physx_cpu`` (one env per process: ManiSkill 3.0.1 refuses ``num_envs > 1`` on the CPU
backend and says to use one process per env, e.g. gymnasium's AsyncVectorEnv) and ``physx_cuda``
(any ``num_envs``). Everything in the step path is torch on ``self.device``.

**Seeding**: ``reset(seed=s)`` reseeds gymnasium's ``np_random`` and ManiSkill's main and episode RNGs;
the env runs with ManiSkill's ``enhanced_determinism`` so ``reset(seed=s); reset()`` is reproducible
(gymnasium's env checker passes with ``CPUGymWrapper``).

**Divergence**: a non-finite robot qpos or object pose raises :class:`SimulationError` naming it.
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
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs import Actor
from mani_skill.utils.structs.pose import Pose
from mani_skill.utils.structs.types import DefaultMaterialsConfig, GPUMemoryConfig, SceneConfig, SimConfig

from synmandex_envs.agents.bimanual_ur5e_xhand import BimanualUR5eXHand
from synmandex_envs.observations import (
    PointSource,
    Segment,
    SyntheticPointCloud,
    link_point_sources,
    rendered_to_fixed,
    sample_meshes,
    split_budget,
    table_points,
)
from synmandex_envs.tasks.table_scene import TableScene, TableSpec

DEFAULT_POINT_FRACTIONS = {Segment.OBJECT: 0.5, Segment.ROBOT: 0.4, Segment.TABLE: 0.1}
"""Share of the synthetic cloud's points per segment."""
HAND_AREA_WEIGHT = 4.0
"""Hand links get 4x their surface share of the robot's synthetic points (the hands matter most)."""
OBJECT_XY = (0.0, 0.0)
"""World xy (m) of the object's rest position: centred between the two arms."""
CAMERA_TARGET = (-0.1, 0.0, 0.15)


class LiftEnvError(ValueError):
    """Bad argument to the Lift env."""


class SimulationError(RuntimeError):
    """The simulation produced non-finite state."""


class ObjectPool:
    """The object library behind the env (imported lazily: the objects package is heavy)."""

    @staticmethod
    def ids(split: str) -> list[str]:
        from synmandex_envs.objects import list_objects

        ids = [r.object_id for r in list_objects(split)]
        if not ids:
            raise LiftEnvError(f"no objects in split {split!r}")
        return ids

    @staticmethod
    def get(object_id: str, object_dir: str | None = None):
        from synmandex_envs.objects.source import load_object

        return load_object(object_id, object_dir)


def object_for_seed(pool: Sequence[str], seed: int) -> str:
    """The object of an episode seed: uniform over ``pool``, deterministic in ``seed``."""
    return pool[int(np.random.RandomState(int(seed) % 2**32).randint(len(pool)))]


def episode_seeds(seed, num_envs: int) -> np.ndarray:
    """ManiSkill 3.0.1's per-env episode seeds for ``reset(seed=seed)`` (mirrors ``_set_episode_rng``)."""
    seeds = np.atleast_1d(np.asarray(seed, dtype=np.int64))
    if len(seeds) == 1 and num_envs > 1:
        seeds = np.concatenate((seeds, np.random.RandomState(seeds[0]).randint(2**31, size=(num_envs - 1,))))
    return seeds


def inertia_frame(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (3,) and the rotation (wxyz) of the principal axes of a 3x3 inertia tensor."""
    inertia = 0.5 * (np.asarray(inertia, dtype=np.float64) + np.asarray(inertia, dtype=np.float64).T)
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(axes).as_quat()
    return np.maximum(moments, 1e-9), np.array([w, x, y, z])


@register_env("SynManDex-Lift-v0", max_episode_steps=200)
class LiftEnv(BaseEnv):
    """Bimanual lift of one object (see the module docstring for scene, success, reward, obs)."""

    SUPPORTED_ROBOTS = ["bimanual_ur5e_xhand"]
    SUPPORTED_REWARD_MODES = ("normalized_dense", "dense", "sparse", "none")
    agent: BimanualUR5eXHand

    def __init__(
        self,
        *args,
        robot_uids: str = "bimanual_ur5e_xhand",
        object_id: str | None = None,
        object_dir: str | None = None,
        split: str = "train",
        pointcloud_source: str = "synthetic",
        num_points: int = 1024,
        point_fractions: dict | None = None,
        pointcloud_seed: int = 0,
        camera_resolution: int = 128,
        lift_height: float = 0.10,
        hold_steps: int = 10,
        require_contact: bool = True,
        object_xy: tuple[float, float] = OBJECT_XY,
        object_xy_noise: float = 0.0,
        object_yaw_noise: float = 0.0,
        robot_init_qpos_noise: float = 0.0,
        table: TableSpec | None = None,
        **kwargs,
    ):
        if pointcloud_source not in ("synthetic", "rendered"):
            raise LiftEnvError(f"pointcloud_source must be 'synthetic' or 'rendered', got {pointcloud_source!r}")
        if split not in ("train", "heldout"):
            raise LiftEnvError(f"split must be 'train' or 'heldout', got {split!r}")
        if int(num_points) <= 0:
            raise LiftEnvError(f"num_points must be positive, got {num_points}")
        if lift_height <= 0 or int(hold_steps) < 1:
            raise LiftEnvError(f"need lift_height > 0 and hold_steps >= 1, got {lift_height}, {hold_steps}")
        for name, value in (("object_xy_noise", object_xy_noise), ("object_yaw_noise", object_yaw_noise),
                            ("robot_init_qpos_noise", robot_init_qpos_noise)):
            if value < 0:
                raise LiftEnvError(f"{name} must be >= 0, got {value}")
        if object_dir is not None and object_id is None:
            raise LiftEnvError(f"object_dir={object_dir!r} needs object_id= (the folder entry to load)")
        self.object_id = object_id
        self.object_dir = None if object_dir is None else str(object_dir)
        self.split = split
        self.pointcloud_source = pointcloud_source
        self.num_points = int(num_points)
        self.point_fractions = dict(point_fractions or DEFAULT_POINT_FRACTIONS)
        self.point_fractions = {Segment(k) if not isinstance(k, str) else Segment[k.upper()]: float(v)
                                for k, v in self.point_fractions.items()}
        split_budget(self.num_points, self.point_fractions)  # validates early
        self.pointcloud_seed = int(pointcloud_seed)
        self.camera_resolution = int(camera_resolution)
        self.lift_height = float(lift_height)
        self.hold_steps = int(hold_steps)
        self.require_contact = bool(require_contact)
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
        eye_front = (0.9, 0.0, 0.7)
        eye_side = (0.2, 0.9, 0.6)
        return [
            CameraConfig("front_camera", sapien_utils.look_at(eye_front, CAMERA_TARGET), r, r, np.pi / 3, 0.01, 5.0),
            CameraConfig("side_camera", sapien_utils.look_at(eye_side, CAMERA_TARGET), r, r, np.pi / 3, 0.01, 5.0),
        ]

    @property
    def _default_human_render_camera_configs(self):
        pose = sapien_utils.look_at((0.75, 0.65, 0.75), CAMERA_TARGET)
        return CameraConfig("render_camera", pose, 640, 480, 1.0, 0.01, 10.0)

    # ------------------------------------------------------------------------------------------ #
    # reset / seeding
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
            self.obj = self._build_object(self.assets[0], list(range(self.num_envs)), "object")
        else:
            # one actor per env, merged in env order so row i of every batched query is env i
            self.obj = Actor.merge([self._build_object(a, [i], f"object-{i}") for i, a in enumerate(self.assets)],
                                   name="object")
        rest = np.stack([np.asarray(a.rest_pose.position, dtype=np.float64) for a in self.assets])
        rest_q = np.stack([np.asarray(a.rest_pose.quaternion, dtype=np.float64) for a in self.assets])
        self._rest_p = torch.as_tensor(rest, dtype=torch.float32, device=self.device)
        self._rest_q = torch.as_tensor(rest_q, dtype=torch.float32, device=self.device)
        self.start_height = torch.zeros(self.num_envs, device=self.device)
        """object centre height (m) at episode start: the reference of ``lift_height``."""
        self.held_steps = torch.zeros(self.num_envs, dtype=torch.int32, device=self.device)
        self._counted_step = torch.full((self.num_envs,), -1, dtype=torch.int32, device=self.device)

    def _build_object(self, asset, env_ids: list[int], name: str) -> Actor:
        builder = self.scene.create_actor_builder()
        parts = asset.convex_parts
        if not parts:
            raise LiftEnvError(f"object {asset.object_id} has no convex parts")
        material = sapien.physx.PhysxMaterial(1.0, 0.8, 0.0)
        for part in parts:
            builder.add_convex_collision_from_file(str(part), material=material)
        builder.add_visual_from_file(str(asset.mesh_path), material=sapien.render.RenderMaterial(
            base_color=(0.2, 0.45, 0.8, 1.0), roughness=0.5))
        moments, axes_q = inertia_frame(asset.inertia)
        builder.set_mass_and_inertia(float(asset.mass), sapien.Pose(p=np.asarray(asset.com, dtype=np.float64), q=axes_q),
                                     moments)
        p, q = asset.rest_pose
        builder.initial_pose = sapien.Pose(p=np.asarray(p) + np.array([*self.object_xy, 0.0]), q=np.asarray(q))
        builder.set_scene_idxs(env_ids)
        actor = builder.build(name=name)
        shapes = actor._bodies[0].get_collision_shapes()
        if len(shapes) != len(parts):
            # SAPIEN's builder swallows mesh-cooking errors; a missing part means a hole in the object.
            raise LiftEnvError(f"object {asset.object_id}: {len(parts)} convex parts but {len(shapes)} collision "
                               f"shapes were cooked (bad part file among {parts[:3]}...)")
        return actor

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
                qz = torch.stack([torch.cos(yaw / 2), torch.zeros(b), torch.zeros(b), torch.sin(yaw / 2)], dim=1)
                q = quat_mul(qz, q)
            self.obj.set_pose(Pose.create_from_pq(p, q))
            self.obj.set_linear_velocity(torch.zeros(b, 3))
            self.obj.set_angular_velocity(torch.zeros(b, 3))
            self.start_height[env_idx] = p[:, 2]
            self.held_steps[env_idx] = 0
            self._counted_step[env_idx] = 0
            if self.obs_mode == "pointcloud" and self.pointcloud_source == "rendered":
                gen_seed = int(self._episode_seed[0]) if self._episode_seed is not None else 0
                self._pc_generator = torch.Generator(device=self.device).manual_seed(gen_seed)

    # ------------------------------------------------------------------------------------------ #
    # evaluation and reward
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
        qpos = self.agent.robot.get_qpos()
        self._check_finite(obj_pose, qpos)
        height = obj_pose[:, 2] - self.start_height
        lifted = height >= self.lift_height
        touch = self._contact.touching()
        touching = touch["left"] | touch["right"] | touch["robot"]
        holding = lifted & touching if self.require_contact else lifted
        # count each control step once, however often evaluate() is called in it
        new = self.elapsed_steps.to(torch.int32) != self._counted_step
        self.held_steps = torch.where(new, torch.where(holding, self.held_steps + 1, torch.zeros_like(self.held_steps)),
                                      self.held_steps)
        self._counted_step = self.elapsed_steps.to(torch.int32).clone()
        return {
            "success": self.held_steps >= self.hold_steps,
            "lift_height": height,
            "is_lifted": lifted,
            "is_touching": touching,
            "left_touching": touch["left"],
            "right_touching": touch["right"],
            "held_steps": self.held_steps.clone(),
        }

    def _palm_poses(self) -> tuple[torch.Tensor, torch.Tensor]:
        return self.agent.palm_links["left"].pose.raw_pose, self.agent.palm_links["right"].pose.raw_pose

    def _get_obs_extra(self, info: dict):
        left, right = self._palm_poses()
        obs = dict(left_palm_pose=left, right_palm_pose=right)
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
        return obs

    def compute_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        left, right = self._palm_poses()
        p = self.obj.pose.p
        d = 0.5 * (torch.linalg.norm(p - left[:, :3], dim=1) + torch.linalg.norm(p - right[:, :3], dim=1))
        reach = 1 - torch.tanh(5 * d)
        grasp = 0.5 * (info["left_touching"].float() + info["right_touching"].float())
        lift = 2 * torch.clamp(info["lift_height"] / self.lift_height, 0, 1) * info["is_touching"].float()
        hold = torch.clamp(info["held_steps"].float() / self.hold_steps, 0, 1)
        reward = reach + grasp + lift + hold
        reward[info["success"]] = 5.0
        return reward

    def compute_normalized_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        return self.compute_dense_reward(obs=obs, action=action, info=info) / 5.0

    # ------------------------------------------------------------------------------------------ #
    # observations
    # ------------------------------------------------------------------------------------------ #
    def get_obs(self, info: dict | None = None, unflattened: bool = False):
        if self.obs_mode != "pointcloud":
            return super().get_obs(info, unflattened=unflattened)
        if info is None:
            info = self.get_info()
        if self.pointcloud_source == "synthetic":
            return dict(agent=self._get_obs_agent(), extra=self._get_obs_extra(info), pointcloud=self._synthetic_pc())
        obs = super().get_obs(info, unflattened=True)
        cloud = rendered_to_fixed(obs["pointcloud"], self._segment_lut, self.num_points, self._pc_generator,
                                  crop_box=(*self._table_crop(), -0.01, 1.5), fractions=self.point_fractions)
        return dict(agent=obs["agent"], extra=obs["extra"], pointcloud=cloud)

    def _build_synthetic_pointcloud(self) -> SyntheticPointCloud:
        budget = split_budget(self.num_points, self.point_fractions)
        rng = np.random.default_rng(self.pointcloud_seed)
        sources = []
        if budget.get(Segment.ROBOT, 0):
            hands = {l.name: HAND_AREA_WEIGHT for side in ("left", "right") for l in self.agent.hand_links[side]}
            sources += link_point_sources(self.agent.robot.get_links(), budget[Segment.ROBOT], rng, area_weight=hands)
        if budget.get(Segment.OBJECT, 0):
            per_env = np.stack([sample_meshes([a.mesh], budget[Segment.OBJECT], np.random.default_rng(
                [self.pointcloud_seed, i])) for i, a in enumerate(self.assets)])
            sources.append(PointSource("object", Segment.OBJECT, per_env, pose=lambda: self.obj.pose.raw_pose,
                                       body=self.obj if self.num_envs == 1 else None))
        if budget.get(Segment.TABLE, 0):
            sources.append(PointSource("table", Segment.TABLE,
                                       table_points(self._table_crop(), budget[Segment.TABLE], rng)))
        return SyntheticPointCloud(sources, self.num_envs, self.device)

    def _table_crop(self) -> tuple[float, float, float, float]:
        """xy window of the clouds (both sources): a 0.8 m x 1.0 m patch of table around the object."""
        xmin, xmax, ymin, ymax = self.table_spec.extent_xy
        cx, cy = self.object_xy
        return (max(xmin, cx - 0.4), min(xmax, cx + 0.4), max(ymin, cy - 0.5), min(ymax, cy + 0.5))

    def _build_segment_lut(self) -> torch.Tensor:
        id_map = self.segmentation_id_map
        lut = torch.full((max(id_map) + 1,), -1, dtype=torch.long)
        robot_names = {l.name for l in self.agent.robot.get_links()}
        for seg_id, thing in id_map.items():
            name = getattr(thing, "name", "")
            if thing is self.obj or name.startswith("object"):
                lut[seg_id] = int(Segment.OBJECT)
            elif name == "table":
                lut[seg_id] = int(Segment.TABLE)
            elif name in robot_names:
                lut[seg_id] = int(Segment.ROBOT)
        return lut.to(self.device)


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product of wxyz quaternions ``(..., 4)``."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ], dim=-1)


class RobotObjectContact:
    """Which hands touch the object, per env: ``{"left", "right", "robot"}`` -> ``(B,)`` bool.

    "left"/"right": any link of that hand (palm + fingers); "robot": any other robot link.
    CPU: one pass over PhysX's contact list per call; GPU: one batched pair-impulse query
    (object body, link body) for all links and envs.
    """

    def __init__(self, env: LiftEnv, min_impulse: float = 1e-6):
        self.env = env
        self.min_impulse = float(min_impulse)
        robot = env.agent.robot
        self.links = list(robot.get_links())
        left = {l.name for l in env.agent.hand_links["left"]}
        right = {l.name for l in env.agent.hand_links["right"]}
        side = [0 if l.name in left else 1 if l.name in right else 2 for l in self.links]
        self.side = torch.as_tensor(side, dtype=torch.long, device=env.device)
        self._query = None
        if not env.gpu_sim_enabled:
            self._entity_side = {}
            for l, s in zip(self.links, side):
                self._entity_side[l._bodies[0].entity] = s
            self._obj_entity = env.obj._bodies[0].entity

    def touching(self) -> dict[str, torch.Tensor]:
        env = self.env
        if env.gpu_sim_enabled:
            px = env.scene.px
            if self._query is None:
                pairs = [(env.obj._bodies[i], link._bodies[i]) for link in self.links for i in range(env.num_envs)]
                self._query = px.gpu_create_contact_pair_impulse_query(pairs)
            px.gpu_query_contact_pair_impulses(self._query)
            imp = self._query.cuda_impulses.torch().clone().reshape(len(self.links), env.num_envs, 3)
            touch = torch.linalg.norm(imp, dim=-1) > self.min_impulse  # (L, B)
            out = {}
            for name, s in (("left", 0), ("right", 1), ("robot", 2)):
                mask = self.side == s
                out[name] = touch[mask].any(dim=0) if bool(mask.any()) else torch.zeros(env.num_envs, dtype=torch.bool,
                                                                                          device=env.device)
            return out
        hit = [False, False, False]
        for c in env.scene.px.get_contacts():
            e0, e1 = c.bodies[0].entity, c.bodies[1].entity
            if e0 is self._obj_entity:
                other = e1
            elif e1 is self._obj_entity:
                other = e0
            else:
                continue
            s = self._entity_side.get(other)
            if s is None or hit[s]:
                continue
            impulse = np.sum([np.asarray(p.impulse) for p in c.points], axis=0) if c.points else np.zeros(3)
            if np.linalg.norm(impulse) > self.min_impulse:
                hit[s] = True
        return {name: torch.tensor([hit[s]], device=env.device) for name, s in (("left", 0), ("right", 1), ("robot", 2))}
