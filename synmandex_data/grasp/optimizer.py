"""Batched force-closure refinement of all seeds of one object at once (Eq. 4), object frame.

Variables per hand: wrist position (B, 3) m, wrist rotation as the continuous 6-D representation
(B, 6) and joints (B, n) rad. Schedule (``OptimizerConfig``): Adam with cosine-decayed step sizes;
the collision weights ramp from ``collision_start`` to 1 over the first ``ramp_frac`` of the steps
(the hand first reaches for the surface, then clears it); joints are projected into their limits
after every step; the chosen contact pads are resampled greedily (DexGraspNet-style contact
switching: a proposal is kept when it lowers the contact + force-closure energy) every
``resample_every`` steps during the first ``resample_until`` of the run. The first contact set is
random (``contact_init: random``) or the pads the seed already brings nearest to the surface
(``nearest``, :func:`nearest_contacts`); ``keep_regions`` limits the proposals to other pads of
the same regions. ``seeded`` holds overrides of these keys for given (e.g. retargeted human)
seeds (:meth:`OptimizerConfig.for_seeds`). Each seed keeps its
lowest-energy configuration. Early stop when the mean energy improved by less than ``tol``
(relative) over ``patience`` steps. Deterministic for ``seed`` (torch generator on the CPU).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
import torch

from synmandex_data.config import known_fields
from synmandex_envs.robots.transforms import pose_from_pos_rot, rotation_6d_to_matrix

from .energies import (EnergyOptions, EnergyWeights, HandModel, HandTerms, ObjectGeometry, _distance,
                       contact_terms, grasp_energy)


class OptimizerError(ValueError):
    """Inconsistent optimizer input (sides, batch sizes, config)."""


CONTACT_INITS = ("random", "nearest", "regions")


@dataclass
class OptimizerConfig:
    """The refinement schedule (config ``optimizer``); step sizes are Adam learning rates.

    ``contact_init``: the first contact set, ``random`` (:func:`sample_contacts`), ``nearest``
    (:func:`nearest_contacts`: the pads nearest the surface at the seed) or ``regions`` (the
    regions nearest the surface at the seed, a random pad of each); ``keep_regions``: the
    resampling proposals only swap a pad for another pad of the same region; ``seeded``: overrides
    of any of these fields for given seeds (:meth:`for_seeds`; ``refine_object`` applies them to
    prepared seeds, never to random ones)."""

    steps: int = 300
    lr_pos: float = 0.002
    lr_rot: float = 0.01
    lr_joint: float = 0.03
    lr_final_frac: float = 0.05
    collision_start: float = 0.1
    ramp_frac: float = 0.3
    n_contacts: int = 6  # thumb + every other region (configs/data/refine.yaml: measured against 5)
    close_frac: float = 0.3
    close_weight: float = 100.0
    resample_every: int = 10
    resample_until: float = 0.6
    patience: int = 25
    proposals: int = 4
    tol: float = 1e-3
    seed: int = 0
    contact_init: str = "random"
    keep_regions: bool = False
    seeded: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.steps < 1 or self.n_contacts < 1 or self.proposals < 0:
            raise OptimizerError(f"optimizer needs steps >= 1, n_contacts >= 1 and proposals >= 0, got steps="
                                 f"{self.steps}, n_contacts={self.n_contacts}, proposals={self.proposals}")
        if self.contact_init not in CONTACT_INITS:
            raise OptimizerError(f"contact_init must be one of {CONTACT_INITS}, got {self.contact_init!r}")
        self.seeded = known_fields(type(self), self.seeded, OptimizerError, "optimizer.seeded keys")
        if "seeded" in self.seeded:
            raise OptimizerError("optimizer.seeded cannot hold 'seeded'")
        if self.seeded:
            self.for_seeds()  # a bad override fails here, not when the first seeds arrive

    def for_seeds(self) -> "OptimizerConfig":
        """This schedule with the ``seeded`` overrides applied (itself when there are none)."""
        return replace(self, **self.seeded, seeded={}) if self.seeded else self

    @classmethod
    def from_dict(cls, d: dict | None) -> "OptimizerConfig":
        d = known_fields(cls, d, OptimizerError, "optimizer options")
        return cls(**d)


@dataclass
class OptimResult:
    """Best configuration per seed: side -> root poses (B, 4, 4) and joints (B, n); chosen contacts
    side -> (B, K); final unweighted energy terms (B,) each; steps run; wall time (s)."""

    roots: dict[str, torch.Tensor]
    joints: dict[str, torch.Tensor]
    contacts: dict[str, torch.Tensor]
    terms: dict[str, torch.Tensor]
    energy: torch.Tensor
    steps: int
    seconds: float
    history: list[float] = field(default_factory=list)


COLLISION_TERMS = ("penetration", "object_in_hand", "self_collision", "table", "inter_hand")


def _region_table(model: HandModel) -> tuple[torch.Tensor, torch.Tensor]:
    """Pads grouped by region: (6, M) pad indices (-1 padded) and (6,) counts."""
    regions = model.pad_regions.cpu()
    groups = [torch.nonzero(regions == r).flatten() for r in range(6)]
    m = max(len(g) for g in groups)
    table = torch.full((6, m), -1, dtype=torch.long)
    for r, g in enumerate(groups):
        table[r, : len(g)] = g
    return table, torch.tensor([len(g) for g in groups])


def sample_contacts(model: HandModel, bsz: int, k: int, gen: torch.Generator) -> torch.Tensor:
    """(B, k) pad indices: one thumb pad, then pads of ``k - 1`` distinct other regions, random."""
    table, counts = _region_table(model)
    others = torch.nonzero(counts[1:] > 0).flatten() + 1
    if counts[0] == 0 or len(others) < k - 1:
        raise OptimizerError(f"{model.spec.name}: need thumb pads and {k - 1} other pad regions")
    order = torch.argsort(torch.rand(bsz, len(others), generator=gen), dim=1)[:, : k - 1]
    regions = torch.cat([torch.zeros(bsz, 1, dtype=torch.long), others[order]], 1)
    pick = (torch.rand(bsz, k, generator=gen) * counts[regions]).long()
    return table[regions, pick].to(model.device)


def nearest_contacts(model: HandModel, obj: ObjectGeometry, root: torch.Tensor, q: torch.Tensor,
                     k: int, gen: torch.Generator | None = None) -> torch.Tensor:
    """(B, k) pad indices the seeds (root poses (B, 4, 4), joints (B, n), object frame) already
    bring nearest the surface: slot 0 the thumb pad of smallest |SDF|, then, of the other regions
    (fingers, palm), the ``k - 1`` whose nearest pad has the smallest |SDF|, each with that pad.
    With ``gen`` only the regions are chosen so, and each gets a random pad of its own.
    The same layout as :func:`sample_contacts` (one thumb pad, distinct regions)."""
    table, counts = _region_table(model)
    others = torch.nonzero(counts[1:] > 0).flatten() + 1
    if counts[0] == 0 or len(others) < k - 1:
        raise OptimizerError(f"{model.spec.name}: need thumb pads and {k - 1} other pad regions")
    with torch.no_grad():
        d = _distance(obj.sdf, model.geometry(root, q)["pads"]).abs().cpu()  # (B, P) m
    d_reg = torch.where(table[None] >= 0, d[:, table.clamp_min(0)], torch.inf)  # (B, 6, M)
    best_d, arg = d_reg.min(-1)  # (B, 6): per region its nearest pad's |SDF| and slot
    pad_of = table[torch.arange(6), arg]  # (B, 6) pad index
    order = torch.argsort(best_d[:, others], dim=1, stable=True)[:, : k - 1]
    regions = torch.cat([torch.zeros(len(d), 1, dtype=torch.long), others[order]], 1)
    if gen is not None:
        pick = (torch.rand(regions.shape, generator=gen) * counts[regions]).long()
        return table[regions, pick].to(model.device)
    return pad_of.gather(1, regions).to(model.device)


def _propose(model: HandModel, contacts: torch.Tensor, gen: torch.Generator,
             keep_regions: bool = False) -> torch.Tensor:
    """Replace one random slot per seed by a random pad of the same slot's region class (thumb
    slot: another thumb pad; other slots: any pad of a region not used by the other slots; with
    ``keep_regions`` a pad of the slot's own region)."""
    table, counts = _region_table(model)
    bsz, k = contacts.shape
    cur = contacts.cpu()
    reg = model.pad_regions.cpu()[cur]  # (B, k)
    slot = torch.randint(0, k, (bsz,), generator=gen)
    used = torch.zeros(bsz, 6, dtype=torch.bool)
    used.scatter_(1, reg, True)
    used[torch.arange(bsz), reg[torch.arange(bsz), slot]] = False
    allowed = (~used) & (counts > 0)
    allowed[:, 0] = False  # thumb stays in slot 0 only
    score = torch.rand(bsz, 6, generator=gen) * allowed
    own = reg[torch.arange(bsz), slot]
    new_reg = own if keep_regions else torch.where(slot == 0, torch.zeros_like(slot), score.argmax(1))
    pick = (torch.rand(bsz, generator=gen) * counts[new_reg]).long()
    out = cur.clone()
    out[torch.arange(bsz), slot] = table[new_reg, pick]
    return out.to(contacts.device)


