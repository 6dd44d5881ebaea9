"""``python -m synmandex_data retarget``: records npz -> RobotSeed json per object that refine reads."""
import json

import numpy as np

from synmandex_data.cli import load_config
from synmandex_data.human_prior.records import save_records
from synmandex_data.retarget.commands import as_arrays, main
from synmandex_envs.robots.spec import load_builtin



def test_retarget_command_writes_seed_json_refine_can_read(tmp_path, pregrasp):
    recs = [pregrasp("right", "bottle_000", seed=1), pregrasp("left", "bottle_000", pair_id=0, seed=2),
            pregrasp("right", "bottle_000", pair_id=0, seed=3), pregrasp("right", "mug_000", seed=4)]
    save_records(tmp_path / "recs.npz", recs)
    cfg = load_config("retarget", [f"records={tmp_path / 'recs.npz'}", f"out_dir={tmp_path / 'seeds'}",
                                   f"cache_dir={tmp_path / 'cache'}", "real_motion=false", "geort.steps=2",
                                   "++geort.n_synthetic=64", "++geort.n_reachable=128", "++geort.chamfer_points=32",
                                   "++geort.hidden=[16]", "align.iters=2"])
    summary = main(cfg)  # default: right hands only, one seed each (the layout of `refine hands=[xhand_right]`)
    assert summary["records"] == 3 and summary["seeds"] == 3 and summary["records_dropped"] == 1
    assert json.loads((tmp_path / "seeds" / "summary.json").read_text())["seeds"] == 3
    from synmandex_data.grasp.refine import load_seeds

    seeds = load_seeds(tmp_path / "seeds", "bottle_000", 10)
    assert [s.side for s in seeds] == ["right", "right"]
    assert all(s.provenance.source == "human_prior" for s in seeds)
    arr = as_arrays(tmp_path / "seeds" / "bottle_000.json")
    lower, upper = load_builtin("xhand_right").joint_limits()
    assert arr["right"][2].shape == (2, 12) and np.all(arr["right"][2] >= lower - 1e-6)
    # Resumable: a second run skips both objects.
    assert main(cfg)["done_before"] == 2
    # Bimanual layout: only the complete left + right pair, as one two-hand seed.
    cfg2 = load_config("retarget", [f"records={tmp_path / 'recs.npz'}", f"out_dir={tmp_path / 'bi'}",
                                    f"cache_dir={tmp_path / 'cache'}", "real_motion=false", "geort.steps=2",
                                    "++geort.n_synthetic=64", "++geort.n_reachable=128", "++geort.chamfer_points=32",
                                    "++geort.hidden=[16]", "align.iters=2", "bimanual=true",
                                    "hands=[xhand_left,xhand_right]"])
    summary = main(cfg2)
    assert summary["seeds"] == 1 and summary["records"] == 2
    seeds = load_seeds(tmp_path / "bi", "bottle_000", 10)
    assert [s.side for s in seeds] == ["both"]
    # mug_000 has no left + right pair: skipped with its reason, the run goes on.
    assert "mug_000" in summary["run"]["skipped"] and "no pre-grasp records usable" in summary["run"]["skipped"]["mug_000"]


def test_retarget_command_applies_the_seed_filter_against_refinement_geometry(tmp_path, pregrasp):
    """The written seeds are the unfiltered ones checked / repaired / ordered by ``seed_filter`` against
    the geometry refinement uses (``filter_geometry``), and the summary counts them."""
    from synmandex_data.grasp.refine import load_seeds
    from synmandex_data.retarget.seedfilter import SeedFilterConfig, filter_geometry, filter_seeds
    from synmandex_envs.objects.source import load_object

    recs = [pregrasp("right", "bottle_000", seed=s) for s in range(6)]
    save_records(tmp_path / "recs.npz", recs)
    base = [f"records={tmp_path / 'recs.npz'}", f"cache_dir={tmp_path / 'cache'}", "real_motion=false", "geort.steps=2",
            "++geort.n_synthetic=64", "++geort.n_reachable=128", "++geort.chamfer_points=32", "++geort.hidden=[16]",
            "align.iters=2"]
    main(load_config("retarget", base + [f"out_dir={tmp_path / 'raw'}", "seed_filter.enabled=false"]))
    summary = main(load_config("retarget", base + [f"out_dir={tmp_path / 'flt'}", "seed_filter.max_backoff=0.03"]))
    raw = load_seeds(tmp_path / "raw", "bottle_000")
    got = load_seeds(tmp_path / "flt", "bottle_000")
    obj, models = filter_geometry(load_object("bottle_000"), hands=["xhand_right"])
    want = filter_seeds(raw, models, obj, SeedFilterConfig(max_backoff=0.03))
    assert len(got) == len(raw) == 6
    assert [s.provenance.seed_index for s in got] == [s.provenance.seed_index for s in want.seeds]
    for a, b in zip(got, want.seeds):
        np.testing.assert_allclose(a.poses[0].position, b.poses[0].position, atol=1e-6)
    rep = want.report()
    assert summary["seed_filter"] == {k: rep[k] for k in ("seeds_in", "pass_as_given", "pass", "repaired")}
    assert summary["objects"]["bottle_000"]["filter"]["seeds_in"] == 6
    assert rep["pass_as_given"] < rep["seeds_in"]  # these records do give failing hands (1 repaired, 1 not)
