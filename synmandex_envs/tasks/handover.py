"""``SynManDex-Handover-v0``: bimanual self-handover: both hands hold the object, one releases, the
other keeps it (paper Sec. 4.5, Table 7 "self handover, left -> right / right -> left release").

Scene, starts (table or ``options["possession"]``, e.g. a two-hand passing keyframe lifted off the
table), observations and errors: :class:`~synmandex_envs.tasks.base.ObjectTableEnv`.
``release_side`` (``"left"``: the left -> right protocol; ``"right"``: right -> left) names the
releasing hand; ``reset(options={"release_side": ...})`` overrides it per episode. Every obs mode's
extras carry ``release_side`` as a one-hot ``(B, 2)`` [left, right].

**Per-episode record** (latched, control steps): *two-hand possession* = both hands touch the object
while it is ``lift_height`` above its rest height; during it the object's position in the
RECEIVING palm's frame is the reference; *released* = after possession the releasing hand no longer
touches the object; *slip* = max distance (m) of the object's position in the receiving palm frame
from the reference since release.

**Success**: released AND the releasing hand does not touch the object AND the receiver touches it
while it stays lifted AND slip <= ``slip_threshold`` (0.02 m), for ``hold_steps`` consecutive steps.

**Failure categories** (first violated): ``no_possession`` (never held by both hands, object not
lifted), ``asymmetric_contact`` (lifted, but only one hand established contact), ``not_released``
(the releasing hand still touches it), ``release_drop`` (after release the receiver does not hold it
lifted), ``release_slip`` (slip past the threshold), ``hold_incomplete``.

**Dense reward** (max 5): reach + (two-hand possession) + (released) + (receiver holds it lifted) +
hold-streak fraction; success gives 5.
"""
from __future__ import annotations

from typing import Any

import torch

from mani_skill.utils.registration import register_env

from synmandex_envs.tasks.base import ObjectTableEnv
from synmandex_envs.tasks.contact import StepStreak
from synmandex_envs.tasks.scene_objects import TaskEnvError, pose_in_frame

HAND_SIDES = ("left", "right")


def other_side(side: str) -> str:
    """``"right"`` for ``"left"`` and vice versa."""
    if side not in HAND_SIDES:
        raise TaskEnvError(f"side must be 'left' or 'right', got {side!r}")
    return "right" if side == "left" else "left"


@register_env("SynManDex-Handover-v0", max_episode_steps=300)
class HandoverEnv(ObjectTableEnv):
    """Self-handover (see the module docstring)."""

    FAILURES = ("none", "no_possession", "asymmetric_contact", "not_released", "release_drop", "release_slip",
                "hold_incomplete")

    def __init__(self, *args, release_side: str = "left", slip_threshold: float = 0.02, **kwargs):
        other_side(release_side)  # validates
        if slip_threshold <= 0:
            raise TaskEnvError(f"slip_threshold must be > 0 m, got {slip_threshold}")
        self.release_side = release_side
        self.slip_threshold = float(slip_threshold)
        self._episode_release = release_side
        super().__init__(*args, **kwargs)

    @property
    def receiver_side(self) -> str:
        return other_side(self._episode_release)

    def _load_task_scene(self, options: dict) -> None:
        b, dev = self.num_envs, self.device
        self._hold = StepStreak(b, dev)
        self.two_hand = torch.zeros(b, dtype=torch.bool, device=dev)
        self.released = torch.zeros(b, dtype=torch.bool, device=dev)
        self.ref_in_receiver = torch.zeros(b, 3, device=dev)
        self.max_slip = torch.zeros(b, device=dev)

    def _initialize_task(self, env_idx: torch.Tensor, options: dict) -> None:
        side = options.get("release_side", self.release_side)
        other_side(side)
        self._episode_release = side
        self._hold.reset(env_idx)
        for t in (self.two_hand, self.released, self.ref_in_receiver, self.max_slip):
            t[env_idx] = 0

    def _evaluate_task(self, obj_pose: torch.Tensor, common: dict) -> dict:
        rel, rec = self._episode_release, self.receiver_side
        lifted = common["is_lifted"]
        touch_rel, touch_rec = common[f"{rel}_touching"], common[f"{rec}_touching"]
        in_receiver, _ = pose_in_frame(self.agent.palm_links[rec].pose.raw_pose, obj_pose)
        # latches move only on a new control step (the reset-time evaluate() sees stale contacts)
        new = self._hold.is_new_step(self.elapsed_steps)
        both = touch_rel & touch_rec & lifted & new
        self.two_hand |= both
        holding_two = both & ~self.released
        self.ref_in_receiver = torch.where(holding_two[:, None], in_receiver, self.ref_in_receiver)
        self.released |= self.two_hand & ~touch_rel & new
        slip = torch.linalg.norm(in_receiver - self.ref_in_receiver, dim=1)
        self.max_slip = torch.where(self.released & new, torch.maximum(self.max_slip, slip), self.max_slip)
        receiver_holds = touch_rec & lifted
        slipped = self.max_slip > self.slip_threshold
        ok = self.released & ~touch_rel & receiver_holds & ~slipped
        held = self._hold.update(ok, self.elapsed_steps)
        success = held >= self.hold_steps
        no_two = ~self.two_hand
        failure = self.failure_code([
            ("no_possession", no_two & ~(lifted & common["is_touching"])),
            ("asymmetric_contact", no_two),
            ("not_released", ~self.released | touch_rel),
            ("release_drop", ~receiver_holds),
            ("release_slip", slipped),
            ("hold_incomplete", ~success),
        ])
        return {"success": success, "failure": failure, "held_steps": held, "two_hand_possession": self.two_hand.clone(),
                "released": self.released.clone(), "slip": self.max_slip.clone(), "receiver_holds": receiver_holds}

    def _task_obs(self) -> dict:
        onehot = torch.zeros(self.num_envs, 2, device=self.device)
        onehot[:, HAND_SIDES.index(self._episode_release)] = 1.0
        return {"release_side": onehot}

    def compute_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        reward = (self._reach_reward() + info["two_hand_possession"].float() + info["released"].float()
                  + (info["released"] & info["receiver_holds"]).float()
                  + torch.clamp(info["held_steps"].float() / self.hold_steps, 0, 1))
        reward = torch.clamp(reward, 0.0, self.MAX_DENSE_REWARD)
        reward[info["success"]] = self.MAX_DENSE_REWARD
        return reward
