"""Readouts from point tokens to ``H`` action latents.

:class:`ActionQueryReadout` (paper App. J.1): ``H`` learnable query tokens appended after the point
tokens in one transformer whose attention mask is one-way: point tokens attend only to point tokens,
query tokens attend to everything. Queries read the points; the points never read the queries, so
the point features (and anything computed from them) do not depend on the queries.

:class:`PooledReadout` (the ``pooled`` ablation): max-pool the point tokens to one global feature (with the
joint-state feature concatenated when the policy uses it) and map it through an MLP to the ``H`` latents
(no queries, no attention).
"""
from __future__ import annotations

import torch
from torch import nn


def one_way_mask(num_points: int, num_queries: int, device: torch.device | None = None) -> torch.Tensor:
    """Boolean attention mask ``(P+Q, P+Q)``, True = blocked: rows are readers, columns are read tokens.

    Point rows (first ``P``) may not read query columns; query rows read all tokens.
    """
    total = num_points + num_queries
    mask = torch.zeros(total, total, dtype=torch.bool, device=device)
    mask[:num_points, num_points:] = True
    return mask


class ActionQueryReadout(nn.Module):
    """Point tokens ``(B, P, d)`` -> action latents ``(B, H, d)`` through ``H`` learnable queries."""

    def __init__(self, d_model: int, horizon: int, num_layers: int = 2, num_heads: int = 4,
                 ff_mult: int = 4, dropout: float = 0.0):
        super().__init__()
        if d_model % num_heads:
            raise ValueError(f"d_model {d_model} must be divisible by num_heads {num_heads}")
        self.horizon = horizon
        self.queries = nn.Parameter(torch.randn(horizon, d_model) * 0.02)
        layer = nn.TransformerEncoderLayer(d_model, num_heads, dim_feedforward=ff_mult * d_model, dropout=dropout,
                                           batch_first=True, norm_first=True, activation="gelu")
        self.blocks = nn.TransformerEncoder(layer, num_layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(d_model)

    def forward(self, tokens: torch.Tensor, return_all: bool = False,
                query_bias: torch.Tensor | None = None) -> torch.Tensor:
        """``tokens (B, P, d)`` -> ``(B, H, d)`` latents (or all ``(B, P+H, d)`` outputs when ``return_all``).
        ``query_bias (B, d)``: added to every query (e.g. the joint-state feature)."""
        b, p, _ = tokens.shape
        queries = self.queries.unsqueeze(0).expand(b, -1, -1).to(tokens.dtype)
        if query_bias is not None:
            queries = queries + query_bias.unsqueeze(1).to(tokens.dtype)
        x = torch.cat([tokens, queries], dim=1)
        out = self.norm(self.blocks(x, mask=one_way_mask(p, self.horizon, tokens.device)))
        return out if return_all else out[:, p:]


class PooledReadout(nn.Module):
    """Point tokens ``(B, P, d)`` -> max-pooled ``(B, d)`` -> MLP -> ``(B, H, d)`` latents."""

    def __init__(self, d_model: int, horizon: int, hidden: int = 512, extra_dim: int = 0):
        super().__init__()
        self.horizon = horizon
        self.d_model = d_model
        self.extra_dim = extra_dim
        width = d_model + extra_dim
        self.mlp = nn.Sequential(nn.LayerNorm(width), nn.Linear(width, hidden), nn.GELU(),
                                 nn.Linear(hidden, hidden), nn.GELU(), nn.Linear(hidden, horizon * d_model))
        self.norm = nn.LayerNorm(d_model)

    def forward(self, tokens: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        """``tokens (B, P, d)`` (and ``extra (B, extra_dim)``, e.g. the joint-state feature, concatenated to the
        pooled feature) -> ``(B, H, d)``."""
        pooled = tokens.amax(dim=1)
        if (extra is None) != (self.extra_dim == 0):
            raise ValueError(f"PooledReadout built with extra_dim={self.extra_dim} got extra="
                             f"{None if extra is None else tuple(extra.shape)}")
        if extra is not None:
            pooled = torch.cat([pooled, extra.to(pooled.dtype)], dim=-1)
        return self.norm(self.mlp(pooled).view(-1, self.horizon, self.d_model))
