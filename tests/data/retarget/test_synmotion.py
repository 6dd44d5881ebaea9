"""Synthesized training hands: MCP frame, determinism, the source mix, hand-shape variety."""
import pytest
import torch

from synmandex_data.retarget.synmotion import SynthConfig, SynthError, synthesize_training_hands
from synmandex_data.retarget.tipmetric import to_mcp


def test_hands_are_in_their_mcp_frame_and_deterministic():
    kp = synthesize_training_hands(200, seed=3)
    assert kp.shape == (200, 21, 3)
    assert torch.allclose(to_mcp(kp), kp, atol=1e-5)
    assert torch.equal(kp, synthesize_training_hands(200, seed=3))
    assert not torch.equal(kp, synthesize_training_hands(200, seed=4))


def test_shapes_vary_and_left_hands_mirror():
    kp = synthesize_training_hands(300, seed=0)
    palm = kp[:, 9].norm(dim=-1)  # wrist -> middle MCP length follows the scale range
    assert float(palm.min()) < 0.075 and float(palm.max()) > 0.11
    left = synthesize_training_hands(50, side="left", seed=0)
    # MCP frame: x palmar for a right hand, dorsal for a left one, so flexed left fingertips sit at -x.
    assert float(left[:, 8, 0].mean()) < 0 < float(kp[:, 8, 0].mean())
    assert float(left[:, 5, 1].mean()) > 0 and float(kp[:, 5, 1].mean()) > 0  # y radial on both sides


def test_source_counts_and_bad_config():
    assert sum(SynthConfig().counts(1001)) == 1001
    assert SynthConfig(coupled=1, uniform=0, taxonomy=0, synergy=0).counts(10) == [10, 0, 0, 0]
    with pytest.raises(SynthError):
        SynthConfig(coupled=-1).counts(5)
    with pytest.raises(SynthError):
        SynthConfig.from_dict({"bogus": 1})