class GraspOptimizer:
    """Refine B seeds of one object for one hand (``{"right": model}``) or two (bimanual)."""

    def __init__(self, models: dict[str, HandModel], obj: ObjectGeometry, weights: EnergyWeights | None = None,
                 cfg: OptimizerConfig | None = None, options: EnergyOptions | None = None):
        if not models or set(models) - {"left", "right"}:
            raise OptimizerError(f"hands must be keyed 'left' / 'right', got {sorted(models)}")
        self.models, self.obj = models, obj
        self.weights = weights or EnergyWeights()
        self.cfg = cfg or OptimizerConfig()
        self.options = options or EnergyOptions()
        self._w_cache: dict[tuple[float, bool], EnergyWeights] = {}

    # ------------------------------------------------------------------ pieces
    def _variables(self, init: dict[str, tuple[torch.Tensor, torch.Tensor]]):
        vars_ = {}
        for side, (root, q) in init.items():
            rot = root[:, :3, :3]
            vars_[side] = {"pos": root[:, :3, 3].detach().clone().requires_grad_(True),
                           "rot": torch.cat([rot[..., 0], rot[..., 1]], -1).detach().clone().requires_grad_(True),
                           "q": q.detach().clone().requires_grad_(True)}
        return vars_

    @staticmethod
    def _root(v) -> torch.Tensor:
        return pose_from_pos_rot(v["pos"], rotation_6d_to_matrix(v["rot"]))

    def _weights_at(self, step: int) -> EnergyWeights:
        ramp = max(1, int(self.cfg.ramp_frac * self.cfg.steps))
        f = self.cfg.collision_start + (1 - self.cfg.collision_start) * min(1.0, step / ramp)
        key = (f, self._closing(step))
        if key not in self._w_cache:  # one object per schedule value (constant after the ramp); never mutated
            w = self.weights.scaled(**{t: f for t in COLLISION_TERMS})
            if key[1]:
                w.closure = self.cfg.close_weight
            self._w_cache[key] = w
        return self._w_cache[key]

    def _closing(self, step: int) -> bool:
        return step >= (1.0 - self.cfg.close_frac) * self.cfg.steps

    def _energy(self, vars_, init, contacts, w: EnergyWeights):
        hands = [HandTerms(self.models[s], self._root(v), v["q"], init[s][0], init[s][1], contacts[s])
                 for s, v in vars_.items()]
        return grasp_energy(self.obj, hands, w, self.options)

    def _contact_score(self, terms, w: EnergyWeights) -> torch.Tensor:
        score = w.contact * terms["contact"] + w.align * terms["align"] + w.force_closure * terms["force_closure"]
        if w.force_closure_hand != 0.0 and "force_closure_hand" in terms:
            # the per-hand pull must steer contact switching too, or resampling undoes it
            score = score + w.force_closure_hand * terms["force_closure_hand"]
        return score

    def _contact_scores(self, vars_, contact_sets: list[dict[str, torch.Tensor]], w: EnergyWeights):
        """:meth:`_contact_score` (B,) of each contact set at the current variables, without grad:
        the contact terms of :func:`grasp_energy` (:func:`contact_terms`), from one forward
        kinematics shared by all sets and without the collision terms the score does not use.
        All sets are scored in one batch of ``len(contact_sets) * B`` rows (scores bitwise those
        of scoring each set alone; measured no faster than a loop over the sets on 2 CPU cores)."""
        n = len(contact_sets)
        with torch.no_grad():
            hands = []
            for s, v in vars_.items():
                g = self.models[s].geometry(self._root(v), v["q"])
                g = {k: t.repeat(n, *([1] * (t.ndim - 1))) for k, t in g.items() if k in ("pads", "pad_normals")}
                hands.append((self.models[s], g, torch.cat([c[s] for c in contact_sets])))
            terms = contact_terms(self.obj, hands, self.options, per_hand=w.force_closure_hand != 0.0)
            score = self._contact_score(terms, w)
            return list(score.view(n, -1))

    def _resample(self, vars_, init, contacts, w, gen):
        """Greedy contact switching: ``proposals`` one-slot proposals per seed; each seed keeps the
        lowest-scoring of its current set and its proposals."""
        props = [{s: _propose(self.models[s], c, gen, self.cfg.keep_regions) for s, c in contacts.items()}
                 for _ in range(self.cfg.proposals)]
        scores = self._contact_scores(vars_, [contacts, *props], w)
        best = torch.stack(scores).argmin(0)  # (B,): 0 keeps the current set
        out = {}
        for s, c in contacts.items():
            cands = torch.stack([c, *[p[s] for p in props]])  # (1 + n, B, K)
            out[s] = cands[best, torch.arange(c.shape[0])]
        return out

    def _optimizer(self, vars_) -> torch.optim.Optimizer:
        groups = []
        for v in vars_.values():
            groups += [{"params": [v["pos"]], "lr": self.cfg.lr_pos}, {"params": [v["rot"]], "lr": self.cfg.lr_rot},
                       {"params": [v["q"]], "lr": self.cfg.lr_joint}]
        opt = torch.optim.Adam(groups)
        for g in opt.param_groups:
            g["base_lr"] = g["lr"]
        return opt

    def _set_lr(self, opt, step: int) -> None:
        c = self.cfg
        frac = c.lr_final_frac + (1 - c.lr_final_frac) * 0.5 * (1 + math.cos(math.pi * step / max(1, c.steps)))
        for g in opt.param_groups:
            g["lr"] = g["base_lr"] * frac

    # ------------------------------------------------------------------ run
    def run(self, init: dict[str, tuple[torch.Tensor, torch.Tensor]],
            contacts: dict[str, torch.Tensor] | None = None) -> OptimResult:
        """Optimize from ``init`` (side -> (root poses (B, 4, 4), joints (B, n)), object frame)."""
        if set(init) != set(self.models):
            raise OptimizerError(f"init sides {sorted(init)} != hands {sorted(self.models)}")
        bsz = {v[0].shape[0] for v in init.values()} | {v[1].shape[0] for v in init.values()}
        if len(bsz) != 1:
            raise OptimizerError(f"all init tensors need the same batch size, got {sorted(bsz)}")
        t0, c = time.perf_counter(), self.cfg
        gen = torch.Generator().manual_seed(int(c.seed))
        init = {s: (r.detach(), q.detach()) for s, (r, q) in init.items()}
        n = bsz.pop()
        if contacts is None:
            contacts = self._first_contacts(init, n, gen)
        self._w_cache = {}  # cfg / weights may have changed since the last run
        vars_ = self._variables(init)
        opt = self._optimizer(vars_)
        best_e = best = None
        history, step, done, closing, phase_start = [], 0, 0, False, 0
        while step < c.steps:
            w = self._weights_at(step)
            if self._closing(step) and not closing:
                # The closing phase adds the closure term, so its energies start a fresh "best".
                closing, best_e, best, phase_start = True, None, None, len(history)
            if c.resample_every > 0 and step > 0 and step % c.resample_every == 0 and step < c.resample_until * c.steps:
                contacts = self._resample(vars_, init, contacts, w, gen)
            self._set_lr(opt, step)
            opt.zero_grad(set_to_none=True)
            total, _ = self._energy(vars_, init, contacts, w)
            total.sum().backward()
            best_e, best = self._keep_best(vars_, contacts, total.detach(), best_e, best, step, w)
            opt.step()
            self._project(vars_)
            history.append(float(total.detach().mean()))
            step, done = step + 1, done + 1
            if self._converged(history[phase_start:] if closing else history, step):
                if closing:
                    break
                step = max(step, math.ceil((1.0 - c.close_frac) * c.steps))  # converged: go close
        return self._result(init, best, done, time.perf_counter() - t0, history)

    def _first_contacts(self, init, n: int, gen: torch.Generator) -> dict[str, torch.Tensor]:
        """side -> (n, K) first contact set (``cfg.contact_init``)."""
        k = self.cfg.n_contacts
        if self.cfg.contact_init in ("nearest", "regions"):
            g = gen if self.cfg.contact_init == "regions" else None
            return {s: nearest_contacts(self.models[s], self.obj, *init[s], k, g) for s in sorted(init)}
        return {s: sample_contacts(self.models[s], n, k, gen) for s in sorted(init)}

    def _keep_best(self, vars_, contacts, energy, best_e, best, step, w):
        # Only configurations scored with the full collision weights count as "best", so a
        # low-energy state of the ramp phase (collisions cheap) is never returned.
        if w.penetration < self.weights.penetration - 1e-9 and step < self.cfg.steps - 1:
            return best_e, best
        if best is None:
            snap = {s: {k: t.detach().clone() for k, t in v.items()} | {"contacts": contacts[s].clone()}
                    for s, v in vars_.items()}
            return energy.clone(), snap
        better = energy < best_e
        for s, v in vars_.items():
            cur = {"pos": v["pos"], "rot": v["rot"], "q": v["q"], "contacts": contacts[s]}
            for k, b in best[s].items():
                # torch.where writes a new tensor, so the current values need no snapshot copy.
                best[s][k] = torch.where(better.view(-1, *([1] * (b.ndim - 1))), cur[k].detach(), b)
        return torch.where(better, energy, best_e), best

    def _project(self, vars_) -> None:
        with torch.no_grad():
            for s, v in vars_.items():
                m = self.models[s]
                v["q"].copy_(torch.maximum(torch.minimum(v["q"], m.upper), m.lower))

    def _converged(self, history: list[float], step: int) -> bool:
        """Mean energy improved by less than ``tol`` (relative) over ``patience`` steps (after the ramp)."""
        p = self.cfg.patience
        ramp_end = self.cfg.ramp_frac * self.cfg.steps
        if p <= 0 or step < ramp_end + p or len(history) <= p:
            return False
        old, new = history[-p - 1], history[-1]
        return old - new < self.cfg.tol * max(abs(old), 1e-9)

    def _result(self, init, best, steps: int, seconds: float, history) -> OptimResult:
        with torch.no_grad():
            vars_ = {s: {k: best[s][k] for k in ("pos", "rot", "q")} for s in best}
            contacts = {s: best[s]["contacts"] for s in best}
            total, terms = self._energy(vars_, init, contacts, self._weights_at(self.cfg.steps - 1))
            roots = {s: self._root(v) for s, v in vars_.items()}
        return OptimResult(roots, {s: v["q"] for s, v in vars_.items()}, contacts, terms, total, steps, seconds,
                           history)


