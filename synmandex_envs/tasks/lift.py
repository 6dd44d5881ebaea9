"""``SynManDex-Lift-v0``: lift one manifest object off the table with the bimanual UR5e + XHand.

Scene, object choice, episode start (table or ``options["possession"]``), observations, backends,
seeding and divergence errors are those of :class:`~synmandex_envs.tasks.base.ObjectTableEnv`.
``reset(options={"object_yaw": rad})`` turns the object about the world z axis (the generator places
the object where its keyframe was solved). ``appearance=True`` (or a dict of ranges) turns on the
per-episode colour / roughness randomization of paper Table 13
(:mod:`synmandex_envs.tasks.appearance`; off by default).

**Success** (``evaluate()["success"]``): the object's centre is at least ``lift_height`` (0.10 m) above
its rest height AND (when ``require_contact``, the default) the object touches some robot link, for
``hold_steps`` (10) consecutive control steps (0.5 s at 20 Hz). A thrown or teleported object that no
robot link touches never succeeds. ``held_steps`` counts the current streak. Failure categories (first
violated): ``not_lifted``, ``no_contact``, ``hold_incomplete``.

**Dense reward** (max 5, ``normalized_dense`` = dense / 5): ``reach`` = 1 - tanh(5 d) with d the mean
palm-to-object distance of the two hands; ``grasp`` = fraction of hands touching the object;
``lift`` = 2 * clip(height / lift_height, 0, 1) while touching; ``hold`` = held_steps / hold_steps;
success gives 5.
"""
from __future__ import annotations

from typing import Any

import torch

from mani_skill.utils.registration import register_env

from synmandex_envs.tasks.base import (  # noqa: F401  (re-exported: the Lift module's public names)
    CAMERA_TARGET,
    DEFAULT_POINT_FRACTIONS,
    HAND_AREA_WEIGHT,
    OBJECT_XY,
    ObjectTableEnv,
    SimulationError,
)
from synmandex_envs.tasks.appearance import AppearanceRandomization, apply_appearance, sample_appearance
from synmandex_envs.tasks.contact import RobotObjectContact, StepStreak  # noqa: F401
from synmandex_envs.tasks.scene_objects import (  # noqa: F401
    ObjectPool,
    TaskEnvError,
    episode_seeds,
    inertia_frame,
    object_for_seed,
    quat_mul,
)

LiftEnvError = TaskEnvError
"""Bad argument to the Lift env (the same class as every task's :class:`TaskEnvError`)."""


@register_env("SynManDex-Lift-v0", max_episode_steps=200)
class LiftEnv(ObjectTableEnv):
    """Bimanual lift of one object (see the module docstring for success and reward)."""

    FAILURES = ("none", "not_lifted", "no_contact", "hold_incomplete")

    def __init__(self, *args, require_contact: bool = True,
                 appearance: AppearanceRandomization | dict | bool | None = None, **kwargs):
        self.require_contact = bool(require_contact)
        self.appearance = AppearanceRandomization.coerce(appearance)
        self.last_appearance = None
        super().__init__(*args, **kwargs)

    def _load_task_scene(self, options: dict) -> None:
        self._hold = StepStreak(self.num_envs, self.device)

    @property
    def held_steps(self) -> torch.Tensor:
        """Current streak of lifted-and-touched control steps, (B,) int32."""
        return self._hold.count

    def _initialize_task(self, env_idx: torch.Tensor, options: dict) -> None:
        self._hold.reset(env_idx)
        if self.appearance.enabled:
            self._randomize_appearance(env_idx)

    def _randomize_appearance(self, env_idx: torch.Tensor) -> None:
        seed = int(self._episode_seed[int(env_idx[0])]) if self._episode_seed is not None else 0
        self.last_appearance = sample_appearance(self.appearance, seed)
        for obj, table in zip(self.obj._objs, self.table_scene.table._objs):
            apply_appearance(obj, table, self.last_appearance)

    def _evaluate_task(self, obj_pose: torch.Tensor, common: dict) -> dict:
        lifted, touching = common["is_lifted"], common["is_touching"]
        holding = lifted & touching if self.require_contact else lifted
        held = self._hold.update(holding, self.elapsed_steps)
        success = held >= self.hold_steps
        failure = self.failure_code([("not_lifted", ~lifted),
                                     ("no_contact", ~touching if self.require_contact else torch.zeros_like(lifted)),
                                     ("hold_incomplete", ~success)])
        return {"success": success, "failure": failure, "held_steps": held}

    def compute_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        reach = self._reach_reward()
        grasp = 0.5 * (info["left_touching"].float() + info["right_touching"].float())
        lift = 2 * torch.clamp(info["lift_height"] / self.lift_height, 0, 1) * info["is_touching"].float()
        hold = torch.clamp(info["held_steps"].float() / self.hold_steps, 0, 1)
        reward = reach + grasp + lift + hold
        reward[info["success"]] = 5.0
        return reward
