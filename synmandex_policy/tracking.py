"""Run bookkeeping for the trainer: the loss record + PNG curve, tqdm progress, optional wandb."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

import numpy as np


class LossLog:
    """Per-step losses and per-epoch means (plain floats, stored in checkpoints for resuming)."""

    def __init__(self, steps: list[float] | None = None, history: list[dict] | None = None):
        self.steps = [float(v) for v in (steps or [])]
        self.history = [dict(h) for h in (history or [])]

    def add_step(self, loss: float) -> None:
        self.steps.append(float(loss))

    def add_epoch(self, epoch: int, loss: float, step: int, **figures: float) -> None:
        """One epoch's mean loss at optimizer step ``step``, with any other epoch-mean figures (e.g. ``l2_rad``)."""
        self.history.append({"epoch": int(epoch), "loss": float(loss), "step": int(step),
                             **{k: float(v) for k, v in figures.items()}})

    def plot(self, path: str | Path, title: str = "") -> Path:
        """Step losses (light), their running mean and the epoch means against optimizer steps."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=110)
        if self.steps:
            y = np.asarray(self.steps)
            x = np.arange(1, len(y) + 1)
            ax.plot(x, y, color="tab:blue", alpha=0.25, lw=0.8, label="step")
            w = max(1, len(y) // 50)
            if w > 1:
                smooth = np.convolve(y, np.ones(w) / w, mode="valid")
                ax.plot(x[w - 1:], smooth, color="tab:blue", lw=1.5, label=f"mean of {w}")
        if self.history:
            ax.plot([h["step"] for h in self.history], [h["loss"] for h in self.history], "o-", color="tab:red",
                    ms=3, lw=1, label="epoch mean")
        ax.set_xlabel("optimizer step")
        ax.set_ylabel("chunk NLL (Eq. 11, normalized units)")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path)
        plt.close(fig)
        return path


class RunLogger:
    """tqdm on the main rank; wandb when ``mode`` is ``"online"``/``"offline"`` (``"disabled"`` by default)."""

    MODES = ("disabled", "offline", "online")

    def __init__(self, out_dir: Path, mode: str = "disabled", project: str = "synmandex-policy",
                 config: dict[str, Any] | None = None, enabled: bool = True):
        if mode not in self.MODES:
            raise ValueError(f"wandb mode must be one of {self.MODES}, got {mode!r}")
        self.enabled = enabled
        self.run = None
        if enabled and mode != "disabled":
            import wandb

            out_dir.mkdir(parents=True, exist_ok=True)
            self.run = wandb.init(project=project, mode=mode, dir=str(out_dir), config=config or {})

    def progress(self, iterable: Iterable, desc: str, enabled: bool = True) -> Iterable:
        if not (self.enabled and enabled):
            return iterable
        from tqdm.auto import tqdm

        return tqdm(iterable, desc=desc, leave=False, dynamic_ncols=True)

    def log(self, values: dict[str, float], step: int) -> None:
        if self.run is not None:
            self.run.log(values, step=step)

    def close(self) -> None:
        if self.run is not None:
            self.run.finish()
            self.run = None
