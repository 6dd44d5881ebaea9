"""Taxonomy pre-grasp synthesizer (synmandex_data/human_prior/synthesize.py): records near the object and
clear of it and the table, pre-contact frame backed off from a contact frame that touches, determinism,
grasp coverage, bimanual pairs."""
from __future__ import annotations

import numpy as np
import pytest

from synmandex_data.human_prior.corpus_config import CorpusConfig
from synmandex_data.human_prior.records import HumanPreGrasp
from synmandex_data.human_prior.surface_geometry import SurfaceGeometry
from synmandex_data.human_prior.synthesize import contact_keypoints, synthesize_object, synthesize_object_with_stats

objects = pytest.importorskip("synmandex_envs.objects")
from synmandex_data.grasp.sdf import exact_signed_distance_np  # noqa: E402

# Bimanual pairs on the lying bottle are rare (most candidates touch the table): 40 candidates per
# role gave >= 1 pair for each of seeds 0-5 (12 gave one for 1 seed of 4), so the fixture does not
# hinge on a lucky draw.
CFG = CorpusConfig(singles_per_type=3, candidates_per_type=24, pairs_per_role=2, candidates_per_role=40)


def _sdf(asset, pts: np.ndarray) -> np.ndarray:
    s, _ = exact_signed_distance_np(asset.mesh, pts.reshape(-1, 3), require_watertight=False)
    return s.reshape(pts.shape[:-1])


@pytest.fixture(scope="module")
def bottle():
    asset = objects.get_object("bottle_000")
    recs, stats = synthesize_object_with_stats(asset, CFG, 0)
    return asset, recs, stats


def test_records_are_valid_and_near_the_object(bottle) -> None:
    asset, recs, stats = bottle
    assert len(recs) == stats["n_records"] > 10
    geom = SurfaceGeometry.from_asset(asset, 2000)
    backoff = CFG.approach_speed * CFG.pre_contact_time
    for r in recs:
        assert isinstance(r, HumanPreGrasp) and r.object_id == "bottle_000" and r.source == "taxonomy"
        s = _sdf(asset, r.keypoints)
        assert s.min() > 0.0, (r.grasp_type, s.min())  # no keypoint inside the object
        # the closest part of the hand is one back-off (+ skin) from the surface; the wrist a hand away
        assert s.min() < backoff + 0.03, (r.grasp_type, s.min())
        assert s[0] < 0.2
        assert geom.world_z(r.keypoints).min() > -CFG.table_tol  # nothing under the table
        # the hand is on the object's side it approaches: moving along approach_dir gets closer
        ahead = _sdf(asset, r.keypoints + backoff * r.approach_dir)
        assert ahead.min() < s.min()


def test_pre_contact_frame_is_backed_off_and_opened(bottle) -> None:
    asset, recs, _ = bottle
    backoff = CFG.approach_speed * CFG.pre_contact_time
    kc = contact_keypoints(recs)
    for r, k in zip(recs, kc):
        sc, sp = _sdf(asset, k), _sdf(asset, r.keypoints)
        # Pre-contact is farther than contact. Not by the whole 3 cm back-off: a re-opened finger may
        # swing toward the object (a bimanual pinch hand: contact 10.4 mm, pre-contact 16.2 mm).
        assert sp.min() > sc.min() + 0.003, r.grasp_type
        assert sc.min() > 0.0  # the contact frame does not penetrate either
        np.testing.assert_allclose(np.array(r.meta["contact_wrist_pos"]) - r.wrist_pos, backoff * r.approach_dir,
                                   atol=2e-5)
        np.testing.assert_allclose(k[0], r.meta["contact_wrist_pos"], atol=1e-5)
        th_c = np.array(r.meta["contact_theta"])
        flex = [4 * f + k for f in range(1, 5) for k in (0, 2, 3)]
        assert np.all(r.theta[flex] <= th_c[flex] + 1e-6) or np.all(r.theta[flex] >= th_c[flex] - 1e-6)
        assert not np.allclose(r.theta, th_c)  # fingers moved back toward the open pre-shape


