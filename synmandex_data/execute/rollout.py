"""Execute an :class:`~.phases.ArmHandPlan` in ``SynManDex-Lift-v0`` and admit it by Eq. 8.

The env is the one users get (``gym.make("SynManDex-Lift-v0", ...)``, ``pd_joint_pos`` control at
20 Hz over 100 Hz physics); nothing in ``synmandex_envs`` knows about this module. One
:class:`RolloutRunner` holds one env for one object and is reset per candidate.

Admission (paper Eq. 8): ``y = 1[max_{t >= t_lift} (z_t - z_0) > lift_threshold]`` with ``z`` the object
centre height (m, world) and ``z_0`` its height at episode start; only ``y = 1`` is admitted.
``held_at_end`` is recorded separately: the env's own ``evaluate()["success"]`` at the last step
(lifted >= 10 cm and touched by the robot for ``hold_steps`` consecutive steps).

Typed rejections, first violated condition in time order:

- ``sim_unstable``: the simulator produced non-finite state (the env's ``SimulationError``);
- ``disturbed_before_grasp``: before the fingers close, the object moved more than
  ``disturb_translation`` m or ``disturb_rotation`` rad from its start pose (the approach hit it), and
  also from where it goes by itself with the robot held still (an object that rolls or settles at its
  rest pose; that reference run happens only for a trial that failed the first test);
- ``slip``: the object rose at least ``slip_rise`` m during the lift but not past the threshold
  (it came up with the hand and slid out);
- ``lift_failed``: it never rose ``slip_rise`` m.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from synmandex_data.config import known_fields

from synmandex_data.records import FailureReason

from synmandex_data.dataset.schema import Phase

from .phases import ArmHandPlan


class RolloutError(RuntimeError):
    """A rollout that cannot run (bad plan shape, env construction failure)."""


@dataclass
class AdmissionConfig:
    """Thresholds of the rollout check (m, rad)."""

    lift_threshold: float = 0.10
    disturb_translation: float = 0.01
    disturb_rotation: float = 0.1745
    slip_rise: float = 0.02

    @classmethod
    def from_dict(cls, values: dict | None) -> "AdmissionConfig":
        values = known_fields(cls, values, RolloutError, "rollout admission keys")
        return cls(**values)


@dataclass
class Rollout:
    """Outcome of one executed plan. ``object_track`` (T+1, 7) world pose (p, wxyz) per step,
    ``max_lift`` m over the lift and hold phases, ``frames`` the recorded observations (or None)."""

    admitted: bool
    failure: FailureReason | None
    max_lift: float
    held_at_end: bool
    object_track: np.ndarray
    steps: int
    frames: dict[str, np.ndarray] | None = None
    extras: dict = field(default_factory=dict)

    def summary(self) -> dict:
        return {"admitted": self.admitted, "failure": None if self.failure is None else self.failure.value,
                "max_lift": float(self.max_lift), "held_at_end": bool(self.held_at_end), "steps": int(self.steps),
                **self.extras}


def rotation_angle(q0: np.ndarray, q1: np.ndarray) -> float:
    """Angle (rad) between two wxyz unit quaternions."""
    d = abs(float(np.dot(q0 / np.linalg.norm(q0), q1 / np.linalg.norm(q1))))
    return float(2 * np.arccos(min(1.0, d)))


def first_disturbance(track: np.ndarray, phase: np.ndarray, cfg: AdmissionConfig,
                      reference: np.ndarray | None = None) -> dict | None:
    """The first step before the close whose object pose is past a disturbance threshold (see
    :func:`classify`): ``{"step", "phase" (name), "translation" m, "rotation" rad}``, or None."""
    before_close = np.nonzero(phase < Phase.CLOSE)[0]
    for t in before_close:
        pose = track[t + 1]
        ref = track[0] if reference is None else reference[min(t + 1, len(reference) - 1)]
        d, a = float(np.linalg.norm(pose[:3] - ref[:3])), rotation_angle(ref[3:], pose[3:])
        if d > cfg.disturb_translation or a > cfg.disturb_rotation:
            return {"step": int(t), "phase": Phase(int(phase[t])).name.lower(), "translation": d, "rotation": a}
    return None


def classify(track: np.ndarray, phase: np.ndarray, cfg: AdmissionConfig,
             reference: np.ndarray | None = None) -> tuple[FailureReason | None, float]:
    """(failure or None, max lift m) of an object track (T+1, 7) under a plan's per-step phases (T,).

    ``track[0]`` is the start pose; ``track[t + 1]`` the pose after step ``t``. ``reference`` (R, 7),
    optional: the object's own track from the same start with the robot holding still (an object
    that settles or rolls on the table by itself); the disturbance before the close is then measured
    from ``reference[t + 1]`` (its last row past its end) instead of from the start pose."""
    start = track[0]
    if first_disturbance(track, phase, cfg, reference) is not None:
        return FailureReason.disturbed_before_grasp, 0.0
    lift_steps = np.nonzero(phase >= Phase.LIFT)[0]
    rise = track[lift_steps + 1, 2] - start[2]
    max_lift = float(rise.max()) if len(rise) else 0.0
    if max_lift > cfg.lift_threshold:
        return None, max_lift
    return (FailureReason.slip if max_lift >= cfg.slip_rise else FailureReason.lift_failed), max_lift


def object_pose(unwrapped) -> np.ndarray:
    """The object's world pose (7,) (p in m, wxyz) in sub-env 0 of a SynManDex task env (``env.unwrapped``)."""
    return unwrapped.obj.pose.raw_pose[0].detach().cpu().numpy().astype(np.float64)


