"""The corpus command (synmandex_data/human_prior/corpus.py): registered CLI config, resumable run over
manifest objects or a mesh folder, and reading the corpus back."""
from __future__ import annotations

import json

import pytest

from synmandex_data.human_prior.corpus import load_corpus, run_corpus
from synmandex_data.human_prior.corpus_config import CorpusConfig, CorpusError

pytest.importorskip("synmandex_envs.objects")


def test_cli_config_and_resumable_run(tmp_path, capsys) -> None:
    from synmandex_data.cli import COMMANDS, load_config

    import synmandex_data  # noqa: F401  (registers the commands)

    assert COMMANDS["corpus"] == "synmandex_data.human_prior.corpus:main"
    cfg = load_config("corpus", [f"out_dir={tmp_path}", "object_ids=[can_000,ball_000]", "gallery.enabled=false",
                                 "synth.candidates_per_type=8", "synth.candidates_per_role=6",
                                 "synth.singles_per_type=2", "synth.pairs_per_role=1"])
    CorpusConfig.from_any(cfg.synth)  # every yaml key is a CorpusConfig field
    summary = run_corpus(cfg)
    assert summary["objects"] == 2 and summary["records"] > 0
    assert (tmp_path / "can_000.json").is_file() and (tmp_path / "summary.json").is_file()
    recs = load_corpus(tmp_path)
    assert len(recs) == summary["records"] and {r.object_id for r in recs} <= {"can_000", "ball_000"}
    stamp = {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*_000.*")}
    capsys.readouterr()
    again = run_corpus(cfg)
    assert "2 already done" in capsys.readouterr().out
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*_000.*")} == stamp  # nothing rewritten
    assert again["records"] == summary["records"]
    st = json.loads((tmp_path / "can_000.json").read_text())
    assert set(st) >= {"accepted", "rejected", "candidates", "seconds", "n_records"}
    with pytest.raises(CorpusError):
        load_corpus(tmp_path / "missing")


def test_corpus_from_a_mesh_folder_skips_an_unusable_mesh(tmp_path) -> None:
    import trimesh

    from synmandex_data.cli import load_config

    meshes = tmp_path / "meshes"
    (meshes / "001_can").mkdir(parents=True)
    trimesh.creation.cylinder(0.03, 0.11).export(meshes / "001_can" / "textured.obj")
    (meshes / "flat.obj").write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n")  # one triangle: no volume
    out = tmp_path / "corpus"
    cfg = load_config("corpus", [f"out_dir={out}", f"object_dir={meshes}", "gallery.enabled=false",
                                 "synth.candidates_per_type=8", "synth.candidates_per_role=4",
                                 "synth.singles_per_type=2", "synth.pairs_per_role=1"])
    summary = run_corpus(cfg)
    assert summary["run"]["ran"] == ["001_can"] and summary["records"] > 0
    assert summary["run"]["skipped"]["flat"].startswith("MeshImportError") and "volume" in summary["run"]["skipped"]["flat"]
    recs = load_corpus(out)
    assert {r.object_id for r in recs} == {"001_can"}
    assert json.loads((out / "001_can.json").read_text())["class_name"] == "can"
