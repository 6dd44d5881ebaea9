"""The refine command end to end on one manifest object (tiny budget): files, summary, resume."""
from __future__ import annotations

import json

import numpy as np
import pytest

from synmandex_data.cli import COMMANDS, load_config
from synmandex_data.grasp.refine import Admission, RefineConfig, RefineError, failure_reason, main
from synmandex_data.grasp.metrics import GraspMetrics
from synmandex_data.records import FailureReason


def _cfg(tmp_path, *extra):
    return load_config("refine", [f"out_dir={tmp_path}", "object_ids=[ball_000]", "n_seeds=6",
                                  "optimizer.steps=16", "sdf.resolution=20", "object_points=64", *extra])


def test_command_registered_and_subset_spread():
    import synmandex_data  # noqa: F401  (registers the commands)

    from synmandex_data.config import plain
    from synmandex_data.runner import ObjectSelection

    assert COMMANDS["refine"] == "synmandex_data.grasp.refine:main"
    cfg = load_config("refine", ["n_objects=4"])
    refs, skipped = ObjectSelection.from_config(plain(cfg)).resolve()
    ids = [r.object_id for r in refs]
    assert len(ids) == 4 and len({i.rsplit("_", 1)[0] for i in ids}) == 4 and not skipped  # spread over classes


def test_whole_yaml_converts_to_a_refine_config():
    from synmandex_data.config import plain

    c = plain(load_config("refine", ["hands=[xhand_left,xhand_right]", "stability.enabled=true", "table=false",
                                     "energy.weights.contact=7.0", "optimizer.steps=12"]))
    rcfg = RefineConfig.from_dict(c)
    assert rcfg.hands == ["xhand_left", "xhand_right"] and rcfg.tag == "xhand_left+xhand_right_random_notable"
    assert rcfg.weights.contact == 7.0 and rcfg.optimizer.steps == 12 and rcfg.stability is not None
    assert rcfg.stability.timestep == pytest.approx(c["stability"]["timestep"])
    assert RefineConfig.from_dict({**c, "stability": {"enabled": False}}).stability is None
    with pytest.raises(RefineError, match="unknown refine keys"):
        RefineConfig.from_dict({**c, "n_seed": 3})
    with pytest.raises(RefineError, match="init must be"):
        RefineConfig.from_dict({**c, "init": "human"})


def test_failure_reason_order():
    ok = GraspMetrics(q1=0.1, max_penetration_m=0.0005, n_contact_regions=4, force_closure=True, contact_success=True)
    adm = Admission()
    assert failure_reason(ok, {}, adm) is None
    deep = GraspMetrics(0.1, 0.01, 4, True, True)
    assert failure_reason(deep, {}, adm) == FailureReason.penetration
    few = GraspMetrics(0.0, 0.0, 2, False, False)
    assert failure_reason(few, {}, adm) == FailureReason.too_few_contacts
    nofc = GraspMetrics(-0.1, 0.0, 3, False, True)
    assert failure_reason(nofc, {}, adm) == FailureReason.no_force_closure
    assert failure_reason(ok, {"table": 0.01}, adm) == FailureReason.table_collision


@pytest.mark.slow
def test_refine_writes_results_summary_gallery_and_resumes(tmp_path):
    table = main(_cfg(tmp_path))
    out = tmp_path / "xhand_right_random"
    npz = np.load(out / "ball_000.npz")
    assert npz["right_position"].shape == (6, 3) and npz["right_joints"].shape == (6, 12)
    assert npz["q1"].shape == (6,) and set(npz["failure"]) <= {""} | {f.value for f in FailureReason}
    meta = json.loads((out / "ball_000.json").read_text())
    assert len(meta["grasps"]) == 6 and meta["grasps"][0]["provenance"]["source"] == "random"
    row = table["xhand_right_random"]
    assert row["candidates"] == 6 and 0 <= row["fc_pct"] <= 100 and row["penetration_mm_mean"] >= 0
    md = (tmp_path / "summary.md").read_text()
    assert md.count("| xhand_right_random |") == 1
    assert "| ball | 1 |" in md and row["classes"]["ball"]["candidates"] == 6  # per-class breakdown
    assert row["classes"]["ball"]["fc_pct"] == pytest.approx(row["fc_pct"])
    assert (tmp_path / "summary.png").stat().st_size > 1000
    assert (out / "gallery" / "ball_000.png").stat().st_size > 1000
    stamp = (out / "ball_000.npz").stat().st_mtime_ns
    main(_cfg(tmp_path))  # resumable: the finished object is skipped, not recomputed
    assert (out / "ball_000.npz").stat().st_mtime_ns == stamp


