"""Objects of a SynManDex task scene: the library object pool, object actors built from CoACD parts,
static box assemblies (bins) and visual-only markers (target zones), and the quaternion helpers
the tasks share.

Frames: world (metres, z up, table top z = 0), quaternions wxyz. An object actor's frame is the
object frame of its :class:`~synmandex_envs.objects.asset.ObjectAsset` (origin at the object's
centre); its initial pose is the asset's rest pose translated by ``(x, y, 0)``.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import sapien
import torch

from mani_skill.utils.structs import Actor

OBJECT_COLOR = (0.2, 0.45, 0.8, 1.0)
CLUTTER_COLOR = (0.55, 0.55, 0.5, 1.0)
BIN_COLOR = (0.35, 0.5, 0.35, 1.0)
ZONE_COLOR = (0.9, 0.25, 0.2, 1.0)


class TaskEnvError(ValueError):
    """Bad argument to a SynManDex task env (the message names it)."""


class ObjectPool:
    """The object library behind the envs (imported lazily: the objects package is heavy)."""

    @staticmethod
    def ids(split: str) -> list[str]:
        from synmandex_envs.objects import list_objects

        ids = [r.object_id for r in list_objects(split)]
        if not ids:
            raise TaskEnvError(f"no objects in split {split!r}")
        return ids

    @staticmethod
    def get(object_id: str, object_dir: str | None = None):
        from synmandex_envs.objects.source import load_object

        return load_object(object_id, object_dir)


def object_for_seed(pool: Sequence[str], seed: int) -> str:
    """The object of an episode seed: uniform over ``pool``, deterministic in ``seed``."""
    return pool[int(np.random.RandomState(int(seed) % 2**32).randint(len(pool)))]


def others_for_seed(pool: Sequence[str], seed: int, count: int, exclude: str) -> list[str]:
    """``count`` distinct ids of ``pool`` other than ``exclude`` (clutter), deterministic in ``seed``."""
    rest = [p for p in pool if p != exclude]
    if count > len(rest):
        raise TaskEnvError(f"need {count} clutter objects but the pool has {len(rest)} others")
    order = np.random.RandomState((int(seed) + 7919) % 2**32).permutation(len(rest))
    return [rest[i] for i in order[:count]]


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


def quat_conj(q: torch.Tensor) -> torch.Tensor:
    """Conjugate (= inverse for unit quaternions) of wxyz quaternions ``(..., 4)``."""
    return q * torch.tensor([1.0, -1.0, -1.0, -1.0], dtype=q.dtype, device=q.device)


def yaw_quat(yaw: torch.Tensor) -> torch.Tensor:
    """wxyz quaternions ``(B, 4)`` of rotations by ``yaw`` (B,) rad about the world z axis."""
    z = torch.zeros_like(yaw)
    return torch.stack([torch.cos(yaw / 2), z, z, torch.sin(yaw / 2)], dim=1)


def pose_in_frame(frame: torch.Tensor, pose: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``pose`` (B, 7) expressed in ``frame`` (B, 7) (both world poses, xyz + wxyz): (position (B, 3)
    m, quaternion (B, 4))."""
    from synmandex_envs.observations import quat_apply

    inv = quat_conj(frame[:, 3:])
    p = quat_apply(inv[:, None], (pose[:, :3] - frame[:, :3])[:, None])[:, 0]
    return p, quat_mul(inv, pose[:, 3:])


