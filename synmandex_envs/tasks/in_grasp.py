"""``SynManDex-InGrasp-v0``: one hand holds the object while the other applies a directional push or
rotation, then lets go; the holding hand must keep it (paper Sec. 4.5, Table 6, App. H.1).

Scene, starts (table or ``options["possession"]``), observations and errors:
:class:`~synmandex_envs.tasks.base.ObjectTableEnv`. ``stabilizing_side`` is the holding hand, the other
is the active hand; every obs mode's extras carry ``stabilizing_side`` one-hot ``(B, 2)`` [left, right].

**Per-episode record** (control steps): *possession* starts at the first step where the object is
``lift_height`` above its rest height and the stabilizing hand touches it; the object's position in
the stabilizing palm's frame at that step is the reference; *slip* = max distance (m) from it since;
*contact lost* = the stabilizing hand did not touch the object for ``contact_loss_steps`` (2)
consecutive steps after possession; *transition* = steps after possession in which the active hand
touched the object (the push).

**Success** (the paper's in-grasp trial): contact kept through the transition, at least
``transition_steps`` (5) steps of active contact, slip <= ``slip_threshold`` (0.02 m), and the final
lift check: the active hand no longer touches the object and the stabilizing hand alone holds it
lifted, for ``hold_steps`` consecutive steps.

**Failure categories** (first violated): ``no_possession``, ``contact_lost``, ``slip``, ``no_transition``,
``not_released`` (the active hand still touches it), ``final_check_failed`` (not held lifted by the
stabilizing hand), ``hold_incomplete``. ``info["final_check"]``: the final lift check alone (the
stabilizing hand holds it lifted, the active hand off it) at this step.
"""
from __future__ import annotations

from typing import Any

import torch

from mani_skill.utils.registration import register_env

from synmandex_envs.tasks.base import ObjectTableEnv
from synmandex_envs.tasks.contact import StepStreak
from synmandex_envs.tasks.handover import HAND_SIDES, other_side
from synmandex_envs.tasks.scene_objects import TaskEnvError, pose_in_frame


@register_env("SynManDex-InGrasp-v0", max_episode_steps=400)
class InGraspEnv(ObjectTableEnv):
    """In-grasp manipulation (see the module docstring)."""

    FAILURES = ("none", "no_possession", "contact_lost", "slip", "no_transition", "not_released",
                "final_check_failed", "hold_incomplete")

    def __init__(self, *args, stabilizing_side: str = "left", slip_threshold: float = 0.02, transition_steps: int = 5,
                 contact_loss_steps: int = 2, **kwargs):
        other_side(stabilizing_side)
        if slip_threshold <= 0 or int(transition_steps) < 1 or int(contact_loss_steps) < 1:
            raise TaskEnvError(f"need slip_threshold > 0, transition_steps >= 1, contact_loss_steps >= 1; got "
                               f"{slip_threshold}, {transition_steps}, {contact_loss_steps}")
        self.stabilizing_side = stabilizing_side
        self.slip_threshold = float(slip_threshold)
        self.transition_steps = int(transition_steps)
        self.contact_loss_steps = int(contact_loss_steps)
        super().__init__(*args, **kwargs)

    @property
    def active_side(self) -> str:
        return other_side(self.stabilizing_side)

    def _load_task_scene(self, options: dict) -> None:
        b, dev = self.num_envs, self.device
        self._hold = StepStreak(b, dev)
        self._loss = StepStreak(b, dev)
        self.possessed = torch.zeros(b, dtype=torch.bool, device=dev)
        self.contact_lost = torch.zeros(b, dtype=torch.bool, device=dev)
        self.active_steps = torch.zeros(b, dtype=torch.int32, device=dev)
        self.ref_in_hand = torch.zeros(b, 3, device=dev)
        self.max_slip = torch.zeros(b, device=dev)

    def _initialize_task(self, env_idx: torch.Tensor, options: dict) -> None:
        self._hold.reset(env_idx)
        self._loss.reset(env_idx)
        for t in (self.possessed, self.contact_lost, self.active_steps, self.ref_in_hand, self.max_slip):
            t[env_idx] = 0

    def _evaluate_task(self, obj_pose: torch.Tensor, common: dict) -> dict:
        stab, act = self.stabilizing_side, self.active_side
        lifted = common["is_lifted"]
        touch_s, touch_a = common[f"{stab}_touching"], common[f"{act}_touching"]
        in_hand, _ = pose_in_frame(self.agent.palm_links[stab].pose.raw_pose, obj_pose)
        new = self._hold.is_new_step(self.elapsed_steps)
        start = ~self.possessed & lifted & touch_s & new
        self.ref_in_hand = torch.where(start[:, None], in_hand, self.ref_in_hand)
        self.possessed |= start
        tracking = self.possessed & new
        lost = self._loss.update(self.possessed & ~touch_s, self.elapsed_steps)
        self.contact_lost |= tracking & (lost >= self.contact_loss_steps)
        self.active_steps += (tracking & touch_a).to(torch.int32)
        slip = torch.linalg.norm(in_hand - self.ref_in_hand, dim=1)
        self.max_slip = torch.where(tracking, torch.maximum(self.max_slip, slip), self.max_slip)
        slipped = self.max_slip > self.slip_threshold
        transitioned = self.active_steps >= self.transition_steps
        final = touch_s & lifted
        ok = self.possessed & ~self.contact_lost & ~slipped & transitioned & ~touch_a & final
        held = self._hold.update(ok, self.elapsed_steps)
        success = held >= self.hold_steps
        failure = self.failure_code([
            ("no_possession", ~self.possessed),
            ("contact_lost", self.contact_lost),
            ("slip", slipped),
            ("no_transition", ~transitioned),
            ("not_released", touch_a),
            ("final_check_failed", ~final),
            ("hold_incomplete", ~success),
        ])
        return {"success": success, "failure": failure, "held_steps": held, "possessed": self.possessed.clone(),
                "slip": self.max_slip.clone(), "active_contact_steps": self.active_steps.clone(),
                "contact_lost": self.contact_lost.clone(), "final_check": final & ~touch_a}

    def _task_obs(self) -> dict:
        onehot = torch.zeros(self.num_envs, 2, device=self.device)
        onehot[:, HAND_SIDES.index(self.stabilizing_side)] = 1.0
        return {"stabilizing_side": onehot}

    def compute_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        kept = info["possessed"] & ~info["contact_lost"]
        reward = (self._reach_reward() + info["possessed"].float() + kept.float()
                  + torch.clamp(info["active_contact_steps"].float() / self.transition_steps, 0, 1) * kept.float()
                  + torch.clamp(info["held_steps"].float() / self.hold_steps, 0, 1))
        reward = torch.clamp(reward, 0.0, self.MAX_DENSE_REWARD)
        reward[info["success"]] = self.MAX_DENSE_REWARD
        return reward
