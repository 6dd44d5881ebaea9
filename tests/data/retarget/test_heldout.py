"""Held-out scoring: both metrics per method, the per-frame floor, the wrist-fixed retargeting entry point."""
import torch

from synmandex_data.retarget.geort import GeoRTConfig, GeoRTRetargeter
from synmandex_data.retarget.heldout import format_rows, heldout_rows
from synmandex_data.retarget.synmotion import synthesize_training_hands
from synmandex_data.retarget.tiprefine import retarget_wrist_fixed
from synmandex_envs.robots.spec import load_builtin


def test_rows_floor_and_refinement_order():
    g = GeoRTRetargeter(load_builtin("xhand_right"), GeoRTConfig(hidden=(16,)))  # untrained: a poor guess
    human = synthesize_training_hands(12, seed=5)
    rows = heldout_rows(human, g, include_position=False)
    names = [r.tip.method for r in rows]
    assert names == ["GeoRT g_psi", "g_psi + Eq. 3 (wrist fixed)", "best per frame (12 starts)"]
    g_row, ref_row, best_row = (r.tip for r in rows)
    assert ref_row.mean_mm < g_row.mean_mm  # Eq. 3 moves the tips onto the targets
    assert best_row.mean_mm <= ref_row.mean_mm + 1e-3  # the floor is a floor
    assert all(r.tip.frames == 12 and r.tip.frames_per_s > 0 and r.resid21_mm > 0 for r in rows)
    assert ref_row.self_collision == 0
    assert "tip mean" in format_rows(rows, "t")


def test_retarget_wrist_fixed_within_limits():
    spec = load_builtin("xhand_right")
    g = GeoRTRetargeter(spec, GeoRTConfig(hidden=(16,)))
    q = retarget_wrist_fixed(g, synthesize_training_hands(5, seed=1))
    lo, hi = (torch.as_tensor(v, dtype=torch.float32) for v in spec.joint_limits())
    assert q.shape == (5, 12) and bool(((q >= lo - 1e-6) & (q <= hi + 1e-6)).all())
