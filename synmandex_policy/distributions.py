"""Truncated normal over joint-limit boxes (paper Eq. 10) and the chunk NLL of Eq. 11.

Everything works in standardized coordinates ``z = (x - loc) / scale`` with the bounds
``alpha = (low - loc) / scale`` and ``beta = (high - loc) / scale``:

    log TN(x) = log phi(z) - log(scale) - log(Phi(beta) - Phi(alpha))

The normalizing mass ``Phi(beta) - Phi(alpha)`` underflows in float32 (and loses all digits through
``1 - Phi``) when ``loc`` lies several sigma outside ``[low, high]``. :func:`log_normal_mass` keeps it
in log space with ``torch.special.log_ndtr`` on the tail that has the digits (both bounds above zero
are mirrored to the left tail) and a ``log1mexp`` that stays accurate when the two CDF values are
close, so the log-density is finite and correct to float precision even 10+ sigma outside the box.
"""
from __future__ import annotations

import math

import torch

LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)
"""log(sqrt(2 pi)), the standard normal's log normalizer."""
TAIL_Z = 30.0
"""beyond this many sigma the sampler uses the exponential tail form"""


def log1mexp(x: torch.Tensor) -> torch.Tensor:
    """``log(1 - exp(x))`` for ``x <= 0``, accurate near 0 and for large ``-x`` (Maechler's split at -ln 2)."""
    x = torch.clamp(x, max=0.0)
    # for x near 0, 1 - exp(x) is computed exactly by -expm1(x); far below, log1p(-exp(x)) keeps its digits
    near = x > -math.log(2.0)
    safe_near = torch.where(near, x, torch.full_like(x, -1.0))
    safe_far = torch.where(near, torch.full_like(x, -1.0), x)
    return torch.where(near, torch.log(-torch.expm1(safe_near)), torch.log1p(-torch.exp(safe_far)))


def log_normal_mass(alpha: torch.Tensor, beta: torch.Tensor) -> torch.Tensor:
    """``log(Phi(beta) - Phi(alpha))`` for standardized bounds ``alpha < beta``, stable in both tails.

    When both bounds are positive the mass equals ``Phi(-alpha) - Phi(-beta)`` (mirror), so the
    larger CDF value is always ``Phi(b)`` with ``b <= |...|`` on the accurate (left/central) side.
    """
    mirror = alpha > 0
    a = torch.where(mirror, -beta, alpha)
    b = torch.where(mirror, -alpha, beta)
    log_b = torch.special.log_ndtr(b)
    log_a = torch.special.log_ndtr(a)
    return log_b + log1mexp(log_a - log_b)


def truncnorm_log_prob(x: torch.Tensor, loc: torch.Tensor, scale: torch.Tensor, low: torch.Tensor,
                       high: torch.Tensor) -> torch.Tensor:
    """Elementwise log-density of ``TN(loc, scale, [low, high])`` at ``x`` (``-inf`` outside the box).

    All arguments broadcast; units are whatever ``x`` uses (rad for joint targets). ``scale > 0``.
    """
    z = (x - loc) / scale
    alpha = (low - loc) / scale
    beta = (high - loc) / scale
    logp = -0.5 * z * z - LOG_SQRT_2PI - torch.log(scale) - log_normal_mass(alpha, beta)
    inside = (x >= low) & (x <= high)
    return torch.where(inside, logp, torch.full_like(logp, -math.inf))