# ----------------------------------------------------------------------------------------- metrics
@dataclass
class MetricsConfig:
    """Table-2 metric settings (config ``metrics``): friction coefficient, cone edges, active-contact
    distance (m), regions needed for contact success, the band (m) within which the exact SDF
    replaces the grid for penetration and contact distances, Q1 worker processes."""

    mu: float = 0.5
    n_edges: int = 8
    contact_threshold: float = 0.005
    min_regions: int = 3
    exact_band: float = 0.003
    workers: int = 1


def _exact_near(sdf, points: torch.Tensor, grid: torch.Tensor, near: torch.Tensor):
    """Grid distances/normals, with the exact SDF where ``near``; float64 numpy (N,), (N, 3)."""
    d = grid[0].detach().double().cpu().numpy().copy()
    n = grid[1].detach().double().cpu().numpy().copy()
    idx = near.cpu().numpy()
    if idx.any() and hasattr(sdf, "query_exact"):
        d[idx], n[idx] = sdf.query_exact(points.detach().cpu().numpy()[idx])
    return d, n


def hand_contacts(obj: ObjectGeometry, models: dict[str, HandModel], roots, joints, cfg: MetricsConfig):
    """Per candidate: max penetration (B,) m, and all pads as (points on the surface (B, P, 3),
    outward normals, distances (B, P), region ids (P,)) with regions of the second hand offset
    by 6 so that both hands' regions count separately."""
    pen, pts, nrm, dist, reg = None, [], [], [], []
    for h, side in enumerate(sorted(models)):
        m = models[side]
        with torch.no_grad():
            g = m.geometry(roots[side], joints[side])
            c = g["spheres"].reshape(-1, 3)
            r = m.radii.repeat(roots[side].shape[0])
            gs = obj.sdf.query(c)
            d_s, _ = _exact_near(obj.sdf, c, gs, gs[0] < r + cfg.exact_band)
            depth = np.maximum(r.cpu().numpy() - d_s, 0).reshape(roots[side].shape[0], -1).max(1)
            pen = depth if pen is None else np.maximum(pen, depth)
            p = g["pads"].reshape(-1, 3)
            gp = obj.sdf.query(p)
            d_p, n_p = _exact_near(obj.sdf, p, gp, gp[0].abs() < cfg.contact_threshold + cfg.exact_band)
        bsz = roots[side].shape[0]
        pts.append((p.double().cpu().numpy() - d_p[:, None] * n_p).reshape(bsz, -1, 3))
        nrm.append(n_p.reshape(bsz, -1, 3))
        dist.append(d_p.reshape(bsz, -1))
        reg.append(m.pad_regions.cpu().numpy() + 6 * h)
    return pen, np.concatenate(pts, 1), np.concatenate(nrm, 1), np.concatenate(dist, 1), np.concatenate(reg)


