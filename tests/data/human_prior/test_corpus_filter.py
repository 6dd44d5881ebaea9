"""filter-corpus (synmandex_data/human_prior/corpus_filter.py): records the robot finishes in force
closure are kept, far or penetrating ones dropped, outcomes per record, resumable, no held-out objects."""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from synmandex_data.human_prior.corpus_filter import CorpusFilterConfig, CorpusFilterError, KeepRule, filter_corpus
from synmandex_data.human_prior.records import load_records, save_records

pytest.importorskip("synmandex_envs.objects")

# A tiny g_psi (trained into the test's cache) and a coarse SDF keep the run short; refinement keeps
# refine.yaml's optimizer, so force closure means what it means in the pipeline.
RETARGET = ["real_motion=false", "geort.steps=2", "++geort.n_synthetic=64", "++geort.n_reachable=128",
            "++geort.chamfer_points=32", "++geort.hidden=[16]"]
REFINE = ["sdf.resolution=24", "object_points=128"]


def test_keep_rule() -> None:
    rule = KeepRule(min_g1=0.01, max_palm_move=0.05, seed_filter=True)
    assert rule.keeps(True, 0.02, 0.04, True)
    assert not rule.keeps(False, 0.02, 0.04, True)  # not in force closure
    assert not rule.keeps(True, 0.01, 0.04, True)  # G1 not above the threshold
    assert not rule.keeps(True, 0.02, 0.06, True)  # the robot finished too far from the human pose
    assert not rule.keeps(True, 0.02, 0.04, False)  # the seed failed the robot seed filter
    assert KeepRule(min_g1=0.0, seed_filter=False).keeps(True, 1e-4, 1.0, False)
    assert not KeepRule(min_g1=0.0).keeps(True, 0.0, 0.0, True)  # Q1 = 0 is no force closure
    # the default keeps force closures with Q1 above 0.02 (measured better on the 62 held-out objects)
    assert KeepRule().keeps(True, 0.021, 0.0, True) and not KeepRule().keeps(True, 0.019, 0.0, True)


def test_config_keys_are_strict() -> None:
    with pytest.raises(CorpusFilterError, match="unknown"):
        CorpusFilterConfig.from_dict({"keep": {"min_q1": 0.0}})
    with pytest.raises(CorpusFilterError, match="unknown"):
        CorpusFilterConfig.from_dict({"hand": "xhand_right"})
    with pytest.raises(CorpusFilterError, match="pairs"):
        CorpusFilterConfig.from_dict({"pairs": "both"})
    from omegaconf import OmegaConf

    from synmandex_data.cli import COMMANDS, load_config

    import synmandex_data  # noqa: F401  (registers the commands)

    assert COMMANDS["filter-corpus"] == "synmandex_data.human_prior.corpus_filter:main"
    cfg = CorpusFilterConfig.from_dict(OmegaConf.to_container(load_config("filter-corpus", []).filter))
    assert cfg.keep == KeepRule() and cfg.pairs == "one_hand"  # every yaml key is a config field


def test_a_corpus_with_a_heldout_object_is_refused(tmp_path) -> None:
    from synmandex_envs.objects.source import select_objects

    heldout = select_objects("heldout")[0][0]
    (tmp_path / f"{heldout}.npz").write_bytes(b"")  # never read: the run stops before any object
    with pytest.raises(CorpusFilterError, match="held-out"):
        filter_corpus({"corpus": str(tmp_path), "out_dir": str(tmp_path / "out"), "filter": {}})


def _moved(rec, shift: np.ndarray):
    """The record carried by ``shift`` (m, object frame): wrist and every keypoint."""
    return replace(rec, wrist_pos=rec.wrist_pos + shift, keypoints=rec.keypoints + shift)