FRAME_KEYS = ("state", "action", "points", "segments", "phase")


def new_frames() -> dict[str, list]:
    """Empty per-step recording lists of a rollout (:func:`record_frame` fills them; stacked into ``Rollout.frames``)."""
    return {k: [] for k in FRAME_KEYS}


def record_frame(frames: dict[str, list], obs: dict, action: np.ndarray, phase: int) -> None:
    """Append one step of sub-env 0: joint state (36,) rad, the commanded action (36,) rad, the point cloud (N, 3)
    world m and its segment ids (N,), and the phase id."""
    frames["state"].append(obs["agent"]["qpos"][0].detach().cpu().numpy().astype(np.float32))
    frames["action"].append(np.asarray(action, dtype=np.float32))
    frames["points"].append(obs["pointcloud"]["xyz"][0].detach().cpu().numpy().astype(np.float32))
    frames["segments"].append(obs["pointcloud"]["segmentation"][0].detach().cpu().numpy().astype(np.uint8))
    frames["phase"].append(phase)


def still_track(env, plan: ArmHandPlan, *, seed: int = 0, options: dict | None = None) -> np.ndarray:
    """The object's world poses (n+1, 7) (p, wxyz) in ``env`` (any SynManDex task env, one sub-env) from
    ``reset(seed, options)`` with the robot held at ``plan``'s first target for the n steps before the fingers
    close: the robot-free reference of the disturbance check (:func:`classify` ``reference``).

    The reset rebuilds the scene (:func:`synmandex_envs.tasks.base.replayable_reset_options`), as a recorded
    rollout's does: a plain reset of a reused env keeps PhysX contact state from its earlier episodes, so the
    reference (and the verdict) would depend on what the env ran before."""
    import torch

    from synmandex_envs.tasks.base import replayable_reset_options

    env.reset(seed=int(seed), options=replayable_reset_options(options))
    hold = torch.as_tensor(plan.actions[:1], dtype=torch.float32)
    track = [object_pose(env.unwrapped)]
    for _ in range(int(np.sum(plan.phase < Phase.CLOSE))):
        env.step(hold)
        track.append(object_pose(env.unwrapped))
    return np.array(track)