def quat_angle(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Rotation angle (rad, (B,)) between unit wxyz quaternions ``a`` and ``b``."""
    dot = torch.abs((a * b).sum(-1)).clamp(max=1.0)
    return 2 * torch.acos(dot)


def build_object_actor(scene, asset, env_ids: list[int], name: str, xy: Sequence[float],
                       color=OBJECT_COLOR) -> Actor:
    """A dynamic actor of ``asset`` (collision: its CoACD parts; visual: its mesh; mass, centre of mass
    and inertia from the asset) in sub-scenes ``env_ids``, initially at its rest pose moved by ``xy``."""
    builder = scene.create_actor_builder()
    parts = asset.convex_parts
    if not parts:
        raise TaskEnvError(f"object {asset.object_id} has no convex parts")
    material = sapien.physx.PhysxMaterial(1.0, 0.8, 0.0)
    for part in parts:
        builder.add_convex_collision_from_file(str(part), material=material)
    builder.add_visual_from_file(str(asset.mesh_path), material=sapien.render.RenderMaterial(
        base_color=color, roughness=0.5))
    moments, axes_q = inertia_frame(asset.inertia)
    builder.set_mass_and_inertia(float(asset.mass), sapien.Pose(p=np.asarray(asset.com, dtype=np.float64), q=axes_q),
                                 moments)
    p, q = asset.rest_pose
    builder.initial_pose = sapien.Pose(p=np.asarray(p) + np.array([xy[0], xy[1], 0.0]), q=np.asarray(q))
    builder.set_scene_idxs(env_ids)
    actor = builder.build(name=name)
    shapes = actor._bodies[0].get_collision_shapes()
    if len(shapes) != len(parts):
        # SAPIEN's builder swallows mesh-cooking errors; a missing part means a hole in the object.
        raise TaskEnvError(f"object {asset.object_id}: {len(parts)} convex parts but {len(shapes)} collision "
                           f"shapes were cooked (bad part file among {parts[:3]}...)")
    return actor


def bin_boxes(inner_xy: Sequence[float], height: float, wall: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(centre (3,), half size (3,)) of the floor and four walls of an open box whose inner floor
    rectangle is ``inner_xy`` (m) at z = 0 of the bin frame, walls ``height`` m tall, ``wall`` thick."""
    ix, iy = inner_xy[0] / 2, inner_xy[1] / 2
    t = wall / 2
    boxes = [(np.array([0.0, 0.0, -t]), np.array([ix + wall, iy + wall, t]))]
    for s in (-1, 1):
        boxes.append((np.array([s * (ix + t), 0.0, height / 2]), np.array([t, iy + wall, height / 2])))
        boxes.append((np.array([0.0, s * (iy + t), height / 2]), np.array([ix, t, height / 2])))
    return boxes


def build_bin(scene, xy: Sequence[float], inner_xy: Sequence[float], height: float, wall: float,
              name: str = "bin") -> Actor:
    """A static open box (floor + four walls, boxes of :func:`bin_boxes`) standing on the table at ``xy``;
    its inner floor is at z = ``wall``."""
    builder = scene.create_actor_builder()
    material = sapien.physx.PhysxMaterial(0.8, 0.6, 0.0)
    for centre, half in bin_boxes(inner_xy, height, wall):
        pose = sapien.Pose(p=centre + np.array([0.0, 0.0, wall]))
        builder.add_box_collision(pose=pose, half_size=half, material=material)
        builder.add_box_visual(pose=pose, half_size=half, material=sapien.render.RenderMaterial(base_color=BIN_COLOR))
    builder.initial_pose = sapien.Pose(p=[float(xy[0]), float(xy[1]), 0.0])
    return builder.build_static(name=name)


def build_zone_marker(scene, xy: Sequence[float], radius: float, name: str = "target_zone") -> Actor:
    """A visual-only disk (1 mm thick, no collision) marking a target zone of ``radius`` m at ``xy``."""
    builder = scene.create_actor_builder()
    builder.add_cylinder_visual(pose=sapien.Pose(q=[0.7071068, 0.0, 0.7071068, 0.0]), radius=float(radius),
                                half_length=0.0005, material=sapien.render.RenderMaterial(base_color=ZONE_COLOR))
    builder.initial_pose = sapien.Pose(p=[float(xy[0]), float(xy[1]), 0.0006])
    return builder.build_static(name=name)
