"""Sphere collision model of the bimanual UR5e + XHand robot for arm-hand IK and motion planning.

World frame (the env's): z up, the table top is the plane z = 0, units metres. Configurations are
36-D (``BIMANUAL_JOINT_NAMES`` order). The spheres are the spec's collision spheres
(:meth:`HandKinematics.collision_spheres`), chains inside each link's capsule fits.

Link groups (per side):
- "arm": the UR5e links ``base_link_inertia, shoulder_link, upper_arm_link, forearm_link,
  wrist_1_link, wrist_2_link, wrist_3_link``. ``base_link_inertia`` and ``shoulder_link`` never
  change height (the base is fixed, the shoulder turns about the vertical), and the base's capsule
  reaches 4 cm below z = 0 by construction: these two are "fixed" links, left out of the table check
  and out of pairs with the other side's fixed links.
- "hand": the XHand palm (``{side}_hand_link``) and all finger links.

Checks, each a signed clearance (m, negative = penetration) per sphere or sphere pair:
- ``arm_table`` / ``hand_table``: sphere bottom height ``z - r`` over the plane z = 0 (non-fixed
  arm links / hand links). The plane is taken as infinite (the table covers the reachable region).
- ``left_right``: every left sphere vs every right sphere (arm-arm, arm-hand), except fixed-vs-fixed
  and hand-vs-hand pairs (the two hands of a bimanual grasp are the grasp stage's: its inter-hand
  term and admission keep them apart); ``d - r_a - r_b``.
- ``self``: within one side, arm links vs the side's arm and hand links, leaving out link pairs at
  tree distance <= 2 (neighbouring UR wrist bodies nest by design: wrist_1/wrist_3, wrist_2/palm)
  and link pairs already overlapping at the home pose. Finger-finger and palm-finger pairs are the
  grasp stage's business (its self-collision term) and are not checked here.
- ``arm_object``: arm spheres vs object surface points (M, 3) in the world: nearest point distance
  minus radius (a point cloud, so a sphere must not swallow the object between samples: use points
  spaced well under the 4 cm smallest arm radius). With ``object_hand_root`` the palm spheres are
  checked too (their margin is ``hand_object``; the palm may touch the object when grasping).
"""
from __future__ import annotations

import copy
from collections import deque
from dataclasses import asdict, dataclass, fields

import numpy as np
import torch

from synmandex_envs.robots.bimanual import SIDES, arm_home_pose, bimanual_spec
from synmandex_envs.robots.kinematics import HandKinematics

ARM_LINKS = ("base_link_inertia", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link",
             "wrist_3_link")
FIXED_ARM_LINKS = ("base_link_inertia", "shoulder_link")
KINDS = ("arm_table", "hand_table", "left_right", "self", "arm_object", "hand_object")
SELF_MIN_TREE_DISTANCE = 3


@dataclass(frozen=True)
class CollisionMargins:
    """Least allowed clearance per check (m). Negative allows that much penetration: the refined
    grasps were admitted with up to 1 mm of hand spheres below the table (grasp.refine max_table),
    and the palm touches the object in power grasps."""

    arm_table: float = 0.01
    hand_table: float = -0.0015
    left_right: float = 0.01
    self: float = 0.005
    arm_object: float = 0.005
    hand_object: float = -0.005

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "CollisionMargins":
        known = {f.name for f in fields(cls)}
        bad = sorted(set(d) - known)
        if bad:
            raise ValueError(f"unknown collision margin key(s) {bad}; known: {sorted(known)}")
        return cls(**{k: float(v) for k, v in d.items()})


