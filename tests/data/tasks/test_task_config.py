"""The task configs' refinement of two-hand keyframes: the per-hand closure weight
(``energy.weights.force_closure_hand``, grasp/energies.py) is on (100) in task-eval / task-generate,
reaches the refine config of a two-hand refinement, and leaves every other refine weight as refine.yaml has it."""
from __future__ import annotations

import dataclasses

import pytest
from omegaconf import OmegaConf

from synmandex_data.cli import load_config
from synmandex_data.grasp.refine import RefineConfig

BOTH = ["xhand_left", "xhand_right"]


def _weights(name: str, overrides: list[str]) -> dict[str, float]:
    refine = OmegaConf.to_container(load_config(name, overrides), resolve=True)["refine"]
    return dataclasses.asdict(RefineConfig.from_dict({**refine, "hands": BOTH, "n_seeds": 4}).weights)


@pytest.mark.parametrize("name", ["task-eval", "task-generate"])
def test_per_hand_closure_weight_is_a_task_config_key(name):
    plain = dataclasses.asdict(RefineConfig.from_dict(
        OmegaConf.to_container(load_config("refine", []), resolve=True)).weights)
    assert plain["force_closure_hand"] == 0.0  # refine.yaml: union closure only
    on = _weights(name, [])
    assert on["force_closure_hand"] == 100.0  # the measured choice (docs/tasks_summary.md section 8)
    assert {k: v for k, v in on.items() if k != "force_closure_hand"} == \
        {k: v for k, v in plain.items() if k != "force_closure_hand"}
    off = _weights(name, ["refine.energy.weights.force_closure_hand=0"])  # no '+': the key exists
    assert off == plain


@pytest.mark.parametrize("name", ["task-eval", "task-generate"])
def test_task_trials_choose_the_pre_grasp_opening_per_keyframe_and_the_generator_does_not(name):
    """task-eval / task-generate try the half-open and the fully open pre-grasp per keyframe and skip inward moves that
    sweep a hand > 5 mm into the object (docs/tasks_summary.md section 9); generate.yaml keeps one opening, no check."""
    from synmandex_data.execute.phases import PhaseConfig

    def phases(cfg: str) -> PhaseConfig:
        return PhaseConfig.from_dict(OmegaConf.to_container(load_config(cfg, []), resolve=True)["execute"]["phases"])

    task = phases(name)
    assert task.open_fractions() == [0.5, 1.0] and task.inward_hand_clearance == pytest.approx(-0.005)
    # section 10: clearances on the hands' collision primitives, the two hands kept apart on the approach
    assert task.hand_shape_checks == ["approach", "inward"] and task.approach_hand_hand_clearance == pytest.approx(0.01)
    gen = phases("generate")
    assert gen.open_fractions() == [1.0] and gen.inward_hand_clearance is None


def test_generator_plans_keep_the_sphere_hand_clearances_and_no_hand_hand_check():
    """generate.yaml measures hand clearances on the spheres and does not keep the hands apart on the approach
    (docs/tasks_summary.md section 10's options are off there), so its plans are unchanged."""
    from synmandex_data.execute.phases import PhaseConfig

    gen = PhaseConfig.from_dict(OmegaConf.to_container(load_config("generate", []), resolve=True)["execute"]["phases"])
    assert gen.hand_shape_checks is None and gen.approach_hand_hand_clearance is None