class RolloutRunner:
    """One Lift env for one object; :meth:`run` executes a plan from a fresh reset.

    ``record=True`` builds the env in ``pointcloud`` mode (synthetic cloud of ``num_points`` points)
    and returns per-frame ``state`` (36), ``action`` (36), ``points`` (N, 3), ``segments`` (N,),
    ``phase``; frame ``t`` is the observation before action ``t``."""

    def __init__(self, object_id: str, object_dir: str | None = None, *, record: bool = True, num_points: int = 2048,
                 object_xy=(0.0, 0.0), admission: AdmissionConfig | None = None, env_kwargs: dict | None = None):
        import gymnasium as gym

        import synmandex_envs  # noqa: F401  (registers the envs)

        self.record = bool(record)
        self.admission = admission or AdmissionConfig()
        kwargs = dict(obs_mode="pointcloud" if record else "state", control_mode="pd_joint_pos",
                      sim_backend="physx_cpu", num_points=int(num_points), object_xy=tuple(object_xy),
                      max_episode_steps=100_000)
        kwargs.update(env_kwargs or {})
        self.env = gym.make("SynManDex-Lift-v0", object_id=object_id, object_dir=object_dir, **kwargs)
        self.unwrapped = self.env.unwrapped

    def close(self) -> None:
        self.env.close()

    def _object_pose(self) -> np.ndarray:
        return object_pose(self.unwrapped)

    def run(self, plan: ArmHandPlan, *, seed: int = 0, object_yaw: float = 0.0, reset_options: dict | None = None) -> Rollout:
        """Reset (episode ``seed``, object turned by ``object_yaw`` rad) and execute ``plan``."""
        import torch

        from synmandex_envs.tasks.base import replayable_reset_options
        from synmandex_envs.tasks.lift import SimulationError

        if plan.actions.ndim != 2 or plan.actions.shape[1] != 36:
            raise RolloutError(f"plan actions must be (T, 36), got {plan.actions.shape}")
        options = {"object_yaw": float(object_yaw), **(reset_options or {})}
        if self.record:  # a recorded rollout must replay in a fresh env (tasks.possessions)
            options = replayable_reset_options(options)
        obs, _ = self.env.reset(seed=int(seed), options=options)
        track = [self._object_pose()]
        frames = new_frames() if self.record else None
        info = {}
        try:
            for t, action in enumerate(plan.actions):
                if frames is not None:
                    record_frame(frames, obs, action, int(plan.phase[t]))
                obs, _, _, _, info = self.env.step(torch.as_tensor(action[None], dtype=torch.float32))
                track.append(self._object_pose())
        except SimulationError as err:
            return Rollout(False, FailureReason.sim_unstable, 0.0, False, np.array(track), len(track) - 1,
                           None, {"error": str(err)})
        track = np.array(track)
        held = bool(np.asarray(info.get("success", [False])).reshape(-1)[0])
        failure, max_lift = classify(track, plan.phase, self.admission)
        extras = {}
        if failure == FailureReason.disturbed_before_grasp:
            # an object that rolls or settles by itself is not disturbed by the approach: measure from its own
            # track with the robot held still (ball_006 rolls 1.3 cm / 11 deg at its rest pose)
            still = self.still_track(plan, seed=seed, object_yaw=object_yaw, reset_options=reset_options)
            failure, max_lift = classify(track, plan.phase, self.admission, still)
            if failure == FailureReason.disturbed_before_grasp:
                extras["disturbance"] = first_disturbance(track, plan.phase, self.admission, still)
        out = {k: np.stack(v) for k, v in frames.items()} if frames is not None else None
        return Rollout(failure is None, failure, max_lift, held, track, len(plan), out, extras)

    def still_track(self, plan: ArmHandPlan, *, seed: int = 0, object_yaw: float = 0.0,
                    reset_options: dict | None = None) -> np.ndarray:
        """Object world poses (n+1, 7) from the same reset with the robot held at the plan's first target for
        the n steps before the fingers close (the reference of the disturbance check): :func:`still_track`."""
        return still_track(self.env, plan, seed=seed, options={"object_yaw": float(object_yaw), **(reset_options or {})})
