"""The robot's simulated collision shapes vs the planner's models of them.

``execute.grasp_motion.HandShapes`` (the opt-in ``phases.hand_shape_checks``) measures hand clearances on the spec's
collision primitives, on the premise that these are the shapes PhysX collides with; and
``benchmarks/collision_coverage.py`` measures how far those shapes stand outside the sphere model."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import synmandex_envs  # noqa: F401  (registers envs and agents, sets up CPU Vulkan)
from synmandex_envs.observations import shape_to_mesh
from synmandex_envs.robots.bimanual import bimanual_spec
from synmandex_envs.robots.geometry import primitive_distance

SCRIPT = Path(__file__).resolve().parents[3] / "benchmarks" / "collision_coverage.py"


@pytest.fixture(scope="module")
def coverage():
    spec = importlib.util.spec_from_file_location("collision_coverage", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def robot_links():
    import gymnasium as gym

    env = gym.make("SynManDex-Lift-v0", object_id="cup_004", obs_mode="state", control_mode="pd_joint_pos",
                   sim_backend="physx_cpu")
    env.reset(seed=0)
    try:
        yield {lk.name: lk for lk in env.unwrapped.agent.robot.get_links()}
    finally:
        env.close()


def test_the_simulated_hand_shapes_are_the_spec_primitives(robot_links):
    """Every hand / wrist link's PhysX collision shapes, one per spec primitive, have their mesh vertices on that
    link's primitives (link frame), so clearances on the primitives are clearances on what PhysX collides with."""
    spec = bimanual_spec()
    checked = 0
    for name, link in robot_links.items():
        if "hand" not in name and "wrist" not in name:
            continue
        prims = spec.link(name).collision
        meshes = [m for m in (shape_to_mesh(s) for b in link._bodies for s in b.get_collision_shapes()) if m is not None]
        assert len(meshes) == len(prims), name
        for mesh in meshes:
            d = np.array([[abs(primitive_distance(p, v)[0]) for p in prims] for v in mesh.vertices]).min(1)
            assert d.max() < 1e-5, (name, d.max())
        checked += len(meshes)
    assert checked == 32  # per side: palm box + 12 finger capsules + 3 wrist links


def test_coverage_measures_the_palm_box_corners_outside_the_spheres(coverage):
    """The benchmark's worst palm point is a box corner, as far outside the palm's spheres as the spec says
    (computed here in the link frame); finger capsules are covered to ~1 mm (spheres spaced one radius apart)."""
    from synmandex_envs.robots.geometry import primitive_pose

    rows, gap = coverage.measure("cup_004", points=200, configs=coverage.hand_configurations())
    by = {r.link: r for r in rows}
    spec = bimanual_spec()
    (box,) = spec.link("right_hand_link").collision
    signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], dtype=np.float64)
    tf = primitive_pose(box)
    corners = (signs * np.asarray(box.size) / 2) @ tf[:3, :3].T + tf[:3, 3]
    spheres = spec.collision_spheres["right_hand_link"]
    centres, radii = np.array([s.center for s in spheres]), np.array([s.radius for s in spheres])
    expected = coverage.outside_distance(corners, centres, radii).max()
    assert gap < 1e-4
    assert expected > 0.015
    np.testing.assert_allclose(by["right_hand_link"].own_max, expected, atol=1e-4)
    assert by["right_hand_link"].own_share_over > 0.2
    assert max(by[f"right_hand_{f}_link1"].own_max for f in ("mid", "ring", "pinky")) < 0.002
    assert coverage.outside_distance(np.zeros((1, 3)), np.zeros((1, 3)), np.array([0.01]))[0] == 0.0
