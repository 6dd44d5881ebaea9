"""EMA of the policy weights: the update rule on a known sequence, checkpoint round trip, resume, eval's choice."""
from __future__ import annotations

import pytest
import torch
from torch import nn

from synmandex_policy.checkpoint import CheckpointError, load_policy, read_checkpoint, save_checkpoint
from synmandex_policy.config import make_config
from synmandex_policy.ema import EMAError, WeightEMA, ema_decay_at
from synmandex_policy.evaluate import EvalConfig, evaluate
from synmandex_policy.trainer import TrainConfig, TrainingError, train


class Tiny(nn.Module):
    """One float parameter, one float buffer, one integer buffer."""

    def __init__(self):
        super().__init__()
        self.w = nn.Parameter(torch.zeros(2))
        self.register_buffer("stat", torch.zeros(1))
        self.register_buffer("count", torch.zeros((), dtype=torch.long))


def test_ema_of_a_known_sequence():
    model = Tiny()
    ema = WeightEMA(model, decay=0.9)
    values = [1.0, 3.0, -2.0, 5.0, 4.0, 0.5, 7.0, 2.0, 1.0, 6.0, -1.0, 3.0, 2.0, 8.0, 0.0]
    expected = 0.0  # the shadow starts at the initial weights
    for t, v in enumerate(values, start=1):
        with torch.no_grad():
            model.w.fill_(v)
            model.stat.fill_(2 * v)
            model.count.fill_(t)
        ema.update(model)
        d = min(0.9, (1 + t) / (10 + t))
        expected = d * expected + (1 - d) * v
        assert ema.shadow["w"].tolist() == pytest.approx([expected, expected], rel=1e-6, abs=1e-6)
        assert float(ema.shadow["stat"]) == pytest.approx(2 * expected, rel=1e-6, abs=1e-6)
        assert int(ema.shadow["count"]) == t  # integer buffers are copied, not averaged
    # the warm-up bound reaches the cap: from t = 80 on (1+t)/(10+t) > 0.9
    assert ema_decay_at(0.9, 3) == pytest.approx(4 / 13) and ema_decay_at(0.9, 100) == 0.9
    assert ema.updates == len(values)


def test_ema_state_round_trip_and_mismatch():
    model = Tiny()
    ema = WeightEMA(model, 0.99)
    with torch.no_grad():
        model.w.fill_(4.0)
    ema.update(model)
    other = WeightEMA(Tiny(), 0.99)
    other.load_state_dict(ema.state_dict())
    assert other.updates == 1
    torch.testing.assert_close(other.shadow["w"], ema.shadow["w"])
    with pytest.raises(EMAError, match="ema_decay"):
        WeightEMA(Tiny(), 0.9).load_state_dict(ema.state_dict())
    with pytest.raises(EMAError, match="missing"):
        WeightEMA(nn.Linear(2, 2), 0.99).load_state_dict(ema.state_dict())
    with pytest.raises(EMAError, match="in \\(0, 1\\)"):
        WeightEMA(model, 1.0)


def run_cfg(root, out, **kw) -> TrainConfig:
    base = dict(dataset_root=str(root), out_dir=str(out), epochs=1, batch_size=16, lr=3e-3, progress=False,
                num_threads=1, max_steps=4)
    base.update(kw)
    return TrainConfig(**base)


def states_close(a: dict, b: dict) -> bool:
    return all(torch.allclose(a[k].double(), b[k].double(), rtol=1e-5, atol=1e-6) for k in a)


def test_training_keeps_ema_beside_unchanged_weights(toy_dataset, tmp_path, tiny_policy):
    cfg = make_config("pointnet", **tiny_policy)
    plain = read_checkpoint(train(cfg, run_cfg(toy_dataset, tmp_path / "plain")).checkpoint)
    with_ema = read_checkpoint(train(cfg, run_cfg(toy_dataset, tmp_path / "ema", ema_decay=0.5)).checkpoint)
    assert "ema" not in plain and with_ema["ema"]["updates"] == 4 and with_ema["ema"]["decay"] == 0.5
    # the EMA consumes no RNG and does not touch the optimizer: the trained weights are the same run's
    assert states_close(plain["model"], with_ema["model"])
    assert not states_close(with_ema["ema"]["model"], with_ema["model"])
    # eval loads the EMA weights by default, the trained ones on request
    ckpt = tmp_path / "ema" / "checkpoints" / "last.pt"
    ema_policy, _, trainer = load_policy(ckpt)
    assert trainer["weights"] == "ema"
    assert states_close(ema_policy.state_dict(), with_ema["ema"]["model"])
    raw_policy, _, trainer = load_policy(ckpt, weights="raw")
    assert trainer["weights"] == "raw" and states_close(raw_policy.state_dict(), with_ema["model"])


def test_resume_keeps_the_ema(toy_dataset, tmp_path, tiny_policy):
    cfg = make_config("pooled", **tiny_policy)
    straight = read_checkpoint(train(cfg, run_cfg(toy_dataset, tmp_path / "a", epochs=2, max_steps=None,
                                                  ema_decay=0.8)).checkpoint)
    train(cfg, run_cfg(toy_dataset, tmp_path / "b", epochs=1, max_steps=None, ema_decay=0.8))
    resumed = read_checkpoint(train(cfg, run_cfg(toy_dataset, tmp_path / "b", epochs=2, max_steps=None,
                                                 ema_decay=0.8, resume=True)).checkpoint)
    assert resumed["ema"]["updates"] == straight["ema"]["updates"] == 12
    assert states_close(resumed["ema"]["model"], straight["ema"]["model"])
    with pytest.raises(TrainingError, match="EMA"):  # an EMA run cannot resume one without it, nor the reverse
        train(cfg, run_cfg(toy_dataset, tmp_path / "b", epochs=3, max_steps=None, resume=True))


def test_checkpoints_without_ema_load_or_name_it(tmp_path, toy_dataset, tiny_policy):
    ckpt = train(make_config("pointnet", **tiny_policy), run_cfg(toy_dataset, tmp_path / "old", max_steps=1)).checkpoint
    assert load_policy(ckpt)[2]["weights"] == "raw"  # what checkpoints written before EMA hold
    with pytest.raises(CheckpointError, match="no EMA weights"):
        load_policy(ckpt, weights="ema")
    with pytest.raises(CheckpointError, match="weights must be one of"):
        load_policy(ckpt, weights="best")
    # eval.py passes its `weights` setting to the loader (refused before any env starts)
    with pytest.raises(CheckpointError, match="no EMA weights"):
        evaluate(EvalConfig(checkpoint=ckpt, out_dir=str(tmp_path / "eval"), weights="ema", num_threads=1))
