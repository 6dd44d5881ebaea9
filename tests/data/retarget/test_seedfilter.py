"""Robot-side seed filter (retarget.seed_filter): penetration / table checked, repaired, passing first."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.grasp.energies import HandModel, ObjectGeometry
from synmandex_data.grasp.init import RandomInitConfig, random_wrist_poses, tensors_to_seeds
from synmandex_data.retarget.seedfilter import (SeedFilterConfig, SeedFilterError, draw_count, filter_seeds,
                                                hand_violations, repair_hands)
from synmandex_envs.robots.spec import load_builtin

R = 0.04  # = SPHERE_RADIUS of the sphere_on_table fixture (tests/data/conftest.py)


@pytest.fixture(scope="module")
def floating(sphere_on_table):
    mesh, sdf, _ = sphere_on_table
    return mesh, ObjectGeometry.from_mesh(mesh, sdf, None, n_points=64)


@pytest.fixture(scope="module")
def on_table(sphere_on_table):
    mesh, sdf, rest = sphere_on_table
    return mesh, ObjectGeometry.from_mesh(mesh, sdf, rest, n_points=64)


@pytest.fixture(scope="module")
def hand():
    return HandModel(load_builtin("xhand_right"))


def _poses(scene, hand, dist: float, n: int = 12, seed: int = 1):
    """Wrist poses with the palm centre ``dist`` m from the sphere (negative: inside), open joints."""
    mesh, obj = scene
    cfg = RandomInitConfig(distance_min=dist, distance_max=dist, jitter_deg=0.0, joint_noise=0.0)
    return random_wrist_poses(hand, mesh, obj, n, cfg, np.random.default_rng(seed))


def test_penetrating_hands_back_off_along_the_approach_just_enough(floating, hand):
    _, obj = floating
    root, q = _poses(floating, hand, -0.015)
    cfg = SeedFilterConfig(max_penetration=0.002, max_backoff=0.08, max_lift=0.0, steps=33)
    depth, _ = hand_violations(hand, obj, root, q)
    assert float(depth.min()) > 0.002  # every hand starts deeper than the threshold
    new, shift, left = repair_hands(hand, obj, root, q, cfg)
    d2, _ = hand_violations(hand, obj, new, q)
    assert bool((d2 <= 0.002 + 1e-6).all()) and bool((left <= 0).all())
    torch.testing.assert_close(new[:, :3, :3], root[:, :3, :3])  # orientation kept
    back = -(root[:, :3, :3] @ hand.palm_normal)
    along = (shift * back).sum(-1)
    assert float((shift - along[:, None] * back).norm(dim=-1).max()) < 1e-6  # only along the reversed palm normal
    assert bool((along > 0).all())
    # smallest: one grid step less does not pass
    step = cfg.max_backoff / (cfg.steps - 1)
    less = root.clone()
    less[:, :3, 3] = root[:, :3, 3] + (along - step)[:, None] * back
    d3, _ = hand_violations(hand, obj, less, q)
    assert bool((d3 > 0.002).all())


def test_hands_under_the_table_are_lifted_and_clear_ones_stay(on_table, hand):
    _, obj = on_table
    root, q = _poses(on_table, hand, 0.03)
    _, below0 = hand_violations(hand, obj, root, q)
    clear = below0 <= 0
    low = root.clone()
    low[:, 2, 3] -= 0.03  # push every hand 30 mm down: some go under the table
    depth, below = hand_violations(hand, obj, low, q)
    under = below > 0
    assert bool(under.any())
    cfg = SeedFilterConfig(max_penetration=0.002, table_clearance=0.0, max_backoff=0.06, max_lift=0.06, steps=25)
    new, shift, left = repair_hands(hand, obj, low, q, cfg)
    d2, b2 = hand_violations(hand, obj, new, q)
    ok = left <= 0
    assert bool(ok[under & clear].all())  # those 30 mm lower than a clear pose can be lifted back
    assert bool((b2[ok] <= 1e-6).all()) and bool((d2[ok] <= 0.002 + 1e-6).all())
    passing = (depth <= 0.002) & (below <= 0)
    torch.testing.assert_close(new[passing], low[passing])  # a passing hand is not moved
    assert float(shift[under & ok][:, 2].min()) > 0  # a lifted hand moved up (table normal is +z)


def test_filter_keeps_passing_seeds_first_in_order_and_repaired_ones_moved(floating, hand):
    _, obj = floating
    out_r, out_q = _poses(floating, hand, 0.04, n=4, seed=2)  # clear
    in_r, in_q = _poses(floating, hand, -0.015, n=4, seed=3)  # 15 mm inside: repairable
    deep_r, deep_q = _poses(floating, hand, -0.035, n=2, seed=4)  # palm 5 mm from the centre: not within 30 mm
    order = [0, 4, 8, 1, 5, 9, 2, 6, 3, 7]  # interleaved: clear, inside, deep, ...
    roots = torch.cat([out_r, in_r, deep_r])[order]
    qs = torch.cat([out_q, in_q, deep_q])[order]
    seeds = tensors_to_seeds({"right": (roots, qs)}, {"right": hand}, "sphere", "human_prior", 0)
    cfg = SeedFilterConfig(max_penetration=0.002, max_backoff=0.03, max_lift=0.0, steps=31)
    d, _ = hand_violations(hand, obj, roots, qs)
    new, _, left = repair_hands(hand, obj, roots, qs, cfg)
    passes = (left <= 0).numpy()
    assert passes.sum() >= 4 and not passes.all()
    res = filter_seeds(seeds, {"right": hand}, obj, cfg, n=len(seeds))
    k = int(passes.sum())
    given = (d <= 0.002).numpy()
    assert 0 < given.sum() < k
    # passing as given first, then repaired, each in their order; then the failing ones
    assert res.order[:k].tolist() == np.flatnonzero(given).tolist() + np.flatnonzero(passes & ~given).tolist()
    assert sorted(res.order.tolist()) == list(range(len(seeds)))
    for j, i in enumerate(res.order):
        np.testing.assert_allclose(res.seeds[j].poses[0].position, new[i, :3, 3].double().numpy(), atol=1e-6)
        np.testing.assert_allclose(res.seeds[j].poses[0].joints, seeds[i].poses[0].joints)
        assert res.seeds[j].provenance == seeds[i].provenance
    np.testing.assert_allclose(res.depth_mm, 1e3 * d.numpy(), rtol=1e-5)
    rep = res.report()
    assert rep["pass"] == k and rep["repaired"] == int((passes & (res.shift_mm > 0)).sum()) > 0
    # n keeps the first n of that order; repair off: failing hands keep their pose and go last
    assert [s.provenance for s in filter_seeds(seeds, {"right": hand}, obj, cfg, n=3).seeds] == \
        [seeds[i].provenance for i in res.order[:3]]
    off = filter_seeds(seeds, {"right": hand}, obj, SeedFilterConfig(max_penetration=0.002, repair=False), n=len(seeds))
    assert off.order[:int(given.sum())].tolist() == np.flatnonzero(given).tolist()
    for j, i in enumerate(off.order):
        np.testing.assert_allclose(off.seeds[j].poses[0].position, seeds[i].poses[0].position)
    disabled = filter_seeds(seeds, {"right": hand}, obj, SeedFilterConfig(enabled=False), n=4)
    assert [s.provenance for s in disabled.seeds] == [s.provenance for s in seeds[:4]]


def test_config_and_draw_count():
    assert draw_count(32, SeedFilterConfig(oversample=3)) == 96
    assert draw_count(32, SeedFilterConfig(enabled=False, oversample=3)) == 32
    with pytest.raises(SeedFilterError, match="unknown"):
        SeedFilterConfig.from_dict({"max_depth": 0.002})
    with pytest.raises(SeedFilterError):
        SeedFilterConfig(oversample=0)
