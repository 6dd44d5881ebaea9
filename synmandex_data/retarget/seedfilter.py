"""Robot-side seed filter: retargeted robot seeds checked (and repaired) against the object and the
table before refinement.

The prior and the taxonomy corpus check the *human* hand (its keypoints clear the table), but the
retargeted robot hand is bigger (XHand vs the human at the same pose) and can start inside the
object or reach under the table although the human keypoints do not (``seed_quality.py`` on 16
held-out objects: 62 % / 50 % of box / pitcher seeds more than 2 mm inside, 22 % of binoculars'
hands under the table). Per hand of a seed (object frame, m):

- ``depth``: deepest collision sphere inside the object, ``max(radius - sdf(centre))`` (the grid
  SDF refinement uses), and ``below``: deepest sphere under the table, ``max(radius - height)``;
- a hand *passes* when ``depth <= max_penetration`` and ``below <= -table_clearance``;
- ``repair``: a failing hand is moved rigidly (joints kept) by the smallest shift
  ``s * back + u * up`` that makes it pass, ``back`` the reversed palm normal (backing off along the
  human's approach), ``up`` the table normal, ``s`` in ``[0, max_backoff]`` and ``u`` in
  ``[0, max_lift]`` (``steps`` samples each, smallest ``|shift|`` first); a hand no shift repairs
  keeps its pose;
- :func:`filter_seeds` then orders the seeds: those passing as given first (in their order), then
  the repaired ones (in their order), then the others by least violation, and keeps ``n``. Callers
  draw ``oversample`` x n pre-grasps (:func:`draw_count`) so that refinement still gets ``n``
  candidates, repaired ones only where too few pass as given.

Measured (``benchmarks/seed_quality.py``, box / pitcher / binoculars / bowl x 32, XHand right,
docs/refine_heldout_summary.md): dropping failing seeds beats repairing them (FC 26.6 % vs 21.1 %,
19.5 % unfiltered), so repair is the top-up, not the first choice.

Config: ``seed_filter`` of ``configs/data/retarget.yaml`` (:class:`SeedFilterConfig`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import torch

from synmandex_data.config import known_fields
from synmandex_data.records import RobotSeed

__all__ = ["SeedFilterConfig", "SeedFilterError", "FilterResult", "hand_violations", "repair_hands",
           "filter_seeds", "draw_count", "filter_geometry"]


class SeedFilterError(ValueError):
    """Bad seed-filter settings (unknown keys, negative bounds) or seeds without the models' hands."""


@dataclass
class SeedFilterConfig:
    """See the module docstring. Lengths in m; ``oversample`` >= 1 pre-grasps drawn per kept seed."""

    enabled: bool = True
    oversample: int = 4
    max_penetration: float = 0.002
    table_clearance: float = 0.0
    repair: bool = True
    max_backoff: float = 0.06
    max_lift: float = 0.04
    steps: int = 13

    def __post_init__(self):
        if int(self.oversample) < 1 or int(self.steps) < 2:
            raise SeedFilterError(f"seed_filter needs oversample >= 1 and steps >= 2, got {self.oversample}, {self.steps}")
        if min(self.max_penetration, self.max_backoff, self.max_lift) < 0:
            raise SeedFilterError("seed_filter max_penetration, max_backoff and max_lift must be >= 0")

    @classmethod
    def from_dict(cls, d: Mapping | None) -> "SeedFilterConfig":
        return cls(**known_fields(cls, dict(d or {}), SeedFilterError, "seed_filter keys"))


def draw_count(n: int, cfg: SeedFilterConfig | None) -> int:
    """Pre-grasps to draw so that :func:`filter_seeds` can keep ``n``: ``n x oversample`` when enabled."""
    return int(n) * (int(cfg.oversample) if cfg is not None and cfg.enabled else 1)


