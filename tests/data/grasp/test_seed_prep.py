"""Seed preparation before refinement (init_seeds): fingers opened, wrist slid along the palm normal."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.grasp.energies import HandModel, ObjectGeometry
from synmandex_data.grasp.init import (InitError, RandomInitConfig, SeedPrepConfig, prepare_seed_pose, prepare_seeds,
                                       random_wrist_poses)
from synmandex_envs.robots.spec import load_builtin

R = 0.04  # = SPHERE_RADIUS of the sphere_on_table fixture (conftest.py)


@pytest.fixture(scope="module")
def scene(sphere_on_table):
    """The sphere floating (no table): every seed direction can reach the stand-off band."""
    mesh, sdf, _ = sphere_on_table
    return mesh, ObjectGeometry.from_mesh(mesh, sdf, None, n_points=64)


@pytest.fixture(scope="module")
def table_scene(sphere_on_table):
    mesh, sdf, rest = sphere_on_table
    return mesh, ObjectGeometry.from_mesh(mesh, sdf, rest, n_points=64)


@pytest.fixture(scope="module")
def hand():
    return HandModel(load_builtin("xhand_right"))


def _palm(m, root):
    return (root[:, :3, :3] @ m.palm_center) + root[:, :3, 3], root[:, :3, :3] @ m.palm_normal


def _seeds(scene, hand, dist: float, n: int = 16):
    mesh, obj = scene
    cfg = RandomInitConfig(distance_min=dist, distance_max=dist, jitter_deg=0.0, joint_noise=0.0)
    root, q = random_wrist_poses(hand, mesh, obj, n, cfg, np.random.default_rng(1))
    return root, q


@pytest.mark.parametrize("start", [-0.015, 0.09])  # palm 15 mm inside the sphere / 90 mm away
def test_prep_puts_the_palm_at_the_stand_off_along_the_same_approach(scene, hand, start):
    _, obj = scene
    root, q = _seeds(scene, hand, start)
    closed = q + 0.5 * (hand.upper - q)
    cfg = SeedPrepConfig(enabled=True, open=1.0, distance_min=0.02, distance_max=0.05, max_shift=0.12,
                         shift_samples=121)
    root2, q2 = prepare_seed_pose(hand, obj, root, closed, cfg)
    p0, n0 = _palm(hand, root)
    p1, n1 = _palm(hand, root2)
    torch.testing.assert_close(root2[:, :3, :3], root[:, :3, :3])  # orientation (approach, roll) kept
    move = p1 - p0
    # the wrist only slides along the palm normal
    along = (move * n0).sum(-1, keepdim=True)
    assert float((move - along * n0).norm(dim=-1).max()) < 1e-5
    d = obj.sdf.distance(p1)
    assert float(d.min()) >= 0.02 - 1e-3 and float(d.max()) <= 0.05 + 1e-3
    torch.testing.assert_close(q2, hand.open_pose.expand_as(q2).clamp(hand.lower, hand.upper))
    spheres = hand.geometry(root2, q2)["spheres"]
    assert float((obj.sdf.distance(spheres) - hand.radii).min()) >= -1e-3  # no sphere inside the object


def test_prep_never_leaves_a_clearable_hand_in_the_table(table_scene, hand):
    mesh, obj = table_scene
    cfg = RandomInitConfig(distance_min=-0.01, distance_max=-0.01, jitter_deg=30.0, joint_noise=0.0)
    root, q = random_wrist_poses(hand, mesh, obj, 32, cfg, np.random.default_rng(2))
    root2, q2 = prepare_seed_pose(hand, obj, root, q, SeedPrepConfig(enabled=True, max_shift=0.12, shift_samples=121))
    spheres = hand.geometry(root2, q2)["spheres"]
    gap = torch.minimum((obj.sdf.distance(spheres) - hand.radii).min(-1).values,
                        (obj.height(spheres) - hand.radii).min(-1).values)
    assert float(gap.min()) >= -1e-3


def test_prep_keeps_a_seed_already_at_the_stand_off_and_half_opens(scene, hand):
    _, obj = scene
    root, q = _seeds(scene, hand, 0.035, n=4)
    q_half = q + 0.4 * (hand.upper - q)
    root2, q2 = prepare_seed_pose(hand, obj, root, q_half, SeedPrepConfig(enabled=True, open=0.5))
    torch.testing.assert_close(root2, root, atol=2e-3, rtol=0)  # smallest shift: (almost) none
    torch.testing.assert_close(q2, q_half + 0.5 * (hand.open_pose - q_half))


def test_disabled_prep_returns_the_seeds_and_bad_config_raises(scene, hand):
    _, obj = scene
    root, q = _seeds(scene, hand, 0.0, n=2)
    init = {"right": (root, q)}
    assert prepare_seeds(init, {"right": hand}, obj, SeedPrepConfig(enabled=False)) is init
    assert prepare_seeds(init, {"right": hand}, obj, None) is init
    with pytest.raises(InitError, match="open"):
        SeedPrepConfig(open=1.5)
    with pytest.raises(InitError, match="distance_min"):
        SeedPrepConfig(distance_min=0.06, distance_max=0.05)
