"""The chunk policy: processor -> PointNet++ tokens -> readout -> truncated-normal head (paper Eq. 9-11).

``p(a_{t:t+H-1} | P_t) = prod_tau TN(a_{t+tau}; mu, sigma, a_min, a_max)`` with ``a_min``/``a_max`` the
36 joint limits. Inputs (a batch dict, dataset keys): ``observation.pointcloud (B, N, 3)`` world-frame
points (m), ``observation.pointcloud_segment (B, N)`` ids, ``observation.state (B, 36)`` rad (the joint state: a
token with ``use_state``, the origin of the location with ``loc_param="state"``). Outputs: normalized
``loc``/``scale`` of ``(B, H, 36)``; :meth:`ChunkPolicy.predict_chunk` returns absolute joint targets
(rad) inside the limits.

Location parameterization (``loc_param``): ``"state"`` (default) ``loc = norm(q_t) + head``: the head
predicts the motion from the current joint state, so zero output holds the current pose; ``"absolute"``
``loc = head`` (zero output = the mean training action). The likelihood is the same Eq. 10-11 TN over
absolute targets in both cases; only the network's job differs (measured in docs/policy_summary.md).
"""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from synmandex_policy.config import PolicyConfig
from synmandex_policy.distributions import chunk_nll, truncnorm_mean, truncnorm_mode, truncnorm_sample
from synmandex_policy.pointnet2 import PointNet2Encoder
from synmandex_policy.processor import NUM_SEGMENTS, NormalizationStats, Normalizer, select_points
from synmandex_policy.readout import ActionQueryReadout, PooledReadout

POINTS_KEY = "observation.pointcloud"
SEGMENT_KEY = "observation.pointcloud_segment"
STATE_KEY = "observation.state"
ACTION_KEY = "action"
PAD_KEY = "action_is_pad"


def soft_clamp(x: torch.Tensor, low: torch.Tensor, high: torch.Tensor, band: torch.Tensor) -> torch.Tensor:
    """Smooth clamp of ``x`` into ``[low, high]``: ``x - band*softplus((x-high)/band) + band*softplus((low-x)/band)``.

    Deviates from ``x`` by less than ``band * exp(-d / band)`` at distance ``d`` inside the interval and
    tends to the bound outside; its derivative is positive everywhere. ``band > 0`` broadcasts like ``x``.
    Evaluated in the algebraically equal form anchored at the nearer bound (``z + softplus(-z) = softplus(z)``),
    so a far-out ``x`` lands on the bound without cancellation."""
    sp = torch.nn.functional.softplus
    upper = high - band * sp((high - x) / band) + band * sp((low - x) / band)
    lower = low + band * sp((x - low) / band) - band * sp((x - high) / band)
    return torch.where(x > 0.5 * (low + high), upper, lower)