@pytest.fixture(scope="module")
def can_corpus(tmp_path_factory):
    """A mesh folder with one can (r 30 mm, h 110 mm) and its corpus: a taxonomy record carried into
    the can (keypoint centroid at the can's centre; first, so the seed filter's passing-first order
    moves it), up to 4 one-hand right taxonomy records, and one carried 0.5 m away."""
    import trimesh

    from synmandex_data.cli import load_config
    from synmandex_data.human_prior.corpus import load_corpus, run_corpus

    root = tmp_path_factory.mktemp("filter")
    meshes = root / "meshes"
    (meshes / "001_can").mkdir(parents=True)
    trimesh.creation.cylinder(0.03, 0.11).export(meshes / "001_can" / "textured.obj")
    run_corpus(load_config("corpus", [f"out_dir={root / 'taxonomy'}", f"object_dir={meshes}", "gallery.enabled=false",
                                      "synth.candidates_per_type=8", "synth.candidates_per_role=4",
                                      "synth.singles_per_type=2", "synth.pairs_per_role=1", "synth.left_fraction=0.0"]))
    singles = [r for r in load_corpus(root / "taxonomy") if r.hand_role == "single" and r.side == "right"][:4]
    assert singles, "the synthesizer gave the can no one-hand right record"
    base = singles[0]
    far = _moved(base, -0.5 * base.approach_dir)
    inside = _moved(base, -base.keypoints.mean(0))
    corpus = root / "corpus"
    save_records(corpus / "001_can.npz", [inside] + singles + [far])
    return root, meshes, corpus, len(singles)


def _run(root, meshes, corpus, out: str, keep: dict, retarget: tuple = ()) -> dict:
    return filter_corpus({"corpus": str(corpus), "out_dir": str(root / out), "object_dir": str(meshes),
                          "progress": False,
                          "filter": {"refine": REFINE, "retarget": RETARGET + [f"cache_dir={root / 'cache'}", *retarget],
                                     "keep": keep}})


@pytest.mark.slow
def test_filter_keeps_what_refines_to_force_closure_and_drops_far_and_penetrating(can_corpus, capsys) -> None:
    root, meshes, corpus, n_good = can_corpus
    keep = {"max_palm_move": 0.1, "min_g1": 0.0, "seed_filter": True}
    # Seed-filter repair off: a hand starting inside the can fails the filter instead of being backed out.
    summary = _run(root, meshes, corpus, "fc", keep, ("seed_filter.repair=false",))
    st = json.loads((root / "fc" / "001_can.json").read_text())
    recs = load_records(corpus / "001_can.npz")
    out = st["outcomes"]
    assert [o["index"] for o in out] == list(range(len(recs)))
    assert [o["grasp_type"] for o in out] == [r.grasp_type for r in recs]
    assert all(o["tested"] for o in out)
    # The rule holds record by record, and the npz holds exactly the kept records, in corpus order.
    rule = KeepRule(**keep)
    assert [o["kept"] for o in out] == [rule.keeps(o["fc"], o["g1"], 1e-3 * o["palm_from_human_mm"], o["seed_passed"])
                                        for o in out]
    kept_idx = [o["index"] for o in out if o["kept"]]
    assert kept_idx, f"no taxonomy record of the can refined to force closure: {out}"
    np.testing.assert_allclose(np.stack([r.wrist_pos for r in load_records(root / "fc" / "001_can.npz")]),
                               np.stack([recs[i].wrist_pos for i in kept_idx]), atol=1e-6)
    assert all(out[i]["fc"] and out[i]["g1"] > 0 for i in kept_idx)
    # The hand 0.5 m away cannot reach the can within 0.1 m of where it starts; the one inside the can
    # fails the seed filter.
    inside, far = out[0], out[n_good + 1]
    assert not far["kept"] and (not far["fc"] or far["palm_from_human_mm"] > 100.0)
    assert not inside["kept"] and not inside["seed_passed"] and inside["seed_shift_mm"] == 0.0
    assert summary["kept"] == len(kept_idx) and summary["records"] == len(recs)
    assert sum(v[1] for v in summary["per_grasp_type"].values()) == len(recs)
    # Resumable: a second run redoes nothing.
    stamp = (root / "fc" / "001_can.json").stat().st_mtime_ns
    capsys.readouterr()
    _run(root, meshes, corpus, "fc", keep, ("seed_filter.repair=false",))
    assert "1 already done" in capsys.readouterr().out
    assert (root / "fc" / "001_can.json").stat().st_mtime_ns == stamp
    # A G1 threshold above every kept grasp's G1 keeps nothing, and writes no npz.
    top = max(out[i]["g1"] for i in kept_idx)
    strict = _run(root, meshes, corpus, "strict", {**keep, "min_g1": top}, ("seed_filter.repair=false",))
    assert strict["kept"] == 0 and not (root / "strict" / "001_can.npz").exists()


