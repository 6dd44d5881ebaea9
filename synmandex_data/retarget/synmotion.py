"""Synthesized human hand poses for training g_psi: broad, human-like, and with varied hand shapes.

Training g_psi only on the frames it is scored on made it memorise that motion (it fell from
45 to 55 mm on frames it had not seen). What it needs instead is the whole region of human
fingertip positions, which the project's human hand model (:mod:`synmandex_data.human_prior.hand_model`)
and grasp taxonomy (:mod:`synmandex_data.human_prior.taxonomy`) can produce without any recorded data.
:func:`synthesize_training_hands` mixes four pose sources (shares in :class:`SynthConfig`):

- ``coupled``: a human-like joint distribution: one flexion level per finger, drawn around a shared
  hand level (neighbouring fingers move together), MCP / PIP flexion from that level with noise,
  DIP ~ 2/3 of PIP (the tendon coupling of the distal joints), small abduction, and the thumb's CMC
  drawn over its whole range with MCP / IP following a thumb level;
- ``uniform``: every joint independently uniform over its range (the corners of the space);
- ``taxonomy``: the five grasp types' synergies (open -> closed, closure and amplitude drawn per
  sample, per-finger closure jitter) plus joint noise: grasp-like postures, pinches and tripods;
- ``synergy``: the older shared-flexion sampler (:func:`.geort.synthesize_human_motion`'s rule).

Each hand also gets its own shape: a global scale, finger-base positions jittered by a few mm, the
thumb's rest direction and twist perturbed, and a fingertip pad (keypoint trackers put the tip on the
skin beyond the last joint). Output keypoints are in each hand's MCP wrist frame (:mod:`.tipmetric`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from synmandex_data.config import known_fields

from .tipmetric import to_mcp


class SynthError(ValueError):
    """Bad synthesizer configuration."""


@dataclass
class SynthConfig:
    """Shares of the four pose sources (normalised), hand-shape ranges (m / rad) and noise (rad).

    ``scale``: (lo, hi) global hand scale (1 = 0.19 m hand length); ``base_jitter``: std (m) of
    each finger-base keypoint; ``thumb_dir_jitter``: std of the thumb rest direction (unitless, on a
    unit vector); ``twist_jitter``: std (rad) of the thumb twist; ``tip_pad``: (lo, hi) m.
    """

    coupled: float = 0.45
    uniform: float = 0.2
    taxonomy: float = 0.25
    synergy: float = 0.1
    scale: tuple[float, float] = (0.65, 1.2)
    base_jitter: float = 0.004
    thumb_dir_jitter: float = 0.12
    twist_jitter: float = 0.25
    tip_pad: tuple[float, float] = (0.0, 0.016)
    joint_noise: float = 0.12
    tip_jitter: float = 0.006

    @classmethod
    def from_dict(cls, d: dict | None) -> "SynthConfig":
        d = known_fields(cls, d, SynthError, "synth config keys")
        for k in ("scale", "tip_pad"):
            if k in d:
                d[k] = tuple(float(v) for v in d[k])
        return cls(**d)

    def counts(self, n: int) -> list[int]:
        w = torch.tensor([self.coupled, self.uniform, self.taxonomy, self.synergy], dtype=torch.float64)
        if bool((w < 0).any()) or float(w.sum()) <= 0:
            raise SynthError(f"source shares must be >= 0 with a positive sum, got {w.tolist()}")
        c = torch.floor(w / w.sum() * n).long()
        c[0] += n - int(c.sum())
        return c.tolist()


def _uniform(n: int, lo: torch.Tensor, hi: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    return lo + (hi - lo) * torch.rand(n, lo.numel(), generator=gen)


def _coupled(n: int, lo: torch.Tensor, hi: torch.Tensor, gen: torch.Generator, noise: float) -> torch.Tensor:
    """Human-like coupled joints (see module docstring), (n, 20) rad, unclamped."""
    r = lambda *s: torch.rand(*s, generator=gen)  # noqa: E731
    g = lambda *s: torch.randn(*s, generator=gen)  # noqa: E731
    hand = r(n, 1)
    level = (hand + 0.25 * g(n, 4)).clamp(-0.2, 1.1)  # index..pinky flexion levels, correlated
    th = torch.zeros(n, 5, 4)
    mcp_hi, pip_hi = 90.0 * math.pi / 180, 105.0 * math.pi / 180
    th[:, 1:, 0] = level * mcp_hi + noise * g(n, 4) * 1.5
    th[:, 1:, 2] = level * pip_hi + noise * g(n, 4) * 1.5
    th[:, 1:, 3] = 0.67 * th[:, 1:, 2] + noise * g(n, 4)
    spread = (1.0 - level).clamp(0, 1) * 0.25  # fingers fan out more when extended
    th[:, 1:, 1] = spread * torch.tensor([1.0, 0.1, -0.6, -1.0]) + 0.6 * noise * g(n, 4)
    thumb = r(n, 1)
    th[:, 0, 0] = lo[0] + (hi[0] - lo[0]) * r(n)
    th[:, 0, 1] = lo[1] + (hi[1] - lo[1]) * r(n)
    th[:, 0, 2] = thumb[:, 0] * hi[2] + noise * g(n)
    th[:, 0, 3] = thumb[:, 0] * hi[3] * (0.5 + 0.5 * r(n)) + noise * g(n)
    return th.reshape(n, 20)


def _taxonomy(n: int, gen: torch.Generator, noise: float) -> torch.Tensor:
    """Grasp-type synergies at random closure and amplitude, with per-finger jitter, (n, 20) rad."""
    from synmandex_data.human_prior.taxonomy import GRASPS

    types = list(GRASPS.values())
    pick = torch.randint(len(types), (n,), generator=gen)
    t = (torch.rand(n, 1, generator=gen) + 0.15 * torch.randn(n, 5, generator=gen)).clamp(0.0, 1.0)
    amp = 0.7 + 0.5 * torch.rand(n, generator=gen)
    out = torch.empty(n, 20)
    for k, gt in enumerate(types):
        m = pick == k
        if bool(m.any()):
            out[m] = torch.as_tensor(gt.synergy(t[m].numpy(), amp[m].numpy()), dtype=torch.float32)
    return out + noise * torch.randn(n, 20, generator=gen)


def _synergy(n: int, lo: torch.Tensor, hi: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    level = torch.rand(n, 1, generator=gen)
    zero_frac = (0.0 - lo) / (hi - lo)
    frac = zero_frac + level * (1.0 - zero_frac) + 0.15 * torch.randn(n, lo.numel(), generator=gen)
    abd = torch.arange(lo.numel()) % 4 == 1
    frac[:, abd] = 0.5 + 0.2 * torch.randn(n, int(abd.sum()), generator=gen)
    return lo + (hi - lo) * frac.clamp(0.0, 1.0)


def synthesize_training_hands(n: int, cfg: SynthConfig | None = None, side: str = "right", seed: int = 0,
                              device: str | torch.device = "cpu") -> torch.Tensor:
    """(n, 21, 3) human keypoints (m) in each hand's MCP wrist frame, from the mix of
    :class:`SynthConfig`; deterministic given ``seed``."""
    from synmandex_data.human_prior.hand_model import JOINT_LOWER, JOINT_UPPER, HandModel, HandShape

    cfg = cfg or SynthConfig()
    if n < 1:
        raise SynthError(f"n must be >= 1, got {n}")
    gen = torch.Generator(device="cpu").manual_seed(seed)
    lo, hi = JOINT_LOWER, JOINT_UPPER
    n_c, n_u, n_t, n_s = cfg.counts(n)
    theta = torch.cat([_coupled(n_c, lo, hi, gen, cfg.joint_noise), _uniform(n_u, lo, hi, gen),
                       _taxonomy(n_t, gen, cfg.joint_noise), _synergy(n_s, lo, hi, gen)])
    theta = torch.maximum(torch.minimum(theta, hi), lo)
    base = HandShape()
    chunks = []
    # Shapes vary per hand; the hand model takes one shape per call, so hands go in small groups.
    group = 64
    model = HandModel(device="cpu")
    for i in range(0, n, group):
        b = min(group, n - i)
        shape = HandShape(
            segments=base.segments,
            bases=base.bases + cfg.base_jitter * torch.randn(5, 3, generator=gen),
            thumb_dir=torch.nn.functional.normalize(
                base.thumb_dir / base.thumb_dir.norm() + cfg.thumb_dir_jitter * torch.randn(3, generator=gen), dim=0),
            thumb_twist=base.thumb_twist + cfg.twist_jitter * torch.randn((), generator=gen),
            tip_pad=torch.tensor(cfg.tip_pad[0] + (cfg.tip_pad[1] - cfg.tip_pad[0]) * float(torch.rand(1, generator=gen))))
        scale = cfg.scale[0] + (cfg.scale[1] - cfg.scale[0]) * torch.rand(b, generator=gen)
        with torch.no_grad():
            chunks.append(model.keypoints(theta[i:i + b], scale=scale, side=side, shape=shape))
    kp = torch.cat(chunks)
    kp[:, [4, 8, 12, 16, 20]] += cfg.tip_jitter * torch.randn(n, 5, 3, generator=gen)
    perm = torch.randperm(n, generator=gen)
    return to_mcp(kp[perm]).to(device)
