"""The shipped built-in specs are what scripts/build_robot_specs.py makes from the vendor files.

The rebuilt YAML is compared to the shipped one as parsed values, floats to a tolerance: the
vendor numbers pass through trigonometry (rpy from matrices), whose last bit differs between
libm builds, so byte-for-byte equality fails on some machines of the same kind.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[3]
SPECS = REPO / "synmandex_envs" / "robots" / "specs"
# Relative tolerance far above a last-digit float difference (~1e-16) and far below any real
# change of a spec number (the vendor files give at most ~7 significant digits).
REL_TOL = 1e-9
ABS_TOL = 1e-12


def assert_same_values(got, want, where: str = "") -> None:
    """Recursive equality of parsed YAML: same keys, list lengths, strings and bools; numbers
    within ``REL_TOL`` / ``ABS_TOL``. The assertion names the first differing path."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and list(got) == list(want), f"{where}: keys {list(got)} != {list(want)}"
        for k in want:
            assert_same_values(got[k], want[k], f"{where}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{where}: {got!r} != {want!r}"
        for i, (g, w) in enumerate(zip(got, want)):
            assert_same_values(g, w, f"{where}[{i}]")
    elif isinstance(want, (int, float)) and not isinstance(want, bool):
        assert isinstance(got, (int, float)) and not isinstance(got, bool), f"{where}: {got!r} != {want!r}"
        assert math.isclose(got, want, rel_tol=REL_TOL, abs_tol=ABS_TOL), f"{where}: {got!r} != {want!r}"
    else:
        assert type(got) is type(want) and got == want, f"{where}: {got!r} != {want!r}"


def test_comparison_tolerates_last_digit_only():
    shipped = {"links": [{"name": "a", "origin_rpy": [0.0, 0.819152234736298, -0.61643640092]}], "fixed": True}
    rebuilt = {"links": [{"name": "a", "origin_rpy": [0.0, 0.8191522347362981, -0.61643640093]}], "fixed": True}
    assert_same_values(rebuilt, shipped)
    for bad in ({"links": [{"name": "a", "origin_rpy": [0.0, 0.8191532, -0.61643640092]}], "fixed": True},
                {"links": [{"name": "b", "origin_rpy": [0.0, 0.819152234736298, -0.61643640092]}], "fixed": True},
                {"links": [{"name": "a", "origin_rpy": [0.0, 0.819152234736298]}], "fixed": True},
                {"links": [{"name": "a", "origin_rpy": [0.0, 0.819152234736298, -0.61643640092]}], "fixed": 1},
                {"links": [{"name": "a", "origin_rpy": [0.0, 0.819152234736298, -0.61643640092]}]}):
        with pytest.raises(AssertionError):
            assert_same_values(bad, shipped)


@pytest.mark.slow
def test_build_script_reproduces_shipped_specs(shared, tmp_path):
    names = ["xhand_right", "ur5e_left", "shadow_right"]
    env = dict(os.environ, SYNMANDEX_SHARED_DIR=str(shared))
    subprocess.run([sys.executable, str(REPO / "scripts" / "build_robot_specs.py"), "--only", *names,
                    "--out", str(tmp_path)], check=True, env=env, capture_output=True)
    for name in names:
        rebuilt = yaml.safe_load((tmp_path / f"{name}.yaml").read_text())
        shipped = yaml.safe_load((SPECS / f"{name}.yaml").read_text())
        assert_same_values(rebuilt, shipped, name)
