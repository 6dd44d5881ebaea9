"""Phase plans: lengths, boundaries, the untouched arm, squeeze direction, limits, config checks."""
import numpy as np
import pytest

from synmandex_data.dataset.schema import Phase
from synmandex_data.execute.phases import PhaseConfig, PhaseError, build_plan, hand_slices, squeeze_target


def _inputs(rng):
    home = rng.uniform(-0.5, 0.5, 36)
    pre, grasp, lift = home.copy(), home.copy(), home.copy()
    arm, hand = hand_slices("right")
    pre[arm] += 0.2
    grasp[arm] += 0.3
    grasp[hand] = 0.8
    lift[arm] += 0.5
    lift[hand] = grasp[hand]
    limits = np.stack([np.full(36, -1.0), np.full(36, 1.0)], 1)
    approach = np.linspace(home, pre, 10)
    return home, approach, pre, grasp, lift, limits


def test_plan_phases_follow_the_config_and_the_left_side_stays_home():
    rng = np.random.default_rng(0)
    home, approach, pre, grasp, lift, limits = _inputs(rng)
    cfg = PhaseConfig(pregrasp_steps=5, close_steps=7, squeeze_steps=3, lift_steps=9, hold_steps=4, squeeze_delta=0.1)
    open_hand = np.zeros(12)
    plan = build_plan(home=home, approach_path=approach, pregrasp=pre, grasp=grasp, lift=lift, sides=["right"],
                      open_hands={"right": open_hand}, limits=limits, cfg=cfg)
    b = plan.boundaries
    assert b["approach"] == 0 and b["pregrasp"] == 9
    assert [b["close"] - b["pregrasp"], b["squeeze"] - b["close"], b["lift"] - b["squeeze"],
            b["hold"] - b["lift"], len(plan) - b["hold"]] == [5, 7, 3, 9, 4]
    for name, start in b.items():
        assert plan.phase[start] == Phase[name.upper()]
    np.testing.assert_allclose(plan.actions[:, :18], np.repeat(home[None, :18], len(plan), 0), atol=1e-6)
    arm, hand = hand_slices("right")
    np.testing.assert_allclose(plan.actions[b["pregrasp"] - 1], pre, atol=1e-6)   # approach ends at the pre-grasp
    np.testing.assert_allclose(plan.actions[b["squeeze"] - 1], grasp, atol=1e-6)  # close ends at the grasp
    np.testing.assert_allclose(plan.actions[-1, hand], 0.9, atol=1e-6)            # squeezed 0.1 past 0.8
    np.testing.assert_allclose(plan.actions[-1, arm], lift[arm], atol=1e-6)


def test_squeeze_goes_past_the_grasp_away_from_open_and_is_clipped():
    grasp, open_ = np.array([0.5, -0.5, 0.95]), np.array([0.0, 0.0, 0.0])
    out = squeeze_target(grasp, open_, 0.2, np.full(3, -1.0), np.full(3, 1.0))
    np.testing.assert_allclose(out, [0.7, -0.7, 1.0])


def test_plan_rejects_bad_configurations():
    rng = np.random.default_rng(1)
    home, approach, pre, grasp, lift, limits = _inputs(rng)
    with pytest.raises(PhaseError, match="grasp"):
        build_plan(home=home, approach_path=approach, pregrasp=pre, grasp=np.full(36, np.nan), lift=lift,
                   sides=["right"], open_hands={"right": np.zeros(12)}, limits=limits, cfg=PhaseConfig())
    with pytest.raises(PhaseError, match="unknown"):
        PhaseConfig.from_dict({"close_step": 3})
    with pytest.raises(PhaseError, match="close_steps"):
        PhaseConfig.from_dict({"close_steps": 0})


def test_pregrasp_offsets_retry_farther_back_at_the_configured_speed():
    cfg = PhaseConfig(pregrasp_offset=0.06, pregrasp_offset_max=0.12, pregrasp_offset_step=0.03, pregrasp_steps=16)
    np.testing.assert_allclose(cfg.pregrasp_offsets(), [0.06, 0.09, 0.12])
    assert [cfg.pregrasp_steps_for(o) for o in cfg.pregrasp_offsets()] == [16, 24, 32]
    assert PhaseConfig().pregrasp_offsets() == [0.06]
    with pytest.raises(PhaseError, match="pregrasp_offset_max"):
        PhaseConfig.from_dict({"pregrasp_offset": 0.06, "pregrasp_offset_max": 0.03})