@pytest.mark.slow
def test_two_workers_give_the_same_results_as_one(tmp_path):
    """Objects refined in spawned worker processes match the inline run seed for seed."""
    def cfg(out, *extra):
        return load_config("refine", [f"out_dir={out}", "object_ids=[ball_000,can_001]", "n_seeds=6",
                                      "optimizer.steps=16", "sdf.resolution=20", "object_points=64",
                                      "gallery.enabled=false", *extra])

    one, two = cfg(tmp_path / "one"), cfg(tmp_path / "two", "workers=2")
    main(one)
    table = main(two)
    assert table["xhand_right_random"]["objects"] == 2
    for obj in ("ball_000", "can_001"):
        a = np.load(tmp_path / "one" / "xhand_right_random" / f"{obj}.npz")
        b = np.load(tmp_path / "two" / "xhand_right_random" / f"{obj}.npz")
        np.testing.assert_allclose(a["right_joints"], b["right_joints"], atol=1e-6)
        np.testing.assert_array_equal(a["failure"], b["failure"])


def test_table_switch_sets_the_plane_and_the_result_tag(tmp_path):
    from synmandex_data.grasp.refine import object_geometry
    from synmandex_envs.objects import get_object

    asset = get_object("marker_000")
    on = object_geometry(asset, _cfg(tmp_path), "cpu")
    off = object_geometry(asset, _cfg(tmp_path, "table=false"), "cpu")
    assert np.isfinite(on.table_offset) and on.rest_matrix is not None
    # The lowest object point rests on the table plane (height ~0) when the table is on.
    assert float(on.height(on.points).min()) == pytest.approx(0.0, abs=2e-3)
    assert off.table_offset == float("inf") and off.rest_matrix is None


@pytest.mark.slow
def test_floating_object_results_get_their_own_folder(tmp_path):
    main(_cfg(tmp_path, "table=false", "n_seeds=2", "optimizer.steps=4", "gallery.enabled=false"))
    assert (tmp_path / "xhand_right_random_notable" / "ball_000.npz").is_file()
    assert not (tmp_path / "xhand_right_random").exists()


def test_bad_worker_count_is_rejected(tmp_path):
    from synmandex_data.runner import RunnerError

    with pytest.raises(RunnerError, match="workers"):
        main(_cfg(tmp_path, "workers=0"))


@pytest.mark.slow
def test_refine_a_mesh_folder_skips_what_cannot_be_imported(tmp_path):
    import trimesh

    meshes = tmp_path / "meshes"
    (meshes / "007_red_can").mkdir(parents=True)
    trimesh.creation.cylinder(0.03, 0.1).export(meshes / "007_red_can" / "textured.obj")
    (meshes / "empty.stl").write_bytes(b"")
    out = tmp_path / "out"
    table = main(load_config("refine", [f"out_dir={out}", f"object_dir={meshes}", "n_objects=null", "n_seeds=4",
                                        "optimizer.steps=8", "sdf.resolution=20", "object_points=64",
                                        "gallery.enabled=false"]))
    row = table["xhand_right_random"]
    assert row["objects"] == 1 and row["candidates"] == 4 and "red_can" in row["classes"]
    run = json.loads((out / "run_xhand_right_random.json").read_text())
    assert run["ran"] == ["007_red_can"] and "empty file" in run["skipped"]["empty"]
    assert np.load(out / "xhand_right_random" / "007_red_can.npz")["right_joints"].shape == (4, 12)


