"""ExecuteConfig: strict keys and the appearance-randomization setting checked at load."""
import pytest

from synmandex_data.execute.stage import ExecuteConfig, ExecuteError


def test_generate_yaml_execute_section_loads():
    from synmandex_data.cli import load_config

    cfg = ExecuteConfig.from_dict(dict(load_config("generate", []).execute))
    assert cfg.appearance is False and cfg.ik_yaws >= 1


@pytest.mark.parametrize("values, match", [
    ({"appearance": {"table_rgb": [0.9, 0.1]}}, "execute.appearance: .*table_rgb"),
    ({"appearance": {"colour": [0, 1]}}, "unknown appearance keys"),
    ({"ik_yaws": 0}, "ik_yaws"),
    ({"yawz": [0.0]}, "yawz"),
])
def test_bad_values_are_named(values, match):
    with pytest.raises(ExecuteError, match=match):
        ExecuteConfig.from_dict(values)


def test_appearance_dict_is_accepted():
    cfg = ExecuteConfig.from_dict({"appearance": {"enabled": True, "table_roughness": [0.4, 0.6]}})
    assert cfg.appearance["enabled"] is True


def test_object_points_source_is_checked():
    with pytest.raises(ExecuteError, match="object_points_from"):
        ExecuteConfig.from_dict({"object_points_from": "hull"})


def test_collision_points_lie_on_the_convex_parts_that_bulge_past_the_mesh():
    """mug_000's CoACD parts bridge its concavities (measured: up to 7 mm outside the mesh), so points
    sampled from them stand outside the mesh where the mesh's own samples do not."""
    import numpy as np
    import trimesh

    from synmandex_data.execute.stage import world_points
    from synmandex_envs.objects.source import load_object

    asset = load_object("mug_000")
    eye = np.eye(4)
    outside = lambda p: -trimesh.proximity.ProximityQuery(asset.mesh).signed_distance(p)  # > 0 outside
    mesh_pts = world_points(asset, eye, 256, 0)
    hull_pts = world_points(asset, eye, 256, 0, "collision")
    assert mesh_pts.shape == hull_pts.shape == (256, 3)
    assert outside(mesh_pts).max() < 1e-4
    assert outside(hull_pts).max() > 2e-3
    shifted = eye.copy()
    shifted[:3, 3] = [0.1, -0.2, 0.3]
    assert np.allclose(world_points(asset, shifted, 256, 0, "collision"), hull_pts + shifted[:3, 3])
