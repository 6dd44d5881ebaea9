"""Initial configurations for grasp refinement, in the object frame (metres, wxyz).

- :func:`random_seeds`: the paper's *Optimization-only* baseline. A point is drawn on the object's
  convex hull (not below the table); the palm faces it along the inward hull normal tilted by up to
  ``jitter_deg``, its centre ``distance`` from the surface, with a random roll about the approach
  axis (or, with ``reach_from``, the roll that points the fingers away from the hand's arm base, the
  wrist toward it, within ``roll_jitter_deg``); joints are drawn near the spec's open pose; draws
  whose hand starts inside the table are replaced by further draws. Deterministic for ``rng_seed``.
- :func:`seeds_to_tensors`: given :class:`~synmandex_data.records.RobotSeed` records (e.g.
  retargeted human priors) -> batched root poses and joints per side; :func:`seed_moves`: how far
  refinement moved them (palm mm, wrist deg, joints rad).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import trimesh

from synmandex_data.records import HandPose, Provenance, RobotSeed
from synmandex_envs.robots.transforms import matrix_to_quat, pose_from_pos_quat, pose_from_pos_rot

from .energies import HandModel, ObjectGeometry


class InitError(ValueError):
    """Bad initialization input (no seeds, sides that do not match the hands)."""


@dataclass
class RandomInitConfig:
    """Random wrist poses around the object (config ``init``): palm-centre distance from the hull
    surface (m, uniform in [min, max]), approach tilt (deg), joint noise (rad, std about the open
    pose), the lowest table height (m) of an accepted surface point, how many poses are drawn per
    seed kept, and the table clearance (m) of the hand's collision spheres a kept seed needs.

    Arm-aware draws (off by default): ``reach_from`` maps a side to the point (3,) the arm reaches
    from (table frame = the frame of the object's rest pose: the Lift env's world with the object at
    ``object_xy = (0, 0)``; m), e.g. its UR5e base; the hand's roll about the approach axis then
    points its finger axis along the palm-from-base direction (projected normal to the approach),
    +- ``roll_jitter_deg`` uniform. ``side_halves``: one-hand seeds also keep to their side's y half
    (left +y, right -y), as bimanual seeds always do; ``side_cone_deg``: on a half, only hull points
    whose outward normal is within this angle (deg) of the half's table y direction."""

    distance_min: float = 0.02
    distance_max: float = 0.05
    jitter_deg: float = 20.0
    joint_noise: float = 0.15
    min_point_height: float = 0.01
    oversample: int = 4
    table_clearance: float = 0.0
    reach_from: dict | None = None
    roll_jitter_deg: float = 45.0
    side_halves: bool = False
    side_cone_deg: float | None = None


def _hull_samples(mesh: trimesh.Trimesh, obj: ObjectGeometry, n: int, rng: np.random.Generator, min_h: float,
                  half: float = 0.0, cone_deg: float | None = None):
    """(n, 3) points and outward normals on the convex hull, above the table and not facing down
    (and on one y half of the table frame when ``half`` is +-1, with the outward normal within
    ``cone_deg`` of that half's table y direction when given)."""
    hull = mesh.convex_hull
    pts, face = trimesh.sample.sample_surface(hull, max(4 * n, 256), seed=int(rng.integers(2**31)))
    nrm = hull.face_normals[face]
    up = obj.table_normal.cpu().numpy().astype(float)
    h = pts @ up + (obj.table_offset if np.isfinite(obj.table_offset) else 1.0)
    ok = (h > min_h) & (nrm @ up > -0.3)  # a hand cannot approach from under the table
    if half != 0.0 and obj.rest_matrix is not None:
        ok &= half * (pts @ obj.rest_matrix[1, :3]) > 0
        if cone_deg is not None:
            ok &= half * (nrm @ obj.rest_matrix[1, :3]) >= np.cos(np.deg2rad(float(cone_deg)))
    if ok.sum() < 1:
        ok = np.ones(len(pts), bool)
    pick = rng.choice(np.flatnonzero(ok), size=n, replace=ok.sum() < n)
    return pts[pick], nrm[pick]


