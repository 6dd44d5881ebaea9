"""Grasp-set metrics beyond the per-grasp Table 2 columns.

- :mod:`.wrench_hull`: exact Ferrari-Canny Q1 on small hull subsets (used by
  :mod:`synmandex_data.grasp.metrics`; numpy + scipy only).
- :mod:`.diversity`: joint-angle entropy, Eq. 25 weights, HMC, weighted DPP, PCD (App. H.2).
- :mod:`.descriptors`: the grasp descriptor phi_i; :mod:`.human_likeness`: the keypoint proxy;
  :mod:`.anchors`: human references (corpus frames, retargeted anchors).
- :mod:`.evaluate` / :mod:`.commands`: Table 10-style rows of refine result folders
  (``python -m synmandex_data diversity``); hyper-parameters in :mod:`.config`.

Nothing is imported here, so ``import synmandex_data.metrics.wrench_hull`` stays free of torch.
"""
