"""Joint-space planner on OMPL: obstacle avoidance, endpoint contract, failure reasons, seeding,
the straight-line fast path, and the time law of ``retime``."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from synmandex_data.execute.planner import (PLANNERS, PlannerConfig, PlannerError, densify, path_is_valid,
                                            plan_joint_path, retime)

MARGIN = 0.02  # rad: the planner's box is inflated by this (> check step) so a fine re-check of the true box passes


def box_checker(half: np.ndarray, center: np.ndarray | None = None, margin: float = 0.0):
    """Batched validity: True outside the axis-aligned joint-space box (half-sizes ``half`` + margin)."""
    half = np.asarray(half, float) + margin
    center = np.zeros_like(half) if center is None else np.asarray(center, float)

    def is_valid(q: np.ndarray) -> np.ndarray:
        assert q.ndim == 2 and q.shape[1] == len(half)
        return ~np.all(np.abs(q - center) < half, axis=1)
    return is_valid


def fine_states(path: np.ndarray, step: float = 1e-3) -> np.ndarray:
    """Independent dense sampling of a polyline (L2 step), for re-checking without the module's densify."""
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        m = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        out.append(a + (b - a) * np.linspace(0, 1, m + 1)[1:, None])
    return np.concatenate(out)


# 2-D: a wall |q0| < 0.3, |q1| < 0.8 between start and goal; free corridors at |q1| > 0.8.
HALF_2D = np.array([0.3, 0.8])
START_2D, GOAL_2D = np.array([-0.9, 0.0]), np.array([0.9, 0.0])
LO_2D, HI_2D = -np.ones(2), np.ones(2)

# 6-D: a box around the origin blocking the straight move of joint 0 from -1 to +1.
HALF_6D = np.array([0.3, 0.6, 0.6, 0.6, 0.6, 0.6])
START_6D, GOAL_6D = np.r_[-1.0, np.zeros(5)], np.r_[1.0, np.zeros(5)]
LO_6D, HI_6D = -np.pi * np.ones(6), np.pi * np.ones(6)


@pytest.mark.parametrize("dim", [2, 6])
def test_plans_around_obstacle_with_exact_endpoints(dim):
    half, start, goal, lo, hi = ((HALF_2D, START_2D, GOAL_2D, LO_2D, HI_2D) if dim == 2
                                 else (HALF_6D, START_6D, GOAL_6D, LO_6D, HI_6D))
    cfg = PlannerConfig()
    assert not path_is_valid(np.stack([start, goal]), box_checker(half), cfg.check_step_rad)
    res = plan_joint_path(start, goal, lo, hi, box_checker(half, margin=MARGIN), cfg)
    assert res.solved and res.reason == "planned" and res.planner == "RRTConnect"
    assert res.path.shape[1] == dim and len(res.path) >= 3
    assert np.array_equal(res.path[0], start) and np.array_equal(res.path[-1], goal)
    assert box_checker(half)(fine_states(res.path)).all()
    assert np.all(res.path >= lo) and np.all(res.path <= hi)
    assert res.n_validity_calls > 2 and res.n_states_checked >= res.n_validity_calls and res.plan_time_s > 0


def test_ompl_own_motion_validator_also_plans():
    # OMPL's validator samples an edge at other points than the final re-check (densify): a corner of
    # the box clipped between its samples (measured: <= 1.3 mrad deep, 2 seeds of 10) is caught by the
    # re-check and typed, never returned.
    runs = [plan_joint_path(START_2D, GOAL_2D, LO_2D, HI_2D, box_checker(HALF_2D, margin=MARGIN),
                            PlannerConfig(batch_edges=False, seed=s)) for s in range(1, 7)]
    assert any(r.solved for r in runs)
    for r in runs:
        assert r.reason == "planned" if r.solved else r.reason == "path_check_failed"
        assert not r.solved or box_checker(HALF_2D)(fine_states(r.path)).all()
    one = next(r for r in runs if r.solved)
    batched = plan_joint_path(START_2D, GOAL_2D, LO_2D, HI_2D, box_checker(HALF_2D, margin=MARGIN))
    assert batched.n_states_checked / batched.n_validity_calls > 5 * one.n_states_checked / one.n_validity_calls


