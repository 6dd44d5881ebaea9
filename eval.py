"""Evaluate a policy checkpoint closed loop: ``python eval.py split=heldout checkpoint=PATH``.

A thin Hydra entry point over :func:`synmandex_policy.evaluate.evaluate` (config: ``configs/eval.yaml``).
Prints the success table and writes ``eval.json``, ``eval.md`` and PNG frame strips under ``out_dir``.
"""
from __future__ import annotations

import hydra
from omegaconf import DictConfig, OmegaConf


@hydra.main(config_path="configs", config_name="eval", version_base=None)
def main(cfg: DictConfig) -> None:
    from synmandex_policy.evaluate import EvalConfig, evaluate

    values = OmegaConf.to_container(cfg, resolve=True)
    values.pop("hydra", None)
    values["object_dir"] = values.pop("objects")
    evaluate(EvalConfig(**values))


if __name__ == "__main__":
    main()