def _tilt(axis: np.ndarray, max_deg: float, rng: np.random.Generator) -> np.ndarray:
    """Unit vectors within ``max_deg`` of unit ``axis`` (N, 3), uniform over the cap."""
    n = len(axis)
    cos_max = np.cos(np.deg2rad(max_deg))
    c = rng.uniform(cos_max, 1.0, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    helper = np.where(np.abs(axis[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(axis, u)
    s = np.sqrt(1 - c**2)
    return c[:, None] * axis + s[:, None] * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)


def _frame(z: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations whose columns are (x, y, z) with z = unit ``z`` and x at angle ``roll``."""
    helper = np.where(np.abs(z[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    x0 = np.cross(helper, z)
    x0 /= np.linalg.norm(x0, axis=1, keepdims=True)
    y0 = np.cross(z, x0)
    x = np.cos(roll)[:, None] * x0 + np.sin(roll)[:, None] * y0
    return np.stack([x, np.cross(z, x), z], axis=-1)


def random_wrist_poses(model: HandModel, mesh: trimesh.Trimesh, obj: ObjectGeometry, n: int,
                       cfg: RandomInitConfig, rng: np.random.Generator,
                       half: float = 0.0, reach_from=None) -> tuple[torch.Tensor, torch.Tensor]:
    """``(root poses (n, 4, 4), joints (n, dofs))`` for random palm-facing-object seeds; ``half``
    +1 / -1 keeps hull points on the +y / -y side of the object centre (table frame), 0 anywhere.

    ``cfg.oversample`` times ``n`` poses are drawn; the first ``n`` (in draw order) whose hand
    clears the table by ``cfg.table_clearance`` m are kept, topped up by the least-colliding ones
    when too few clear it (a seed whose hand starts inside the table wastes the optimizer's
    budget on leaving it; without a table every draw is kept). ``reach_from``: the side's arm base
    (3,), table frame (see :class:`RandomInitConfig`), or None for a uniform roll."""
    m = max(1, int(cfg.oversample)) * n
    root, q = _draw_wrist_poses(model, mesh, obj, m, cfg, rng, half, reach_from)
    if m == n or not np.isfinite(obj.table_offset):
        return root[:n], q[:n]
    with torch.no_grad():
        centers = model.geometry(root, q)["spheres"]
        clearance = (obj.height(centers) - model.radii).min(1).values.cpu().numpy()
    ok = clearance >= cfg.table_clearance
    order = np.concatenate([np.flatnonzero(ok), np.flatnonzero(~ok)[np.argsort(-clearance[~ok], kind="stable")]])
    keep = torch.as_tensor(order[:n], device=root.device)  # clearing draws first, in draw order
    return root.index_select(0, keep), q.index_select(0, keep)


def reach_roll(approach: np.ndarray, palm: np.ndarray, base: np.ndarray) -> np.ndarray:
    """(N,) roll (rad, the ``_frame`` convention) about unit ``approach`` (N, 3) that points the frame's
    x (finger) axis along ``palm - base`` projected normal to the approach (object frame, m)."""
    frame0 = _frame(approach, np.zeros(len(approach)))
    d = palm - np.asarray(base, dtype=np.float64)[None]
    d = d - np.sum(d * approach, axis=1, keepdims=True) * approach
    return np.arctan2(np.sum(d * frame0[:, :, 1], axis=1), np.sum(d * frame0[:, :, 0], axis=1))


def _base_in_object(obj: ObjectGeometry, point) -> np.ndarray:
    """A table-frame point (3,) in the object frame (``rest_matrix``: table-from-object)."""
    if obj.rest_matrix is None:
        raise InitError("init_random.reach_from needs the object's rest pose (a table); got none")
    tf = np.asarray(obj.rest_matrix, dtype=np.float64)
    return tf[:3, :3].T @ (np.asarray(point, dtype=np.float64) - tf[:3, 3])


def _draw_wrist_poses(model: HandModel, mesh: trimesh.Trimesh, obj: ObjectGeometry, n: int,
                      cfg: RandomInitConfig, rng: np.random.Generator, half: float,
                      reach_from=None) -> tuple[torch.Tensor, torch.Tensor]:
    """``n`` random palm-facing poses and joints (no table check)."""
    p, nrm = _hull_samples(mesh, obj, n, rng, cfg.min_point_height, half, cfg.side_cone_deg)
    approach = _tilt(-nrm, cfg.jitter_deg, rng)  # palm normal points along the approach (into the object)
    dist = rng.uniform(cfg.distance_min, cfg.distance_max, n)
    palm_world = p - approach * dist[:, None]
    # Rotation R (object-from-root) maps the palm normal to the approach and the finger axis to a
    # random direction about it: R = F_target @ F_local^T with both frames built the same way.
    if reach_from is None:
        roll = rng.uniform(0, 2 * np.pi, n)
    else:
        jitter = np.deg2rad(float(cfg.roll_jitter_deg))
        roll = reach_roll(approach, palm_world, _base_in_object(obj, reach_from)) + rng.uniform(-jitter, jitter, n)
    target = _frame(approach, roll)
    pn, fa = model.palm_normal.cpu().double().numpy(), model.finger_axis.cpu().double().numpy()
    local = np.stack([fa, np.cross(pn, fa), pn], axis=-1)  # x = fingers, z = palm normal
    rot = target @ local.T
    pos = palm_world - rot @ model.palm_center.cpu().double().numpy()
    lo, hi = model.lower.cpu().double().numpy(), model.upper.cpu().double().numpy()
    q = np.clip(model.open_pose.cpu().double().numpy() + rng.normal(0, cfg.joint_noise, (n, model.num_dofs)), lo, hi)
    kw = dict(device=model.device, dtype=model.dtype)
    return pose_from_pos_rot(torch.as_tensor(pos, **kw), torch.as_tensor(rot, **kw)), torch.as_tensor(q, **kw)


def random_seeds(models: dict[str, HandModel], mesh: trimesh.Trimesh, obj: ObjectGeometry, object_id: str,
                 n: int, rng_seed: int, cfg: RandomInitConfig | None = None) -> list[RobotSeed]:
    """``n`` random seeds (source ``random``) for the hands in ``models`` (side -> model).

    Bimanual (or ``cfg.side_halves``): the left hand is drawn on the object's +y half (table frame,
    where the left arm stands), the right hand on the -y half, so the two start on opposite sides;
    ``cfg.reach_from`` sets each side's roll toward its arm (see :class:`RandomInitConfig`)."""
    cfg = cfg or RandomInitConfig()
    rng = np.random.default_rng(rng_seed)
    per_side = {}
    for side, model in models.items():
        half = (1.0 if side == "left" else -1.0) if len(models) == 2 or cfg.side_halves else 0.0
        base = None if not cfg.reach_from else cfg.reach_from.get(side)
        per_side[side] = random_wrist_poses(model, mesh, obj, n, cfg, rng, half, base)
    return tensors_to_seeds(per_side, models, object_id, "random", rng_seed)


def tensors_to_seeds(per_side: dict[str, tuple[torch.Tensor, torch.Tensor]], models: dict[str, HandModel],
                     object_id: str, source: str, rng_seed: int) -> list[RobotSeed]:
    """Batched (root poses, joints) per side -> one RobotSeed per row."""
    sides = list(per_side)
    n = per_side[sides[0]][0].shape[0]
    out = []
    host = {s: (matrix_to_quat(r[:, :3, :3]).cpu().double().numpy(), r[:, :3, 3].cpu().double().numpy(),
                q.detach().cpu().double().numpy()) for s, (r, q) in per_side.items()}
    for i in range(n):
        poses = [HandPose(s, host[s][1][i], host[s][0][i], host[s][2][i], models[s].spec.name) for s in sides]
        out.append(RobotSeed(poses, Provenance(object_id, source, i, int(rng_seed))))
    return out


def seeds_to_tensors(seeds: list[RobotSeed], models: dict[str, HandModel]) -> dict[str, tuple[torch.Tensor, torch.Tensor]]:
    """RobotSeed records -> side -> (root poses (B, 4, 4), joints (B, n)) on each model's device."""
    if not seeds:
        raise InitError("no seeds given")
    out = {}
    for side, model in models.items():
        try:
            poses = [s.pose(side) for s in seeds]
        except ValueError as err:
            raise InitError(f"seeds do not match the hands {sorted(models)}: {err}") from err
        if any(len(p.joints) != model.num_dofs for p in poses):
            raise InitError(f"{side} seeds need {model.num_dofs} joints for {model.spec.name}")
        kw = dict(device=model.device, dtype=model.dtype)
        pos = torch.as_tensor(np.stack([p.position for p in poses]), **kw)
        quat = torch.as_tensor(np.stack([p.quaternion for p in poses]), **kw)
        q = torch.as_tensor(np.stack([p.joints for p in poses]), **kw)
        out[side] = (pose_from_pos_quat(pos, quat), q)
    return out


@dataclass
class SeedPrepConfig:
    """How refinement treats given seeds (config ``init_seeds``; random seeds never pass here).

    ``enabled``: False refines the seeds as given. Otherwise each hand's joints are blended toward
    the spec's open pose by ``open`` (0 keeps the seed's fingers, 1 is the open pose) and the wrist
    is slid (orientation kept) along its palm normal (``slide="normal"``) or toward the object's
    nearest surface sample in front of the palm (``"nearest"``: fingertip grasps, whose palm
    normal passes beside the object, close in along the fingers), by the smallest shift
    (at most ``max_shift`` m either way) that puts the palm centre between ``distance_min`` and
    ``distance_max`` m from the surface with every collision sphere clear of the object and the
    table by ``clearance`` m: the stand-off random seeds start from, in the human's approach.
    A clear hand that no shift brings into the band takes the clear shift nearest to it; a hand
    that no shift clears takes the shift with the largest clearance.

    ``reg``: the weight of Eq. 4's ``||q - q_init||^2`` (``energy.weights.reg``) while given seeds
    refine, whether or not they are prepared (None: ``energy.weights.reg``, as for random seeds)."""

    enabled: bool = False
    open: float = 1.0
    slide: str = "normal"
    distance_min: float = 0.02
    distance_max: float = 0.05
    clearance: float = 0.0
    max_shift: float = 0.08
    shift_samples: int = 65
    reg: float | None = None

    def __post_init__(self):
        if self.reg is not None and not self.reg >= 0.0:
            raise InitError(f"init_seeds.reg must be null or >= 0, got {self.reg}")
        if self.slide not in ("normal", "nearest"):
            raise InitError(f"init_seeds.slide must be 'normal' or 'nearest', got {self.slide!r}")
        if not 0.0 <= self.open <= 1.0 or self.distance_min > self.distance_max or self.shift_samples < 2:
            raise InitError(f"init_seeds needs open in [0, 1], distance_min <= distance_max and shift_samples >= 2, "
                            f"got open={self.open}, distance=[{self.distance_min}, {self.distance_max}], "
                            f"shift_samples={self.shift_samples}")


def seed_moves(model: HandModel, start: tuple[torch.Tensor, torch.Tensor], final: tuple[torch.Tensor, torch.Tensor]
               ) -> dict[str, np.ndarray]:
    """How far refinement moved each hand of one side from ``start`` to ``final`` (root poses (B, 4, 4) in
    the object frame and joints (B, n), as :func:`seeds_to_tensors` gives them): ``dpos_mm`` palm-centre
    translation (mm), ``drot_deg`` wrist rotation angle (deg), ``dq_rad`` mean |joint change| (rad)."""
    (r0, q0), (r1, q1) = start, final
    with torch.no_grad():
        (p0, _), (p1, _) = _palm_axis(model, r0), _palm_axis(model, r1)
        rel = r0[:, :3, :3].transpose(1, 2) @ r1[:, :3, :3]
        cos = ((rel.diagonal(dim1=1, dim2=2).sum(-1) - 1) / 2).clamp(-1, 1)
        return {"dpos_mm": 1e3 * (p1 - p0).norm(dim=-1).cpu().numpy(),
                "drot_deg": np.degrees(torch.arccos(cos).cpu().numpy()),
                "dq_rad": (q1 - q0).abs().mean(-1).cpu().numpy()}


def _palm_axis(model: HandModel, root: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Palm centre (B, 3) and unit palm normal (B, 3) in the object frame."""
    rot = root[:, :3, :3]
    return rot @ model.palm_center + root[:, :3, 3], rot @ model.palm_normal


def _toward_nearest(obj: ObjectGeometry, palm: torch.Tensor, normal: torch.Tensor) -> torch.Tensor:
    """(B, 3) unit directions from the palm centre to the nearest surface sample in front of the
    palm (positive along ``normal``); the palm normal where no sample is in front."""
    rel = obj.points[None] - palm[:, None]  # (B, N, 3)
    dist = rel.norm(dim=-1)
    front = (rel * normal[:, None]).sum(-1) > 0
    idx = torch.where(front, dist, torch.full_like(dist, float("inf"))).argmin(1)
    d = rel[torch.arange(len(palm)), idx]
    d = d / d.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    return torch.where(front.any(1, keepdim=True), d, normal)


def prepare_seed_pose(model: HandModel, obj: ObjectGeometry, root: torch.Tensor, q: torch.Tensor,
                      cfg: SeedPrepConfig) -> tuple[torch.Tensor, torch.Tensor]:
    """One hand's seeds (root poses (B, 4, 4), joints (B, n), object frame) -> opened and slid
    along the palm normal as :class:`SeedPrepConfig` says. Returns new tensors."""
    if not cfg.enabled:
        return root, q
    with torch.no_grad():
        q2 = q + cfg.open * (model.open_pose - q)
        q2 = torch.maximum(torch.minimum(q2, model.upper), model.lower)
        palm, normal = _palm_axis(model, root)
        if cfg.slide == "nearest":
            normal = _toward_nearest(obj, palm, normal)
        spheres = model.geometry(root, q2)["spheres"]  # (B, S, 3); a wrist shift moves them rigidly
        s = torch.linspace(-cfg.max_shift, cfg.max_shift, int(cfg.shift_samples), dtype=q.dtype, device=q.device)
        back = -normal[:, None, :] * s[None, :, None]  # (B, K, 3): positive s backs off from the object
        moved = spheres[:, None] + back[:, :, None]  # (B, K, S, 3)
        gap = (obj.sdf.distance(moved) - model.radii).min(-1).values  # (B, K) closest sphere to the object
        if np.isfinite(obj.table_offset):
            gap = torch.minimum(gap, (obj.height(moved) - model.radii).min(-1).values)
        palm_d = obj.sdf.distance(palm[:, None] + back)  # (B, K)
        clear = gap >= cfg.clearance
        band = (palm_d - palm_d.clamp(cfg.distance_min, cfg.distance_max)).abs()  # 0 inside the stand-off band
        # Lexicographic choice: clear first, then inside (or nearest to) the band, then the smallest shift;
        # a hand that nothing clears takes the shift with the largest clearance.
        cost = torch.where(clear, band * 1e3 + s.abs(), torch.full_like(gap, float("inf")))
        pick = torch.where(clear.any(1), cost.argmin(1), gap.argmax(1))
        shift = back[torch.arange(len(q)), pick]  # (B, 3)
        out = root.clone()
        out[:, :3, 3] = root[:, :3, 3] + shift
        return out, q2


def prepare_seeds(init: dict[str, tuple[torch.Tensor, torch.Tensor]], models: dict[str, HandModel],
                  obj: ObjectGeometry, cfg: SeedPrepConfig | None) -> dict[str, tuple[torch.Tensor, torch.Tensor]]:
    """:func:`prepare_seed_pose` for every hand of ``init`` (side -> (roots, joints)); None or
    disabled returns ``init`` unchanged."""
    if cfg is None or not cfg.enabled:
        return init
    return {s: prepare_seed_pose(models[s], obj, r, q, cfg) for s, (r, q) in init.items()}