def candidate_metrics(obj: ObjectGeometry, models: dict[str, HandModel], roots, joints,
                      cfg: MetricsConfig | None = None) -> list:
    """``GraspMetrics`` per candidate: Q1 of the active pads (``|d| <= contact_threshold``),
    max penetration of the collision spheres (exact SDF near the surface), active regions."""
    from .metrics import GraspMetrics, Q1Result, q1_batch

    cfg = cfg or MetricsConfig()
    pen, pts, nrm, dist, reg = hand_contacts(obj, models, roots, joints, cfg)
    active = np.abs(dist) <= cfg.contact_threshold
    center = None if obj.center is None else obj.center.cpu().double().numpy()
    sets = [(pts[i][active[i]], nrm[i][active[i]]) for i in range(len(pts))]
    has = [i for i, s in enumerate(sets) if len(s[0]) > 0]
    q1s = q1_batch([sets[i] for i in has], cfg.mu, workers=cfg.workers, n_edges=cfg.n_edges,
                   torque_scale=obj.scale, center=center)
    res = [Q1Result(0.0, "no active contacts")] * len(sets)
    for i, q in zip(has, q1s):
        res[i] = q
    out = []
    for i, q in enumerate(res):
        n_reg = int(len(np.unique(reg[active[i]])))
        out.append(GraspMetrics(q1=q.q1, max_penetration_m=float(pen[i]), n_contact_regions=n_reg,
                                force_closure=q.q1 > 0.0, contact_success=n_reg >= cfg.min_regions,
                                q1_reason=q.reason))
    return out
