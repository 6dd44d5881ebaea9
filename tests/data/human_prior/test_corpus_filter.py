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
    assert KeepRule(seed_filter=False).keeps(True, 1e-4, 1.0, False)
    assert not KeepRule().keeps(True, 0.0, 0.0, True)  # Q1 = 0 is no force closure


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
