"""Eq. 3 with the wrist fixed: refine g_psi's joints onto fingertip targets, batched.

For the wrist-fixed convention of :mod:`.tipmetric` (the robot root stays where the human wrist is,
so ``T`` of Eq. 3 is the identity) Eq. 3 reduces to a problem in the joints alone,

    theta* = argmin_{lo <= theta <= hi} sum_f ||x_f^R(theta) - t_f||^2 + lambda_psi ||theta - g_psi(X^H)||^2
                                        + lambda_self L_self(theta),

with ``t_f`` the fingertip targets in the root frame (m). It is solved per frame by projected
Levenberg-Marquardt started at g_psi's joints, with the *analytic* fingertip Jacobian (for a
revolute joint with world axis ``a`` at ``o``: ``d x_f / d theta_j = a x (x_f - o)`` when the joint is
on the finger's chain), so one iteration costs one batched forward-kinematics call. Self-collision
is handled where it occurs: frames whose deepest sphere-pair penetration exceeds ``repair_depth``
after the fingertip solve get extra LM iterations with the penetration depths of the overlapping
sphere pairs as residual rows (analytic too: ``d depth / d theta = -n . (dc_a - dc_b) / d theta`` with
``n`` the unit vector between the sphere centres), only on those frames. g_psi supplies the basin: started from a poor
guess the same solver lands in worse local minima (fingers folded the wrong way round the target).
"""
from __future__ import annotations

from dataclasses import dataclass

import torch

from synmandex_data.config import known_fields
from synmandex_envs.robots.kinematics import HandKinematics

from .frames import FINGERTIPS
from .selfcollision import SelfCollisionModel


class TipRefineError(ValueError):
    """Bad input to the fingertip refinement (shapes, config, spec without chains)."""


@dataclass
class TipRefineConfig:
    """``iters``: LM iterations on the fingertips; ``lambda_psi`` [m^2/rad^2]: pull toward g_psi;
    ``damping``: initial LM damping [m^2/rad^2]; ``lambda_self`` [1] weight of the squared sphere
    penetration (m^2); ``repair_depth`` [m]: frames deeper than this get ``repair_iters`` LM
    iterations with the self-collision rows of its ``repair_pairs`` deepest sphere pairs."""

    iters: int = 4
    lambda_psi: float = 1e-5
    damping: float = 1e-5
    lambda_self: float = 50.0
    repair_depth: float = 0.002
    repair_iters: int = 8
    repair_pairs: int = 16

    @classmethod
    def from_dict(cls, d: dict | None) -> "TipRefineConfig":
        return cls(**known_fields(cls, d, TipRefineError, "tip refine config keys"))