# ----------------------------------------------------------------------------------------- rekeep_from
def _record(i: int, side: str = "right", grasp_type: str = "power_wrap"):
    """A record told apart by its wrist position (x = i cm)."""
    from synmandex_data.human_prior.records import HumanPreGrasp

    return HumanPreGrasp(object_id="toy_000", side=side, grasp_type=grasp_type, hand_role="single",
                         approach_dir=np.array([0.0, 0.0, -1.0]), wrist_pos=np.array([0.01 * i, 0.0, 0.1]),
                         wrist_rot=np.eye(3), theta=np.zeros(20), keypoints=np.zeros((21, 3)) + 0.01 * i)


# (fc, g1, palm_from_human_mm, seed_passed) of toy_000's right records 0-5; record 6 is a left one,
# untested (the finished run had no left hand).
TOY = [(True, 0.005, 30.0, True), (True, 0.030, 40.0, True), (False, 0.0, 20.0, True),
       (True, 0.050, 30.0, False), (True, 0.025, 80.0, True), (True, 0.100, 10.0, True)]


@pytest.fixture()
def finished_run(tmp_path):
    """A corpus of one object (7 records) and a finished filter run on it (keep min_g1 = 0, right
    hand only): its outcome json, kept npz and summary.json, as FilterJob / filter_corpus write them."""
    from dataclasses import asdict

    from synmandex_data.human_prior.corpus_filter import RecordOutcome, outcome_kept, summarize_filter
    from synmandex_data.runner import write_json

    corpus, src = tmp_path / "corpus", tmp_path / "fc"
    records = [_record(i) for i in range(len(TOY))] + [_record(len(TOY), side="left")]
    save_records(corpus / "toy_000.npz", records)
    cfg = CorpusFilterConfig.from_dict({"hands": {"right": "xhand_right"}, "keep": {"min_g1": 0.0}})
    outcomes = []
    for i, r in enumerate(records):
        base = dict(index=i, side=r.side, grasp_type=r.grasp_type, hand_role=r.hand_role, pair_id=-1)
        if i < len(TOY):
            fc, g1, move, passed = TOY[i]
            f = dict(fc=fc, g1=g1, palm_from_human_mm=move, seed_passed=passed)
            outcomes.append(RecordOutcome(**base, tested=True, kept=outcome_kept(cfg, r.side, -1, f), **f))
        else:
            outcomes.append(RecordOutcome(**base, tested=False, kept=False))
    kept = [r for r, o in zip(records, outcomes) if o.kept]
    assert [o.index for o in outcomes if o.kept] == [0, 1, 4, 5]  # min_g1 = 0: FC and seed passed
    save_records(src / "toy_000.npz", kept)
    write_json(src / "toy_000.json", {"object_id": "toy_000", "class_name": "toy", "records": len(records),
                                      "kept": len(kept), "seconds": 1.0, "outcomes": [asdict(o) for o in outcomes]})
    write_json(src / "summary.json", {**summarize_filter(src), "config": asdict(cfg)})
    return tmp_path, corpus, src, records


