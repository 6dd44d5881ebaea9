"""``generate``'s seed stage: the seeds one object's refinement starts from, by ``source``
(:class:`SeedChoice`, built by :meth:`synmandex_data.pipeline.GenerateJob.seed_choice`).

- ``random``: None (refinement draws ``n_seeds`` random seeds itself: the paper's Optimization-only
  baseline), or with ``pairing.reach_random`` (one hand) ``seed_oversample`` x ``n_seeds`` random
  seeds of which the ``n_seeds`` their own arm reaches are kept first;
- ``taxonomy``: the taxonomy synthesizer's pre-grasps (:mod:`synmandex_data.human_prior.synthesize`),
  retargeted (GeoRT-style, :mod:`synmandex_data.retarget.commands`) and seed-filtered;
- ``human_prior`` / ``retarget_only``: SynManDex-Human samples, retargeted and seed-filtered; one
  hand: oversampled and reach-ranked (``pairing.reach_seeds``); two hands: one-hand samples per side
  paired where both arms reach (``pairing.seeds=arm_aware``) or by index (:func:`paired_samples`).

Seeds are :class:`~synmandex_data.records.RobotSeed` lists in the object frame with their provenance.
It sits beside :mod:`synmandex_data.pipeline` because it composes the prior, the retargeting, the
random initialization and the execution layer's reach checks (:mod:`synmandex_data.execute.pairs`).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from synmandex_data.execute.pairs import PairingConfig

__all__ = ["SeedChoice", "is_bimanual", "paired_samples", "sampler_keys"]


def sampler_keys(prior: dict) -> dict:
    """The keys of generate's ``prior`` section that configure the sampler
    (:class:`~synmandex_data.human_prior.commands.SampleConfig`): all but the checkpoint, its BPS and
    the taxonomy synthesizer's overrides."""
    return {k: v for k, v in prior.items() if k not in ("checkpoint", "bps", "taxonomy")}


def is_bimanual(hands: list[str]) -> bool:
    """True when ``hands`` (hand names ending in ``_left`` / ``_right``) hold both sides."""
    return len({h.split("_")[-1] for h in hands}) == 2