class RobotSphereModel:
    """Sphere sets and pair lists of the bimanual robot on ``device``; see the module docstring.

    ``object_hand_root``: also check the palm spheres against the object (``hand_object``)."""

    def __init__(self, device: str | torch.device = "cpu", dtype: torch.dtype = torch.float32,
                 kin: HandKinematics | None = None, object_hand_root: bool = False):
        self.kin = kin if kin is not None else HandKinematics(bimanual_spec(), device, dtype, surface_points_per_link=0)
        self.device, self.dtype = self.kin.device, self.kin.dtype
        self.radii = self.kin.sphere_radii
        names = self.kin.link_names
        link_of = self.kin.sphere_link_ids.tolist()
        side = np.array([0 if names[i].startswith("left_") else 1 for i in link_of])
        local = [names[i].split("_", 1)[1] if not names[i].startswith(("left_hand", "right_hand")) else "hand"
                 for i in link_of]
        arm = np.array([n in ARM_LINKS for n in local])
        fixed = np.array([n in FIXED_ARM_LINKS for n in local])
        palm = np.array([names[i] in (f"{s}_hand_link" for s in SIDES) for i in link_of])
        idx = lambda m: torch.as_tensor(np.nonzero(m)[0], dtype=torch.long, device=self.device)  # noqa: E731
        self.arm_table_idx, self.hand_table_idx = idx(arm & ~fixed), idx(~arm)
        self.left_idx, self.right_idx = idx(side == 0), idx(side == 1)
        lf, rf = fixed[side == 0], fixed[side == 1]
        # hand-vs-hand pairs are the grasp stage's business (its inter-hand term and admission): two
        # hands of one bimanual grasp hold the same object centimetres apart by design.
        lh, rh = ~arm[side == 0], ~arm[side == 1]
        self.left_right_mask = torch.as_tensor(~(lf[:, None] & rf[None, :]) & ~(lh[:, None] & rh[None, :]),
                                               device=self.device)
        self.left_right_pairs: torch.Tensor | None = None  # explicit (P, 2) list in a restricted copy
        self.object_idx = idx(arm)
        self.palm_idx = idx(palm) if object_hand_root else idx(np.zeros_like(palm))
        self.self_pairs = self._self_pairs(np.array(link_of), arm, side)
        self.sphere_side = torch.as_tensor(side, device=self.device)
        self.sphere_is_arm = torch.as_tensor(arm, device=self.device)
        spec = self.kin.spec
        local = [s.center for n in names for s in spec.collision_spheres.get(n, [])]  # the kinematics' order
        self._layout = self.kin.point_set(self.kin.sphere_link_ids, torch.as_tensor(np.array(local, float)))

    def _self_pairs(self, link_of: np.ndarray, arm: np.ndarray, side: np.ndarray) -> torch.Tensor:
        """(P, 2) sphere index pairs of the ``self`` check (see the module docstring)."""
        spec, names = self.kin.spec, self.kin.link_names
        graph = {n: [] for n in names}
        for j in spec.joints:
            graph[j.parent].append(j.child)
            graph[j.child].append(j.parent)
        home = torch.as_tensor(arm_home_pose(), dtype=self.dtype, device=self.device)[None]
        centres, radii = self.kin.collision_spheres(home)
        gap = (torch.cdist(centres[0], centres[0]) - radii[:, None] - radii[None, :]).cpu().numpy()
        overlap_links = {frozenset((link_of[a], link_of[b])) for a, b in zip(*np.nonzero(gap < 0))}
        pairs = []
        for a in np.nonzero(arm)[0]:
            dist = _tree_distances(graph, names[link_of[a]])
            for b in range(len(link_of)):
                if side[b] != side[a] or (arm[b] and b <= a) or link_of[b] == link_of[a]:
                    continue
                if dist[names[link_of[b]]] < SELF_MIN_TREE_DISTANCE:
                    continue
                if frozenset((link_of[a], link_of[b])) in overlap_links:
                    continue
                pairs.append((a, b))
        return torch.as_tensor(pairs, dtype=torch.long, device=self.device).reshape(-1, 2)

    def restricted(self, centres: torch.Tensor, object_points: torch.Tensor | None = None,
                   within: float = 0.05) -> "RobotSphereModel":
        """A copy that checks only the spheres / pairs whose clearance is below ``within`` (m) in
        some configuration of ``centres`` (B, S, 3): cheap penalties for an optimizer that moves
        the spheres less than about ``within`` from there (validate with the full model)."""
        if self.left_right_pairs is not None:
            raise ValueError("restricted() needs the full model, not a restricted copy")
        with torch.no_grad():
            terms = self.clearance_terms(centres, object_points)
        near = {k: (v < within).flatten(1).any(0) for k, v in terms.items()}
        new = copy.copy(self)
        new.arm_table_idx, new.hand_table_idx = self.arm_table_idx[near["arm_table"]], self.hand_table_idx[near["hand_table"]]
        li, ri = torch.nonzero(near["left_right"].reshape(len(self.left_idx), len(self.right_idx)), as_tuple=True)
        new.left_right_pairs = torch.stack([self.left_idx[li], self.right_idx[ri]], 1)
        new.self_pairs = self.self_pairs[near["self"]]
        if "arm_object" in near:
            new.object_idx = self.object_idx[near["arm_object"]]
        if "hand_object" in near:
            new.palm_idx = self.palm_idx[near["hand_object"]]
        return new

    # ------------------------------------------------------------------ clearances
    def spheres(self, q: torch.Tensor) -> torch.Tensor:
        """World sphere centres (B, S, 3) for 36-D configurations (B, 36)."""
        return self.centres_from_poses(self.kin.link_poses(q))

    def centres_from_poses(self, poses: torch.Tensor) -> torch.Tensor:
        """World sphere centres (B, S, 3) from link poses (B, L, 4, 4) of :attr:`kin`."""
        return self._layout.apply(poses, translate=True)

    def clearance_terms(self, centres: torch.Tensor, object_points: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """Signed clearances (m) per check: ``arm_table`` (B, A), ``hand_table`` (B, H),
        ``left_right`` (B, SL, SR) (excluded pairs +inf), ``self`` (B, P), ``arm_object`` (B, O) and
        ``hand_object`` (B, Pm) (absent without ``object_points``: (M, 3) world, or (B, M, 3) one
        cloud per configuration)."""
        r = self.radii
        out = {"arm_table": centres[:, self.arm_table_idx, 2] - r[self.arm_table_idx],
               "hand_table": centres[:, self.hand_table_idx, 2] - r[self.hand_table_idx]}
        if self.left_right_pairs is None:  # dense: all left x right spheres, excluded pairs +inf
            lc, rc = centres[:, self.left_idx], centres[:, self.right_idx]
            lr = torch.cdist(lc, rc) - r[self.left_idx][:, None] - r[self.right_idx][None, :]
            out["left_right"] = torch.where(self.left_right_mask, lr, torch.full_like(lr, float("inf")))
        else:
            out["left_right"] = _pair_clearance(centres, r, self.left_right_pairs)
        out["self"] = _pair_clearance(centres, r, self.self_pairs)
        if object_points is not None and len(object_points):
            pts = torch.as_tensor(object_points, dtype=self.dtype, device=self.device)
            pts = pts.expand(len(centres), *pts.shape) if pts.ndim == 2 else pts
            for kind, sel in (("arm_object", self.object_idx), ("hand_object", self.palm_idx)):
                if len(sel):
                    near = torch.cdist(centres[:, sel], pts).amin(-1)
                    out[kind] = near - r[sel]
        return out

    def min_clearances(self, centres: torch.Tensor, object_points: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """(B,) least clearance per check kind (m); kinds without terms are +inf."""
        terms = self.clearance_terms(centres, object_points)
        inf = torch.full((centres.shape[0],), float("inf"), dtype=centres.dtype, device=centres.device)
        return {k: terms[k].flatten(1).amin(1) if k in terms and terms[k].flatten(1).shape[1] else inf for k in KINDS}

    def penalty(self, centres: torch.Tensor, object_points: torch.Tensor | None = None,
                margins: CollisionMargins = CollisionMargins(), buffer: float = 0.0) -> torch.Tensor:
        """(B,) differentiable sum over all checked spheres / pairs of
        ``relu(margin + buffer - clearance)^2`` (m^2); ``buffer`` keeps the optimum off the margin."""
        total = centres.new_zeros(centres.shape[0])
        m = margins.as_dict()
        for kind, c in self.clearance_terms(centres, object_points).items():
            total = total + torch.relu(m[kind] + buffer - c).square().flatten(1).sum(1)
        return total

    def violations(self, centres: torch.Tensor, object_points: torch.Tensor | None = None,
                   margins: CollisionMargins = CollisionMargins()) -> dict[str, torch.Tensor]:
        """(B,) bool per kind: the least clearance is below that kind's margin."""
        m = margins.as_dict()
        return {k: v < m[k] for k, v in self.min_clearances(centres, object_points).items()}

    @torch.no_grad()
    def is_collision_free(self, q, object_points=None, margins: CollisionMargins | None = None,
                          chunk: int = 512) -> np.ndarray:
        """(K,) bool state validity for configurations ``q`` (K, 36) (numpy or torch, rad):
        every check's least clearance is at or above its margin. No gradients; chunked."""
        q = torch.as_tensor(np.asarray(q) if not torch.is_tensor(q) else q, dtype=self.dtype, device=self.device)
        if q.ndim != 2 or q.shape[1] != self.kin.num_dofs:
            raise ValueError(f"q must be (K, {self.kin.num_dofs}), got {tuple(q.shape)}")
        pts = None if object_points is None else torch.as_tensor(np.asarray(object_points), dtype=self.dtype,
                                                                    device=self.device).reshape(-1, 3)
        margins = margins or CollisionMargins()
        out = []
        for start in range(0, len(q), chunk):
            bad = self.violations(self.spheres(q[start:start + chunk]), pts, margins)
            out.append(~torch.stack(list(bad.values())).any(0))
        return torch.cat(out).cpu().numpy() if out else np.zeros(0, bool)


def _pair_clearance(centres: torch.Tensor, radii: torch.Tensor, pairs: torch.Tensor) -> torch.Tensor:
    """(B, P) ``|c_a - c_b| - r_a - r_b`` for sphere index pairs (P, 2)."""
    a, b = pairs[:, 0], pairs[:, 1]
    return (centres[:, a] - centres[:, b]).norm(dim=-1) - radii[a] - radii[b]


def _tree_distances(graph: dict[str, list[str]], start: str) -> dict[str, int]:
    """Number of joints between ``start`` and every link (breadth-first over the tree)."""
    dist, todo = {start: 0}, deque([start])
    while todo:
        n = todo.popleft()
        for m in graph[n]:
            if m not in dist:
                dist[m] = dist[n] + 1
                todo.append(m)
    return dist
