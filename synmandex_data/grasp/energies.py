"""Grasp-refinement energies in robot configuration space, batched over B candidates (Eq. 4).

Everything lives in the **object frame** (metres): hand root poses are object-from-palm (B, 4, 4),
the object's signed distance is negative inside, the table is the plane the object rests on.
Hands are modelled by their spec's collision spheres (the collision model used for filtering and
for the penetration metric) and contact pads (the candidates for "the chosen contacts").

Terms (each returns (B,), zero when the constraint holds):

- ``penetration``: hand spheres inside the object, sum of ``relu(r - sdf(c))`` (m).
- ``object_in_hand``: object surface samples inside hand spheres, sum of ``relu(r - |o - c|)`` (m);
  catches thin features that the SDF grid smooths away.
- ``self_collision``: overlap of sphere pairs on non-adjacent links that are apart at the
  reference poses (m).
- ``table``: spheres below the table plane plus a margin (m).
- ``contact``: ``|sdf|`` of the chosen contact pads (m); ``align``: ``1 + n_pad . n_obj`` (0 when
  the pad faces the surface).
- ``force_closure``: differentiable force-closure energy of the chosen contacts, by default the
  frictional equilibrium residual :func:`friction_fc_energy` (DFC generalised to Coulomb cones and
  unequal forces); DFC and the sampled ``-Q_FC`` of :mod:`.force_closure` are options. Bimanual
  grasps: on the union of both hands' chosen contacts.
- ``force_closure_hand`` (bimanual): the same configured force-closure energy of EACH hand's own chosen
  contacts, summed over the two hands (unitless like ``force_closure``); 0 for one hand (there
  ``force_closure`` is that hand's own). The union term is ~0 when the two hands squeeze the object
  between them although neither holds it alone; a task whose last phase leaves ONE hand holding
  (handover receiver, in-grasp stabilizer) needs each hand's own closure. Weight 0 by default; it is
  computed only when its weight is non-zero.
- ``joint_limits``: violation of joint limits (rad); ``reg``: ``||q - q_init||^2`` over wrist
  position (m), rotation (Frobenius, unitless) and joints (rad).
- ``inter_hand`` (bimanual): overlap of the two hands' spheres (m).
- ``closure``: ``sum_regions min(|sdf|, closure_cap)`` over every region's nearest pad (m): pulls
  the fingers that are already near the surface onto it (a grasp-closing term for the last phase).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import torch
import trimesh

from synmandex_data.config import known_fields
from synmandex_envs.robots.kinematics import HandKinematics
from synmandex_envs.robots.spec import HandSpec

from . import force_closure as fc

FC_MODELS = ("friction", "dfc", "qfc")
TERMS = ("penetration", "object_in_hand", "self_collision", "table", "contact", "align", "force_closure",
         "joint_limits", "reg", "inter_hand", "closure", "force_closure_hand")


class EnergyError(ValueError):
    """Bad input to an energy term (shapes, missing geometry); the message names it."""


@dataclass
class EnergyWeights:
    """Weights of the energy terms (config ``energy.weights``); units make each product unitless-ish."""

    penetration: float = 4000.0
    object_in_hand: float = 1200.0
    self_collision: float = 4000.0
    table: float = 4000.0
    contact: float = 1500.0
    align: float = 1.0
    force_closure: float = 30.0
    joint_limits: float = 100.0
    reg: float = 0.0
    inter_hand: float = 4000.0
    closure: float = 0.0
    force_closure_hand: float = 0.0  # per-hand closure of bimanual grasps; 0: off (unchanged behaviour)

    @classmethod
    def from_dict(cls, d: dict | None) -> "EnergyWeights":
        d = known_fields(cls, d, EnergyError, "energy weights", f"; known: {TERMS}")
        return cls(**{k: float(v) for k, v in d.items()})

    def scaled(self, **factors: float) -> "EnergyWeights":
        """A copy with some weights multiplied (used by annealing schedules)."""
        return EnergyWeights(**{f.name: getattr(self, f.name) * factors.get(f.name, 1.0) for f in fields(self)})


# ----------------------------------------------------------------------------------------- scene
@dataclass
class ObjectGeometry:
    """What the energies need to know about the object, in the object frame.

    ``sdf``: anything with ``query(points (..., 3)) -> (sdf (...), outward normals (..., 3))``
    (e.g. :class:`~synmandex_data.grasp.sdf.ObjectSDF`). ``points``/``normals``: (N, 3) surface
    samples. ``table_normal`` (3,) and ``table_offset``: height above the table of a point ``p`` is
    ``table_normal . p + table_offset`` (m); ``table_offset = inf`` disables the table.
    ``scale``: torque normaliser (m), e.g. the object's bounding radius.
    """

    sdf: object
    points: torch.Tensor
    normals: torch.Tensor
    table_normal: torch.Tensor
    table_offset: float
    scale: float
    rest_matrix: np.ndarray | None = None  # table-from-object (4, 4), for side preferences
    center: torch.Tensor | None = None  # (3,) torque reference (centre of mass); None: origin

    @classmethod
    def from_mesh(cls, mesh: trimesh.Trimesh, sdf, rest_pose_matrix: np.ndarray | None = None,
                  n_points: int = 256, seed: int = 0, device="cpu", dtype=torch.float32) -> "ObjectGeometry":
        """Surface samples (seeded) and the table plane from the object's rest pose (table-from-object
        4x4; None: no table)."""
        pts, face = trimesh.sample.sample_surface_even(mesh, n_points, seed=seed)
        if len(pts) < n_points:  # sample_surface_even may return fewer; top up deterministically
            extra, f2 = trimesh.sample.sample_surface(mesh, n_points - len(pts), seed=seed + 1)
            pts, face = np.concatenate([pts, extra]), np.concatenate([face, f2])
        nrm = mesh.face_normals[face]
        kw = dict(device=device, dtype=dtype)
        if rest_pose_matrix is None:
            normal, offset = np.array([0.0, 0.0, 1.0]), float("inf")
        else:
            rest = np.asarray(rest_pose_matrix, float)
            normal, offset = rest[2, :3], float(rest[2, 3])  # z row of table-from-object
        # Torque scale: the object's largest radius from its centre of mass (as metrics.py uses).
        scale = float(np.linalg.norm(mesh.vertices - mesh.center_mass, axis=1).max())
        return cls(sdf, torch.as_tensor(pts, **kw), torch.as_tensor(nrm, **kw), torch.as_tensor(normal, **kw),
                   offset, scale, None if rest_pose_matrix is None else np.asarray(rest_pose_matrix, float),
                   torch.as_tensor(np.asarray(mesh.center_mass, float), **kw))

    def height(self, points: torch.Tensor) -> torch.Tensor:
        """Height (m) above the table of points (..., 3)."""
        return points @ self.table_normal + self.table_offset


class HandModel:
    """A hand's kinematics plus what the energies precompute once: link-local sphere centres and
    pads, the self-collision pair list and the palm frame (palm centre, palm normal, finger axis)
    in the root frame. One FK per evaluation: :meth:`geometry`."""

    def __init__(self, spec: HandSpec, device="cpu", dtype=torch.float32, self_margin: float = 0.002):
        self.spec = spec
        self.kin = HandKinematics(spec, device=device, dtype=dtype)
        self.device, self.dtype = self.kin.device, dtype
        self.lower, self.upper = self.kin.lower, self.kin.upper
        self.open_pose = torch.as_tensor(spec.open_pose_vector(), device=self.device, dtype=dtype)
        q0 = torch.zeros(1, self.kin.num_dofs, device=self.device, dtype=dtype)
        inv = torch.linalg.inv(self.kin.link_poses(q0)[0])  # (L, 4, 4) link-from-root at q = 0
        centers, self.radii = self.kin.collision_spheres(q0)
        self.sphere_links = self.kin.sphere_link_ids
        self._sph_local = _apply(inv[self.sphere_links], centers[0])
        pads, pad_n, self.pad_regions = self.kin.contact_points(q0)
        self.pad_links = torch.as_tensor([self.kin.link_index(p.link) for p in spec.contact_pads],
                                         device=self.device)
        self._pad_local = _apply(inv[self.pad_links], pads[0])
        self._pad_nlocal = (inv[self.pad_links, :3, :3] @ pad_n[0][..., None]).squeeze(-1)
        # Movers for the link-local sets (one batched matmul per set, no per-point 4x4 gather);
        # sphere centres and pads share one (both are translated points).
        self._point_set = self.kin.point_set(torch.cat([self.sphere_links, self.pad_links]),
                                             torch.cat([self._sph_local, self._pad_local]))
        self._pad_nset = self.kin.point_set(self.pad_links, self._pad_nlocal)
        # (6, P): which pads belong to each contact region (thumb, index, middle, ring, pinky, palm)
        self.region_mask = torch.stack([self.pad_regions == r for r in range(6)])
        self.pairs = self._self_pairs(self_margin)
        self._palm_frame(pads[0], pad_n[0])

    @property
    def num_dofs(self) -> int:
        return self.kin.num_dofs

    def _self_pairs(self, margin: float) -> torch.Tensor:
        """(M, 2) sphere index pairs checked for self-collision: different, non-adjacent links whose
        spheres are apart (by ``margin``) at q = 0, the open pose and mid-range (touching there is
        built into the collision model, not a collision)."""
        parent = {j.child: j.parent for j in self.spec.joints}
        names = self.kin.link_names
        lk = self.sphere_links.tolist()
        adjacent = torch.zeros(len(names), len(names), dtype=torch.bool)
        for child, par in parent.items():
            adjacent[names.index(child), names.index(par)] = adjacent[names.index(par), names.index(child)] = True
        refs = torch.stack([torch.zeros_like(self.lower), self.open_pose, (self.lower + self.upper) / 2])
        c, r = self.kin.collision_spheres(refs)
        gap = torch.cdist(c, c) - (r[:, None] + r[None, :])
        apart = (gap > margin).all(0)
        i, j = torch.triu_indices(len(lk), len(lk), 1)
        li, lj = torch.as_tensor(lk)[i], torch.as_tensor(lk)[j]
        keep = (li != lj) & ~adjacent[li, lj] & apart[i, j]
        return torch.stack([i[keep], j[keep]], 1).to(self.device)

    def _palm_frame(self, pads: torch.Tensor, pad_n: torch.Tensor) -> None:
        palm = self.pad_regions == 5  # CONTACT_REGIONS index of "palm"
        if not bool(palm.any()):
            raise EnergyError(f"{self.spec.name}: spec has no palm contact pads (needed for the palm frame)")
        self.palm_center = pads[palm].mean(0)
        n = pad_n[palm].mean(0)
        self.palm_normal = n / n.norm()
        tips = pads[~palm].mean(0) - self.palm_center  # fingers' mean direction from the palm
        axis = tips - (tips @ self.palm_normal) * self.palm_normal
        self.finger_axis = axis / axis.norm().clamp_min(1e-9)

    def geometry(self, root: torch.Tensor, q: torch.Tensor) -> dict[str, torch.Tensor]:
        """One FK: sphere centres (B, S, 3), pads (B, P, 3) and pad normals (B, P, 3), object frame."""
        poses = self.kin.link_poses(q, root)
        pts = self._point_set.apply(poses, translate=True)
        n_sph = len(self.sphere_links)
        return {"spheres": pts[:, :n_sph], "pads": pts[:, n_sph:],
                "pad_normals": self._pad_nset.apply(poses, translate=False)}


def _apply(poses: torch.Tensor, pts: torch.Tensor) -> torch.Tensor:
    """Per-point poses (..., P, 4, 4) applied to points (P, 3) -> (..., P, 3)."""
    return (poses[..., :3, :3] @ pts[..., None]).squeeze(-1) + poses[..., :3, 3]


# ----------------------------------------------------------------------------------------- terms
def _distance(sdf, points: torch.Tensor) -> torch.Tensor:
    """Signed distance (...) of points (..., 3): ``sdf.distance`` where the SDF has it (no normals
    computed), else ``sdf.query(points)[0]``."""
    return sdf.distance(points) if hasattr(sdf, "distance") else sdf.query(points)[0]


def penetration_energy(sdf, centers: torch.Tensor, radii: torch.Tensor) -> torch.Tensor:
    """Sum over spheres of the depth ``relu(r - sdf(c))`` (m), (B,)."""
    d = _distance(sdf, centers)
    return torch.relu(radii - d).sum(-1)


def object_in_hand_energy(obj_points: torch.Tensor, centers: torch.Tensor, radii: torch.Tensor,
                          near: torch.Tensor | None = None) -> torch.Tensor:
    """Sum over (sphere, object sample) of ``relu(r - |o - c|)`` (m), (B,).

    ``near`` (B, S) bool restricts the sum to spheres that can hold object points (e.g. those
    with ``sdf(c) < r + margin``); an object point inside a sphere implies ``sdf(c) < r``, so the
    restriction only drops exact zeros and keeps the cost at the few spheres touching the object.

    A gradient-free pass over the near spheres finds the (sphere, point) pairs that overlap; only
    those are recomputed with gradients (the other pairs add exact zeros), so the backward pass
    never touches the full (near spheres x points) distance matrix."""
    bsz, n_s = centers.shape[:2]
    if near is None:
        near = torch.ones(bsz, n_s, dtype=torch.bool, device=centers.device)
    flat_near = torch.nonzero(near.reshape(-1)).squeeze(-1)  # indices into B * S
    out = centers.new_zeros(bsz)
    keep_graph = 0.0 * centers.sum((-1, -2))
    if len(flat_near) == 0:
        return out + keep_graph
    flat = centers.reshape(bsz * n_s, 3)
    r_flat = radii.repeat(bsz)
    with torch.no_grad():
        dist = torch.cdist(flat.detach().index_select(0, flat_near)[None], obj_points[None])[0]  # (M, N)
        row, col = torch.nonzero(dist < r_flat.index_select(0, flat_near)[:, None], as_tuple=True)
        sphere = flat_near.index_select(0, row)
    diff = flat.index_select(0, sphere) - obj_points.index_select(0, col)
    d = (diff * diff).sum(-1).clamp_min(1e-12).sqrt()
    return out.index_add(0, sphere // n_s, torch.relu(r_flat.index_select(0, sphere) - d)) + keep_graph


def sphere_overlap(ca: torch.Tensor, ra: torch.Tensor, cb: torch.Tensor, rb: torch.Tensor) -> torch.Tensor:
    """Overlap ``relu(ra + rb - |ca - cb|)`` of matched sphere lists (..., M, 3) -> (..., M) m."""
    diff = ca - cb
    dist = (diff * diff).sum(-1).clamp_min(1e-12).sqrt()
    return torch.relu(ra + rb - dist)


def self_collision_energy(centers: torch.Tensor, radii: torch.Tensor, pairs: torch.Tensor) -> torch.Tensor:
    """Summed overlap (m) of the sphere ``pairs`` (M, 2), (B,).

    A gradient-free pass finds the overlapping (candidate, pair) entries first; only those are
    recomputed with gradients (self-contact is rare, so this is a few hundred of B * M entries).
    The pass is batched matmuls: with a_i = [-2 c_i, -2 r_i, |c_i|^2 - r_i^2, 1] and
    b_j = [c_j, r_j, 1, |c_j|^2 - r_j^2], a_i . b_j = |c_i - c_j|^2 - (r_i + r_j)^2, plus a huge
    constant for unlisted pairs, over row blocks of the sphere matrix each limited to the column
    span of its listed pairs; rows (candidate, i) with no negative entry are dropped before the
    nonzero. A small slack keeps every overlapping pair despite float32 rounding (extra entries
    have zero overlap after the exact recomputation)."""
    bsz, n, _ = centers.shape
    with torch.no_grad():
        x = centers.detach()
        x = x - x.mean(1, keepdim=True)  # small |c|^2 terms: less cancellation in the expansion
        r = radii.to(x.dtype).expand(bsz, n)[..., None]
        sq = (x * x).sum(-1, keepdim=True) - r * r
        one = torch.ones_like(r)
        a = torch.cat([-2.0 * x, -2.0 * r, sq, one], -1)  # (B, S, 6)
        bt = torch.cat([x, r, one, sq], -1).transpose(1, 2)  # (B, 6, S)
        unlisted = torch.full((n, n), 1e30, dtype=x.dtype, device=x.device)
        unlisted[pairs[:, 0], pairs[:, 1]] = 0.0
        slack = 1e-6  # m^2: ~2.5e-5 m of distance at 2 cm, far above the rounding (~1e-8 m^2)
        keys = [pairs.new_zeros(0)]
        for r0, r1, c0, c1 in _pair_blocks(pairs, n, blocks=2):
            h, w = r1 - r0, c1 - c0
            # bmm then an in-place add: baddbmm's broadcast copy of the (S, S) input is slower.
            gap2 = torch.bmm(a[:, r0:r1], bt[:, :, c0:c1]).add_(unlisted[r0:r1, c0:c1]).view(bsz * h, w)
            rows = torch.nonzero(gap2.amin(1) < slack).squeeze(-1)
            sub, jj = torch.nonzero(gap2.index_select(0, rows) < slack, as_tuple=True)
            row = rows.index_select(0, sub)
            keys.append(((row // h) * n + r0 + row % h) * n + c0 + jj)
        key = torch.sort(torch.cat(keys)).values  # (b, i, j) in row-major order
        bi, i, j = key // (n * n), (key // n) % n, key % n
    flat = centers.reshape(bsz * n, 3)
    ov = sphere_overlap(flat.index_select(0, bi * n + i), radii.index_select(0, i),
                        flat.index_select(0, bi * n + j), radii.index_select(0, j))
    return centers.new_zeros(bsz).index_add(0, bi, ov) + 0.0 * centers.sum((-1, -2))


def _pair_blocks(pairs: torch.Tensor, n: int, blocks: int) -> list[tuple[int, int, int, int]]:
    """Row blocks ``[r0, r1) x [c0, c1)`` of the (n, n) sphere matrix that hold all ``pairs``:
    the rows spanned by the pairs split evenly, each with the column span of its own pairs."""
    if len(pairs) == 0:
        return []
    i, j = pairs[:, 0].tolist(), pairs[:, 1].tolist()
    lo, hi = min(i), max(i) + 1
    edges = [lo + round(k * (hi - lo) / blocks) for k in range(blocks + 1)]
    out = []
    for r0, r1 in zip(edges[:-1], edges[1:]):
        cols = [jb for ib, jb in zip(i, j) if r0 <= ib < r1]
        if cols:
            out.append((r0, r1, min(cols), max(cols) + 1))
    return out


def inter_hand_energy(ca: torch.Tensor, ra: torch.Tensor, cb: torch.Tensor, rb: torch.Tensor) -> torch.Tensor:
    """Summed overlap (m) between every sphere of hand a and every sphere of hand b, (B,)."""
    gap = torch.cdist(ca, cb) - (ra[:, None] + rb[None, :])
    return torch.relu(-gap).sum((-1, -2))


def table_energy(obj: ObjectGeometry, centers: torch.Tensor, radii: torch.Tensor, margin: float = 0.0) -> torch.Tensor:
    """Summed depth (m) of spheres below the table plane plus ``margin``, (B,)."""
    if not np.isfinite(obj.table_offset):
        return centers.new_zeros(centers.shape[0])
    return torch.relu(radii + margin - obj.height(centers)).sum(-1)


def smooth_normals(sdf, points: torch.Tensor) -> torch.Tensor:
    """Outward normals (..., 3) that are differentiable w.r.t. ``points`` where the SDF offers them
    (:meth:`ObjectSDF.smooth_normals`: trilinear node normals whose weights keep their gradient,
    so force balance can pull contacts along the surface); other SDFs give their (detached)
    query normals."""
    if hasattr(sdf, "smooth_normals"):
        return sdf.smooth_normals(points)
    return sdf.query(points)[1]


def contact_energy(sdf, pads: torch.Tensor, pad_normals: torch.Tensor, region_mask: torch.Tensor,
                   chosen: torch.Tensor):
    """Contact term of the chosen pads (B, K) (indices into the hand's pads (B, P, 3)).

    Returns ``(distance (B,) = sum |sdf|, align (B,) = sum (1 + n_pad . n_obj), contact points
    (B, K, 3), outward object normals there (B, K, 3), differentiable where the SDF allows,
    signed distance of every region's pad nearest the surface (B, 6))``."""
    d_all = _distance(sdf, pads)  # (B, P)
    masked = torch.where(region_mask[None], d_all.detach().abs()[:, None, :], torch.inf)  # (B, 6, P)
    nearest = masked.argmin(-1)  # (B, 6)
    d = d_all.gather(1, chosen)
    idx = chosen[..., None].expand(-1, -1, 3)
    pts, pad_n = pads.gather(1, idx), pad_normals.gather(1, idx)
    n_obj = smooth_normals(sdf, pts)
    align = (1.0 + (pad_n * n_obj.detach()).sum(-1)).sum(-1)
    return d.abs().sum(-1), align, pts, n_obj, d_all.gather(1, nearest)


def _tangents(n: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Two unit tangents (..., 3) orthogonal to unit normals ``n`` (..., 3)."""
    helper = torch.where(n[..., :1].abs() < 0.9, n.new_tensor([1.0, 0.0, 0.0]), n.new_tensor([0.0, 1.0, 0.0]))
    t1 = torch.cross(n, helper.expand_as(n), dim=-1)
    t1 = t1 / t1.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    return t1, torch.cross(n, t1, dim=-1)


def friction_fc_energy(points: torch.Tensor, normals: torch.Tensor, scale: float, mu: float = 0.5,
                       min_force: float = 0.2, iters: int = 30) -> torch.Tensor:
    """Frictional equilibrium energy: ``min || sum_k G_k f_k ||`` over contact forces ``f_k = a_k n_k +
    t_k`` with inward normals ``n_k`` = -``normals`` (B, K, 3), magnitudes ``a_k`` in
    [``min_force``, 1] and tangential parts ``|t_k| <= mu a_k`` (Coulomb cone); torque arms
    ``points / scale`` (m / m). Zero iff the contacts can hold the object in equilibrium with every
    contact pushing (DFC is the frictionless, equal-force special case).

    The inner minimum is solved without gradients by projected gradient descent; by the envelope
    theorem the gradient w.r.t. points and normals is that of the objective at the optimal forces."""
    n = -normals
    t1, t2 = _tangents(n)
    basis = torch.stack([n, t1, t2], -2)  # (B, K, 3, 3): rows n, t1, t2
    wr = _wrench_basis(points / scale, basis)  # (B, K, 3, 6); its detached values drive the inner loop
    with torch.no_grad():
        # The refinement is chaotic: any change of rounding here (e.g. a Gram-matrix form of the
        # gradient) changes its results far beyond float32 rounding, so these are the plain sums;
        # the speed comes from one product buffer reused by both products and in-place updates.
        wd = wr.detach()
        coef = torch.zeros(*wd.shape[:2], 3, dtype=wd.dtype, device=wd.device)
        coef[..., 0] = 1.0
        lip = wd.square().sum((1, 2, 3)).clamp_min(1e-9)[:, None, None]  # >= largest eigenvalue
        prod = torch.empty_like(wd)
        for _ in range(iters):
            net = torch.mul(coef[..., None], wd, out=prod).sum((1, 2))  # (B, 6)
            grad = torch.mul(wd, net[:, None, None, :], out=prod).sum(-1)  # (B, K, 3)
            _project_cone(coef.sub_(grad.div_(lip)), mu, min_force, out=coef)
    return (coef[..., None] * wr).sum((1, 2)).norm(dim=-1)


def _wrench_basis(arms: torch.Tensor, basis: torch.Tensor) -> torch.Tensor:
    """Wrenches (B, K, 3, 6) of unit forces along each contact's (n, t1, t2)."""
    tau = torch.cross(arms[..., None, :].expand_as(basis), basis, dim=-1)
    return torch.cat([basis, tau], -1)


def _project_cone(coef: torch.Tensor, mu: float, min_force: float, out: torch.Tensor | None = None) -> torch.Tensor:
    """Clamp normal magnitudes (coef[..., 0]) into [min_force, 1] and tangential parts (coef[..., 1:])
    into the friction disk ``|t| <= mu a``; into ``out`` (may be ``coef`` itself: in place, no grad)."""
    if out is None:
        out = coef.clone()
    elif out is not coef:
        out.copy_(coef)
    a = out[..., :1].clamp_(min_force, 1.0)
    t = out[..., 1:]
    scale = torch.mul(a, mu).div_(torch.linalg.vector_norm(t, dim=-1, keepdim=True).clamp_min_(1e-12))
    t.mul_(scale.clamp_(max=1.0))  # shrink only tangents outside the disk
    return out


def joint_limit_energy(q: torch.Tensor, lower: torch.Tensor, upper: torch.Tensor) -> torch.Tensor:
    """Summed limit violation (rad), (B,)."""
    return (torch.relu(q - upper) + torch.relu(lower - q)).sum(-1)


def regularizer(root: torch.Tensor, q: torch.Tensor, root_init: torch.Tensor, q_init: torch.Tensor) -> torch.Tensor:
    """``||q - q_init||^2`` over wrist position (m^2), rotation (squared Frobenius) and joints (rad^2)."""
    dp = (root[:, :3, 3] - root_init[:, :3, 3]).square().sum(-1)
    dr = (root[:, :3, :3] - root_init[:, :3, :3]).square().sum((-1, -2))
    return dp + dr + (q - q_init).square().sum(-1)


# ----------------------------------------------------------------------------------------- total
@dataclass
class EnergyOptions:
    """Non-weight energy settings (config ``energy``): table clearance (m), the SDF-error margin of
    the object-in-hand check (m), force-closure model (``friction``, ``dfc`` or ``qfc``), friction
    coefficient, minimum normal-force share and inner iterations of the frictional model, the cap
    (m) of the closure term, and the penetration knee (m): with ``k > 0`` a sphere depth ``x``
    costs ``x (1 + x / k)`` instead of ``x``, so the push-out grows with depth and the chosen
    pads' pull toward the surface (an L1 pull of constant strength) cannot hold a sphere deep
    inside a thin wall; 0 keeps the linear depth."""

    table_margin: float = 0.0
    near_margin: float = 0.005
    fc_model: str = "friction"
    mu: float = 0.5
    min_force: float = 0.2
    fc_iters: int = 30
    closure_cap: float = 0.01
    penetration_knee: float = 0.0

    def __post_init__(self):
        if self.fc_model not in FC_MODELS:
            raise EnergyError(f"fc_model must be one of {FC_MODELS}, got {self.fc_model!r}")


def force_closure_energy(obj: ObjectGeometry, points: torch.Tensor, normals: torch.Tensor,
                         opt: EnergyOptions) -> torch.Tensor:
    """The configured force-closure energy of contacts (B, K, 3) with outward object normals, (B,):
    ``friction`` (:func:`friction_fc_energy`), ``dfc`` (``||Gc||^2`` of Liu et al., from
    :mod:`.force_closure`) or ``qfc`` (``-Q_FC`` of Eq. 5, sampled, from :mod:`.force_closure`)."""
    arms = points - (obj.center if obj.center is not None else 0.0)
    if opt.fc_model == "dfc":
        return fc.dfc_energy(arms, normals, torque_scale=obj.scale)
    if opt.fc_model == "qfc":
        return -fc.q_fc_sampled(arms, normals, opt.mu, torque_scale=obj.scale)
    return friction_fc_energy(arms, normals, obj.scale, opt.mu, opt.min_force, opt.fc_iters)


@dataclass
class HandTerms:
    """Inputs for one hand of one evaluation: model, root poses (B, 4, 4), joints (B, n), the
    seed configuration, and the chosen contact pads (B, K) (indices into the spec's pads)."""

    model: HandModel
    root: torch.Tensor
    q: torch.Tensor
    root_init: torch.Tensor
    q_init: torch.Tensor
    contacts: torch.Tensor


def contact_terms(obj: ObjectGeometry, hands: list[tuple[HandModel, dict[str, torch.Tensor], torch.Tensor]],
                  opt: EnergyOptions, per_hand: bool = False) -> dict[str, torch.Tensor]:
    """``contact``, ``align`` and ``closure`` summed over the hands and ``force_closure`` on the
    union of their chosen pads, each (B,); ``hands``: (model, its :meth:`HandModel.geometry`,
    chosen pads (B, K)) per hand. With ``per_hand`` and two hands also ``force_closure_hand``: the
    sum over the hands of the force-closure energy of each hand's own pads (:func:`per_hand_fc_energy`).
    Shared by :func:`grasp_energy` and the optimizer's contact resampling, so both score a contact
    set the same way."""
    terms: dict[str, torch.Tensor] = {}
    fc_pts, fc_nrm = [], []
    for model, g, chosen in hands:
        dist, align, pads, n_obj, d_reg = contact_energy(obj.sdf, g["pads"], g["pad_normals"], model.region_mask,
                                                         chosen)
        present = model.region_mask.any(1)
        for k, v in (("closure", d_reg.abs().clamp(max=opt.closure_cap)[:, present].sum(-1)),
                     ("contact", dist), ("align", align)):
            terms[k] = terms.get(k, 0.0) + v
        fc_pts.append(pads)
        fc_nrm.append(n_obj)
    terms["force_closure"] = force_closure_energy(obj, torch.cat(fc_pts, 1), torch.cat(fc_nrm, 1), opt)
    if per_hand and len(hands) == 2:
        terms["force_closure_hand"] = per_hand_fc_energy(obj, fc_pts, fc_nrm, opt)
    return terms


def per_hand_fc_energy(obj: ObjectGeometry, points: list[torch.Tensor], normals: list[torch.Tensor],
                       opt: EnergyOptions) -> torch.Tensor:
    """Sum over hands of the configured force-closure energy (:func:`force_closure_energy`) of each
    hand's own contacts: ``points`` / ``normals`` one (B, K_h, 3) tensor per hand (object frame, m;
    outward object normals), (B,). With the ``friction`` model: zero iff every hand alone can hold
    the object in equilibrium with all its contacts pushing."""
    return sum(force_closure_energy(obj, p, n, opt) for p, n in zip(points, normals))


def grasp_energy(obj: ObjectGeometry, hands: list[HandTerms], w: EnergyWeights,
                 opt: EnergyOptions | None = None) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Total weighted energy (B,) and the unweighted terms (each (B,)) for one or two hands.

    Force closure is evaluated on the union of all hands' chosen contacts (bimanual grasps share
    the object) and, when ``w.force_closure_hand`` is non-zero and there are two hands, on each hand's
    own contacts (``force_closure_hand``; else that term is 0 and costs nothing); the inter-hand term
    needs exactly two hands. Spheres with ``sdf(c) < r +
    opt.near_margin`` are checked for object points inside them (covers SDF grid error).
    """
    opt = opt or EnergyOptions()
    if not 1 <= len(hands) <= 2:
        raise EnergyError(f"grasp_energy takes one or two hands, got {len(hands)}")
    terms = {t: 0.0 for t in TERMS}
    geos = []
    for h in hands:
        g = h.model.geometry(h.root, h.q)
        geos.append(g)
        c, r = g["spheres"], h.model.radii
        d_c = _distance(obj.sdf, c)
        depth = torch.relu(r - d_c)
        if opt.penetration_knee > 0:  # slope 1 at the surface, growing with depth (see EnergyOptions)
            depth = depth * (1.0 + depth / opt.penetration_knee)
        terms["penetration"] = terms["penetration"] + depth.sum(-1)
        near = d_c.detach() < r + opt.near_margin
        terms["object_in_hand"] = terms["object_in_hand"] + object_in_hand_energy(obj.points, c, r, near)
        terms["self_collision"] = terms["self_collision"] + self_collision_energy(c, r, h.model.pairs)
        terms["table"] = terms["table"] + table_energy(obj, c, r, opt.table_margin)
        terms["joint_limits"] = terms["joint_limits"] + joint_limit_energy(h.q, h.model.lower, h.model.upper)
        terms["reg"] = terms["reg"] + regularizer(h.root, h.q, h.root_init, h.q_init)
    terms.update(contact_terms(obj, [(h.model, g, h.contacts) for h, g in zip(hands, geos)], opt,
                               per_hand=w.force_closure_hand != 0.0))
    if len(hands) == 2:
        terms["inter_hand"] = inter_hand_energy(geos[0]["spheres"], hands[0].model.radii,
                                                geos[1]["spheres"], hands[1].model.radii)
    bsz = hands[0].q.shape[0]
    terms = {k: v if torch.is_tensor(v) else hands[0].q.new_full((bsz,), float(v)) for k, v in terms.items()}
    total = sum(getattr(w, k) * v for k, v in terms.items())
    return total, terms