class ChunkPolicy(nn.Module):
    """A registered policy variant (see :mod:`synmandex_policy.config`) with its normalizer inside."""

    def __init__(self, config: PolicyConfig, stats: NormalizationStats | None = None):
        super().__init__()
        self.config = config
        self.normalizer = Normalizer(config.action_dim, config.state_dim)
        if stats is not None:
            self.normalizer.fit(stats)
        # per-point input features: segment one-hot (the robot / object / table label of each point)
        self.encoder = PointNet2Encoder(config.levels, in_channels=NUM_SEGMENTS, fps_backend=config.fps_backend)
        d = config.d_model
        self.token_proj = nn.Linear(self.encoder.out_channels, d)
        self.pos_embed = nn.Sequential(nn.Linear(3, d), nn.GELU(), nn.Linear(d, d))
        self.state_proj = (nn.Sequential(nn.Linear(config.state_dim, d), nn.GELU(), nn.Linear(d, d))
                           if config.use_state else None)
        if config.readout == "queries":
            self.readout = ActionQueryReadout(d, config.horizon, config.readout_layers, config.num_heads)
        else:
            self.readout = PooledReadout(d, config.horizon, config.pooled_hidden, extra_dim=d if config.use_state else 0)
        self.pool_query = (nn.Sequential(nn.LayerNorm(d), nn.Linear(d, d)) if config.pool_in_queries else None)
        self.head = nn.Linear(d, 2 * config.action_dim)
        nn.init.zeros_(self.head.weight)  # start at the mean action with unit normalized scale
        nn.init.zeros_(self.head.bias)

    # ------------------------------------------------------------------------------------------ #
    def check_inputs(self, batch: dict) -> None:
        """Raise ``ValueError`` naming the key whose shape does not fit the config."""
        pts, seg = batch.get(POINTS_KEY), batch.get(SEGMENT_KEY)
        if pts is None or seg is None:
            raise ValueError(f"policy input needs {POINTS_KEY!r} and {SEGMENT_KEY!r}; got keys {sorted(batch)}")
        if pts.ndim != 3 or pts.shape[-1] != 3:
            raise ValueError(f"{POINTS_KEY} must be (B, N, 3), got {tuple(pts.shape)}")
        if seg.shape != pts.shape[:2]:
            raise ValueError(f"{SEGMENT_KEY} must be (B, N) = {tuple(pts.shape[:2])}, got {tuple(seg.shape)}")
        if self.config.use_state or self.config.loc_param == "state":
            q = batch.get(STATE_KEY)
            if q is None or q.shape[-1] != self.config.state_dim:
                raise ValueError(f"{STATE_KEY} must be (B, {self.config.state_dim}), got "
                                 f"{None if q is None else tuple(q.shape)}")

    def forward(self, batch: dict) -> tuple[torch.Tensor, torch.Tensor]:
        """Normalized ``loc`` and ``scale``, each ``(B, H, action_dim)``."""
        self.check_inputs(batch)
        cfg = self.config
        xyz, seg = select_points(batch[POINTS_KEY].float(), batch[SEGMENT_KEY].long(), cfg.use_robot_points,
                                 cfg.num_points, shuffle=self.training)
        centred = self.normalizer.centre_points(xyz)
        feats = F.one_hot(seg.clamp(0, NUM_SEGMENTS - 1), NUM_SEGMENTS).to(centred.dtype)
        centres, point_feats = self.encoder(centred, feats)
        tokens = self.token_proj(point_feats) + self.pos_embed(self.normalizer.scale_points(centres))
        pool_bias = self.pool_query(tokens.amax(dim=1)) if self.pool_query is not None else None
        if self.state_proj is None:
            latents = self.readout(tokens, query_bias=pool_bias) if cfg.readout == "queries" else self.readout(tokens)
        else:
            state = self.state_proj(self.normalizer.norm_state(batch[STATE_KEY].float()))
            if cfg.readout == "queries":  # one more point-side token: queries read it, like the points
                bias = [b for b in (state if cfg.state_in_queries else None, pool_bias) if b is not None]
                latents = self.readout(torch.cat([tokens, state.unsqueeze(1)], dim=1),
                                       query_bias=sum(bias) if bias else None)
            else:  # pooled: beside the max-pooled point feature
                latents = self.readout(tokens, extra=state)
        raw = self.head(latents).float()
        raw_loc, raw_scale = raw.chunk(2, dim=-1)
        # softplus(0.5413) = 1: unit initial scale; the floor keeps the NLL bounded below
        scale = F.softplus(raw_scale + 0.5413) + cfg.min_scale
        if cfg.loc_param == "state":
            return self._state_loc(raw_loc, batch[STATE_KEY].float()), scale
        return self._loc(raw_loc), scale

    def _state_loc(self, raw: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        """Normalized location ``norm(q) + raw`` (``q (B, 36)`` rad, broadcast over the chunk). ``loc_in_box``:
        softly bounded to the joint box widened by ``loc_margin`` of each range: identity (to ~1e-5 of the
        range) inside the box, saturating outside, so a target at a limit cannot drive the location (and the
        likelihood) without bound, while the gradient never vanishes inside the box as a sigmoid's does."""
        loc = self.normalizer.norm_action(q).unsqueeze(1) + raw
        if not self.config.loc_in_box:
            return loc
        low, high = self.normalizer.action_bounds()
        margin = self.config.loc_margin * (high - low)
        return soft_clamp(loc, low - margin, high + margin, band=margin / 10.0)

    def _loc(self, raw: torch.Tensor) -> torch.Tensor:
        """Normalized location. ``loc_in_box``: a sigmoid onto the joint-limit box, offset so raw 0 gives the
        training mean. Demo targets sitting exactly at a limit (open fingers) otherwise drive an unbounded
        loc outside the box, with a likelihood that grows without bound."""
        if not self.config.loc_in_box:
            return raw
        low, high = self.normalizer.action_bounds()
        width = high - low
        frac = torch.clamp(-low / width, 1e-4, 1 - 1e-4)  # where the mean (0) sits in the box
        loc = low + width * torch.sigmoid(raw + torch.log(frac / (1 - frac)))
        return torch.minimum(torch.maximum(loc, low), high)  # round-off at a saturated sigmoid

    def loss(self, batch: dict) -> tuple[torch.Tensor, dict[str, float]]:
        """Batch mean of the Eq. 11 chunk NLL (normalized action units), and logging figures."""
        loc, scale = self(batch)
        target = self.normalizer.norm_action(batch[ACTION_KEY].float())
        if target.shape != loc.shape:
            raise ValueError(f"{ACTION_KEY} chunk must be {tuple(loc.shape)}, got {tuple(target.shape)}")
        low, high = self.normalizer.action_bounds()
        pad = batch.get(PAD_KEY)
        active = self.normalizer.action_active
        beta = self.config.nll_beta
        # beta-NLL (Seitzer et al. 2022): sigma^(2 beta), no gradient, evens out the 1/sigma^2 weighting of
        # plain NLL, under which precisely fitted joints drown the rest; beta = 0 is Eq. 11 exactly
        weight = scale[..., active].detach() ** (2 * beta) if beta > 0 else None
        nll = chunk_nll(target[..., active], loc[..., active], scale[..., active], low[active], high[active], pad,
                        weight=weight)
        valid = (~pad).sum() if pad is not None else torch.tensor(loc.shape[0] * loc.shape[1])
        with torch.no_grad():
            pred = self.normalizer.unnorm_action(torch.where(active, truncnorm_mode(loc, low, high),
                                                             torch.zeros_like(loc)))
            err = torch.linalg.norm(pred - batch[ACTION_KEY].float(), dim=-1)
            if pad is not None:
                err = err.masked_fill(pad, 0.0)
            l2 = err.sum() / valid.clamp(min=1)
            nll_d = nll.detach()
            figures = {"nll": float(nll_d.mean()), "nll_per_step": float(nll_d.sum() / valid.clamp(min=1)),
                       "l2_rad": float(l2)}
        return nll.mean(), figures

    @torch.no_grad()
    def predict_chunk(self, batch: dict, mode: str = "mode", generator: torch.Generator | None = None) -> torch.Tensor:
        """Absolute joint targets ``(B, H, action_dim)`` (rad, inside the joint limits).

        ``mode``: ``"mode"`` (loc clamped to the box; deterministic), ``"mean"`` or ``"sample"``.
        """
        loc, scale = self(batch)
        low, high = self.normalizer.action_bounds()
        if mode == "mode":
            a = truncnorm_mode(loc, low, high)
        elif mode == "mean":
            a = truncnorm_mean(loc, scale, low, high)
        elif mode == "sample":
            a = truncnorm_sample(loc, scale, low, high, generator)
        else:
            raise ValueError(f"predict_chunk: mode must be 'mode', 'mean' or 'sample', got {mode!r}")
        a = torch.where(self.normalizer.action_active, a, torch.zeros_like(a))  # fixed joints: the training value
        out = self.normalizer.unnorm_action(a)
        return torch.minimum(torch.maximum(out, self.normalizer.joint_low), self.normalizer.joint_high)
