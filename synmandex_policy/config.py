"""Policy configs, registered by name (LeRobot's pattern: ``policy=pointnet`` picks a config class).

Every variant is the same :class:`~synmandex_policy.model.ChunkPolicy` with a different config:

- ``pointnet``   scene + robot points, action-query readout (the full policy of Tables 5 / 11)
- ``scene_only`` robot points removed by segment id before encoding, action-query readout
- ``pooled``     scene + robot points, max-pooled global feature + MLP (no queries)

Configs are plain dataclasses of plain types, so they round-trip through a checkpoint loaded with
``torch.load(weights_only=True)`` (:meth:`PolicyConfig.to_dict` / :func:`config_from_dict`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from synmandex_policy.pointnet2 import FPS_BACKENDS, SetAbstractionConfig

POLICY_CONFIGS: dict[str, type["PolicyConfig"]] = {}
"""registry: policy name -> config class"""

READOUTS = ("queries", "pooled")
LOC_PARAMS = ("state", "absolute")


class PolicyConfigError(ValueError):
    """A policy config (or a config read from a checkpoint) that cannot be built."""


def register_policy(name: str):
    """Class decorator: register a :class:`PolicyConfig` subclass under ``name``."""

    def wrap(cls: type[PolicyConfig]) -> type[PolicyConfig]:
        if name in POLICY_CONFIGS and POLICY_CONFIGS[name] is not cls:
            raise PolicyConfigError(f"policy name {name!r} is already registered to {POLICY_CONFIGS[name].__name__}")
        cls.type = name
        POLICY_CONFIGS[name] = cls
        return cls

    return wrap


def default_levels() -> list[SetAbstractionConfig]:
    """Two set-abstraction levels for 2048 input points (radii in metres: the encoder sees metric points)."""
    return [SetAbstractionConfig(npoint=256, radius=0.06, nsample=16, mlp=[32, 32, 64]),
            SetAbstractionConfig(npoint=64, radius=0.15, nsample=16, mlp=[64, 64, 128])]


@dataclass
class PolicyConfig:
    """Hyperparameters of a chunk policy (units: rad for actions/state, m for points and radii)."""

    type = "base"
    horizon: int = 16
    """action chunk length H (paper Table 14)"""
    action_dim: int = 36
    state_dim: int = 36
    num_points: int = 2048
    """points the encoder consumes per observation (after robot-point removal, resampled to this count)"""
    use_robot_points: bool = True
    readout: str = "queries"
    use_state: bool = True
    """proprioception: the normalized 36-D joint state as one extra point-side token (queries readout) or
    concatenated to the pooled feature (pooled readout). Paper Sec. 3.3: the policy "relies on visual geometry
    and proprioception"; measured: without it (and with ``loc_param="absolute"``) 128 demo frames did not
    overfit below ~1.3 rad teacher-forced L2 (see docs/policy_summary.md)"""
    state_in_queries: bool = False
    """queries readout with ``use_state``: also add the joint-state feature to every action query"""
    pool_in_queries: bool = False
    """queries readout: also add ``Linear(LayerNorm(max over the point tokens))`` (the global feature the pooled
    readout maps through its MLP) to every action query, so the queries start from the whole cloud's summary
    instead of having to gather it by attention"""
    loc_param: str = "state"
    """where the truncated normal's location comes from: ``"state"``: normalized current joint state plus a learned
    offset (the head predicts the motion; zero output holds the current pose), ``"absolute"``: the head predicts the
    location itself (zero output = the mean training action). Either way the distribution is a TN over ABSOLUTE
    joint targets bounded by the joint limits (Eq. 10-11 unchanged)."""
    loc_margin: float = 0.1
    """``loc_param="state"`` with ``loc_in_box``: the location is softly bounded to the joint box widened by this
    fraction of each joint's range (identity inside the box; keeps the NLL bounded for targets at a limit)"""
    d_model: int = 128
    levels: list[SetAbstractionConfig] = field(default_factory=default_levels)
    fps_backend: str = "auto"
    readout_layers: int = 2
    num_heads: int = 4
    pooled_hidden: int = 512
    min_scale: float = 0.05
    """floor of the predicted scale, in normalized action units (std of the training actions)"""
    nll_beta: float = 0.0
    """0: the NLL of Eq. 11; > 0: beta-NLL weighting (each term times sigma^(2 beta), no gradient)"""
    loc_in_box: bool = True
    """keep the truncated normal's location inside the joint-limit box (see ``ChunkPolicy._loc``)"""
    action_std_floor: float = 0.05
    """rad: joints that barely move in the data are normalized by at least this std"""

    def __post_init__(self):
        self.levels = [lv if isinstance(lv, SetAbstractionConfig) else SetAbstractionConfig(**lv) for lv in self.levels]
        self.validate()

    def validate(self) -> None:
        """Raise :class:`PolicyConfigError` naming the first bad field."""
        if self.readout not in READOUTS:
            raise PolicyConfigError(f"policy {self.type}: readout must be one of {READOUTS}, got {self.readout!r}")
        if self.fps_backend not in FPS_BACKENDS:
            raise PolicyConfigError(f"policy {self.type}: fps_backend must be one of {FPS_BACKENDS}, got {self.fps_backend!r}")
        for name in ("horizon", "action_dim", "state_dim", "num_points", "d_model", "readout_layers", "num_heads"):
            if int(getattr(self, name)) < 1:
                raise PolicyConfigError(f"policy {self.type}: {name} must be >= 1, got {getattr(self, name)}")
        if self.d_model % self.num_heads:
            raise PolicyConfigError(f"policy {self.type}: d_model {self.d_model} not divisible by num_heads {self.num_heads}")
        if not 0.0 <= self.nll_beta <= 1.0:
            raise PolicyConfigError(f"policy {self.type}: nll_beta must be in [0, 1], got {self.nll_beta}")
        if self.loc_param not in LOC_PARAMS:
            raise PolicyConfigError(f"policy {self.type}: loc_param must be one of {LOC_PARAMS}, got {self.loc_param!r}")
        if not 0.0 < self.loc_margin <= 1.0:
            raise PolicyConfigError(f"policy {self.type}: loc_margin must be in (0, 1], got {self.loc_margin}")
        if self.min_scale <= 0 or self.action_std_floor <= 0:
            raise PolicyConfigError(f"policy {self.type}: min_scale and action_std_floor must be > 0")
        if not self.levels:
            raise PolicyConfigError(f"policy {self.type}: needs at least one set-abstraction level")
        if self.pool_in_queries and self.readout != "queries":
            raise PolicyConfigError(f"policy {self.type}: pool_in_queries needs readout='queries', got {self.readout!r}")
        if self.levels[0].npoint > self.num_points:
            raise PolicyConfigError(f"policy {self.type}: first level samples {self.levels[0].npoint} centres from "
                                    f"{self.num_points} points")

    @property
    def robot_aware(self) -> bool:
        """True when the policy sees the robot: its points, its joint state, or a state-relative location."""
        return self.use_robot_points or self.use_state or self.loc_param == "state"

    def to_dict(self) -> dict[str, Any]:
        """Plain-type dict (with ``type``), safe for ``torch.save`` / ``weights_only=True`` loads."""
        out = dataclasses.asdict(self)
        out["type"] = self.type
        return out


