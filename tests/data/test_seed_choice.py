"""generate's seed stage (synmandex_data/seed_choice.py): one-hand prior seeds oversampled with every
filtered seed kept, then the reach choice."""
from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

from synmandex_data.pipeline import GenerateJob
from synmandex_data.seed_choice import SeedChoice


def _prior_job(tmp_path, **kw) -> GenerateJob:
    ckpt = tmp_path / "prior.pt"
    ckpt.write_bytes(b"")  # only its existence is checked here
    return GenerateJob(out_dir="/tmp/unused", source="human_prior", hands=["xhand_right"], n_seeds=3,
                       refine={"init_random": {"oversample": 2}}, execute={"object_xy": [0.1, 0.0]},
                       prior={"checkpoint": str(ckpt)}, retarget={"seed_filter": {"oversample": 4}}, **kw)


def test_the_job_hands_its_config_to_its_seed_choice(tmp_path):
    job = _prior_job(tmp_path, pairing={"seed_oversample": 5})
    choice = job.seed_choice()
    assert (choice.source, choice.hands, choice.n_seeds, choice.device) == ("human_prior", ["xhand_right"], 3, "cpu")
    assert choice.pairing is job._pairing and choice.retarget == job.retarget and choice.execute == job.execute
    assert not choice.bimanual and not job.bimanual


def test_one_hand_prior_seeds_are_oversampled_with_every_filtered_seed_kept(tmp_path, monkeypatch):
    seen = {}

    def fake_prior_seeds(self, asset, seed):
        seen.update(n=self.n_seeds, hands=self.hands, reach=self.pairing.reach_seeds, seed=seed,
                    oversample=self.retarget["seed_filter"]["oversample"])
        return ["drawn"]

    monkeypatch.setattr(SeedChoice, "prior_seeds", fake_prior_seeds)
    choice = _prior_job(tmp_path, pairing={"seed_oversample": 5}).seed_choice()
    assert choice.oversampled_seeds(None, "xhand_right", 7) == ["drawn"]
    # 5 x 3 drawn, the seed filter keeps them all (its own oversampling replaced), no second reach choice
    assert seen == {"n": 15, "hands": ["xhand_right"], "reach": False, "seed": 7, "oversample": 1}


def test_one_hand_prior_seeds_go_through_the_reach_choice_by_default(tmp_path, monkeypatch):
    import synmandex_data.execute.pairs as pairs

    calls = []
    monkeypatch.setattr(SeedChoice, "oversampled_seeds", lambda self, asset, hand, seed: ["a", "b", "c", "d"])
    monkeypatch.setattr(pairs, "reachable_seeds",
                        lambda executor, seeds, n, branches, seed: calls.append((seeds, n, branches)) or (seeds[:n], 2))
    monkeypatch.setattr("synmandex_data.execute.stage.ObjectExecutor.__init__", lambda self, *a, **k: None)
    monkeypatch.setattr("synmandex_data.execute.stage.ObjectExecutor.close", lambda self: None)
    choice = _prior_job(tmp_path).seed_choice()
    assert choice.pairing.reach_seeds is True  # the default
    assert choice.prior_seeds(SimpleNamespace(object_id="obj"), 0) == ["a", "b", "c"]
    assert calls == [(["a", "b", "c", "d"], 3, choice.pairing.branches)]


def test_prior_grasp_type_reaches_the_sampler(tmp_path, monkeypatch):
    """generate's ``prior.grasp_type`` conditions every one-hand prior draw on that label (and null keeps the
    checkpoint's label mix); the checkpoint keys are not sampler keys."""
    import synmandex_data.human_prior.commands as commands

    seen = []
    monkeypatch.setattr(commands, "cached_prior", lambda ckpt, bps, device: "prior")
    monkeypatch.setattr(commands, "sample_object", lambda prior, asset, cfg, seed: seen.append(cfg) or ["rec"])
    monkeypatch.setattr(SeedChoice, "retargeted", lambda self, records, seed, source, asset=None: records)
    for grasp_type in ("power_wrap", None):
        job = _prior_job(tmp_path, pairing={"reach_seeds": False})
        job = replace(job, prior={**job.prior, "grasp_type": grasp_type, "ddim_steps": 5})
        assert job.seed_choice().prior_seeds(SimpleNamespace(object_id="obj"), 0) == ["rec"]
    assert [(c.grasp_type, c.side, c.ddim_steps) for c in seen] == [("power_wrap", "right", 5), (None, "right", 5)]


def test_a_prior_label_or_key_the_sampler_lacks_fails_when_the_job_is_built(tmp_path):
    import pytest

    from synmandex_data.pipeline import GenerateError

    job = _prior_job(tmp_path)
    with pytest.raises(GenerateError, match="power_grip"):
        replace(job, prior={**job.prior, "grasp_type": "power_grip"})
    with pytest.raises(GenerateError, match="grasp_typ"):
        replace(job, prior={**job.prior, "grasp_typ": "power_wrap"})
    assert replace(job, prior={**job.prior, "grasp_type": "hook"}).prior["grasp_type"] == "hook"