class TipRefiner:
    """Batched wrist-fixed fingertip refinement for one hand (see the module docstring)."""

    def __init__(self, kin: HandKinematics, cfg: TipRefineConfig | None = None,
                 selfcol: SelfCollisionModel | None = None, tips: tuple[int, ...] = FINGERTIPS,
                 lower: torch.Tensor | None = None, upper: torch.Tensor | None = None):
        self.kin = kin
        self.cfg = cfg or TipRefineConfig()
        self.selfcol = selfcol or SelfCollisionModel(kin)
        self.lower = kin.lower if lower is None else lower.to(kin.lower)
        self.upper = kin.upper if upper is None else upper.to(kin.upper)
        spec = kin.spec
        kps = {k.human_index: k for k in spec.keypoints}
        missing = [t for t in tips if t not in kps]
        if missing:
            raise TipRefineError(f"{spec.name}: no keypoints {missing}")
        self._tips = kin.point_set(torch.tensor([kin.link_index(kps[t].link) for t in tips]),
                                   torch.tensor([list(kps[t].offset) for t in tips], dtype=kin.dtype))
        names = kin.joint_names
        by_name = {j.name: j for j in spec.joints}
        self._child = torch.tensor([kin.link_index(by_name[n].child) for n in names], device=kin.device)
        axes = torch.tensor([by_name[n].axis for n in names], dtype=kin.dtype, device=kin.device)
        self._axis = axes / axes.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        if any(by_name[n].type != "revolute" for n in names):
            raise TipRefineError(f"{spec.name}: the analytic fingertip Jacobian handles revolute joints only")
        self._mask = self._chain_mask([kps[t].link for t in tips])  # (F, n): joint j moves fingertip f
        # Collision spheres in the kinematics' order (link order), so the pair indices of ``selfcol`` apply.
        sph_links = [ln for ln in kin.link_names for _ in spec.collision_spheres.get(ln, [])]
        centres = [list(sp.center) for ln in kin.link_names for sp in spec.collision_spheres.get(ln, [])]
        self._spheres = kin.point_set(torch.tensor([kin.link_index(ln) for ln in sph_links], dtype=torch.long),
                                      torch.tensor(centres, dtype=kin.dtype).reshape(-1, 3))
        self._sph_mask = self._chain_mask(sph_links)  # (S, n)

    def _chain_mask(self, links: list[str]) -> torch.Tensor:
        """(len(links), n): 1 where actuated joint j lies on the chain from the root to the link."""
        spec, names = self.kin.spec, self.kin.joint_names
        parent_joint = {j.child: j for j in spec.joints}
        mask = torch.zeros(len(links), len(names), dtype=self.kin.dtype, device=self.kin.device)
        for f, link in enumerate(links):
            while link in parent_joint:
                j = parent_joint[link]
                if j.type != "fixed":
                    mask[f, names.index(j.name)] = 1.0
                link = j.parent
        return mask

    def _point_jacobian(self, poses: torch.Tensor, pts: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """(B, P, 3, n) Jacobian of root-frame points ``pts`` (B, P, 3) carried by chains ``mask`` (P, n)."""
        child = poses[:, self._child]  # (B, n, 4, 4): joint frame = child link frame (URDF)
        axis_w = (child[:, :, :3, :3] @ self._axis[..., None])[..., 0]
        lever = pts[:, :, None] - child[:, None, :, :3, 3]  # (B, P, n, 3)
        jac = torch.cross(axis_w[:, None].expand_as(lever), lever, dim=-1) * mask[None, :, :, None]
        return jac.permute(0, 1, 3, 2)

    def tips_and_jacobian(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Root-frame fingertips (B, F, 3) m and their Jacobian (B, 3F, n) m/rad at joints ``q`` (B, n)."""
        poses = self.kin.link_poses(q)
        tips = self._tips.apply(poses, translate=True)
        return tips, self._point_jacobian(poses, tips, self._mask).reshape(q.shape[0], -1, q.shape[1])

    def _clamp(self, q: torch.Tensor) -> torch.Tensor:
        return torch.maximum(torch.minimum(q, self.upper), self.lower)

    def refine(self, targets: torch.Tensor, q_init: torch.Tensor) -> torch.Tensor:
        """(B, F, 3) root-frame fingertip targets (m) and g_psi's joints (B, n) -> refined joints (B, n)."""
        tgt = torch.as_tensor(targets, dtype=self.kin.dtype, device=self.kin.device)
        q_g = self._clamp(torch.as_tensor(q_init, dtype=self.kin.dtype, device=self.kin.device))
        if tgt.ndim != 3 or tgt.shape[0] != q_g.shape[0] or tgt.shape[1:] != (self._mask.shape[0], 3):
            raise TipRefineError(f"targets must be (B, {self._mask.shape[0]}, 3) with B = {q_g.shape[0]}, "
                                 f"got {tuple(tgt.shape)}")
        with torch.no_grad():
            q = self._solve_tips(tgt, q_g)
            deep = self.selfcol.max_depth(q) > self.cfg.repair_depth
            if bool(deep.any()) and self.cfg.repair_iters > 0:
                idx = deep.nonzero()[:, 0]
                q[idx] = self._repair(tgt[idx], q_g[idx], q[idx])
        return q

    def _cost(self, tips: torch.Tensor, tgt: torch.Tensor, q: torch.Tensor, q_g: torch.Tensor) -> torch.Tensor:
        return (tips - tgt).square().sum((-1, -2)) + self.cfg.lambda_psi * (q - q_g).square().sum(-1)

    def _solve_tips(self, tgt: torch.Tensor, q_g: torch.Tensor) -> torch.Tensor:
        cfg, n = self.cfg, q_g.shape[1]
        eye = torch.eye(n, dtype=q_g.dtype, device=q_g.device)
        q = q_g.clone()
        tips, jac = self.tips_and_jacobian(q)
        cost = self._cost(tips, tgt, q, q_g)
        mu = torch.full_like(cost, cfg.damping)
        for _ in range(cfg.iters):
            r = (tips - tgt).reshape(len(q), -1)
            a = jac.transpose(1, 2) @ jac + (cfg.lambda_psi + mu)[:, None, None] * eye
            g = jac.transpose(1, 2) @ r[..., None] + cfg.lambda_psi * (q - q_g)[..., None]
            cand = self._clamp(q - torch.linalg.solve(a, g)[..., 0])
            tips_c, jac_c = self.tips_and_jacobian(cand)
            cost_c = self._cost(tips_c, tgt, cand, q_g)
            ok = cost_c < cost
            q = torch.where(ok[:, None], cand, q)
            tips = torch.where(ok[:, None, None], tips_c, tips)
            jac = torch.where(ok[:, None, None], jac_c, jac)
            cost = torch.where(ok, cost_c, cost)
            mu = torch.where(ok, mu * 0.3, mu * 10.0).clamp(1e-9, 1e3)
        return q

    def _residuals_and_jacobian(self, q: torch.Tensor, tgt: torch.Tensor, q_g: torch.Tensor
                                ) -> tuple[torch.Tensor, torch.Tensor]:
        """Stacked residuals (B, 3F + n + P) of the full objective and their Jacobian (B, 3F + n + P, n)."""
        b, n = q.shape
        poses = self.kin.link_poses(q)
        tips = self._tips.apply(poses, translate=True)
        j_tip = self._point_jacobian(poses, tips, self._mask).reshape(b, -1, n)
        c = self._spheres.apply(poses, translate=True)
        sc = self.selfcol
        all_depth = sc.signed_depths_of_centres(c)  # (B, P)
        # Only the deepest pairs get Jacobian rows (the others are apart: zero rows); the cost of the
        # accept test still sees every pair through ``overflow``, the squared depth left out.
        k = min(self.cfg.repair_pairs, sc.num_pairs)
        depth, pick = all_depth.clamp_min(0.0).topk(k, dim=-1)
        overflow = (all_depth.clamp_min(0.0).square().sum(-1) - depth.square().sum(-1)).clamp_min(0.0)
        pa, pb = sc.pair_a[pick], sc.pair_b[pick]  # (B, K) sphere indices
        ar = torch.arange(b, device=q.device)[:, None]
        ca, cb = c[ar, pa], c[ar, pb]
        unit = (ca - cb) / (ca - cb).norm(dim=-1, keepdim=True).clamp_min(1e-9)
        child = poses[:, self._child]
        axis_w = (child[:, :, :3, :3] @ self._axis[..., None])[..., 0][:, None]  # (B, 1, n, 3)
        origin = child[:, None, :, :3, 3]

        def moved(cen: torch.Tensor, sph: torch.Tensor) -> torch.Tensor:  # unit . d centre / d theta, (B, K, n)
            return (unit[:, :, None] * torch.cross(axis_w.expand(b, k, n, 3), cen[:, :, None] - origin, dim=-1)
                    ).sum(-1) * self._sph_mask[sph]

        j_depth = moved(cb, pb) - moved(ca, pa)
        active = (depth > 0).to(q.dtype)
        w_self, w_psi = self.cfg.lambda_self ** 0.5, self.cfg.lambda_psi ** 0.5
        eye = torch.eye(n, dtype=q.dtype, device=q.device).expand(b, n, n)
        r = torch.cat([(tips - tgt).reshape(b, -1), w_psi * (q - q_g), w_self * depth,
                       w_self * overflow.sqrt()[:, None]], dim=-1)
        jac = torch.cat([j_tip, w_psi * eye, w_self * active[..., None] * j_depth, torch.zeros_like(j_tip[:, :1])],
                        dim=1)
        return r, jac

    def _repair(self, tgt: torch.Tensor, q_g: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        """LM on the full objective (fingertips, pull, self-collision rows) on the colliding frames."""
        n = q.shape[1]
        eye = torch.eye(n, dtype=q.dtype, device=q.device)
        mu = torch.full((len(q),), 1e-4, dtype=q.dtype, device=q.device)
        r, jac = self._residuals_and_jacobian(q, tgt, q_g)
        cost = r.square().sum(-1)
        for _ in range(self.cfg.repair_iters):
            jt = jac.transpose(1, 2)
            cand = self._clamp(q - torch.linalg.solve(jt @ jac + mu[:, None, None] * eye, jt @ r[..., None])[..., 0])
            r_c, jac_c = self._residuals_and_jacobian(cand, tgt, q_g)
            cost_c = r_c.square().sum(-1)
            ok = cost_c < cost
            q = torch.where(ok[:, None], cand, q)
            r = torch.where(ok[:, None], r_c, r)
            jac = torch.where(ok[:, None, None], jac_c, jac)
            cost = torch.where(ok, cost_c, cost)
            mu = torch.where(ok, mu * 0.3, mu * 10.0).clamp(1e-9, 1e3)
        return q


def retarget_wrist_fixed(retargeter, human_kp: torch.Tensor, refiner: TipRefiner | None = None,
                         cfg: TipRefineConfig | None = None) -> torch.Tensor:
    """Human keypoints (B, 21, 3) (m, any frame, the spec's side) -> robot joints (B, n) rad with the
    wrist fixed: g_psi (a :class:`~.geort.GeoRTRetargeter`) then this module's Eq. 3 on its
    fingertip targets (:mod:`.tipmetric`). Pass ``refiner`` to reuse one across calls."""
    g = retargeter
    if refiner is None:
        refiner = TipRefiner(g.kin, cfg, lower=g.palm.lower, upper=g.palm.upper)
    kp = torch.as_tensor(human_kp, dtype=g.kin.dtype, device=g.kin.device)
    targets = g.tipmap.targets(kp)[:, list(FINGERTIPS)]
    return refiner.refine(targets, g.joints(kp))
