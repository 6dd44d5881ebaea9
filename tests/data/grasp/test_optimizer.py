"""The batched optimizer on a sphere object from fixed seeds: it lowers energy and penetration,
is deterministic, and its metrics follow the Table-2 definitions."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.grasp.energies import EnergyWeights, HandModel, ObjectGeometry
from synmandex_data.grasp.init import RandomInitConfig, random_wrist_poses
from synmandex_data.grasp.optimizer import (GraspOptimizer, MetricsConfig, OptimizerConfig, OptimizerError,
                                            _propose, candidate_metrics, sample_contacts)
from synmandex_envs.robots.spec import load_builtin

R = 0.04  # = SPHERE_RADIUS of the sphere_on_table fixture (conftest.py)


@pytest.fixture(scope="module")
def setup(sphere_on_table):
    mesh, sdf, rest = sphere_on_table
    obj = ObjectGeometry.from_mesh(mesh, sdf, rest, n_points=64)
    model = HandModel(load_builtin("xhand_right"))
    # Seeds that start 1 cm *inside* the surface (palm centre), so penetration is positive at step 0.
    cfg = RandomInitConfig(distance_min=-0.01, distance_max=-0.005, jitter_deg=10.0)
    root, q = random_wrist_poses(model, mesh, obj, 8, cfg, np.random.default_rng(3))
    return mesh, obj, model, root, q


CFG = dict(steps=40, patience=0, resample_every=5, seed=0)


def _energy(opt, root, q, contacts):
    hands_init = {"right": (root, q)}
    vars_ = opt._variables(hands_init)
    with torch.no_grad():
        return opt._energy(vars_, hands_init, contacts, opt.weights)


def test_optimizer_reduces_energy_and_penetration(setup):
    _, obj, model, root, q = setup
    opt = GraspOptimizer({"right": model}, obj, EnergyWeights(), OptimizerConfig(**CFG))
    res = opt.run({"right": (root, q)})
    start_total, start_terms = _energy(opt, root, q, res.contacts)
    assert float(start_terms["penetration"].mean()) > 0.01
    assert float(res.terms["penetration"].mean()) < 0.2 * float(start_terms["penetration"].mean())
    assert float(res.energy.mean()) < float(start_total.mean())
    assert res.steps == CFG["steps"]
    lo, hi = model.lower, model.upper
    assert bool(((res.joints["right"] >= lo - 1e-6) & (res.joints["right"] <= hi + 1e-6)).all())
    rot = res.roots["right"][:, :3, :3]
    assert torch.allclose(rot @ rot.transpose(1, 2), torch.eye(3).expand(8, 3, 3), atol=1e-5)


def test_optimizer_is_deterministic(setup):
    _, obj, model, root, q = setup
    a = GraspOptimizer({"right": model}, obj, EnergyWeights(), OptimizerConfig(**CFG)).run({"right": (root, q)})
    b = GraspOptimizer({"right": model}, obj, EnergyWeights(), OptimizerConfig(**CFG)).run({"right": (root, q)})
    assert torch.equal(a.joints["right"], b.joints["right"]) and torch.equal(a.roots["right"], b.roots["right"])
    assert torch.equal(a.contacts["right"], b.contacts["right"])


def test_early_stop_when_converged(setup):
    _, obj, model, root, q = setup
    cfg = OptimizerConfig(steps=400, patience=5, tol=0.5, close_frac=0.0, seed=0)
    res = GraspOptimizer({"right": model}, obj, EnergyWeights(), cfg).run({"right": (root, q)})
    assert res.steps < 400


def test_contact_sampling_thumb_plus_distinct_regions(setup):
    model = setup[2]
    c = sample_contacts(model, 50, 4, torch.Generator().manual_seed(0))
    reg = model.pad_regions[c]
    assert bool((reg[:, 0] == 0).all())
    assert all(len(set(r.tolist())) == 4 for r in reg)


def test_mismatched_sides_rejected(setup):
    _, obj, model, root, q = setup
    with pytest.raises(OptimizerError):
        GraspOptimizer({"right": model}, obj).run({"left": (root, q)})


def test_candidate_metrics_definitions(setup):
    _, obj, model, root, q = setup
    far = root.clone()
    far[:, :3, 3] += 1.0  # a hand 1 m away: no contacts, no penetration, no force closure
    m = candidate_metrics(obj, {"right": model}, {"right": far}, {"right": q}, MetricsConfig())
    assert all(x.n_contact_regions == 0 and not x.force_closure and x.max_penetration_m == 0 for x in m)
    inside = candidate_metrics(obj, {"right": model}, {"right": root}, {"right": q}, MetricsConfig())
    # seeds start 5-10 mm inside: the deepest sphere is deeper than that
    assert min(x.max_penetration_m for x in inside) > 0.005
    assert all(x.contact_success == (x.n_contact_regions >= 3) for x in inside)


def test_bimanual_optimizes_both_hands_and_separates_them(setup):
    mesh, obj, right, _, _ = setup
    left = HandModel(load_builtin("xhand_left"))
    models = {"left": left, "right": right}
    rng = np.random.default_rng(0)
    cfg = RandomInitConfig(distance_min=0.0, distance_max=0.005)
    init = {s: random_wrist_poses(m, mesh, obj, 4, cfg, rng) for s, m in models.items()}
    # both hands start at the same place: maximal inter-hand overlap
    init["left"] = (init["right"][0].clone(), init["left"][1])
    opt = GraspOptimizer(models, obj, EnergyWeights(), OptimizerConfig(steps=30, patience=0, seed=0))
    with torch.no_grad():
        start = opt._energy(opt._variables(init), init, {s: sample_contacts(m, 4, 4, torch.Generator().manual_seed(0))
                                                          for s, m in models.items()}, opt.weights)[1]
    res = opt.run(init)
    assert set(res.roots) == {"left", "right"} and res.joints["left"].shape == (4, 12)
    assert float(start["inter_hand"].mean()) > 0.05
    assert float(res.terms["inter_hand"].mean()) < 0.2 * float(start["inter_hand"].mean())
    m = candidate_metrics(obj, models, res.roots, res.joints, MetricsConfig())
    assert len(m) == 4


def test_resample_score_equals_full_energy_contact_score(setup):
    # _resample scores contact sets without the collision terms; the score must be that of the
    # full grasp_energy terms, bitwise, for one hand and for two.
    # With the per-hand force-closure term on, both must include it (two hands).
    mesh, obj, right, root, q = setup
    left = HandModel(load_builtin("xhand_left"))
    per_hand = EnergyWeights.from_dict({"force_closure_hand": 100.0})
    for models, weights in (({"right": right}, EnergyWeights()), ({"left": left, "right": right}, EnergyWeights()),
                            ({"left": left, "right": right}, per_hand)):
        opt = GraspOptimizer(models, obj, weights, OptimizerConfig(**CFG))
        init = {s: (root, q) for s in models}
        vars_ = opt._variables(init)
        gen = torch.Generator().manual_seed(0)
        sets = [{s: sample_contacts(m, 8, 5, gen) for s, m in models.items()}]
        sets.append({s: _propose(models[s], c, gen) for s, c in sets[0].items()})
        w = opt._weights_at(3)
        fast = opt._contact_scores(vars_, sets, w)
        with torch.no_grad():
            full = [opt._contact_score(opt._energy(vars_, init, c, w)[1], w) for c in sets]
        assert all(torch.equal(a, b) for a, b in zip(fast, full))
        assert not torch.equal(full[0], full[1])
        if weights is per_hand:
            unweighted = opt._contact_scores(vars_, sets, EnergyWeights())
            assert all(bool((a > b).any()) for a, b in zip(fast, unweighted))


def test_resample_keeps_the_best_of_several_proposals(setup):
    # With n proposals per seed, _resample returns the lowest-scoring of the current set and the
    # n proposals (ties keep the earliest, so an unimproved seed keeps its current set).
    _, obj, model, root, q = setup
    opt = GraspOptimizer({"right": model}, obj, EnergyWeights(), OptimizerConfig(**{**CFG, "proposals": 3}))
    init = {"right": (root, q)}
    vars_, w = opt._variables(init), opt._weights_at(3)
    current = {"right": sample_contacts(model, 8, 5, torch.Generator().manual_seed(1))}
    got = opt._resample(vars_, init, current, w, torch.Generator().manual_seed(2))["right"]
    gen = torch.Generator().manual_seed(2)
    sets = [current] + [{"right": _propose(model, current["right"], gen)} for _ in range(3)]
    scores = torch.stack(opt._contact_scores(vars_, sets, w))  # (4, B)
    pick = scores.argmin(0)
    expected = torch.stack([c["right"] for c in sets])[pick, torch.arange(8)]
    assert torch.equal(got, expected)
    assert (pick > 0).any()  # some proposal won: the test exercises the switch
    chosen = scores.gather(0, pick[None])[0]
    assert torch.all(chosen <= scores[0]) and torch.all(chosen <= scores.min(0).values)


@pytest.mark.parametrize("bad", [{"proposals": -1}, {"steps": 0}, {"n_contacts": 0}])
def test_bad_schedule_values_are_rejected(bad):
    with pytest.raises(OptimizerError, match=next(iter(bad))):
        OptimizerConfig.from_dict(bad)


def test_best_energy_is_minimum_over_closing_steps(setup, monkeypatch):
    # Each seed returns its lowest full-weight energy of the closing phase (whose weights the
    # result is scored with): record the per-seed totals of every gradient step and compare.
    _, obj, model, root, q = setup
    cfg = OptimizerConfig(**CFG)
    opt = GraspOptimizer({"right": model}, obj, EnergyWeights(), cfg)
    totals = []
    real = opt._energy

    def recording(vars_, init, contacts, w):
        out = real(vars_, init, contacts, w)
        if torch.is_grad_enabled():
            totals.append(out[0].detach().clone())
        return out

    monkeypatch.setattr(opt, "_energy", recording)
    res = opt.run({"right": (root, q)})
    assert len(totals) == res.steps == cfg.steps
    first_closing = next(s for s in range(cfg.steps) if opt._closing(s))
    best = torch.stack(totals[first_closing:]).min(0).values
    assert torch.allclose(res.energy, best, rtol=1e-6, atol=1e-6)
    assert bool((res.energy < torch.stack(totals[first_closing:])[0]).any())  # it did improve


def test_nearest_contacts_pick_the_pads_nearest_the_surface(setup):
    # Slot 0 is the thumb pad of smallest |SDF|; the other slots are the k - 1 non-thumb regions whose
    # nearest pad is closest to the surface, each with that pad (brute force over every region below).
    from synmandex_data.grasp.optimizer import nearest_contacts

    _, obj, model, root, q = setup
    k = 4
    got = nearest_contacts(model, obj, root, q, k)
    with torch.no_grad():
        d = obj.sdf.distance(model.geometry(root, q)["pads"]).abs()
    reg = model.pad_regions
    for b in range(len(root)):
        per_region = {}
        for r in range(6):
            idx = torch.nonzero(reg == r).flatten()
            if len(idx):
                per_region[r] = (float(d[b, idx].min()), int(idx[d[b, idx].argmin()]))
        assert int(got[b, 0]) == per_region[0][1]
        others = sorted((v for r, v in per_region.items() if r > 0))[: k - 1]
        assert sorted(got[b, 1:].tolist()) == sorted(p for _, p in others)
        # every chosen non-thumb pad is at least as near as every region's nearest pad left out
        left_out = [v[0] for r, v in per_region.items() if r > 0 and v[1] not in got[b].tolist()]
        assert max(float(d[b, p]) for p in got[b, 1:]) <= min(left_out) + 1e-9
    # a different seed pose moves the choice: the selection follows the seed, not a fixed set
    flipped = root.clone()
    flipped[:, :3, 3] = -flipped[:, :3, 3]  # the palm now faces away from the sphere
    assert not torch.equal(nearest_contacts(model, obj, flipped, q, k), got)


def test_contact_init_nearest_starts_from_the_nearest_set(setup, monkeypatch):
    # With contact_init=nearest and no resampling the run keeps exactly nearest_contacts' set;
    # random (the default) draws another one.
    from synmandex_data.grasp.optimizer import nearest_contacts

    _, obj, model, root, q = setup
    base = {**CFG, "steps": 6, "resample_every": 0}
    near = GraspOptimizer({"right": model}, obj, EnergyWeights(),
                          OptimizerConfig(**base, contact_init="nearest")).run({"right": (root, q)})
    assert torch.equal(near.contacts["right"], nearest_contacts(model, obj, root, q, OptimizerConfig().n_contacts))
    rand = GraspOptimizer({"right": model}, obj, EnergyWeights(), OptimizerConfig(**base)).run({"right": (root, q)})
    assert not torch.equal(rand.contacts["right"], near.contacts["right"])


def test_keep_regions_proposals_stay_in_their_regions(setup):
    model = setup[2]
    cur = sample_contacts(model, 64, 5, torch.Generator().manual_seed(0))
    gen = torch.Generator().manual_seed(1)
    kept = _propose(model, cur, gen, keep_regions=True)
    assert torch.equal(model.pad_regions[kept], model.pad_regions[cur])
    moved = _propose(model, cur, torch.Generator().manual_seed(1))
    assert not torch.equal(model.pad_regions[moved], model.pad_regions[cur])  # the default may change regions


def test_seeded_overrides_apply_only_through_for_seeds():
    cfg = OptimizerConfig.from_dict({"contact_init": "random", "seeded": {"contact_init": "nearest",
                                                                          "keep_regions": True}})
    assert cfg.contact_init == "random" and not cfg.keep_regions
    seeded = cfg.for_seeds()
    assert seeded.contact_init == "nearest" and seeded.keep_regions and seeded.seeded == {}
    assert OptimizerConfig().for_seeds() == OptimizerConfig()
    with pytest.raises(OptimizerError, match="contact_init"):
        OptimizerConfig(contact_init="human")
    with pytest.raises(OptimizerError, match="seeded"):
        OptimizerConfig(seeded={"not_a_key": 1})
    with pytest.raises(OptimizerError, match="contact_init"):
        OptimizerConfig(seeded={"contact_init": "human"})


def test_regions_contacts_keep_the_nearest_regions_with_random_pads(setup):
    from synmandex_data.grasp.optimizer import nearest_contacts

    _, obj, model, root, q = setup
    near = nearest_contacts(model, obj, root, q, 5)
    reg = nearest_contacts(model, obj, root, q, 5, torch.Generator().manual_seed(0))
    assert torch.equal(model.pad_regions[reg], model.pad_regions[near])
    assert not torch.equal(reg, near)  # the pads inside the regions are drawn, not the nearest
