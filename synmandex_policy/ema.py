"""Exponential moving average of a policy's weights (as diffusion_policy / timm keep one for evaluation).

After each optimizer step ``t`` (1-based count of updates) every floating-point entry ``w`` of the policy's
``state_dict`` (parameters and float buffers such as BatchNorm running statistics) updates its shadow copy::

    decay_t = min(decay, (1 + t) / (10 + t))          # warm-up: early shadows follow the weights closely
    shadow  = decay_t * shadow + (1 - decay_t) * w

Non-float entries (``num_batches_tracked``, boolean masks) are copied. The shadow is stored in the checkpoint
(``payload["ema"]``, plain tensors and numbers, so ``weights_only=True`` reads it) and ``eval.py`` uses it by
default when present (see :func:`synmandex_policy.checkpoint.load_policy`).
"""
from __future__ import annotations

from typing import Any

import torch
from torch import nn


class EMAError(ValueError):
    """A bad EMA setting or an EMA state that does not fit the model; names the mismatch."""


def ema_decay_at(decay: float, updates: int) -> float:
    """The decay used for update number ``updates`` (1-based): ``min(decay, (1 + t) / (10 + t))``."""
    return min(float(decay), (1.0 + updates) / (10.0 + updates))


class WeightEMA:
    """Shadow copy of ``model.state_dict()`` averaged over optimizer steps (see the module docstring)."""

    def __init__(self, model: nn.Module, decay: float):
        if not 0.0 < float(decay) < 1.0:
            raise EMAError(f"ema_decay must be in (0, 1), got {decay}")
        self.decay = float(decay)
        self.updates = 0
        self.shadow: dict[str, torch.Tensor] = {k: v.detach().clone() for k, v in model.state_dict().items()}

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        """One update from the model's current weights (call after ``optimizer.step()``)."""
        self.updates += 1
        d = ema_decay_at(self.decay, self.updates)
        for key, value in model.state_dict().items():
            shadow = self.shadow[key]
            if shadow.is_floating_point():
                shadow.lerp_(value.detach().to(shadow.dtype), 1.0 - d)
            else:
                shadow.copy_(value)

    def state_dict(self) -> dict[str, Any]:
        """Plain tensors and numbers (CPU), for the checkpoint."""
        return {"decay": self.decay, "updates": self.updates,
                "model": {k: v.detach().cpu().clone() for k, v in self.shadow.items()}}

    def load_state_dict(self, state: dict[str, Any], source: str = "ema state") -> None:
        """Restore from :meth:`state_dict` (e.g. on resume); the decay and keys must match this EMA."""
        if float(state.get("decay", -1.0)) != self.decay:
            raise EMAError(f"{source}: ema_decay {state.get('decay')} differs from this run's {self.decay}")
        saved = state.get("model", {})
        if set(saved) != set(self.shadow):
            raise EMAError(f"{source}: keys differ from the model: missing {sorted(set(self.shadow) - set(saved))[:5]}, "
                           f"unexpected {sorted(set(saved) - set(self.shadow))[:5]}")
        for key, value in saved.items():
            if tuple(value.shape) != tuple(self.shadow[key].shape):
                raise EMAError(f"{source}: {key} has shape {tuple(value.shape)}, model {tuple(self.shadow[key].shape)}")
            self.shadow[key].copy_(value)
        self.updates = int(state["updates"])
