"""Random seeds around an object and RobotSeed <-> tensor conversion."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.grasp.energies import HandModel, ObjectGeometry
from synmandex_data.grasp.init import (InitError, RandomInitConfig, random_seeds, random_wrist_poses,
                                       seeds_to_tensors)
from synmandex_envs.robots.spec import load_builtin

R = 0.04  # = SPHERE_RADIUS of the sphere_on_table fixture (conftest.py)


@pytest.fixture(scope="module")
def scene(sphere_on_table):
    mesh, sdf, rest = sphere_on_table
    return mesh, ObjectGeometry.from_mesh(mesh, sdf, rest, n_points=64)


@pytest.fixture(scope="module")
def hands():
    return {"right": HandModel(load_builtin("xhand_right")), "left": HandModel(load_builtin("xhand_left"))}


def test_palm_faces_object_at_configured_distance(scene, hands):
    mesh, obj = scene
    m = hands["right"]
    cfg = RandomInitConfig(distance_min=0.02, distance_max=0.05, jitter_deg=0.0)
    root, q = random_wrist_poses(m, mesh, obj, 64, cfg, np.random.default_rng(0))
    palm = (root[:, :3, :3] @ m.palm_center) + root[:, :3, 3]
    normal = root[:, :3, :3] @ m.palm_normal
    to_centre = -palm / palm.norm(dim=-1, keepdim=True)
    # no jitter on a sphere: the palm normal points at the centre, the palm centre d + R from it
    assert torch.allclose((normal * to_centre).sum(-1), torch.ones(64), atol=2e-2)
    dist = palm.norm(dim=-1) - R
    assert float(dist.min()) > 0.02 - 2e-3 and float(dist.max()) < 0.05 + 2e-3
    assert bool(((q >= m.lower - 1e-6) & (q <= m.upper + 1e-6)).all())
    # hull points below the table are never used: palms stay above the lowest object point
    assert float(palm[:, 2].min()) > -R


def test_random_seeds_are_deterministic_and_carry_provenance(scene, hands):
    mesh, obj = scene
    a = random_seeds({"right": hands["right"]}, mesh, obj, "ball_x", 5, rng_seed=7)
    b = random_seeds({"right": hands["right"]}, mesh, obj, "ball_x", 5, rng_seed=7)
    c = random_seeds({"right": hands["right"]}, mesh, obj, "ball_x", 5, rng_seed=8)
    assert [s.poses[0].position.tolist() for s in a] == [s.poses[0].position.tolist() for s in b]
    assert a[0].poses[0].position.tolist() != c[0].poses[0].position.tolist()
    assert a[3].provenance.source == "random" and a[3].provenance.seed_index == 3 and a[3].side == "right"


def test_seeds_round_trip_to_tensors(scene, hands):
    mesh, obj = scene
    seeds = random_seeds(hands, mesh, obj, "ball_x", 4, rng_seed=1)
    assert all(s.side == "both" for s in seeds)
    t = seeds_to_tensors(seeds, hands)
    again = random_seeds(hands, mesh, obj, "ball_x", 4, rng_seed=1)
    for side in ("left", "right"):
        root, q = t[side]
        assert root.shape == (4, 4, 4) and q.shape == (4, 12)
        pos = torch.as_tensor(np.stack([s.pose(side).position for s in again]), dtype=root.dtype)
        assert torch.allclose(root[:, :3, 3], pos, atol=1e-6)
    with pytest.raises(InitError):
        seeds_to_tensors([], hands)


def _table_clearance(m, obj, root, q):
    centers = m.geometry(root, q)["spheres"]
    return (obj.height(centers) - m.radii).min(1).values


def test_oversampling_keeps_seeds_whose_hand_clears_the_table(scene, hands):
    mesh, obj = scene
    m = hands["right"]
    once = RandomInitConfig(oversample=1)
    root1, q1 = random_wrist_poses(m, mesh, obj, 64, once, np.random.default_rng(3))
    assert float((_table_clearance(m, obj, root1, q1) < 0).float().mean()) > 0.1  # the plain draw hits the table
    many = RandomInitConfig(oversample=16, table_clearance=0.0)
    root, q = random_wrist_poses(m, mesh, obj, 64, many, np.random.default_rng(3))
    assert root.shape == (64, 4, 4) and q.shape == (64, m.num_dofs)
    assert bool((_table_clearance(m, obj, root, q) >= 0).all())


def test_oversampling_tops_up_with_the_least_colliding_draws(scene, hands):
    mesh, obj = scene
    m = hands["right"]
    # a clearance no draw can meet: every kept seed is among the best of the draws
    cfg = RandomInitConfig(oversample=4, table_clearance=1.0)
    root, q = random_wrist_poses(m, mesh, obj, 16, cfg, np.random.default_rng(5))
    kept = _table_clearance(m, obj, root, q)
    all_root, all_q = random_wrist_poses(m, mesh, obj, 64, RandomInitConfig(oversample=1), np.random.default_rng(5))
    best16 = torch.sort(_table_clearance(m, obj, all_root, all_q), descending=True).values[:16]
    assert torch.allclose(torch.sort(kept, descending=True).values, best16, atol=1e-6)


def test_reach_roll_points_the_fingers_away_from_the_arm_base(scene, hands):
    # with reach_from and no jitter, each seed's finger axis is the palm-from-base direction projected
    # normal to its approach (the wrist toward the arm); a plain draw's rolls are spread uniformly
    mesh, obj = scene
    m = hands["left"]
    base = np.array([-0.6, 0.3, 0.16])  # table frame; the sphere's rest pose has its centre at z = R
    cfg = RandomInitConfig(jitter_deg=10.0, roll_jitter_deg=0.0, oversample=1)
    root, _ = random_wrist_poses(m, mesh, obj, 64, cfg, np.random.default_rng(4), reach_from=base)
    rot = root[:, :3, :3].double()
    palm = (rot @ m.palm_center.double()) + root[:, :3, 3].double()
    approach = rot @ m.palm_normal.double()
    fingers = rot @ m.finger_axis.double()
    base_obj = torch.as_tensor(base - np.array([0.0, 0.0, R]))  # object frame (rest = translation only)
    d = palm - base_obj
    d = d - (d * approach).sum(-1, keepdim=True) * approach
    d = d / d.norm(dim=-1, keepdim=True)
    assert float((fingers * d).sum(-1).min()) > 0.999
    plain, _ = random_wrist_poses(m, mesh, obj, 64, RandomInitConfig(jitter_deg=10.0, oversample=1),
                                  np.random.default_rng(4))
    f2 = plain[:, :3, :3].double() @ m.finger_axis.double()
    assert float((f2 * d).sum(-1).min()) < 0.0  # uniform rolls: some point back toward the base
    # within roll_jitter_deg of that direction
    cfg = RandomInitConfig(jitter_deg=10.0, roll_jitter_deg=30.0, oversample=1)
    root, _ = random_wrist_poses(m, mesh, obj, 64, cfg, np.random.default_rng(4), reach_from=base)
    f3 = root[:, :3, :3].double() @ m.finger_axis.double()
    assert float((f3 * d).sum(-1).min()) > np.cos(np.deg2rad(30.0)) - 1e-6


def test_side_halves_and_reach_from_reach_random_seeds(scene, hands):
    mesh, obj = scene
    cfg = RandomInitConfig(jitter_deg=0.0, side_halves=True, reach_from={"left": [-0.6, 0.3, 0.16], "right": [-0.6, -0.3, 0.16]})

    def palm_y(side, seeds):  # palm centres' y (object frame = table axes here)
        root, _ = seeds_to_tensors(seeds, {side: hands[side]})[side]
        return (root[:, :3, :3] @ hands[side].palm_center + root[:, :3, 3])[:, 1]

    left = random_seeds({"left": hands["left"]}, mesh, obj, "ball_x", 16, rng_seed=2, cfg=cfg)
    right = random_seeds({"right": hands["right"]}, mesh, obj, "ball_x", 16, rng_seed=2, cfg=cfg)
    assert float(palm_y("left", left).min()) > 0 and float(palm_y("right", right).max()) < 0
    plain = random_seeds({"left": hands["left"]}, mesh, obj, "ball_x", 16, rng_seed=2, cfg=RandomInitConfig(jitter_deg=0.0))
    assert float(palm_y("left", plain).min()) < 0  # one hand without side_halves: anywhere


def test_side_cone_keeps_hull_normals_near_the_sides_y_direction(scene, hands):
    from synmandex_data.grasp.init import _hull_samples

    mesh, obj = scene
    for half in (1.0, -1.0):
        _, nrm = _hull_samples(mesh, obj, 64, np.random.default_rng(0), 0.01, half, cone_deg=40.0)
        assert float((half * nrm[:, 1]).min()) >= np.cos(np.deg2rad(40.0)) - 1e-9
    _, nrm = _hull_samples(mesh, obj, 64, np.random.default_rng(0), 0.01, 1.0)
    assert float(nrm[:, 1].min()) < np.cos(np.deg2rad(40.0))  # the half alone allows any side normal
