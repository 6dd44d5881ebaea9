"""Wrist-fixed Eq. 3: analytic fingertip Jacobian, convergence onto reachable targets, limits, repair."""
import pytest
import torch

from synmandex_data.retarget.selfcollision import SelfCollisionModel
from synmandex_data.retarget.tiprefine import TipRefineConfig, TipRefiner, TipRefineError
from synmandex_envs.robots.kinematics import HandKinematics
from synmandex_envs.robots.spec import load_builtin


def _kin(name="xhand_right"):
    return HandKinematics(load_builtin(name), dtype=torch.float64)


def _rand_q(kin, n, seed=0):
    gen = torch.Generator().manual_seed(seed)
    return kin.lower + (kin.upper - kin.lower) * torch.rand(n, kin.num_dofs, generator=gen, dtype=torch.float64)


@pytest.mark.parametrize("name", ["xhand_right", "shadow_right"])
def test_analytic_jacobian_matches_finite_differences(name):
    kin = _kin(name)
    ref = TipRefiner(kin)
    q = _rand_q(kin, 3)
    _, jac = ref.tips_and_jacobian(q)
    h = 1e-6
    for j in range(kin.num_dofs):
        dq = torch.zeros_like(q)
        dq[:, j] = h
        num = (ref.tips_and_jacobian(q + dq)[0] - ref.tips_and_jacobian(q - dq)[0]).reshape(3, -1) / (2 * h)
        assert torch.allclose(jac[:, :, j], num, atol=1e-7)


def test_refine_reaches_reachable_targets_from_a_nearby_guess_within_limits():
    kin = _kin()
    ref = TipRefiner(kin, TipRefineConfig(iters=12, lambda_psi=0.0))
    q_true = _rand_q(kin, 16, seed=1)
    tips = ref.tips_and_jacobian(q_true)[0]
    guess = (q_true + 0.15 * torch.randn(q_true.shape, dtype=torch.float64,
                                         generator=torch.Generator().manual_seed(2)))
    err0 = (ref.tips_and_jacobian(ref._clamp(guess))[0] - tips).norm(dim=-1).mean()
    q = ref.refine(tips, guess)
    err = (ref.tips_and_jacobian(q)[0] - tips).norm(dim=-1)
    # Most tips land exactly; a few start where the projected LM stops at a joint limit short of them.
    assert float((err < 1e-4).float().mean()) > 0.8 and float(err.mean()) < 0.25 * float(err0)
    assert bool(((q >= kin.lower - 1e-9) & (q <= kin.upper + 1e-9)).all())


def test_unreachable_target_pulls_finger_to_the_limit_not_beyond():
    kin = _kin()
    ref = TipRefiner(kin, TipRefineConfig(iters=10, lambda_psi=0.0, repair_iters=0))
    q0 = _rand_q(kin, 1, seed=3)
    far = ref.tips_and_jacobian(q0)[0] * 5.0  # far outside the workspace
    q = ref.refine(far, q0)
    assert bool(((q >= kin.lower - 1e-9) & (q <= kin.upper + 1e-9)).all())
    assert float((ref.tips_and_jacobian(q)[0] - far).norm()) < float((ref.tips_and_jacobian(q0)[0] - far).norm())


def test_repair_reduces_self_penetration():
    kin = _kin()
    sc = SelfCollisionModel(kin)
    q = _rand_q(kin, 256, seed=4)
    deep = sc.max_depth(q) > 0.004
    assert bool(deep.any())  # random joints do cross fingers
    q, tips = q[deep][:8], TipRefiner(kin).tips_and_jacobian(q[deep][:8])[0]
    ref = TipRefiner(kin, TipRefineConfig(iters=0, repair_depth=0.0, repair_iters=10), sc)
    out = ref.refine(tips, q)  # targets = the colliding tips themselves: only L_self moves the joints
    assert float(sc.max_depth(out).mean()) < 0.5 * float(sc.max_depth(q).mean())


def test_bad_target_shape_is_named():
    kin = _kin()
    with pytest.raises(TipRefineError, match="targets must be"):
        TipRefiner(kin).refine(torch.zeros(2, 4, 3), torch.zeros(2, kin.num_dofs))