def test_given_random_seeds_refined_unprepared_match_the_internal_random_draw():
    """``refine_object(seeds=random_seeds(...), prepare=False)`` is the seeds=None path (what generate's
    reach choice of random seeds relies on); prepared (``init_seeds`` on), the same seeds start elsewhere."""
    from synmandex_data.grasp.init import random_seeds
    from synmandex_data.grasp.refine import cached_hand_models, object_geometry, refine_object
    from synmandex_data.runner import ObjectSelection

    asset = ObjectSelection.from_config({"object_ids": ["ball_000"]}).resolve()[0][0].load()
    cfg = RefineConfig.from_dict({"n_seeds": 3, "optimizer": {"steps": 4}, "sdf": {"resolution": 20},
                                  "object_points": 64, "init_seeds": {"enabled": True, "open": 1.0}})
    models = cached_hand_models(tuple(cfg.hands), "cpu")
    seeds = random_seeds(models, asset.mesh, object_geometry(asset, cfg, "cpu"), asset.object_id, 3, 5, cfg.init_random)

    def roots(**kw):
        return np.stack([g.poses[0].position for g in refine_object(asset, models, cfg, "cpu", rng_seed=5, **kw).grasps])

    internal = roots()
    np.testing.assert_allclose(roots(seeds=seeds, prepare=False), internal, atol=1e-9)
    assert np.abs(roots(seeds=seeds) - internal).max() > 1e-4


def test_seeded_optimizer_overrides_reach_given_seeds_only():
    """``optimizer.seeded`` (here the nearest-pad contact set) changes the refinement of given, prepared
    seeds and leaves given random seeds (``prepare=False``) exactly as without it."""
    from synmandex_data.grasp.init import random_seeds
    from synmandex_data.grasp.refine import cached_hand_models, object_geometry, refine_object
    from synmandex_data.runner import ObjectSelection

    asset = ObjectSelection.from_config({"object_ids": ["ball_000"]}).resolve()[0][0].load()
    base = {"n_seeds": 3, "optimizer": {"steps": 6, "resample_every": 0}, "sdf": {"resolution": 20},
            "object_points": 64}
    plain_cfg = RefineConfig.from_dict(base)
    seeded_cfg = RefineConfig.from_dict({**base, "optimizer": {**base["optimizer"],
                                                               "seeded": {"contact_init": "nearest"}}})
    models = cached_hand_models(tuple(plain_cfg.hands), "cpu")
    seeds = random_seeds(models, asset.mesh, object_geometry(asset, plain_cfg, "cpu"), asset.object_id, 3, 5,
                         plain_cfg.init_random)

    def roots(cfg, **kw):
        return np.stack([g.poses[0].position for g in refine_object(asset, models, cfg, "cpu", seeds=seeds, rng_seed=5,
                                                                    **kw).grasps])

    np.testing.assert_allclose(roots(seeded_cfg, prepare=False), roots(plain_cfg, prepare=False), atol=1e-9)
    assert np.abs(roots(seeded_cfg) - roots(plain_cfg)).max() > 1e-5


def test_seed_regularizer_weight_holds_given_seeds_near_their_start():
    """``init_seeds.reg`` weighs Eq. 4's ``||q - q_init||^2`` for given seeds: a strong pull keeps the refined
    joints (the term's largest part: rad^2 against m^2 for the wrist) nearer the seeds' than without it;
    given random seeds (``prepare=False``) ignore it."""
    from synmandex_data.grasp.init import random_seeds
    from synmandex_data.grasp.refine import cached_hand_models, object_geometry, refine_object
    from synmandex_data.runner import ObjectSelection

    asset = ObjectSelection.from_config({"object_ids": ["ball_000"]}).resolve()[0][0].load()
    base = {"n_seeds": 4, "optimizer": {"steps": 30, "patience": 0}, "sdf": {"resolution": 20}, "object_points": 64}
    free, held = RefineConfig.from_dict(base), RefineConfig.from_dict({**base, "init_seeds": {"reg": 1e4}})
    assert free.init_seeds.reg is None and free.weights.reg == 0.0
    models = cached_hand_models(tuple(free.hands), "cpu")
    seeds = random_seeds(models, asset.mesh, object_geometry(asset, free, "cpu"), asset.object_id, 4, 5, free.init_random)
    start = np.stack([s.poses[0].joints for s in seeds])

    def moved(cfg, **kw):
        res = refine_object(asset, models, cfg, "cpu", seeds=seeds, rng_seed=5, **kw)
        return np.abs(np.stack([g.poses[0].joints for g in res.grasps]) - start).mean(1)

    assert moved(held).mean() < 0.5 * moved(free).mean()
    np.testing.assert_allclose(moved(held, prepare=False), moved(free, prepare=False), atol=1e-9)
    with pytest.raises(Exception, match="reg"):
        RefineConfig.from_dict({"init_seeds": {"reg": -1.0}})
