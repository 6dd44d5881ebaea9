"""Diversity metrics of App. H.2 (Eq. 25-28) and the entropy of DexGraspNet on hand-checkable cases."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_data.metrics.config import DiversityConfig, MetricsConfigError
from synmandex_data.metrics.diversity import (DiversityError, dpp_distinctness, hmc, joint_entropy, pcd,
                                              plausibility_weights)


def test_joint_entropy_uniform_and_constant():
    lower, upper = np.zeros(2), np.ones(2)
    # Joint 0 spread evenly over 10 bins, joint 1 constant: (log 10 + 0) / 2.
    q = np.stack([(np.arange(100) + 0.5) / 100, np.full(100, 0.3)], axis=1)
    assert joint_entropy(q, lower, upper, bins=10) == pytest.approx(np.log(10) / 2)
    # Out-of-limit angles fall into the end bins instead of being dropped.
    assert joint_entropy(np.array([[-1.0, 0.3], [2.0, 0.3]]), lower, upper, bins=10) == pytest.approx(np.log(2) / 2)
    assert np.isnan(joint_entropy(np.zeros((0, 2)), lower, upper))
    with pytest.raises(DiversityError):
        joint_entropy(np.zeros((3, 3)), lower, upper)


def test_plausibility_weights():
    w = plausibility_weights(np.array([0.0, 1.0, -1.0]), np.array([0.0, 1.0, 1.0]), 0.0, 0.1, 0.0, 0.1)
    assert w[0] == pytest.approx(0.25)  # both at their thresholds: 1/2 * 1/2
    assert w[1] == pytest.approx(1.0, abs=1e-4) and w[2] == pytest.approx(0.0, abs=1e-4)
    gated = plausibility_weights(np.ones(3), np.ones(3), 0, 0.1, 0, 0.1, gate=np.array([True, False, True]))
    assert gated[1] == 0.0 and gated[0] > 0.99


def test_hmc_counts_anchors_near_plausible_grasps():
    anchors = np.array([[0.0, 0.0], [10.0, 0.0]])
    phi = np.array([[0.0, 0.0]])
    # One grasp at the first anchor: that anchor is covered (k = 1), the far one not at all.
    assert hmc(phi, np.ones(1), anchors, sigma_r=0.5) == pytest.approx(0.5)
    assert hmc(phi, np.zeros(1), anchors, sigma_r=0.5) == 0.0  # implausible grasps cover nothing
    # Two grasps of weight 0.5 at one anchor: 1 - (1 - 0.5)^2 = 0.75 coverage of it.
    assert hmc(np.zeros((2, 2)), np.full(2, 0.5), anchors[:1], sigma_r=0.5) == pytest.approx(0.75)
    # Distance enters through the Gaussian kernel.
    d = 0.3
    expected = np.exp(-d**2 / (2 * 0.5**2))
    assert hmc(np.array([[d, 0.0]]), np.ones(1), anchors[:1], 0.5) == pytest.approx(expected)


def test_dpp_rewards_distinct_plausible_grasps():
    far = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]])
    same = np.zeros((3, 2))
    w = np.ones(3)
    assert dpp_distinctness(far, w, 1.0) == pytest.approx(1.0)  # normalised: log 2 per distinct grasp
    assert dpp_distinctness(far, w, 1.0, normalize=False) == pytest.approx(np.log(2))
    # Identical grasps: K = 11^T, det(I + 3 * 11^T / 3 ...) = 1 + N, so (1/N) log(1 + N).
    assert dpp_distinctness(same, w, 1.0, normalize=False) == pytest.approx(np.log(4) / 3)
    assert dpp_distinctness(far, np.zeros(3), 1.0) == pytest.approx(0.0)
    assert dpp_distinctness(far, np.full(3, 0.5), 1.0, normalize=False) == pytest.approx(np.log(1.5))
    assert pcd(0.5, 0.4) == pytest.approx(0.2)
    with pytest.raises(DiversityError):
        dpp_distinctness(far, np.full(3, 2.0), 1.0)


def test_config_from_dict_rejects_unknown_keys_and_bad_values():
    cfg = DiversityConfig.from_dict({"sigma": 0.5, "weights": {"tau_q": 0.01}, "descriptor": {"contact_scale": 0.01}})
    assert cfg.sigma == 0.5 and cfg.weights.tau_q == 0.01 and cfg.descriptor.contact_scale == 0.01
    assert cfg.descriptor.group_weights["joints"] == 1.0
    with pytest.raises(MetricsConfigError, match="unknown"):
        DiversityConfig.from_dict({"sigmaa": 1.0})
    with pytest.raises(MetricsConfigError, match="unknown descriptor groups"):
        DiversityConfig.from_dict({"descriptor": {"group_weights": {"wrist": 1.0}}})
    with pytest.raises(MetricsConfigError):
        DiversityConfig.from_dict({"entropy_candidates": "some"})


def test_shipped_metrics_yaml_matches_the_dataclass():
    from synmandex_data.cli import load_config
    from synmandex_data.config import plain

    c = plain(load_config("diversity", []))
    cfg = DiversityConfig.from_dict(c["metrics"])
    assert cfg.to_dict()["weights"]["gate_failures"] == DiversityConfig().weights.gate_failures
    assert DiversityConfig.from_dict(cfg.to_dict()) == cfg
