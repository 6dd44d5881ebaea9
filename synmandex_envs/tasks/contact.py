"""Robot-object contact sensing and per-control-step success streaks, shared by the tasks."""
from __future__ import annotations

import numpy as np
import torch

SIDES = ("left", "right", "robot")


class RobotObjectContact:
    """Which hands touch an actor, per env: ``{"left", "right", "robot"}`` -> ``(B,)`` bool.

    "left"/"right": any link of that hand (palm + fingers); "robot": any other robot link.
    CPU: one pass over PhysX's contact list per call; GPU: one batched pair-impulse query
    (actor body, link body) for all links and envs. ``actor`` defaults to the env's task object.
    """

    def __init__(self, env, actor=None, min_impulse: float = 1e-6):
        self.env = env
        self.actor = env.obj if actor is None else actor
        self.min_impulse = float(min_impulse)
        robot = env.agent.robot
        self.links = list(robot.get_links())
        left = {l.name for l in env.agent.hand_links["left"]}
        right = {l.name for l in env.agent.hand_links["right"]}
        side = [0 if l.name in left else 1 if l.name in right else 2 for l in self.links]
        self.side = torch.as_tensor(side, dtype=torch.long, device=env.device)
        self._query = None
        if not env.gpu_sim_enabled:
            self._entity_side = {l._bodies[0].entity: s for l, s in zip(self.links, side)}
            self._obj_entity = self.actor._bodies[0].entity

    def touching(self) -> dict[str, torch.Tensor]:
        env = self.env
        if env.gpu_sim_enabled:
            return self._touching_gpu()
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
        return {name: torch.tensor([hit[s]], device=env.device) for s, name in enumerate(SIDES)}

    def contact_points(self, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CPU, one env: PhysX contact points between ``side``'s links ("left" / "right" hand, or "robot"
        for the other links) and the actor: world positions (K, 3) m, unit normals (K, 3) pointing out
        of the actor, impulse magnitudes (K,) N s (points with no impulse are dropped)."""
        env = self.env
        if env.gpu_sim_enabled:
            raise RuntimeError("contact_points reads the CPU contact list (physx_cpu, one env)")
        want = SIDES.index(side)
        centre = self.actor.pose.p[0].cpu().numpy().astype(np.float64)
        pts, nrm, imp = [], [], []
        for c in env.scene.px.get_contacts():
            e0, e1 = c.bodies[0].entity, c.bodies[1].entity
            other = e1 if e0 is self._obj_entity else e0 if e1 is self._obj_entity else None
            if other is None or self._entity_side.get(other) != want:
                continue
            for p in c.points:
                mag = float(np.linalg.norm(p.impulse))
                if mag <= self.min_impulse:
                    continue
                x, n = np.asarray(p.position, dtype=np.float64), np.asarray(p.normal, dtype=np.float64)
                n = n / max(np.linalg.norm(n), 1e-12)
                # PhysX's normal sign depends on the pair order: orient it away from the actor's centre
                pts.append(x)
                nrm.append(n if np.dot(n, x - centre) >= 0 else -n)
                imp.append(mag)
        if not pts:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        return np.array(pts), np.array(nrm), np.array(imp)

    def _touching_gpu(self) -> dict[str, torch.Tensor]:
        env = self.env
        px = env.scene.px
        if self._query is None:
            pairs = [(self.actor._bodies[i], link._bodies[i]) for link in self.links for i in range(env.num_envs)]
            self._query = px.gpu_create_contact_pair_impulse_query(pairs)
        px.gpu_query_contact_pair_impulses(self._query)
        imp = self._query.cuda_impulses.torch().clone().reshape(len(self.links), env.num_envs, 3)
        touch = torch.linalg.norm(imp, dim=-1) > self.min_impulse  # (L, B)
        out = {}
        for s, name in enumerate(SIDES):
            mask = self.side == s
            out[name] = touch[mask].any(dim=0) if bool(mask.any()) else torch.zeros(env.num_envs, dtype=torch.bool,
                                                                                      device=env.device)
        return out


class StepStreak:
    """Consecutive control steps a condition held, per env; counted once per control step however
    often ``update`` is called in it (``evaluate()`` runs more than once per step)."""

    def __init__(self, num_envs: int, device):
        self.count = torch.zeros(num_envs, dtype=torch.int32, device=device)
        self._counted_step = torch.full((num_envs,), -1, dtype=torch.int32, device=device)

    def reset(self, env_idx: torch.Tensor) -> None:
        self.count[env_idx] = 0
        self._counted_step[env_idx] = 0

    def is_new_step(self, elapsed_steps: torch.Tensor) -> torch.Tensor:
        """``(B,)`` True where ``elapsed_steps`` has not been counted yet."""
        return elapsed_steps.to(torch.int32) != self._counted_step

    def update(self, condition: torch.Tensor, elapsed_steps: torch.Tensor) -> torch.Tensor:
        """Count ``condition`` (B,) bool at this step (once); returns the streak lengths (a copy)."""
        new = self.is_new_step(elapsed_steps)
        self.count = torch.where(new, torch.where(condition, self.count + 1, torch.zeros_like(self.count)), self.count)
        self._counted_step = elapsed_steps.to(torch.int32).clone()
        return self.count.clone()
