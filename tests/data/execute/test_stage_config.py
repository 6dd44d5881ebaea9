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
