"""SynManDex ManiSkill tasks. Importing this package registers the agents and environments:
``SynManDex-Lift-v0``, ``-Handover-v0``, ``-PickPlace-v0``, ``-InGrasp-v0`` (all on
:class:`~synmandex_envs.tasks.base.ObjectTableEnv`)."""
from synmandex_envs import agents as _agents  # noqa: F401  (registers the robots)
from synmandex_envs.tasks.base import ObjectTableEnv, SimulationError, replayable_reset_options  # noqa: F401
from synmandex_envs.tasks.handover import HandoverEnv  # noqa: F401
from synmandex_envs.tasks.in_grasp import InGraspEnv  # noqa: F401
from synmandex_envs.tasks.lift import LiftEnv  # noqa: F401
from synmandex_envs.tasks.pick_place import PickPlaceEnv  # noqa: F401
from synmandex_envs.tasks.possession import Possession, load_possession, save_possession  # noqa: F401
from synmandex_envs.tasks.rendering import render_scene_png  # noqa: F401
from synmandex_envs.tasks.scene_objects import TaskEnvError  # noqa: F401

__all__ = ["HandoverEnv", "InGraspEnv", "LiftEnv", "ObjectTableEnv", "PickPlaceEnv", "Possession", "SimulationError", "TaskEnvError", "load_possession",
           "render_scene_png", "replayable_reset_options", "save_possession"]
