"""Batched, differentiable torch forward kinematics for any :class:`HandSpec` (hand, arm, ...).

All outputs are in the world frame given by ``root_pose`` (B, 4, 4) = world-from-root-link
(identity when None), metres. Joint vectors are (B, n) in ``spec.actuated_joint_names`` order
(rad / m). Everything is differentiable w.r.t. ``q`` and ``root_pose``.
"""
from __future__ import annotations

import numpy as np
import torch

from .geometry import sample_link_surface
from .spec import CONTACT_REGIONS, HandSpec
from .transforms import pose_np


class KinematicsError(ValueError):
    """Bad input to the kinematic model (shape, names); the message names it."""


class HandKinematics:
    """FK of a spec's kinematic tree on ``device``; per-link point sets precomputed at init.

    ``surface_points_per_link``: points sampled (seeded, deterministic) on each link's collision
    primitives for penetration checks and synthetic point clouds.
    """

    def __init__(self, spec: HandSpec, device: str | torch.device = "cpu", dtype: torch.dtype = torch.float32,
                 surface_points_per_link: int = 64, seed: int = 0):
        spec.validate()
        self.spec = spec
        self.device = torch.device(device)
        self.dtype = dtype
        self.link_names = spec.link_names
        self.joint_names = spec.actuated_joint_names
        self._link_idx = {n: i for i, n in enumerate(self.link_names)}
        qidx = {n: i for i, n in enumerate(self.joint_names)}
        self._levels, self._slot_of_link = self._build_levels(spec, qidx)
        lower, upper = spec.joint_limits()
        self.lower, self.upper = self._t(lower), self._t(upper)

        kps = sorted(spec.keypoints, key=lambda k: k.human_index)
        self._kp_link = self._idx([k.link for k in kps])
        self._kp_off = self._t(np.array([k.offset for k in kps], float).reshape(-1, 3))

        pads = spec.contact_pads
        self._pad_link = self._idx([p.link for p in pads])
        self._pad_pos = self._t(np.array([p.position for p in pads], float).reshape(-1, 3))
        self._pad_nrm = self._t(np.array([p.normal for p in pads], float).reshape(-1, 3))
        self.pad_regions = torch.tensor([CONTACT_REGIONS.index(p.region) for p in pads], dtype=torch.long,
                                        device=self.device)

        sph_links, sph_c, sph_r = [], [], []
        for lname in self.link_names:  # link order, so results are grouped by link
            for s in spec.collision_spheres.get(lname, []):
                sph_links.append(lname)
                sph_c.append(s.center)
                sph_r.append(s.radius)
        self._sph_link = self._idx(sph_links)
        self._sph_c = self._t(np.array(sph_c, float).reshape(-1, 3))
        self.sphere_radii = self._t(np.array(sph_r, float))

        self._layouts: dict = {}
        rng = np.random.default_rng(seed)
        s_links, s_pts, s_nrm = [], [], []
        for i, link in enumerate(spec.links):
            pts, nrm = sample_link_surface(link.collision, surface_points_per_link, rng)
            s_links += [i] * len(pts)
            s_pts.append(pts)
            s_nrm.append(nrm)
        self.surface_link_ids = torch.tensor(s_links, dtype=torch.long, device=self.device)
        self._surf_pts = self._t(np.concatenate(s_pts) if s_pts else np.zeros((0, 3)))
        self._surf_nrm = self._t(np.concatenate(s_nrm) if s_nrm else np.zeros((0, 3)))

    # ------------------------------------------------------------------ helpers
    def _build_levels(self, spec: HandSpec, qidx: dict[str, int]):
        """Joints grouped by tree depth, so FK takes one batched step per level, not per joint.
        Returns the per-level constant tensors and, per link, its slot in the running tensors."""
        joints = spec.topological_joints()
        depth = {spec.root_link: 0}
        for j in joints:
            depth[j.child] = depth[j.parent] + 1
        pos = {spec.root_link: 0}  # link -> slot in the running (B, slots, ...) tensors
        levels, nq = [], len(qidx)
        for d in range(1, max(depth.values(), default=0) + 1):
            level = [j for j in joints if depth[j.child] == d]
            origins = np.stack([pose_np(j.origin_xyz, j.origin_rpy) for j in level])
            axes = np.stack([np.asarray(j.axis, float) / max(np.linalg.norm(j.axis), 1e-12) for j in level])
            skew = np.zeros((len(level), 3, 3))
            skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -axes[:, 2], axes[:, 1], -axes[:, 0]
            skew -= skew.transpose(0, 2, 1)
            # q column per joint; column nq is an appended zero (fixed joints, the other motion kind)
            rev = [qidx[j.name] if j.type == "revolute" else nq for j in level]
            pri = [qidx[j.name] if j.type == "prismatic" else nq for j in level]
            rot = origins[:, :3, :3]
            levels.append(dict(
                parent=torch.tensor([pos[j.parent] for j in level], device=self.device),
                rev=torch.tensor(rev, device=self.device), pri=torch.tensor(pri, device=self.device),
                # The local transform [[R_l, t_l], [0 0 0 1]] (n, 4, 4) as c0 + sin q * c1 + (1 - cos q)
                # * c2 + q_prismatic * c3, with the origin rotation folded in (float64 here), so FK
                # takes one matmul per level: rot @ (I + s K + c K^2) = rot + s rot K + c rot K^2 and
                # rot @ (shift * axis) = shift * (rot axis).
                c0=self._t(origins), c1=self._t(_block(rot @ skew)), c2=self._t(_block(rot @ skew @ skew)),
                c3=self._t(_block(None, np.einsum("nij,nj->ni", rot, axes)))))
            for j in level:  # slots follow the order the level's results are appended
                pos[j.child] = len(pos)
        return levels, torch.tensor([pos[n] for n in self.link_names], device=self.device)

    def _t(self, x) -> torch.Tensor:
        return torch.as_tensor(np.asarray(x), dtype=self.dtype, device=self.device)

    def _idx(self, names: list[str]) -> torch.Tensor:
        return torch.tensor([self._link_idx[n] for n in names], dtype=torch.long, device=self.device)

    def link_index(self, name: str) -> int:
        if name not in self._link_idx:
            raise KinematicsError(f"{self.spec.name}: no link {name!r}")
        return self._link_idx[name]

    @property
    def num_dofs(self) -> int:
        return len(self.joint_names)

    def _check(self, q: torch.Tensor, root_pose: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        if q.ndim != 2 or q.shape[1] != self.num_dofs:
            raise KinematicsError(f"{self.spec.name}: q must be (B, {self.num_dofs}), got {tuple(q.shape)}")
        q = q.to(device=self.device, dtype=self.dtype)
        bsz = q.shape[0]
        if root_pose is None:
            root_pose = torch.eye(4, dtype=self.dtype, device=self.device).expand(bsz, 4, 4)
        elif root_pose.shape != (bsz, 4, 4):
            raise KinematicsError(f"{self.spec.name}: root_pose must be ({bsz}, 4, 4), got {tuple(root_pose.shape)}")
        return q, root_pose.to(device=self.device, dtype=self.dtype)

    # ------------------------------------------------------------------ FK
    def link_poses(self, q: torch.Tensor, root_pose: torch.Tensor | None = None) -> torch.Tensor:
        """(B, L, 4, 4) world-from-link poses in ``spec.links`` order."""
        q, root = self._check(q, root_pose)
        bsz = q.shape[0]
        qpad = torch.cat([q, q.new_zeros(bsz, 1)], dim=1)
        # Running world-from-link poses as (B, slots, 3, 4) = [R | t]; one level of the tree per
        # step. A child is parent [R_p | t_p] times its local [R_l | t_l; 0 0 0 1]: R_p @ [R_l | t_l]
        # plus t_p in the last column, i.e. one batched 3x3 @ 3x4 matmul per level (small matmuls
        # dominate this function's cost, forward and backward).
        poses = root[:, None, :3, :]
        for lv in self._levels:
            parent = poses.index_select(1, lv["parent"])  # (B, n, 3, 4)
            angle = qpad.index_select(1, lv["rev"])[..., None, None]  # (B, n, 1, 1)
            shift = qpad.index_select(1, lv["pri"])[..., None, None]
            local = lv["c0"] + torch.sin(angle) * lv["c1"] + (1 - torch.cos(angle)) * lv["c2"] + shift * lv["c3"]
            poses = torch.cat([poses, parent @ local], dim=1)  # (3x4) @ (4x4): [R_p R_l | R_p t_l + t_p]
        top = poses.index_select(1, self._slot_of_link)
        bottom = torch.zeros(bsz, len(self.link_names), 1, 4, dtype=self.dtype, device=self.device)
        bottom[..., 0, 3] = 1.0
        return torch.cat([top, bottom], dim=-2)

    def _points(self, poses: torch.Tensor, link_ids: torch.Tensor, local: torch.Tensor) -> torch.Tensor:
        """Move link-frame points ``local`` (P, 3) owned by ``link_ids`` (P,) with ``poses``."""
        return self._layout(link_ids, local).apply(poses, translate=True)

    def _dirs(self, poses: torch.Tensor, link_ids: torch.Tensor, local: torch.Tensor) -> torch.Tensor:
        return self._layout(link_ids, local).apply(poses, translate=False)

    def _layout(self, link_ids: torch.Tensor, local: torch.Tensor) -> "PointLayout":
        key = (link_ids.data_ptr(), local.data_ptr())
        layout = self._layouts.get(key)
        if layout is None:
            layout = self._layouts[key] = PointLayout(link_ids, local)
        return layout

    def point_set(self, link_ids: torch.Tensor, local: torch.Tensor) -> "PointLayout":
        """A reusable mover for link-frame points or directions ``local`` (P, 3) owned by links
        ``link_ids`` (P,): ``point_set(...).apply(link_poses(q), translate)`` -> (B, P, 3) world
        frame. Build it once and keep it (it copies ``local``); applying it is cheaper forward
        and backward than gathering a 4x4 pose per point."""
        return PointLayout(link_ids.to(self.device), local.to(device=self.device, dtype=self.dtype))

    def keypoints(self, q: torch.Tensor, root_pose: torch.Tensor | None = None) -> torch.Tensor:
        """(B, 21, 3) robot points for the MediaPipe keypoints (wrist, thumb 1-4, ... pinky 1-4)."""
        if len(self._kp_link) == 0:
            raise KinematicsError(f"{self.spec.name}: spec has no keypoints")
        return self._points(self.link_poses(q, root_pose), self._kp_link, self._kp_off)

    def contact_points(self, q: torch.Tensor, root_pose: torch.Tensor | None = None):
        """Contact pads: ``(points (B, P, 3), outward normals (B, P, 3), region ids (P,))``; region ids
        index ``CONTACT_REGIONS`` (thumb, index, middle, ring, pinky, palm)."""
        poses = self.link_poses(q, root_pose)
        return (self._points(poses, self._pad_link, self._pad_pos),
                self._dirs(poses, self._pad_link, self._pad_nrm), self.pad_regions)

    def collision_spheres(self, q: torch.Tensor, root_pose: torch.Tensor | None = None):
        """``(centers (B, S, 3), radii (S,))``, grouped by link in ``spec.links`` order."""
        poses = self.link_poses(q, root_pose)
        return self._points(poses, self._sph_link, self._sph_c), self.sphere_radii

    @property
    def sphere_link_ids(self) -> torch.Tensor:
        """(S,) link index of each collision sphere (for self-collision masks)."""
        return self._sph_link

    def surface_points(self, q: torch.Tensor, root_pose: torch.Tensor | None = None, with_normals: bool = False):
        """(B, N, 3) points on the collision primitives (fixed count per link, ``surface_link_ids``
        gives each point's link); with ``with_normals`` also (B, N, 3) outward normals."""
        poses = self.link_poses(q, root_pose)
        pts = self._points(poses, self.surface_link_ids, self._surf_pts)
        if with_normals:
            return pts, self._dirs(poses, self.surface_link_ids, self._surf_nrm)
        return pts


def _block(rot: np.ndarray | None, trans: np.ndarray | None = None) -> np.ndarray:
    """(n, 4, 4) with ``rot`` (n, 3, 3) top-left and ``trans`` (n, 3) top-right, zeros elsewhere."""
    n = len(rot if rot is not None else trans)
    out = np.zeros((n, 4, 4))
    if rot is not None:
        out[:, :3, :3] = rot
    if trans is not None:
        out[:, :3, 3] = trans
    return out


class PointLayout:
    """Link-frame points (P, 3) of given links, moved to the world frame by link poses.

    Points grouped per link in a padded (L_used, M, 3) block, so moving them is one batched
    matmul over links plus one index_select (a per-point gather of 4x4 poses is ~5x slower,
    mostly in its backward)."""

    def __init__(self, link_ids: torch.Tensor, local: torch.Tensor):
        used, inverse = torch.unique(link_ids, return_inverse=True)
        counts = torch.bincount(inverse, minlength=len(used))
        m = int(counts.max()) if len(counts) else 0
        slot = torch.zeros_like(inverse)
        for u in range(len(used)):  # rank of each point within its link (init only)
            sel = torch.nonzero(inverse == u).squeeze(-1)
            slot[sel] = torch.arange(len(sel), device=link_ids.device)
        self.used = used
        self.flat = inverse * m + slot
        self.padded = torch.zeros(len(used), m, 3, dtype=local.dtype, device=local.device)
        self.padded[inverse, slot] = local

    def apply(self, poses: torch.Tensor, translate: bool) -> torch.Tensor:
        """(B, P, 3) points (``translate``) or directions (rotation only) for poses (B, L, 4, 4)."""
        sel = poses.index_select(1, self.used)  # (B, U, 4, 4)
        out = torch.einsum("buij,umj->bumi", sel[..., :3, :3], self.padded)
        if translate:
            out = out + sel[:, :, None, :3, 3]
        return out.reshape(poses.shape[0], -1, 3).index_select(1, self.flat)