@dataclass(frozen=True)
class SeedChoice:
    """The seed stage of one generate job: its source, hands, seed count and the config sections
    it reads (plain dicts as in :class:`~synmandex_data.pipeline.GenerateJob`); ``pairing`` is the
    job's validated :class:`~synmandex_data.execute.pairs.PairingConfig`."""

    source: str
    hands: list[str]
    n_seeds: int
    refine: dict
    execute: dict
    prior: dict
    retarget: dict
    device: str
    pairing: "PairingConfig"

    @property
    def bimanual(self) -> bool:
        return is_bimanual(self.hands)

    def seeds(self, asset, models, rcfg, seed: int) -> list | None:
        """The object's seeds by source (None: refinement draws its own random seeds). ``models``:
        side -> hand model and ``rcfg``: the job's ``RefineConfig`` (random seeds only)."""
        if self.source == "random":
            return self.random_seeds(asset, models, rcfg, seed)
        if self.source == "taxonomy":
            return self.taxonomy_seeds(asset, seed)
        return self.prior_seeds(asset, seed)

    def retargeted(self, records, seed: int, source: str, asset=None):
        """Human pre-grasp ``records`` -> robot seeds (``retarget`` config, ``source`` in their provenance),
        seed-filtered against the refinement's geometry when ``asset`` is given and the filter is on."""
        from synmandex_data.retarget.commands import RetargetConfig, retarget_models, retarget_object
        from synmandex_data.retarget.seedfilter import filter_geometry

        rcfg = RetargetConfig.from_dict({**self.retarget, "hands": list(self.hands), "bimanual": self.bimanual,
                                         "source": source})
        # Robot-side seed filter (retarget.seed_filter): penetration / table checked and repaired
        # against the geometry refinement uses, passing seeds first, n_seeds kept.
        geometry = filter_geometry(asset, self.refine, self.hands, self.device) \
            if asset is not None and rcfg.seed_filter.enabled else None
        return retarget_object(records, retarget_models(rcfg), rcfg, seed, geometry, int(self.n_seeds))

    def taxonomy_seeds(self, asset, seed: int):
        """Seeds from the taxonomy synthesizer itself (the prior's training corpus, no model)."""
        from synmandex_data.human_prior.synthesize import synthesize_object

        synth = dict(self.prior.get("taxonomy") or {})
        return self.retargeted(synthesize_object(asset, synth or None, rng=seed), seed, "taxonomy", asset)

    def prior_seeds(self, asset, seed: int):
        """SynManDex-Human seeds: arm-paired (two hands, ``pairing.seeds=arm_aware``), reach-ranked (one
        hand, ``pairing.reach_seeds``), else ``n`` samples per side (index-paired for two hands) retargeted."""
        if self.bimanual and self.pairing.seeds == "arm_aware":
            return self.arm_paired_seeds(asset, seed)
        if not self.bimanual and self.pairing.reach_seeds:
            return self.reachable_seeds(asset, seed)
        from synmandex_data.human_prior.commands import SampleConfig, cached_prior, sample_object

        prior = cached_prior(str(self.prior["checkpoint"]), dict(self.prior.get("bps") or {}), self.device)
        sides = sorted({h.split("_")[-1] for h in self.hands})
        from synmandex_data.retarget.seedfilter import SeedFilterConfig, draw_count

        n = draw_count(self.n_seeds, SeedFilterConfig.from_dict(self.retarget.get("seed_filter")))  # filter keeps n_seeds
        base = sampler_keys(self.prior) | {"n": n}
        if len(sides) == 1:
            records = sample_object(prior, asset, SampleConfig.from_dict(base | {"side": sides[0]}), seed)
        else:
            records = paired_samples(prior, asset, base, seed)
        return self.retargeted(records, seed, self.source, asset)

    def oversampled_seeds(self, asset, hand: str, seed: int) -> list:
        """``pairing.seed_oversample`` x ``n_seeds`` one-hand prior seeds of ``hand``, retargeted and
        seed-filtered with every drawn seed kept (passing ones first): the arm-aware choice that
        follows replaces the seed filter's own oversampling (the same number of prior draws)."""
        from synmandex_data.execute.pairs import PairingConfig

        retarget = {**self.retarget, "seed_filter": {**dict(self.retarget.get("seed_filter") or {}), "oversample": 1}}
        sub = replace(self, hands=[hand], n_seeds=int(self.pairing.seed_oversample) * int(self.n_seeds),
                      pairing=PairingConfig.from_dict({"reach_seeds": False}), retarget=retarget)
        return sub.prior_seeds(asset, seed)

    def random_seeds(self, asset, models, rcfg, seed: int):
        """None (refinement draws ``n_seeds`` random seeds itself), or with pairing.reach_random (one
        hand): ``seed_oversample`` x ``n_seeds`` random seeds (``refine.init_random``, the refine RNG
        seed), those their own arm reaches first, ``n_seeds`` kept."""
        if self.bimanual or not self.pairing.reach_random:
            return None
        from synmandex_data.grasp.init import random_seeds
        from synmandex_data.grasp.refine import object_geometry

        obj = object_geometry(asset, rcfg, self.device)
        drawn = random_seeds(models, asset.mesh, obj, asset.object_id, int(self.pairing.seed_oversample) * int(self.n_seeds),
                             seed, rcfg.init_random)
        return self.reach_choice(asset, drawn, seed)

    def reach_choice(self, asset, drawn: list, seed: int) -> list:
        """The ``n_seeds`` of ``drawn`` one-hand seeds their own arm reaches first
        (:func:`synmandex_data.execute.pairs.reachable_seeds`)."""
        from synmandex_data.execute.pairs import reachable_seeds
        from synmandex_data.execute.stage import ExecuteConfig, ObjectExecutor

        with ObjectExecutor(asset, ExecuteConfig.from_dict(self.execute), device=self.device) as executor:
            seeds, n_ok = reachable_seeds(executor, drawn, int(self.n_seeds), self.pairing.branches, seed)
        print(f"[generate] {asset.object_id}: {n_ok} of {len(drawn)} drawn seeds reachable by their arm, "
              f"{min(n_ok, len(seeds))} of the {len(seeds)} kept", flush=True)
        return seeds

    def reachable_seeds(self, asset, seed: int):
        """pairing.reach_seeds (one hand): the oversampled seeds whose own arm reaches them first
        (:func:`synmandex_data.execute.pairs.reachable_seeds`), ``n_seeds`` kept."""
        return self.reach_choice(asset, self.oversampled_seeds(asset, self.hands[0], seed), seed)

    def arm_paired_seeds(self, asset, seed: int):
        """pairing.seeds=arm_aware: ``seed_oversample`` x ``n_seeds`` one-hand prior seeds per side (left
        RNG seed ``seed``, right ``seed + 1``, as :func:`paired_samples`), retargeted (and seed-filtered,
        all kept) per side, then ``n_seeds`` two-hand seeds paired where both arms reach
        (:func:`synmandex_data.execute.pairs.pair_seeds`)."""
        from synmandex_data.execute.pairs import pair_seeds
        from synmandex_data.execute.stage import ExecuteConfig, ObjectExecutor

        per_side = [self.oversampled_seeds(asset, next(h for h in self.hands if h.split("_")[-1] == side), seed + k)
                    for k, side in enumerate(("left", "right"))]
        with ObjectExecutor(asset, ExecuteConfig.from_dict(self.execute), device=self.device) as executor:
            seeds, n_fit = pair_seeds(executor, per_side[0], per_side[1], int(self.n_seeds), self.pairing, seed)
        print(f"[generate] {asset.object_id}: {n_fit} of {len(seeds)} seed pairs arm-compatible "
              f"(from {len(per_side[0])} left / {len(per_side[1])} right seeds)", flush=True)
        return seeds


def paired_samples(prior, asset, base: dict, seed: int) -> list:
    """Bimanual seeds from a one-hand prior: ``n`` left and ``n`` right samples (independent draws,
    the same object code), the i-th left and i-th right forming pair ``i``. The prior models one
    hand at a time, so a pair's hands do not know each other; refinement's inter-hand term
    separates them."""
    from synmandex_data.human_prior.commands import SampleConfig, sample_object

    left = sample_object(prior, asset, SampleConfig.from_dict(base | {"side": "left"}), seed)
    right = sample_object(prior, asset, SampleConfig.from_dict(base | {"side": "right"}), seed + 1)
    return [replace(r, pair_id=i) for i, (a, b) in enumerate(zip(left, right)) for r in (a, b)]
