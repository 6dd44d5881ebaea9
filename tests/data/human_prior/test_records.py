"""HumanPreGrasp validation and npz round trip."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_data.human_prior.records import HumanPreGrasp, RecordError, load_records, save_records


def _rec(i: int, **kw) -> HumanPreGrasp:
    rng = np.random.default_rng(i)
    fields = dict(
        object_id=f"obj_{i}", side="left" if i % 2 else "right", grasp_type="tripod", hand_role="single",
        approach_dir=np.array([0.0, 0.0, -2.0]), wrist_pos=rng.normal(size=3) * 0.1, wrist_rot=np.eye(3),
        theta=rng.normal(size=20) * 0.1, keypoints=rng.normal(size=(21, 3)) * 0.05, meta={"k": i},
    )
    fields.update(kw)
    return HumanPreGrasp(**fields)


def test_round_trip(tmp_path) -> None:
    recs = [_rec(i) for i in range(3)]
    assert np.allclose(recs[0].approach_dir, [0, 0, -1])  # normalised
    out = load_records(save_records(tmp_path / "c.npz", recs))
    assert len(out) == 3
    for a, b in zip(recs, out):
        assert a.object_id == b.object_id and a.side == b.side and a.meta == b.meta
        assert np.allclose(a.keypoints, b.keypoints, atol=1e-6) and np.allclose(a.theta, b.theta, atol=1e-6)


@pytest.mark.parametrize(
    "bad",
    [dict(side="both"), dict(grasp_type="fist"), dict(hand_role="boss"), dict(theta=np.zeros(19)),
     dict(wrist_rot=np.diag([1.0, 1.0, -1.0])), dict(approach_dir=np.zeros(3)), dict(keypoints=np.full((21, 3), np.nan))],
)
def test_bad_fields_raise(bad) -> None:
    with pytest.raises(RecordError):
        _rec(0, **bad)


def test_dict_round_trip_through_json() -> None:
    import json

    a = _rec(5, pair_id=2, scale=1.05)
    b = HumanPreGrasp.from_dict(json.loads(json.dumps(a.to_dict())))
    assert (b.object_id, b.side, b.pair_id, b.scale, b.meta) == (a.object_id, a.side, 2, 1.05, a.meta)
    for f in ("approach_dir", "wrist_pos", "wrist_rot", "theta", "keypoints"):
        np.testing.assert_allclose(getattr(b, f), getattr(a, f), rtol=0, atol=1e-15)
    with pytest.raises(RecordError, match="unknown HumanPreGrasp keys"):
        HumanPreGrasp.from_dict({**a.to_dict(), "hand": "xhand"})


def test_save_leaves_no_temp_file(tmp_path) -> None:
    save_records(tmp_path / "c.npz", [_rec(0)])
    assert [p.name for p in tmp_path.iterdir()] == ["c.npz"]