@pytest.mark.parametrize("name", PLANNERS)
def test_every_listed_planner_solves_2d(name):
    cfg = PlannerConfig(planner=name, time_limit_s=0.5)
    res = plan_joint_path(START_2D, GOAL_2D, LO_2D, HI_2D, box_checker(HALF_2D, margin=MARGIN), cfg)
    assert res.solved, res.reason
    assert box_checker(HALF_2D)(fine_states(res.path)).all()


def test_straight_line_fast_path_when_free():
    res = plan_joint_path(START_6D, GOAL_6D, LO_6D, HI_6D, box_checker(HALF_6D, center=np.full(6, 2.5)))
    assert res.solved and res.reason == "straight_line" and res.planner == ""
    assert np.array_equal(res.path, np.stack([START_6D, GOAL_6D]))
    # one batched call for both endpoints, one for the dense straight segment (2 / 0.01 + 1 states)
    assert res.n_validity_calls == 2 and res.n_states_checked == 2 + 201
    off = plan_joint_path(START_6D, GOAL_6D, LO_6D, HI_6D, box_checker(HALF_6D, center=np.full(6, 2.5)),
                          PlannerConfig(straight_line_first=False))
    assert off.solved and off.reason == "planned" and off.planner == "RRTConnect"


@pytest.mark.parametrize("start,goal,reason", [
    (np.zeros(2), GOAL_2D, "start_invalid"),
    (START_2D, np.zeros(2), "goal_invalid"),
    (np.array([-1.5, 0.0]), GOAL_2D, "start_out_of_bounds"),
    (START_2D, np.array([0.9, 1.01]), "goal_out_of_bounds"),
])
def test_bad_endpoints_are_typed(start, goal, reason):
    res = plan_joint_path(start, goal, LO_2D, HI_2D, box_checker(HALF_2D))
    assert not res.solved and res.reason == reason and res.path.shape == (0, 2)


def test_no_path_times_out():
    wall = box_checker(np.array([0.1, 2.0]))  # spans the whole q1 range: start and goal disconnected
    res = plan_joint_path(START_2D, GOAL_2D, LO_2D, HI_2D, wall, PlannerConfig(time_limit_s=0.1))
    assert not res.solved and res.reason == "timeout" and res.path.shape == (0, 2)


def _plan_6d(seed: int) -> np.ndarray:
    return plan_joint_path(START_6D, GOAL_6D, LO_6D, HI_6D, box_checker(HALF_6D, margin=MARGIN),
                           PlannerConfig(seed=seed)).path


def test_same_seed_same_path_different_seed_different_path():
    a, b, c = _plan_6d(7), _plan_6d(7), _plan_6d(8)
    assert a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-12)
    assert a.shape != c.shape or not np.allclose(a, c, atol=1e-6)


@pytest.mark.parametrize("mode", ["reduce", "none"])
def test_other_simplify_modes_plan_valid_reproducible_paths(mode):
    cfg = PlannerConfig(simplify=mode, seed=3)
    runs = [plan_joint_path(START_6D, GOAL_6D, LO_6D, HI_6D, box_checker(HALF_6D, margin=MARGIN), cfg)
            for _ in range(2)]
    assert all(r.solved for r in runs)
    assert box_checker(HALF_6D)(fine_states(runs[0].path)).all()
    assert runs[0].path.shape == runs[1].path.shape and np.allclose(runs[0].path, runs[1].path, rtol=0, atol=1e-12)


def test_full_simplification_shortens_the_raw_plan():
    def length(mode: str) -> float:
        res = plan_joint_path(START_6D, GOAL_6D, LO_6D, HI_6D, box_checker(HALF_6D, margin=MARGIN),
                              PlannerConfig(simplify=mode, seed=4))
        return float(np.linalg.norm(np.diff(res.path, axis=0), axis=1).sum())
    assert length("full") < length("none")


def test_same_seed_same_path_in_a_fresh_process():
    code = "import json, test_planner as t; print(json.dumps(t._plan_6d(7).tolist()))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).parent)
    other = np.array(json.loads(out.stdout.strip().splitlines()[-1]))
    here = _plan_6d(7)
    assert other.shape == here.shape and np.allclose(other, here, rtol=0, atol=1e-12)


