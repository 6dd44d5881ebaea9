"""Truncated normal of Eq. 10 / NLL of Eq. 11 against scipy.stats.truncnorm, far outside the bounds too."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy.stats import truncnorm

from synmandex_policy.distributions import (chunk_nll, log_normal_mass, truncnorm_log_prob, truncnorm_mean,
                                            truncnorm_mode, truncnorm_sample)

LOW, HIGH = -1.0, 0.5


def grid():
    """(x, loc, scale) over a grid whose loc reaches 6-10 sigma (and more) outside [LOW, HIGH]."""
    rows = []
    for scale in (0.02, 0.1, 0.3, 1.0, 2.5):
        for k in (-10.0, -8.0, -6.0, -3.0, -0.5):
            rows.append((LOW + k * scale, scale))
        for k in (0.5, 3.0, 6.0, 8.0, 10.0):
            rows.append((HIGH + k * scale, scale))
        rows += [(-0.25, scale), (LOW, scale), (HIGH, scale)]
    xs = np.linspace(LOW, HIGH, 9)
    return [(x, loc, s) for loc, s in rows for x in xs]


def scipy_logpdf(x, loc, scale):
    return truncnorm.logpdf(x, (LOW - loc) / scale, (HIGH - loc) / scale, loc=loc, scale=scale)


def test_log_prob_matches_scipy_float64():
    x, loc, scale = map(np.array, zip(*grid()))
    ref = scipy_logpdf(x, loc, scale)
    got = truncnorm_log_prob(*(torch.tensor(v) for v in (x, loc, scale)), torch.tensor(LOW), torch.tensor(HIGH))
    assert np.all(np.isfinite(ref))
    np.testing.assert_allclose(got.numpy(), ref, rtol=1e-9, atol=1e-9)


def test_log_prob_matches_scipy_float32_to_float_precision():
    x, loc, scale = map(np.array, zip(*grid()))
    ref = scipy_logpdf(x, loc, scale)
    f = lambda v: torch.tensor(v, dtype=torch.float32)  # noqa: E731
    got = truncnorm_log_prob(f(x), f(loc), f(scale), f(LOW), f(HIGH)).double().numpy()
    # float32 keeps ~7 digits of the two O(z^2) terms that cancel: tolerance scales with z^2
    z2 = ((np.abs(loc) + 2) / scale) ** 2
    assert np.all(np.abs(got - ref) <= 1e-4 + 2e-7 * z2), np.max(np.abs(got - ref) / (1e-4 + 2e-7 * z2))


def test_torchrl_fails_where_ours_holds():
    """The reason this module exists: torchrl's TruncatedNormal is off by nats 6 sigma out; ours is not."""
    from torchrl.modules import TruncatedNormal

    loc, scale, x = HIGH + 6 * 0.1, 0.1, 0.45
    ref = scipy_logpdf(x, loc, scale)
    t = lambda v: torch.tensor([v], dtype=torch.float64)  # noqa: E731
    ours = truncnorm_log_prob(t(x), t(loc), t(scale), t(LOW), t(HIGH))
    assert abs(float(ours) - ref) < 1e-8
    theirs = TruncatedNormal(t(loc).float(), t(scale).float(), low=LOW, high=HIGH).log_prob(t(x).float())
    assert abs(float(theirs) - ref) > 1.0


def test_outside_box_is_minus_inf_and_gradients_finite_far_out():
    lo, hi = torch.tensor(LOW), torch.tensor(HIGH)
    assert truncnorm_log_prob(torch.tensor(0.6), torch.tensor(0.0), torch.tensor(1.0), lo, hi) == -math.inf
    lo, hi = lo.double(), hi.double()
    loc = torch.tensor([LOW - 10.0, HIGH + 10.0, 0.0], dtype=torch.float64, requires_grad=True)
    scale = torch.tensor([1.0, 1.0, 0.05], dtype=torch.float64, requires_grad=True)
    x = torch.tensor([LOW + 0.01, HIGH - 0.01, HIGH - 0.02], dtype=torch.float64)
    lp = truncnorm_log_prob(x, loc, scale, lo, hi)
    lp.sum().backward()
    assert torch.isfinite(lp).all() and torch.isfinite(loc.grad).all() and torch.isfinite(scale.grad).all()
    # gradients agree with central differences of scipy's logpdf (float64)
    eps = 1e-6
    for i in range(3):
        l0, s0, x0 = float(loc[i].detach()), float(scale[i].detach()), float(x[i])
        num_loc = (scipy_logpdf(x0, l0 + eps, s0) - scipy_logpdf(x0, l0 - eps, s0)) / (2 * eps)
        num_scale = (scipy_logpdf(x0, l0, s0 + eps) - scipy_logpdf(x0, l0, s0 - eps)) / (2 * eps)
        assert abs(float(loc.grad[i]) - num_loc) < 1e-3 * max(1.0, abs(num_loc)), (i, float(loc.grad[i]), num_loc)
        assert abs(float(scale.grad[i]) - num_scale) < 1e-3 * max(1.0, abs(num_scale)), (i, num_scale)