@register_policy("pointnet")
@dataclass
class PointNetPolicyConfig(PolicyConfig):
    """Full policy: scene + robot points, PointNet++ tokens read by H action queries."""


@register_policy("scene_only")
@dataclass
class SceneOnlyPolicyConfig(PolicyConfig):
    """Ablation: no robot awareness: robot points (segment ROBOT) removed before encoding, no joint state token,
    absolute location (a state-relative location would hand the current joint state to the head)."""

    use_robot_points: bool = False
    use_state: bool = False
    loc_param: str = "absolute"

    def validate(self) -> None:
        super().validate()
        if self.robot_aware:
            raise PolicyConfigError("policy scene_only must not see the robot: needs use_robot_points=false, "
                                    f"use_state=false, loc_param='absolute' (got {self.use_robot_points}, "
                                    f"{self.use_state}, {self.loc_param!r})")


@register_policy("pooled")
@dataclass
class PooledPolicyConfig(PolicyConfig):
    """Ablation: max-pooled global point feature + MLP, no action queries."""

    readout: str = "pooled"


def make_config(name: str, **overrides: Any) -> PolicyConfig:
    """The registered config ``name`` with field ``overrides`` (unknown fields raise, naming them)."""
    if name not in POLICY_CONFIGS:
        raise PolicyConfigError(f"unknown policy {name!r}; registered: {sorted(POLICY_CONFIGS)}")
    cls = POLICY_CONFIGS[name]
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise PolicyConfigError(f"policy {name!r} has no field(s) {unknown}; fields: {sorted(known)}")
    return cls(**overrides)


def config_from_dict(data: dict[str, Any]) -> PolicyConfig:
    """Inverse of :meth:`PolicyConfig.to_dict`."""
    data = dict(data)
    # checkpoints written before the option existed predicted absolute locations
    data.setdefault("loc_param", "absolute")
    data.setdefault("use_state", False)
    name = data.pop("type", None)
    if name is None:
        raise PolicyConfigError("policy config has no 'type' field")
    return make_config(name, **data)