# ----------------------------------------------------------------------------------------- checks
def _violations(model, obj, spheres: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(..., S, 3) sphere centres -> (object depth (...), table depth (...)) in m (> 0: inside / under)."""
    depth = (model.radii - obj.sdf.distance(spheres)).max(-1).values
    if np.isfinite(obj.table_offset):
        below = (model.radii - obj.height(spheres)).max(-1).values
    else:
        below = torch.full_like(depth, -float("inf"))
    return depth, below


def hand_violations(model, obj, root: torch.Tensor, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """One hand's (B,) object depth and table depth (m; > 0 inside the object / under the table) at
    root poses (B, 4, 4) and joints (B, n), object frame."""
    with torch.no_grad():
        return _violations(model, obj, model.geometry(root, q)["spheres"])


def _excess(depth: torch.Tensor, below: torch.Tensor, cfg: SeedFilterConfig) -> torch.Tensor:
    """How far (m) a hand is from passing (<= 0: it passes)."""
    return torch.maximum(depth - cfg.max_penetration, below + cfg.table_clearance)


def repair_hands(model, obj, root: torch.Tensor, q: torch.Tensor, cfg: SeedFilterConfig
                 ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Failing hands moved by the smallest passing shift (module docstring). Returns the new root
    poses (B, 4, 4), the shift (B, 3) m applied, and the remaining excess (B,) m (<= 0: passes)."""
    with torch.no_grad():
        spheres = model.geometry(root, q)["spheres"]  # a wrist shift moves them rigidly
        back = -(root[:, :3, :3] @ model.palm_normal)  # (B, 3)
        up = obj.table_normal.to(root.dtype).expand_as(back) if np.isfinite(obj.table_offset) else torch.zeros_like(back)
        s = torch.linspace(0.0, cfg.max_backoff, int(cfg.steps), dtype=root.dtype, device=root.device)
        u = torch.linspace(0.0, cfg.max_lift, int(cfg.steps), dtype=root.dtype, device=root.device)
        ss, uu = (g.reshape(-1) for g in torch.meshgrid(s, u, indexing="ij"))  # (K,), (0, 0) first
        shift = ss[None, :, None] * back[:, None] + uu[None, :, None] * up[:, None]  # (B, K, 3)
        excess = _excess(*_violations(model, obj, spheres[:, None] + shift[:, :, None]), cfg)  # (B, K)
        size = shift.norm(dim=-1)
        # Smallest passing shift; a hand that no shift repairs (or repair off) keeps its pose (index 0).
        pick = torch.where(excess <= 0, size, torch.full_like(size, float("inf"))).argmin(1)  # all inf: 0
        if not cfg.repair:
            pick = torch.zeros_like(pick)
        rows = torch.arange(len(q))
        chosen = shift[rows, pick]
        out = root.clone()
        out[:, :3, 3] = root[:, :3, 3] + chosen
        left = excess[rows, pick]
        return out, chosen, left


# ----------------------------------------------------------------------------------------- seeds
@dataclass
class FilterResult:
    """Kept seeds (at most ``n``, passing first) and per-input-seed figures: ``depth_mm`` /
    ``below_mm`` before repair (max over the seed's hands), ``shift_mm`` applied, ``passed``."""

    seeds: list[RobotSeed]
    depth_mm: np.ndarray
    below_mm: np.ndarray
    shift_mm: np.ndarray
    passed: np.ndarray
    order: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    def report(self) -> dict:
        """Counts of the inputs (seeds, passing as given, passing after repair, repaired, kept)."""
        given = int(np.sum((self.shift_mm == 0) & self.passed))
        return {"seeds_in": int(len(self.passed)), "pass_as_given": int(given), "pass": int(self.passed.sum()),
                "repaired": int(np.sum((self.shift_mm > 0) & self.passed)), "kept": len(self.seeds)}


def _moved(seed: RobotSeed, side: str, root: torch.Tensor) -> RobotSeed:
    poses = [replace(p, position=root[:3, 3].detach().cpu().double().numpy()) if p.side == side else p
             for p in seed.poses]
    return RobotSeed(poses, seed.provenance)


def filter_seeds(seeds: Sequence[RobotSeed], models: Mapping, obj, cfg: SeedFilterConfig, n: int | None = None
                 ) -> FilterResult:
    """Check, repair and order ``seeds`` (the hands of ``models``: side -> grasp ``HandModel``;
    ``obj``: the refinement's ``ObjectGeometry``) and keep ``n`` (None: all): seeds passing as given
    in their order, then repaired ones in their order, then the others by least excess. A seed
    passes when every hand does. Disabled: the first ``n`` as given."""
    from synmandex_data.grasp.init import InitError, seeds_to_tensors

    seeds = list(seeds)
    n = len(seeds) if n is None else int(n)
    if not seeds or not cfg.enabled:
        z = np.zeros(len(seeds))
        return FilterResult(seeds[:n], z, z, z, np.ones(len(seeds), bool), np.arange(min(n, len(seeds))))
    try:
        init = seeds_to_tensors(seeds, dict(models))
    except InitError as err:
        raise SeedFilterError(str(err)) from err
    depth = np.full(len(seeds), -np.inf)
    below = np.full(len(seeds), -np.inf)
    shift = np.zeros(len(seeds))
    excess = np.full(len(seeds), -np.inf)
    out = list(seeds)
    for side, (root, q) in init.items():
        d, b = hand_violations(models[side], obj, root, q)
        new_root, moved, left = repair_hands(models[side], obj, root, q, cfg)
        depth, below = np.maximum(depth, d.cpu().numpy()), np.maximum(below, b.cpu().numpy())
        shift = np.maximum(shift, moved.norm(dim=-1).cpu().numpy())
        excess = np.maximum(excess, left.cpu().numpy())
        for i in torch.nonzero(moved.norm(dim=-1) > 0).flatten().tolist():
            out[i] = _moved(out[i], side, new_root[i])
    passed = excess <= 0
    as_given = passed & (shift == 0)
    repaired = passed & (shift > 0)
    order = np.concatenate([np.flatnonzero(as_given), np.flatnonzero(repaired),
                            np.flatnonzero(~passed)[np.argsort(excess[~passed], kind="stable")]])[:n]
    return FilterResult([out[i] for i in order], 1e3 * depth, 1e3 * below, 1e3 * shift, passed, order)


def filter_geometry(asset, refine: Mapping | None = None, hands: Sequence[str] | None = None, device: str = "cpu"):
    """The ``ObjectGeometry`` refinement will use for ``asset`` (``configs/data/refine.yaml`` +
    ``refine`` overrides: its SDF and table settings; the SDF grid is cached on disk) and the grasp
    hand models of ``hands``, for callers that have neither (the retarget command, generate)."""
    from synmandex_data.cli import load_config
    from synmandex_data.config import plain
    from synmandex_data.grasp.refine import RefineConfig, cached_hand_models, object_geometry

    base = plain(load_config("refine", []))
    rcfg = RefineConfig.from_dict({**base, **dict(refine or {}), **({"hands": list(hands)} if hands else {})})
    return object_geometry(asset, rcfg, device), cached_hand_models(rcfg.hands, device)
