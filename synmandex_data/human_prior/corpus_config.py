"""Configuration of the taxonomy pre-grasp synthesizer (:mod:`.synthesize`) and its error type.

:class:`CorpusConfig` mirrors the ``synth`` block of ``configs/data/corpus.yaml``; :class:`CorpusError`
is what the synthesizer, the corpus command (:mod:`.corpus`) and their readers raise.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

__all__ = ["CorpusError", "CorpusConfig"]


class CorpusError(ValueError):
    """Bad corpus configuration or an object the synthesizer cannot handle."""


@dataclass
class CorpusConfig:
    """Synthesizer parameters (m, s, rad). Mirrors ``configs/data/corpus.yaml`` (``synth`` block).

    singles_per_type: accepted one-hand records kept per suitable grasp type and object;
    candidates_per_type: candidates tried for them. pairs_per_role / candidates_per_role: the same
    for bimanual pairs (two records each). approach_speed (m/s) x pre_contact_time (s) is the
    back-off of the pre-contact frame; pre_contact_time / closing_time is the fraction by which the
    fingers are re-opened. finger_radius / palm_radius: skin radius (m) around the finger / palm
    keypoints (the keypoints are joint centres) at scale 1. contact_tol: a point touches when its
    signed distance is <= radius + contact_tol. table_tol: how far (m) a hand point's skin may
    dip below the table plane. tip_standoff_max: how far (m) short of its grasp centre a precision
    grasp may stop. scale_range / amplitude_range: hand scale and synergy amplitude draws.
    left_fraction: probability of a left hand for one-hand records.
    """

    singles_per_type: int = 6
    candidates_per_type: int = 40
    pairs_per_role: int = 3
    candidates_per_role: int = 16
    approach_speed: float = 0.15
    pre_contact_time: float = 0.2
    closing_time: float = 0.5
    finger_radius: float = 0.008
    palm_radius: float = 0.011
    contact_tol: float = 0.003
    table_tol: float = 0.002
    tip_standoff_max: float = 0.02
    closure_levels: int = 24
    bisection_steps: int = 5
    slide_step: float = 0.006
    n_surface_samples: int = 20000
    scale_range: tuple[float, float] = (0.92, 1.08)
    amplitude_range: tuple[float, float] = (0.9, 1.1)
    cage_amplitude_range: tuple[float, float] = (0.45, 0.75)
    approach_tilt_deg: float = 20.0
    roll_jitter_deg: float = 12.0
    max_approach_up: float = 0.3
    left_fraction: float = 0.5
    thumb_up_fraction: float = 0.8
    wrap_axis_weights: tuple[float, float, float] = (0.6, 0.2, 0.2)
    min_hand_gap: float = 0.01
    device: str = "cpu"

    @classmethod
    def from_any(cls, cfg: Any | None) -> "CorpusConfig":
        """From None (defaults), a CorpusConfig, a dict or an OmegaConf node (unknown keys are errors)."""
        if cfg is None:
            return cls()
        if isinstance(cfg, cls):
            return cfg
        try:
            from omegaconf import DictConfig, OmegaConf

            if isinstance(cfg, DictConfig):
                cfg = OmegaConf.to_container(cfg, resolve=True)
        except ImportError:  # pragma: no cover - omegaconf is a dependency
            pass
        if not isinstance(cfg, dict):
            raise CorpusError(f"corpus config must be a mapping, got {type(cfg).__name__}")
        names = {f.name for f in fields(cls)}
        unknown = set(cfg) - names
        if unknown:
            raise CorpusError(f"unknown corpus synth keys: {sorted(unknown)}")
        kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in cfg.items()}
        out = cls(**kw)
        out.validate()
        return out

    def validate(self) -> None:
        if self.approach_speed < 0 or self.pre_contact_time < 0 or self.closing_time <= 0:
            raise CorpusError("approach_speed and pre_contact_time must be >= 0 and closing_time > 0")
        if self.pre_contact_time > self.closing_time:
            raise CorpusError("pre_contact_time must not exceed closing_time (fingers cannot open past the pre-shape)")
        if self.closure_levels < 2 or self.n_surface_samples < 500:
            raise CorpusError("closure_levels must be >= 2 and n_surface_samples >= 500")
        if min(self.singles_per_type, self.candidates_per_type, self.pairs_per_role, self.candidates_per_role) < 0:
            raise CorpusError("record and candidate counts must be >= 0")