def _rekeep(root, corpus, src, out: str, keep: dict, **filt) -> dict:
    return filter_corpus({"corpus": str(corpus), "rekeep_from": str(src), "out_dir": str(root / out),
                          "filter": {"hands": {"right": "xhand_right"}, "keep": keep, **filt}})


def _kept_x_cm(path) -> list[int]:
    return [int(round(100 * r.wrist_pos[0])) for r in load_records(path)]


def test_rekeep_applies_the_new_rule_to_the_finished_outcomes(finished_run) -> None:
    root, corpus, src, records = finished_run
    before = (src / "toy_000.json").read_text()
    s = _rekeep(root, corpus, src, "g02", {"min_g1": 0.02})
    # G1 > 0.02, FC and seed passed: records 1, 4, 5 (0 is below, 2 not FC, 3 failed the seed filter, 6 untested).
    assert _kept_x_cm(root / "g02" / "toy_000.npz") == [1, 4, 5]
    st = json.loads((root / "g02" / "toy_000.json").read_text())
    assert [o["index"] for o in st["outcomes"] if o["kept"]] == [1, 4, 5] and st["kept"] == 3
    assert [o["g1"] for o in st["outcomes"][:len(TOY)]] == [t[1] for t in TOY]  # outcomes carried over unchanged
    assert s["kept"] == 3 and s["records"] == len(records) and s["rekeep_from"] == str(src)
    assert s["config"]["keep"]["min_g1"] == 0.02
    assert (src / "toy_000.json").read_text() == before  # the finished run is left as it was
    # A palm bound drops record 4 (80 mm from the human pose); a threshold above every G1 keeps nothing.
    _rekeep(root, corpus, src, "g02", {"min_g1": 0.02, "max_palm_move": 0.05})
    assert _kept_x_cm(root / "g02" / "toy_000.npz") == [1, 5]
    s = _rekeep(root, corpus, src, "g02", {"min_g1": 0.1})
    assert s["kept"] == 0 and not (root / "g02" / "toy_000.npz").exists()  # the earlier npz is gone too
    # The seed filter ignored: record 3 comes back.
    _rekeep(root, corpus, src, "nofilter", {"min_g1": 0.02, "seed_filter": False})
    assert _kept_x_cm(root / "nofilter" / "toy_000.npz") == [1, 3, 4, 5]


def test_rekeep_refuses_what_it_cannot_judge(finished_run) -> None:
    root, corpus, src, records = finished_run
    with pytest.raises(CorpusFilterError, match="only filter.keep"):
        _rekeep(root, corpus, src, "x", {"min_g1": 0.02}, refine=["optimizer.steps=10"])
    with pytest.raises(CorpusFilterError, match="only filter.keep"):  # left records were never tested
        filter_corpus({"corpus": str(corpus), "rekeep_from": str(src), "out_dir": str(root / "x"), "filter": {}})
    with pytest.raises(CorpusFilterError, match="differ from rekeep_from"):
        filter_corpus({"corpus": str(corpus), "rekeep_from": str(src), "out_dir": str(src),
                       "filter": {"hands": {"right": "xhand_right"}}})
    other = root / "other"  # a corpus whose records are not the ones the outcomes describe
    save_records(other / "toy_000.npz", [_record(i, grasp_type="tripod") for i in range(len(records))])
    with pytest.raises(CorpusFilterError, match="not of the records"):
        _rekeep(root, other, src, "x", {"min_g1": 0.02})
    st = json.loads((src / "toy_000.json").read_text())  # an outcome file from before palm_from_human_mm existed
    for o in st["outcomes"]:
        o.pop("palm_from_human_mm")
    (src / "toy_000.json").write_text(json.dumps(st))
    assert _rekeep(root, corpus, src, "y", {"min_g1": 0.02})["kept"] == 3
    with pytest.raises(CorpusFilterError, match="palm_from_human_mm"):
        _rekeep(root, corpus, src, "y", {"min_g1": 0.02, "max_palm_move": 0.05})