def test_log_normal_mass_both_tails():
    a = torch.tensor([-40.0, 20.0, -1.0, 5.0], dtype=torch.float64)
    b = torch.tensor([-39.0, 21.0, 1.0, 5.0 + 1e-6], dtype=torch.float64)
    from scipy.special import log_ndtr
    # log(Phi(b) - Phi(a)) = log Phi(b) + log(1 - exp(log Phi(a) - log Phi(b))); right tail mirrored
    ref = [log_ndtr(-39.0) + np.log(-np.expm1(log_ndtr(-40.0) - log_ndtr(-39.0))),
           log_ndtr(-20.0) + np.log(-np.expm1(log_ndtr(-21.0) - log_ndtr(-20.0))),
           np.log(0.682689492137086), None]
    got = log_normal_mass(a, b).numpy()
    np.testing.assert_allclose(got[:3], ref[:3], rtol=1e-10)
    # a narrow box: mass ~ width * phi(5)
    np.testing.assert_allclose(got[3], np.log(1e-6) - 12.5 - 0.5 * np.log(2 * np.pi), rtol=1e-5)


def test_mean_mode_sample_match_scipy():
    loc = torch.tensor([-1.3, 0.0, 1.5], dtype=torch.float64)
    scale = torch.tensor([0.2, 0.4, 0.1], dtype=torch.float64)
    lo, hi = torch.tensor(LOW, dtype=torch.float64), torch.tensor(HIGH, dtype=torch.float64)
    ref_mean = truncnorm.mean((LOW - loc.numpy()) / scale.numpy(), (HIGH - loc.numpy()) / scale.numpy(),
                              loc=loc.numpy(), scale=scale.numpy())
    np.testing.assert_allclose(truncnorm_mean(loc, scale, lo, hi).numpy(), ref_mean, rtol=1e-8)
    np.testing.assert_allclose(truncnorm_mode(loc, lo, hi).numpy(), [LOW, 0.0, HIGH])
    g = torch.Generator().manual_seed(0)
    draws = truncnorm_sample(loc.expand(20000, 3), scale.expand(20000, 3), lo, hi, generator=g)
    assert float(draws.min()) >= LOW and float(draws.max()) <= HIGH
    np.testing.assert_allclose(draws.mean(0).numpy(), ref_mean, atol=0.01)
    # boxes 50 sigma out on either side (the exponential tail form): mean of the draws vs scipy's mean
    far_loc = torch.tensor([LOW - 50 * 0.1, HIGH + 50 * 0.1], dtype=torch.float64)
    far_scale = torch.tensor([0.1, 0.1], dtype=torch.float64)
    far = truncnorm_sample(far_loc.expand(20000, 2), far_scale.expand(20000, 2), lo, hi, generator=g)
    ref_far = truncnorm.mean((LOW - far_loc.numpy()) / 0.1, (HIGH - far_loc.numpy()) / 0.1, loc=far_loc.numpy(),
                             scale=0.1)
    np.testing.assert_allclose(far.mean(0).numpy(), ref_far, atol=2e-4)


def test_chunk_nll_sums_valid_steps_only():
    torch.manual_seed(0)
    b, h, d = 3, 4, 5
    loc, scale = torch.randn(b, h, d) * 0.3, torch.rand(b, h, d) + 0.2
    a = torch.rand(b, h, d) * 1.4 - 0.95
    low, high = torch.full((d,), LOW), torch.full((d,), HIGH)
    pad = torch.tensor([[False] * 4, [False, False, True, True], [False, True, True, True]])
    nll = chunk_nll(a, loc, scale, low, high, pad)
    per = -truncnorm_log_prob(a, loc, scale, low, high).sum(-1)
    expected = torch.stack([per[0].sum(), per[1, :2].sum(), per[2, :1].sum()])
    torch.testing.assert_close(nll, expected)
    # padded steps may hold anything (even values outside the box): they must not matter
    a2 = a.clone()
    a2[pad] = 99.0
    torch.testing.assert_close(chunk_nll(a2, loc, scale, low, high, pad, clamp_targets=False), expected)
    with pytest.raises(ValueError, match="is_pad"):
        chunk_nll(a, loc, scale, low, high, pad[:, :2])
