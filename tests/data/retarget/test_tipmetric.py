"""Wrist-fixed fingertip convention: MCP frame, the human -> root map, the held-out split."""
import numpy as np
import pytest
import torch

from synmandex_data.human_prior.hand_model import HandModel
from synmandex_data.retarget.frames import FrameError, so3_exp
from synmandex_data.retarget.tipmetric import (TipTargetMap, heldout_split, mcp_frame, snap_to_axes, tip_residuals,
                                               to_mcp)
from synmandex_envs.robots.kinematics import HandKinematics
from synmandex_envs.robots.spec import load_builtin

DEX_R = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]])


def _hands(n=6, seed=0):
    gen = torch.Generator().manual_seed(seed)
    return HandModel().keypoints(0.5 * torch.rand(n, 20, generator=gen))


def test_mcp_frame_of_the_hand_model_is_its_hand_frame_and_rigid_invariant():
    kp = _hands()
    rot, origin = mcp_frame(kp)  # the model's hand frame: middle MCP on +z, index MCP in the y-z plane
    assert torch.allclose(rot, torch.eye(3).expand_as(rot), atol=1e-5) and torch.allclose(origin, torch.zeros(6, 3))
    r = so3_exp(torch.randn(6, 3))
    moved = kp @ r.transpose(1, 2) + torch.randn(6, 1, 3)
    assert torch.allclose(to_mcp(moved), kp, atol=1e-5)


def test_mcp_frame_of_the_shared_file_is_identity(shared):
    kp = torch.as_tensor(np.load(shared / "data" / "human_hand_keypoints_mediapipe_right.npy")[:50])
    assert torch.allclose(to_mcp(kp), kp, atol=1e-5)


def test_mcp_frame_rejects_degenerate_palm():
    kp = torch.zeros(1, 21, 3)
    kp[0, 5, 2] = kp[0, 9, 2] = 0.1
    with pytest.raises(FrameError):
        mcp_frame(kp)


def test_snap_to_axes_and_the_xhand_map():
    noisy = DEX_R @ so3_exp(torch.tensor([[0.05, -0.04, 0.03]], dtype=torch.float64))[0].numpy()
    assert np.array_equal(snap_to_axes(noisy), DEX_R)
    m = TipTargetMap.for_robot(HandKinematics(load_builtin("xhand_right")), scale=1.2)
    assert np.allclose(m.rot.numpy(), DEX_R) and torch.allclose(m.origin, torch.zeros(3), atol=1e-6)
    kp = _hands(3)
    assert torch.allclose(m.targets(kp), 1.2 * kp @ torch.as_tensor(DEX_R, dtype=torch.float32).T, atol=1e-6)


def test_tip_residuals_zero_on_own_fingertips():
    kin = HandKinematics(load_builtin("xhand_right"))
    q = kin.lower + (kin.upper - kin.lower) * torch.rand(4, kin.num_dofs)
    kp = kin.keypoints(q)
    assert float(tip_residuals(kin, q, kp).max()) < 1e-6
    shifted = kp + torch.tensor([0.0, 0.0, 0.01])
    assert torch.allclose(tip_residuals(kin, q, shifted), torch.full((4, 5), 0.01), atol=1e-5)


def test_heldout_split_disjoint_with_gaps():
    train, held = heldout_split(621)
    assert len(set(train) & set(held)) == 0 and len(held) == 150
    gaps = np.abs(train[:, None] - held[None]).min()
    assert gaps > 5  # no training frame within the gap of a scored one
    assert np.array_equal(heldout_split(621)[1], held)
    with pytest.raises(ValueError):
        heldout_split(100, every=1)
