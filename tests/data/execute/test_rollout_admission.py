"""Eq. 8 admission and the typed rollout rejections on object tracks."""
import numpy as np
import pytest

from synmandex_data.dataset.schema import Phase
from synmandex_data.execute.rollout import AdmissionConfig, classify
from synmandex_data.records import FailureReason

PHASES = np.array([Phase.APPROACH] * 5 + [Phase.CLOSE] * 5 + [Phase.LIFT] * 10 + [Phase.HOLD] * 5)


def _track(z_lift: np.ndarray, pre_shift: float = 0.0) -> np.ndarray:
    t = np.zeros((len(PHASES) + 1, 7))
    t[:, 3] = 1.0
    t[:, 2] = 0.05
    t[1:6, 0] = pre_shift
    t[11:, 2] += z_lift
    return t


def test_admitted_only_above_the_threshold():
    fail, lift = classify(_track(np.linspace(0, 0.14, 15)), PHASES, AdmissionConfig())
    assert fail is None and abs(lift - 0.14) < 1e-9
    fail, lift = classify(_track(np.linspace(0, 0.099, 15)), PHASES, AdmissionConfig())
    assert fail == FailureReason.slip and abs(lift - 0.099) < 1e-9


def test_slip_lift_failed_and_disturbed():
    assert classify(_track(np.r_[np.linspace(0, 0.06, 8), np.zeros(7)]), PHASES, AdmissionConfig())[0] == FailureReason.slip
    assert classify(_track(np.full(15, 0.005)), PHASES, AdmissionConfig())[0] == FailureReason.lift_failed
    assert classify(_track(np.linspace(0, 0.14, 15), pre_shift=0.02), PHASES,
                    AdmissionConfig())[0] == FailureReason.disturbed_before_grasp


def test_disturbance_is_measured_from_the_robot_free_reference_track():
    moving = _track(np.linspace(0, 0.14, 15), pre_shift=0.02)  # the object rolls 2 cm before the close
    assert classify(moving, PHASES, AdmissionConfig())[0] == FailureReason.disturbed_before_grasp
    still = moving[:6].copy()  # it rolls the same 2 cm with the robot held still: not the approach's doing
    fail, lift = classify(moving, PHASES, AdmissionConfig(), reference=still)
    assert fail is None and abs(lift - 0.14) < 1e-9
    other = still.copy()
    other[1:, 0] = -0.01  # it rolls the other way by itself: the approach moved it 3 cm
    assert classify(moving, PHASES, AdmissionConfig(), reference=other)[0] == FailureReason.disturbed_before_grasp


def test_first_disturbance_names_the_step_phase_and_size():
    from synmandex_data.execute.rollout import first_disturbance

    assert first_disturbance(_track(np.linspace(0, 0.14, 15)), PHASES, AdmissionConfig()) is None
    d = first_disturbance(_track(np.linspace(0, 0.14, 15), pre_shift=0.02), PHASES, AdmissionConfig())
    assert d["step"] == 0 and d["phase"] == "approach" and abs(d["translation"] - 0.02) < 1e-9 and d["rotation"] == 0.0


@pytest.mark.slow
def test_runner_does_not_blame_the_robot_for_an_object_that_rolls_by_itself():
    """ball_006 rolls ~1.3 cm off its library rest pose with the robot still: a plan that never moves the
    robot is a lift failure, not a disturbance."""
    from synmandex_data.execute.phases import ArmHandPlan
    from synmandex_data.execute.rollout import RolloutRunner
    from synmandex_envs.robots.bimanual import arm_home_pose

    phases = np.array([Phase.APPROACH] * 60 + [Phase.CLOSE] * 4 + [Phase.LIFT] * 4)
    plan = ArmHandPlan(np.repeat(arm_home_pose()[None], len(phases), 0).astype(np.float32), phases, {})
    runner = RolloutRunner("ball_006", record=False)
    try:
        still = runner.still_track(plan)
        moved = np.linalg.norm(still[:, :3] - still[0, :3], axis=1).max()
        assert moved > AdmissionConfig().disturb_translation  # the premise: it rolls past the threshold
        out = runner.run(plan)
        assert out.failure == FailureReason.lift_failed
    finally:
        runner.close()


def test_still_reference_track_rebuilds_the_scene_so_it_does_not_depend_on_env_history():
    """The robot-free reference of the disturbance check starts from a rebuilt scene (replayable reset), like a
    recorded rollout: a plain reset of a reused env keeps PhysX contact state from earlier episodes. The
    reference after other episodes in the env equals the one of a fresh env."""
    from synmandex_data.execute.phases import ArmHandPlan
    from synmandex_data.execute.rollout import RolloutRunner
    from synmandex_envs.robots.bimanual import arm_home_pose

    phases = np.array([Phase.APPROACH] * 8 + [Phase.CLOSE] * 2)
    plan = ArmHandPlan(np.repeat(arm_home_pose()[None], len(phases), 0).astype(np.float32), phases, {})
    fresh = RolloutRunner("mug_000", record=False)
    used = RolloutRunner("mug_000", record=False)
    try:
        ref = fresh.still_track(plan, object_yaw=0.3)
        assert ref.shape == (9, 7)
        used.run(plan, object_yaw=1.2)  # an earlier episode in this env
        scene, obj = used.unwrapped.scene, used.unwrapped.obj
        again = used.still_track(plan, object_yaw=0.3)
        assert used.unwrapped.scene is not scene and used.unwrapped.obj is not obj  # rebuilt, not a plain reset
        np.testing.assert_allclose(again, ref, atol=1e-9)
    finally:
        fresh.close()
        used.close()
