"""The per-object runner: seed rule, atomic writes, skip-if-done, skipped objects, executors."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from synmandex_data import runner
from synmandex_data.runner import (FilesDone, ObjectRef, ObjectSelection, RunConfig, RunnerError, SkipObject,
                                   atomic_write, object_seed, run_objects, write_json)
from synmandex_envs.objects import MeshImportError


def test_object_seed_is_seedsequence_of_seed_and_id_bytes():
    want = int(np.random.SeedSequence([3, *b"mug_007"]).generate_state(1)[0])
    assert object_seed(3, "mug_007") == want
    assert object_seed(3, "mug_007") != object_seed(4, "mug_007") != object_seed(3, "mug_008")
    assert 0 <= object_seed(0, "x") < 2**32


def test_atomic_write_bytes_text_and_writer(tmp_path):
    assert atomic_write(tmp_path / "a" / "b.bin", b"\x00\x01").read_bytes() == b"\x00\x01"  # makes the folder
    assert atomic_write(tmp_path / "t.txt", "héllo").read_text(encoding="utf-8") == "héllo"
    atomic_write(tmp_path / "x.npz", lambda f: np.savez(f, v=np.arange(3)))
    assert np.load(tmp_path / "x.npz")["v"].tolist() == [0, 1, 2]  # no ".npz" appended to the name
    write_json(tmp_path / "j.json", {"k": [1, 2]})
    assert json.loads((tmp_path / "j.json").read_text()) == {"k": [1, 2]}


def test_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    path = atomic_write(tmp_path / "r.json", "old")

    def boom(f):
        f.write(b"partial")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, boom)
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]


def _square(ref: ObjectRef, seed: int) -> dict:
    """A job: records its seed; skips ids starting with 'bad', raises a bug for 'bug'."""
    if ref.object_id.startswith("bad"):
        raise SkipObject("cannot use this one")
    if ref.object_id.startswith("mesh"):
        raise MeshImportError(ref.object_id, "not watertight")
    if ref.object_id == "bug":
        raise ZeroDivisionError("a real bug")
    return {"id": ref.object_id, "seed": seed}


def test_run_objects_seeds_order_and_skips(capsys):
    report = run_objects(_square, ["b", "a", "bad_1", "mesh_2", "c"], RunConfig(seed=5, progress=False),
                         skipped={"gone": "not in the manifest"})
    assert list(report.results) == ["b", "a", "c"]  # input order
    assert report.results["a"] == {"id": "a", "seed": object_seed(5, "a")}
    assert report.skipped["bad_1"] == "SkipObject: cannot use this one"
    assert report.skipped["mesh_2"].startswith("MeshImportError") and "not watertight" in report.skipped["mesh_2"]
    assert report.skipped["gone"] == "not in the manifest"
    out = capsys.readouterr().out
    assert "skipped bad_1: SkipObject: cannot use this one" in out and "skipped gone" in out
    d = report.to_dict()
    assert d["ran"] == ["b", "a", "c"] and set(d["seconds"]) == {"a", "b", "c", "bad_1", "mesh_2"}
    json.dumps(d)


def test_a_bug_stops_the_run():
    with pytest.raises(ZeroDivisionError):
        run_objects(_square, ["a", "bug"], RunConfig(progress=False))


def _write_marker(ref: ObjectRef, seed: int) -> int:
    out = Path(ref.object_dir)
    write_json(out / f"{ref.object_id}.json", {"seed": seed})
    return seed


def test_finished_objects_are_not_redone_unless_overwrite(tmp_path):
    refs = [ObjectRef(o, str(tmp_path)) for o in ("a", "b")]
    done = FilesDone(str(tmp_path))
    write_json(tmp_path / "a.json", {"seed": -1})
    report = run_objects(_write_marker, refs, RunConfig(progress=False), is_done=done)
    assert report.done_before == ["a"] and list(report.results) == ["b"]
    assert json.loads((tmp_path / "a.json").read_text()) == {"seed": -1}
    again = run_objects(_write_marker, refs, RunConfig(progress=False, overwrite=True), is_done=done)
    assert list(again.results) == ["a", "b"] and json.loads((tmp_path / "a.json").read_text())["seed"] >= 0
    assert FilesDone(str(tmp_path), (".json", ".npz"))(refs[0]) is False  # every suffix must exist


@pytest.mark.slow  # two spawned interpreters import the project (~10 s on 2 busy cores)
def test_two_spawned_workers_give_the_inline_results():
    ids = [f"o{i}" for i in range(4)] + ["bad_x"]
    inline = run_objects(_square, ids, RunConfig(seed=1, progress=False))
    pooled = run_objects(_square, ids, RunConfig(seed=1, workers=2, threads=1, progress=False))
    assert pooled.results == inline.results and list(pooled.results) == list(inline.results)
    assert pooled.skipped == inline.skipped


def test_executors_are_pluggable(monkeypatch):
    calls = []

    def backwards(fn, tasks, cfg):  # another executor: runs the tasks last-first
        calls.append(len(tasks))
        for i in reversed(range(len(tasks))):
            yield i, fn(*tasks[i])

    monkeypatch.setitem(runner.EXECUTORS, "backwards", backwards)
    report = run_objects(_square, ["a", "b", "c"], RunConfig(executor="backwards", progress=False))
    assert calls == [3] and list(report.results) == ["a", "b", "c"]
    with pytest.raises(RunnerError, match="unknown executor 'nope'"):
        run_objects(_square, ["a"], RunConfig(executor="nope", progress=False))


def test_run_config_from_a_command_config():
    cfg = RunConfig.from_config({"seed": 2, "workers": 2, "threads": 1, "split": "train", "out_dir": "x"})
    assert (cfg.seed, cfg.workers, cfg.threads, cfg.executor, cfg.overwrite) == (2, 2, 1, "local", False)
    with pytest.raises(RunnerError, match="workers"):
        RunConfig.from_config({"workers": 0})


def test_object_selection_from_a_command_config():
    sel = ObjectSelection.from_config({"split": "heldout", "n_objects": 3, "object_ids": None, "seed": 0})
    refs, skipped = sel.resolve()
    assert len(refs) == 3 and not skipped and all(r.object_dir is None for r in refs)
    refs, skipped = ObjectSelection.from_config({"object_ids": ["ball_000", "nope_999"]}).resolve()
    assert [r.object_id for r in refs] == ["ball_000"] and "nope_999" in skipped
    assert refs[0].load().object_id == "ball_000"
