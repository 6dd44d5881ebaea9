"""Hyper-parameters of the diversity and human-likeness metrics (paper App. H.2, Eq. 25-28).

``configs/data/metrics.yaml`` holds the defaults below; ``DiversityConfig.from_dict`` builds the
record from it (unknown keys raise). Units: metres, radians; descriptor distances are unitless.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Mapping

from synmandex_data.config import known_fields

__all__ = ["DescriptorConfig", "DiversityConfig", "MetricsConfigError", "WeightConfig"]

DESCRIPTOR_GROUPS = ("position", "orientation", "approach", "joints", "fingertips", "contacts")


class MetricsConfigError(ValueError):
    """A diversity-metric setting out of range or unknown."""


@dataclass
class DescriptorConfig:
    """The grasp descriptor phi_i (App. H.2): per hand, in the object frame.

    ``group_weights``: multiplies each feature group after it is divided by sqrt(its size), so a
    group's squared distance is ``weight^2 x`` its mean squared per-dimension difference (groups:
    wrist ``position`` / object radius, wrist ``orientation`` as the rotation matrix's first two
    columns, ``approach`` = palm normal, ``joints`` normalised to [0, 1] by the limits,
    ``fingertips`` = signed distance of the 5 fingertips to the surface / ``tip_distance_clip``,
    ``contacts`` = soft contact per region (thumb .. pinky, palm) ``exp(-max(d, 0) / contact_scale)``
    with ``d`` the region's nearest pad distance).
    """

    group_weights: dict = field(default_factory=lambda: {g: 1.0 for g in DESCRIPTOR_GROUPS})
    tip_distance_clip: float = 0.05  # m
    contact_scale: float = 0.005  # m

    def __post_init__(self):
        unknown = set(self.group_weights) - set(DESCRIPTOR_GROUPS)
        if unknown:
            raise MetricsConfigError(f"unknown descriptor groups {sorted(unknown)}; known: {DESCRIPTOR_GROUPS}")
        self.group_weights = {g: float(self.group_weights.get(g, 1.0)) for g in DESCRIPTOR_GROUPS}
        if min(self.group_weights.values()) < 0:
            raise MetricsConfigError(f"descriptor group weights must be >= 0, got {self.group_weights}")
        if self.tip_distance_clip <= 0 or self.contact_scale <= 0:
            raise MetricsConfigError("tip_distance_clip and contact_scale must be > 0 (m)")


@dataclass
class WeightConfig:
    """Soft plausibility weight of Eq. 25, ``w = sigma((Q - tau_Q) / T_Q) sigma((H - tau_H) / T_H)``.

    ``Q`` is G1 (the Ferrari-Canny Q1 of the grasp, <= 0 when not force closure); ``H`` is the
    offline human-likeness proxy: minus the mean keypoint distance (m) to the nearest human
    pre-grasp of the object. The paper writes one temperature; Q (dimensionless) and H (m) differ
    in scale, so each has its own. Candidates whose ``failure`` is in ``gate_failures`` (static
    physical checks) get w = 0.
    """

    tau_q: float = 0.0
    temperature_q: float = 0.01
    tau_h: float = -0.05  # m: H = -distance, so the midpoint is a 5 cm mean keypoint distance
    temperature_h: float = 0.01  # m
    gate_failures: list = field(default_factory=lambda: ["penetration", "table_collision", "self_collision",
                                                          "too_few_contacts"])

    def __post_init__(self):
        if self.temperature_q <= 0 or self.temperature_h <= 0:
            raise MetricsConfigError("weight temperatures must be > 0")
        self.gate_failures = [str(f) for f in self.gate_failures]


@dataclass
class DiversityConfig:
    """All diversity hyper-parameters.

    ``entropy_bins``: histogram bins per joint over its limit range (DexGraspNet's mean per-joint
    entropy, natural log); ``entropy_candidates``: ``admitted`` (statically admitted: failure not in
    the gate) or ``all``. ``sigma_r``: anchor kernel bandwidth of HMC (Eq. 26); ``sigma``: DPP kernel
    bandwidth (Eq. 27), both in descriptor units. ``normalize_dpp``: divide Eq. 27 by log 2, its
    largest value (all weights 1, all grasps distinct), so DPP and PCD = HMC * DPP lie in [0, 1].
    ``per_object``: HMC / DPP / PCD / entropy are computed per object (anchors and grasps of the
    same object) and averaged over objects; False pools every grasp into one set.
    ``human_scale_anchor``: how the human pre-grasps are resized to the robot's palm length before
    the keypoint distance of the human-likeness proxy, as retargeting does it (``palm`` | ``wrist``
    | ``none``, :func:`synmandex_data.retarget.align.scaled_human_targets`). ``human_frame``: which
    frame of the corpus records the proxy and the corpus-built anchors use: ``contact`` (the
    frame the taxonomy corpus stores in ``meta``; refined grasps touch the object) or
    ``pre_contact`` (the record itself, 0.2 s before contact).
    """

    entropy_bins: int = 100
    entropy_candidates: str = "admitted"
    sigma_r: float = 0.5
    sigma: float = 0.5
    normalize_dpp: bool = True
    per_object: bool = True
    human_scale_anchor: str = "palm"
    human_frame: str = "contact"
    descriptor: DescriptorConfig = field(default_factory=DescriptorConfig)
    weights: WeightConfig = field(default_factory=WeightConfig)

    def __post_init__(self):
        if self.entropy_bins < 2:
            raise MetricsConfigError(f"entropy_bins must be >= 2, got {self.entropy_bins}")
        if self.entropy_candidates not in ("admitted", "all"):
            raise MetricsConfigError(f"entropy_candidates must be 'admitted' or 'all', got {self.entropy_candidates!r}")
        if self.sigma_r <= 0 or self.sigma <= 0:
            raise MetricsConfigError("sigma_r and sigma must be > 0")
        if self.human_frame not in ("contact", "pre_contact"):
            raise MetricsConfigError(f"human_frame must be contact or pre_contact, got {self.human_frame!r}")
        if self.human_scale_anchor not in ("palm", "wrist", "none"):
            raise MetricsConfigError(f"human_scale_anchor must be palm, wrist or none, got {self.human_scale_anchor!r}")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None) -> "DiversityConfig":
        d = known_fields(cls, d, MetricsConfigError, "diversity metric keys")
        if "descriptor" in d:
            d["descriptor"] = DescriptorConfig(**known_fields(DescriptorConfig, d["descriptor"], MetricsConfigError,
                                                              "descriptor keys"))
        if "weights" in d:
            d["weights"] = WeightConfig(**known_fields(WeightConfig, d["weights"], MetricsConfigError, "weight keys"))
        return cls(**d)

    def to_dict(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["descriptor"] = {f.name: getattr(self.descriptor, f.name) for f in fields(self.descriptor)}
        out["weights"] = {f.name: getattr(self.weights, f.name) for f in fields(self.weights)}
        return out