def truncnorm_mean(loc: torch.Tensor, scale: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    """Mean of ``TN(loc, scale, [low, high])``: ``loc + scale (phi(alpha) - phi(beta)) / Z``, in log space.

    Clamped into ``[low, high]`` (it always lies there; the clamp removes round-off at the edges).
    """
    alpha = (low - loc) / scale
    beta = (high - loc) / scale
    log_z = log_normal_mass(alpha, beta)
    log_pa = -0.5 * alpha * alpha - LOG_SQRT_2PI
    log_pb = -0.5 * beta * beta - LOG_SQRT_2PI
    ratio = torch.exp(log_pa - log_z) - torch.exp(log_pb - log_z)
    mean = loc + scale * ratio
    return torch.minimum(torch.maximum(mean, low), high)


def truncnorm_mode(loc: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    """Mode of ``TN(loc, scale, [low, high])``: ``loc`` clamped into the box."""
    return torch.minimum(torch.maximum(loc, low), high)


def truncnorm_sample(loc: torch.Tensor, scale: torch.Tensor, low: torch.Tensor, high: torch.Tensor,
                     generator: torch.Generator | None = None) -> torch.Tensor:
    """Samples of ``TN(loc, scale, [low, high])`` by inverse CDF in log space (float64 inside).

    Mirrored like :func:`log_normal_mass` so the box is never in the right tail. Where even the nearer
    bound lies more than ``TAIL_Z`` sigma out, the density is an exponential of rate ``|b|`` away from
    that bound to relative accuracy ``1/b^2``, sampled in closed form (``ndtri`` cannot invert there).
    """
    dtype = loc.dtype
    loc64, scale64 = loc.double(), scale.double()
    alpha = ((low - loc) / scale).double().expand_as(loc64)
    beta = ((high - loc) / scale).double().expand_as(loc64)
    mirror = alpha > 0
    a = torch.where(mirror, -beta, alpha)
    b = torch.where(mirror, -alpha, beta)
    u = torch.rand(loc64.shape, dtype=torch.float64, device=loc.device, generator=generator)
    log_a, log_b = torch.special.log_ndtr(a), torch.special.log_ndtr(b)
    # log(Phi(a) + u (Phi(b) - Phi(a))) = log Phi(b) + log(u + (1 - u) Phi(a) / Phi(b))
    log_p = log_b + torch.log(u + (1 - u) * torch.exp(log_a - log_b))
    z_exact = torch.special.ndtri(torch.exp(torch.clamp(log_p, min=-700.0)))
    rate = torch.clamp(-b, min=1.0)
    z_tail = b + torch.log1p(-u * -torch.expm1(-rate * (b - a))) / rate
    z = torch.where(b < -TAIL_Z, z_tail, z_exact)
    z = torch.minimum(torch.maximum(z, a), b)
    z = torch.where(mirror, -z, z)
    x = loc64 + scale64 * z
    return torch.minimum(torch.maximum(x, low.double()), high.double()).to(dtype)


def chunk_nll(actions: torch.Tensor, loc: torch.Tensor, scale: torch.Tensor, low: torch.Tensor,
              high: torch.Tensor, is_pad: torch.Tensor | None = None, clamp_targets: bool = True,
              weight: torch.Tensor | None = None) -> torch.Tensor:
    """Eq. 11 per sample: ``-sum_tau sum_j log TN(a_{t+tau, j})`` over the chunk's valid steps, shape ``(B,)``.

    ``actions``, ``loc``, ``scale``: ``(B, H, D)``; ``low``/``high``: ``(D,)``; ``is_pad``: ``(B, H)``
    bool, True where the chunk ran past the episode end (those steps contribute nothing).
    ``clamp_targets`` moves targets that sit a round-off outside the limits onto them (a demo target
    exactly at a limit must not give ``+inf``). ``weight`` (broadcast to ``(B, H, D)``) multiplies each
    element's log-density (e.g. beta-NLL weights); None is Eq. 11 as written. Computed in float32 or
    wider, even under autocast.
    """
    if actions.shape != loc.shape or loc.shape != scale.shape:
        raise ValueError(f"chunk_nll: actions {tuple(actions.shape)}, loc {tuple(loc.shape)} and scale "
                         f"{tuple(scale.shape)} must match")
    dtype = torch.promote_types(loc.dtype, torch.float32)
    actions, loc, scale = actions.to(dtype), loc.to(dtype), scale.to(dtype)
    low, high = low.to(dtype), high.to(dtype)
    if clamp_targets:
        actions = torch.minimum(torch.maximum(actions, low), high)
    logp = truncnorm_log_prob(actions, loc, scale, low, high)
    if weight is not None:
        logp = logp * weight.to(dtype)
    logp = logp.sum(dim=-1)  # (B, H)
    if is_pad is not None:
        if is_pad.shape != logp.shape:
            raise ValueError(f"chunk_nll: is_pad {tuple(is_pad.shape)} must be (B, H) = {tuple(logp.shape)}")
        logp = torch.where(is_pad, torch.zeros_like(logp), logp)
    return -logp.sum(dim=-1)
