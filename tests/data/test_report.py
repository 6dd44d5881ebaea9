"""The generator funnel: cumulative stage counts, failure labels, Table 12 columns, files written."""
import json

from synmandex_data.report import funnel_counts, ik_table_row, write_summary


def _row(**kw):
    row = {"contact": True, "refine_failure": None, "floating_failure": None, "executed": False, "ik_failure": None,
           "rollout_failure": None, "admitted": False, "held_at_end": False}
    row.update(kw)
    return row


ROWS = [
    _row(contact=False, refine_failure="too_few_contacts"),
    _row(refine_failure="no_force_closure"),
    _row(),  # statically admitted, not executed (capped)
    _row(executed=True, ik_failure="ik_unreachable",
         ik={"wrist_pos_err": {"right": 0.05}, "wrist_rot_err": {"right": 0.5}, "keypoint_err": 0.04, "seconds": 1.0}),
    _row(executed=True, rollout_failure="slip",
         ik={"wrist_pos_err": {"right": 0.001}, "wrist_rot_err": {"right": 0.01}, "keypoint_err": 0.002, "seconds": 1.0}),
    _row(executed=True, admitted=True, held_at_end=True,
         ik={"wrist_pos_err": {"right": 0.003}, "wrist_rot_err": {"right": 0.03}, "keypoint_err": 0.004, "seconds": 2.0}),
]


def test_funnel_is_cumulative_and_labels_the_first_failure():
    f = funnel_counts(ROWS)
    assert f["counts"] == {"candidates": 6, "contact": 5, "fc": 4, "floating": 4, "executed": 3, "ik": 2, "lift": 1,
                           "held": 1}
    assert abs(f["ik_pct_of_executed"] - 200 / 3) < 1e-9 and abs(f["lift_pct_of_executed"] - 100 / 3) < 1e-9
    assert f["failures"] == {"admitted": 1, "ik_unreachable": 1, "no_force_closure": 1, "not_executed": 1, "slip": 1,
                             "too_few_contacts": 1}


def test_ik_table_over_executed_and_valid_candidates():
    t = ik_table_row(ROWS)
    assert t["executed"] == 3
    assert abs(t["valid_wrist_err_cm"] - 0.2) < 1e-9 and abs(t["wrist_err_cm"] - 100 * 0.054 / 3) < 1e-9
    assert abs(t["ik_valid_pct"] - 200 / 3) < 1e-9 and abs(t["lift_pct"] - 100 / 3) < 1e-9
    assert abs(t["ik_seconds_per_candidate"] - 4 / 3) < 1e-9


def test_summary_files(tmp_path):
    s = write_summary(tmp_path, "t", ROWS, {"episodes": 1})
    assert json.loads((tmp_path / "summary.json").read_text())["funnel"]["counts"]["lift"] == 1
    assert "| lift | 1 |" in (tmp_path / "summary.md").read_text()
    assert (tmp_path / "funnel.png").read_bytes()[:4] == b"\x89PNG" and s["episodes"] == 1
