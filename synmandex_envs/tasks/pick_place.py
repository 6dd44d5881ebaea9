"""``SynManDex-PickPlace-v0``: pick the object up and put it down at a target (paper Sec. 4.5, Table 7).

Protocols (``protocol=``):

- ``target_zone``: tabletop pick -> place inside a target zone (a visual disk of ``zone_radius`` m at
  ``target_xy``, no collision) and let go;
- ``offhand_support``: the object is lifted with both hands (e.g. from a two-hand keyframe); the
  offhand (``offhand_side``) must let go BEFORE the object touches down in the zone;
- ``bin_drop``: cluttered pickup -> drop into a bin: ``num_clutter`` other library objects stand around
  the object (a ring just outside both footprints, angles from the episode seed; the clutter set is a
  function of the object id, so it changes only when the object does) and a static open box (floor +
  four walls, ``bin_inner`` m inside, ``bin_height`` m tall) stands at ``bin_xy``.

Scene, starts, observations and errors: :class:`~synmandex_envs.tasks.base.ObjectTableEnv`; clutter and
the bin are ``Segment.TABLE`` in point clouds; every obs mode's extras carry ``target_pos`` (B, 3), the
target's centre on the table.

**Per-episode record**: *lifted* once (``lift_height`` above rest); *landed* = after that, the object is
low again (centre within ``land_height`` of its rest height; bin: of the bin floor ... rim), with which
hands touched it at that moment.

**Success**: lifted once, now at rest (speed < ``settle_speed`` m/s) inside the target (zone: centre
within ``zone_radius`` of ``target_xy``; bin: centre inside the inner walls, below the rim), no robot
link touching it, for ``hold_steps`` consecutive steps.

**Failure categories** (first violated): ``pick_failed`` (never lifted), ``late_offhand_release``
(offhand protocol: the offhand still touched it at touch-down), ``not_placed`` (not down yet),
``dropped`` (zone protocols: it came down with no robot contact outside the zone), ``placement_overshoot``
(down, but outside the zone), ``missed_bin`` (bin: outside the bin), ``not_released`` (a robot link
still touches it), ``not_settled``.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch

from mani_skill.utils.registration import register_env
from mani_skill.utils.structs import Actor
from mani_skill.utils.structs.pose import Pose

from synmandex_envs.observations import PointSource, Segment, sample_meshes
from synmandex_envs.tasks.base import ObjectTableEnv
from synmandex_envs.tasks.contact import StepStreak
from synmandex_envs.tasks.handover import other_side
from synmandex_envs.tasks.scene_objects import (
    CLUTTER_COLOR,
    ObjectPool,
    TaskEnvError,
    bin_boxes,
    build_bin,
    build_object_actor,
    build_zone_marker,
    others_for_seed,
    quat_mul,
    yaw_quat,
)

PROTOCOLS = ("target_zone", "offhand_support", "bin_drop")


def footprint_radius(asset) -> float:
    """Half the diagonal of the object's xy extent at rest (m): a disk that covers its footprint."""
    ext = np.asarray(asset.extents, dtype=np.float64)
    return float(0.5 * np.linalg.norm(np.sort(ext)[-2:]))


