"""Table 13 appearance randomization: ranges, seeding, config errors, and the Lift env's materials."""
import colorsys

import numpy as np
import pytest

from synmandex_envs.tasks.appearance import AppearanceError, AppearanceRandomization, sample_appearance
from synmandex_envs.tasks.table_scene import TABLE_COLOR


def test_draws_stay_inside_the_table_13_ranges():
    cfg = AppearanceRandomization(enabled=True)
    draws = [sample_appearance(cfg, seed) for seed in range(300)]
    hsv = np.array([colorsys.rgb_to_hsv(*d.object_rgb) for d in draws])
    assert hsv[:, 1].min() >= 0.3 - 1e-9 and hsv[:, 2].min() >= 0.3 - 1e-9
    assert hsv[:, 0].max() - hsv[:, 0].min() > 0.8  # hues cover the circle
    table = np.array([d.table_rgb for d in draws])
    assert table.min() >= 0.0 and table.max() <= 1.0 and table.std(axis=0).min() > 0.2
    rough = np.array([d.table_roughness for d in draws])
    assert rough.min() >= 0.3 and rough.max() <= 0.9 and rough.max() - rough.min() > 0.5


def test_draw_depends_on_the_episode_seed_only():
    cfg = AppearanceRandomization(enabled=True)
    assert sample_appearance(cfg, 7) == sample_appearance(cfg, 7)
    assert sample_appearance(cfg, 7) != sample_appearance(cfg, 8)
    narrow = AppearanceRandomization(enabled=True, table_roughness=(0.5, 0.5))
    assert sample_appearance(narrow, 3).table_roughness == pytest.approx(0.5)


@pytest.mark.parametrize("value, match", [
    ({"enabled": True, "table_rgb": (0.8, 0.2)}, "table_rgb"),
    ({"enabled": True, "object_value": (0.1, 1.5)}, "object_value"),
    ({"enabled": True, "hue": (0, 1)}, "unknown appearance keys"),
    ("yes", "must be a dict"),
])
def test_bad_settings_name_the_problem(value, match):
    with pytest.raises(AppearanceError, match=match):
        AppearanceRandomization.coerce(value)


def test_coerce_bool_and_none():
    assert AppearanceRandomization.coerce(None).enabled is False
    assert AppearanceRandomization.coerce(True) == AppearanceRandomization(enabled=True)


@pytest.mark.slow
def test_lift_env_recolours_object_and_table_per_episode():
    import gymnasium as gym

    import synmandex_envs  # noqa: F401
    from synmandex_envs.tasks.appearance import entity_materials, table_top_material

    def materials(env):
        u = env.unwrapped
        top = table_top_material(u.table_scene.table._objs[0])
        obj = entity_materials(u.obj._objs[0])[0]
        return np.array(top.base_color[:3]), float(top.roughness), np.array(obj.base_color[:3])

    def mean_pixel(env):
        return env.render()[0].cpu().numpy().reshape(-1, 3).astype(np.float64).mean(0)

    plain = gym.make("SynManDex-Lift-v0", object_id="mug_000", obs_mode="state", render_mode="rgb_array")
    plain.reset(seed=0)
    table, rough, _ = materials(plain)
    np.testing.assert_allclose(table, TABLE_COLOR[:3], atol=1e-6)
    plain_pixel = mean_pixel(plain)
    plain.close()

    env = gym.make("SynManDex-Lift-v0", object_id="mug_000", obs_mode="state", render_mode="rgb_array",
                   appearance=True)
    env.reset(seed=0)
    first = materials(env)
    draw = env.unwrapped.last_appearance
    np.testing.assert_allclose(first[0], draw.table_rgb, atol=1e-6)
    np.testing.assert_allclose(first[2], draw.object_rgb, atol=1e-6)
    assert first[1] == pytest.approx(draw.table_roughness, abs=1e-6)
    pixel0 = mean_pixel(env)
    assert np.abs(pixel0 - plain_pixel).max() > 2.0  # the camera sees the new colours
    env.reset(seed=1)
    assert np.abs(materials(env)[0] - first[0]).max() > 1e-3
    env.reset(seed=0)
    np.testing.assert_allclose(materials(env)[0], first[0], atol=1e-6)
    env.close()