def test_bad_checker_output_is_named():
    with pytest.raises(PlannerError, match="is_valid must return shape"):
        plan_joint_path(START_2D, GOAL_2D, LO_2D, HI_2D, lambda q: np.ones((len(q), 1), bool))


def test_config_from_dict_rejects_unknown_keys_by_name():
    cfg = PlannerConfig.from_dict({"planner": "RRT", "time_limit_s": 1.5, "seed": 3})
    assert cfg.planner == "RRT" and cfg.time_limit_s == 1.5 and PlannerConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(PlannerError, match="time_limit"):
        PlannerConfig.from_dict({"time_limit": 1.0})
    with pytest.raises(PlannerError, match="planner='PRMX'"):
        PlannerConfig(planner="PRMX")
    with pytest.raises(PlannerError, match="seed"):
        PlannerConfig(seed=0)
    with pytest.raises(PlannerError, match="simplify=True"):
        PlannerConfig(simplify=True)


def test_densify_keeps_waypoints_and_bounds_the_step():
    path = np.array([[0.0, 0.0], [1.0, 0.05], [1.0, -0.5]])
    d = densify(path, 0.1)
    assert np.abs(np.diff(d, axis=0)).max() <= 0.1 + 1e-12
    for w in path:
        assert np.any(np.all(d == w, axis=1))
    assert len(d) == 1 + 10 + 6
    # endpoints valid but the segment crosses the wall: only the dense check sees it
    assert not path_is_valid(np.stack([START_2D, GOAL_2D]), box_checker(HALF_2D), 0.01)
    assert box_checker(HALF_2D)(np.stack([START_2D, GOAL_2D])).all()


def test_retime_single_segment_matches_trapezoid():
    path = np.array([[0.0, 0.0], [1.0, -0.5]])
    tr = retime(path, 0.05, max_vel=1.0, max_acc=2.0)
    # joint 0 leads: accelerate 0.5 s to 1 rad/s (0.25 rad), cruise 0.5 s, decelerate 0.5 s -> 1.5 s
    assert len(tr) == 31
    assert np.array_equal(tr[0], path[0]) and np.array_equal(tr[-1], path[1])
    assert np.allclose(tr[10], [0.25, -0.125], atol=1e-9) and np.allclose(tr[15], [0.5, -0.25], atol=1e-9)
    assert np.allclose(tr[:, 1], -0.5 * tr[:, 0], atol=1e-12)  # stays on the segment


def test_retime_respects_speed_and_acceleration_on_a_polyline():
    path = np.array([[0.0, 0.0, 0.0], [0.8, -0.3, 0.1], [0.8, 0.4, 0.1], [0.2, 0.4, 0.5]])
    vmax, amax, dt = np.array([1.0, 0.5, 2.0]), 1.5, 0.05
    tr = retime(path, dt, vmax, amax)
    assert np.array_equal(tr[0], path[0]) and np.array_equal(tr[-1], path[-1])
    assert np.all(np.abs(np.diff(tr, axis=0)) <= vmax * dt + 1e-12)
    assert np.all(np.abs(np.diff(tr, 2, axis=0)) <= amax * dt ** 2 + 1e-12)
    for w in path:  # passes through (stops at) every waypoint
        assert np.min(np.abs(tr - w).max(axis=1)) < vmax.max() * dt
    # unbounded acceleration: constant speed of the slowest-limited joint per segment
    fast = retime(path, dt, vmax)
    assert len(fast) < len(tr) and np.all(np.abs(np.diff(fast, axis=0)) <= vmax * dt + 1e-12)


def test_retime_degenerate_and_bad_inputs():
    assert retime(np.array([[0.1, 0.2], [0.1, 0.2]]), 0.05, 1.0).shape == (1, 2)
    with pytest.raises(PlannerError, match="max_vel"):
        retime(np.zeros((2, 2)), 0.05, 0.0)
    with pytest.raises(PlannerError, match="dt"):
        retime(np.zeros((2, 2)), 0.0, 1.0)