@register_env("SynManDex-PickPlace-v0", max_episode_steps=400)
class PickPlaceEnv(ObjectTableEnv):
    """Pick-and-place (see the module docstring)."""

    FAILURES = ("none", "pick_failed", "late_offhand_release", "not_placed", "dropped", "placement_overshoot",
                "missed_bin", "not_released", "not_settled")

    def __init__(self, *args, protocol: str = "target_zone", target_xy=(0.05, -0.25), zone_radius: float = 0.06,
                 offhand_side: str = "left", bin_xy=(0.05, -0.28), bin_inner=(0.2, 0.2), bin_height: float = 0.06,
                 bin_wall: float = 0.01, num_clutter: int = 3, clutter_gap: float = 0.03, clutter_split: str | None = None,
                 land_height: float = 0.03, settle_speed: float = 0.05, **kwargs):
        if protocol not in PROTOCOLS:
            raise TaskEnvError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")
        other_side(offhand_side)
        checks = (("zone_radius", zone_radius), ("bin_height", bin_height), ("bin_wall", bin_wall),
                  ("land_height", land_height), ("settle_speed", settle_speed))
        for name, value in checks:
            if value <= 0:
                raise TaskEnvError(f"{name} must be > 0, got {value}")
        if int(num_clutter) < 0 or clutter_gap < 0 or min(bin_inner) <= 0:
            raise TaskEnvError(f"need num_clutter >= 0, clutter_gap >= 0, bin_inner > 0; got {num_clutter}, "
                               f"{clutter_gap}, {bin_inner}")
        self.protocol = protocol
        self.target_xy = tuple(float(v) for v in (bin_xy if protocol == "bin_drop" else target_xy))
        self.zone_radius = float(zone_radius)
        self.offhand_side = offhand_side
        self.bin_inner = tuple(float(v) for v in bin_inner)
        self.bin_height, self.bin_wall = float(bin_height), float(bin_wall)
        self.num_clutter = int(num_clutter) if protocol == "bin_drop" else 0
        self.clutter_gap = float(clutter_gap)
        self.clutter_split = clutter_split
        self.land_height, self.settle_speed = float(land_height), float(settle_speed)
        super().__init__(*args, **kwargs)

    # ------------------------------------------------------------------------------------------ #
    # scene
    # ------------------------------------------------------------------------------------------ #
    def _load_task_scene(self, options: dict) -> None:
        b, dev = self.num_envs, self.device
        self._hold = StepStreak(b, dev)
        self.was_lifted = torch.zeros(b, dtype=torch.bool, device=dev)
        self.landed = torch.zeros(b, dtype=torch.bool, device=dev)
        self.landing_touch = torch.zeros(b, 3, dtype=torch.bool, device=dev)  # left, right, robot at touch-down
        self._target = torch.tensor([*self.target_xy], dtype=torch.float32, device=dev).expand(b, -1)
        if self.protocol == "bin_drop":
            self.bin = build_bin(self.scene, self.target_xy, self.bin_inner, self.bin_height, self.bin_wall)
            self.scene_actor_names.add("bin")
        else:
            self.zone = build_zone_marker(self.scene, self.target_xy, self.zone_radius)
            self.scene_actor_names.add("target_zone")
        self.clutter: list[Actor] = []
        self.clutter_assets: list[list] = []
        if self.num_clutter:
            self._load_clutter()

    def _load_clutter(self) -> None:
        pool = ObjectPool.ids(self.clutter_split or self.split)
        per_env = [others_for_seed(pool, sum(map(ord, oid)), self.num_clutter, oid) for oid in self.loaded_object_ids]
        for k in range(self.num_clutter):
            ids = [row[k] for row in per_env]
            assets = [ObjectPool.get(i) for i in ids]
            name = f"clutter-{k}"
            if len(set(ids)) == 1:
                actor = build_object_actor(self.scene, assets[0], list(range(self.num_envs)), name, (0.0, 0.0),
                                           CLUTTER_COLOR)
            else:
                actor = Actor.merge([build_object_actor(self.scene, a, [i], f"{name}-{i}", (0.0, 0.0), CLUTTER_COLOR)
                                     for i, a in enumerate(assets)], name=name)
            self.clutter.append(actor)
            self.clutter_assets.append(assets)
            self.scene_actor_names.update({name, *(f"{name}-{i}" for i in range(self.num_envs))})

    def _initialize_task(self, env_idx: torch.Tensor, options: dict) -> None:
        self._hold.reset(env_idx)
        for t in (self.was_lifted, self.landed, self.landing_touch):
            t[env_idx] = False
        if self.clutter:
            self._place_clutter(env_idx)

    def _place_clutter(self, env_idx: torch.Tensor) -> None:
        """Clutter on a ring around the object's start: radius = both footprints + ``clutter_gap``,
        evenly spaced angles turned by a random offset, random yaws (torch RNG seeded by the episode)."""
        b = len(env_idx)
        offset = torch.rand(b, device=self.device) * 2 * math.pi
        start = self.obj.pose.p[env_idx]
        for k, (actor, assets) in enumerate(zip(self.clutter, self.clutter_assets)):
            idx = env_idx.cpu().numpy()
            radius = torch.tensor([footprint_radius(self.assets[i]) + footprint_radius(assets[i]) + self.clutter_gap
                                   for i in idx], dtype=torch.float32, device=self.device)
            angle = offset + 2 * math.pi * k / len(self.clutter)
            rest_p = torch.tensor(np.stack([a.rest_pose.position for a in assets])[idx], dtype=torch.float32,
                                  device=self.device)
            rest_q = torch.tensor(np.stack([a.rest_pose.quaternion for a in assets])[idx], dtype=torch.float32,
                                  device=self.device)
            p = rest_p.clone()
            p[:, 0] += start[:, 0] + radius * torch.cos(angle)
            p[:, 1] += start[:, 1] + radius * torch.sin(angle)
            q = quat_mul(yaw_quat(torch.rand(b, device=self.device) * 2 * math.pi), rest_q)
            actor.set_pose(Pose.create_from_pq(p, q))
            actor.set_linear_velocity(torch.zeros(b, 3, device=self.device))
            actor.set_angular_velocity(torch.zeros(b, 3, device=self.device))

    def _crop_xy(self) -> list[tuple[float, float]]:
        return [self.object_xy, self.target_xy]

    def _scene_point_sources(self, count: int, rng: np.random.Generator) -> list[PointSource]:
        """Half of the scene budget on the bin and clutter surfaces (none for the zone protocols: the
        zone is a painted disk, the table points cover it)."""
        if self.protocol != "bin_drop":
            return []
        import trimesh

        n = count // 2
        bodies = [("bin", None, [trimesh.creation.box(extents=2 * h, transform=trimesh.transformations.translation_matrix(
            c + np.array([self.target_xy[0], self.target_xy[1], self.bin_wall]))) for c, h in
            bin_boxes(self.bin_inner, self.bin_height, self.bin_wall)])]
        bodies += [(f"clutter-{k}", actor, None) for k, actor in enumerate(self.clutter)]
        share = [n // len(bodies) + (1 if i < n % len(bodies) else 0) for i in range(len(bodies))]
        out = []
        for (name, actor, meshes), m in zip(bodies, share):
            if m == 0:
                continue
            if actor is None:
                out.append(PointSource(name, Segment.TABLE, sample_meshes(meshes, m, rng)))
            else:
                k = int(name.split("-")[1])
                pts = np.stack([sample_meshes([a.mesh], m, rng) for a in self.clutter_assets[k]])
                out.append(PointSource(name, Segment.TABLE, pts, pose=lambda a=actor: a.pose.raw_pose,
                                       body=actor if self.num_envs == 1 else None))
        return out

    # ------------------------------------------------------------------------------------------ #
    # evaluation
    # ------------------------------------------------------------------------------------------ #
    def _in_target(self, obj_pose: torch.Tensor, height: torch.Tensor) -> torch.Tensor:
        d = obj_pose[:, :2] - self._target
        if self.protocol != "bin_drop":
            return torch.linalg.norm(d, dim=1) <= self.zone_radius
        hx, hy = self.bin_inner[0] / 2, self.bin_inner[1] / 2
        inside = (d[:, 0].abs() <= hx) & (d[:, 1].abs() <= hy)
        return inside & (obj_pose[:, 2] <= self.bin_wall + self.bin_height + self.start_height)

    def _low(self, height: torch.Tensor) -> torch.Tensor:
        top = self.land_height + (self.bin_wall + self.bin_height if self.protocol == "bin_drop" else 0.0)
        return height <= top

    def _evaluate_task(self, obj_pose: torch.Tensor, common: dict) -> dict:
        height, touching = common["lift_height"], common["is_touching"]
        new = self._hold.is_new_step(self.elapsed_steps)
        self.was_lifted |= common["is_lifted"] & touching & new
        down = self.was_lifted & ~self.landed & self._low(height) & new
        now = torch.stack([common["left_touching"], common["right_touching"], touching], dim=1)
        self.landing_touch = torch.where(down[:, None], now, self.landing_touch)
        self.landed |= down
        in_target = self._in_target(obj_pose, height)
        speed = torch.linalg.norm(self.obj.get_linear_velocity(), dim=1)
        ok = self.was_lifted & self.landed & in_target & ~touching & (speed < self.settle_speed)
        held = self._hold.update(ok, self.elapsed_steps)
        success = held >= self.hold_steps
        off = 0 if self.offhand_side == "left" else 1
        zone = self.protocol != "bin_drop"
        never = torch.zeros_like(success)
        failure = self.failure_code([
            ("pick_failed", ~self.was_lifted),
            ("late_offhand_release", self.landing_touch[:, off] if self.protocol == "offhand_support" else never),
            ("not_placed", ~self.landed),
            ("dropped", (~self.landing_touch[:, 2] & ~in_target) if zone else never),
            ("placement_overshoot", ~in_target if zone else never),
            ("missed_bin", never if zone else ~in_target),
            ("not_released", touching),
            ("not_settled", ~success),
        ])
        return {"success": success, "failure": failure, "held_steps": held, "was_lifted": self.was_lifted.clone(),
                "landed": self.landed.clone(), "in_target": in_target,
                "target_distance": torch.linalg.norm(obj_pose[:, :2] - self._target, dim=1)}

    def _task_obs(self) -> dict:
        return {"target_pos": torch.cat([self._target, torch.zeros(self.num_envs, 1, device=self.device)], dim=1)}

    def compute_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        carry = 1 - torch.tanh(5 * info["target_distance"])
        reward = (self._reach_reward() * (~info["was_lifted"]).float() + info["was_lifted"].float()
                  + carry * info["was_lifted"].float() + info["landed"].float() * info["in_target"].float()
                  + torch.clamp(info["held_steps"].float() / self.hold_steps, 0, 1))
        reward = torch.clamp(reward, 0.0, self.MAX_DENSE_REWARD)
        reward[info["success"]] = self.MAX_DENSE_REWARD
        return reward