def test_contact_frame_touches_with_the_required_digits(bottle) -> None:
    asset, recs, _ = bottle
    kc = contact_keypoints(recs)
    tips = {"thumb": 4, "index": 8, "middle": 12, "ring": 16, "pinky": 20}
    for r, k in zip(recs, kc):
        if r.hand_role != "single":
            continue
        assert {"index"} <= set(r.meta["contacts"]) or r.grasp_type == "lateral"
        s = _sdf(asset, k)
        near = [f for f, i in tips.items() if s[i - 2:i + 1].min() < CFG.finger_radius * r.scale + CFG.contact_tol + 0.004]
        assert len(near) >= 2, (r.grasp_type, s[[4, 8, 12, 16, 20]])
        if r.grasp_type in ("precision_pinch", "tripod"):
            assert s[4] < 0.015 and s[8] < 0.015  # thumb and index pads on the surface


def test_deterministic_for_a_seed(bottle) -> None:
    asset, recs, _ = bottle
    again = synthesize_object(asset, CFG, 0)
    assert len(again) == len(recs)
    assert all(np.array_equal(a.keypoints, b.keypoints) and a.grasp_type == b.grasp_type for a, b in zip(recs, again))
    other = synthesize_object(asset, CFG, 1)
    assert not (len(other) == len(recs) and all(np.allclose(a.keypoints, b.keypoints) for a, b in zip(recs, other)))


@pytest.mark.parametrize("object_id,expected", [
    ("bottle_000", {"power_wrap", "precision_pinch", "hook"}),
    ("duck_000", {"power_wrap", "tripod"}),
    ("pitcher_000", {"hook"}),
])
def test_grasp_types_on_suitable_objects(object_id: str, expected: set[str]) -> None:
    cfg = CorpusConfig(singles_per_type=2, candidates_per_type=24, pairs_per_role=0, candidates_per_role=0)
    recs = synthesize_object(objects.get_object(object_id), cfg, 0)
    assert expected <= {r.grasp_type for r in recs}


def test_lateral_on_a_thin_object() -> None:
    # The lateral grip has the lowest yield (~2-3 % of candidates: the thumb often closes past the
    # part); the stapler's thin arm takes one of 40 candidates with this seed.
    cfg = CorpusConfig(singles_per_type=2, candidates_per_type=40, pairs_per_role=0, candidates_per_role=0)
    recs = synthesize_object(objects.get_object("stapler_001"), cfg, 0)
    lat = [r for r in recs if r.grasp_type == "lateral"]
    assert lat and {"thumb", "index"} <= set(lat[0].meta["contacts"])


def _pairs(recs):
    out: dict[int, list] = {}
    for r in recs:
        if r.pair_id >= 0:
            out.setdefault(r.pair_id, []).append(r)
    return out


def test_bimanual_pairs_have_left_right_and_roles(bottle) -> None:
    asset, recs, _ = bottle
    box = objects.get_object("box_000")
    box_recs = synthesize_object(box, CorpusConfig(singles_per_type=0, candidates_per_type=0, pairs_per_role=2,
                                                   candidates_per_role=12), 0)
    seen = set()
    for asset_, rs in ((asset, recs), (box, box_recs)):
        geom = SurfaceGeometry.from_asset(asset_, 1000)
        pairs = _pairs(rs)
        assert pairs
        for members in pairs.values():
            assert sorted(m.side for m in members) == ["left", "right"]
            a, b = members
            role = a.meta["bimanual"]
            assert b.meta["bimanual"] == role
            seen.add(role)
            want = {"both_support": ["support", "support"], "support_pinch": ["pinch", "support"],
                    "cage": ["cage", "cage"]}[role]
            assert sorted(m.hand_role for m in members) == want
            if role == "support_pinch":
                assert {m.grasp_type for m in members} == {"power_wrap", "precision_pinch"}
            assert np.linalg.norm(a.keypoints[:, None] - b.keypoints[None], axis=-1).min() > 0.02
            left = a if a.side == "left" else b
            right = b if left is a else a
            lw, rw = geom.world(np.array(left.meta["contact_wrist_pos"])), geom.world(np.array(right.meta["contact_wrist_pos"]))
            if role != "cage":  # the left arm stands at +y: its hand takes the +y site
                assert lw[1] >= rw[1] - 0.08
    assert {"support_pinch", "cage"} <= seen
