"""g_psi: outputs inside joint limits, training lowers the GeoRT loss, checkpoints round-trip."""
import numpy as np
import pytest
import torch

from synmandex_data.retarget.geort import (GeoRTConfig, GeoRTError, GeoRTRetargeter, load_motion, load_or_train,
                                           synthesize_human_motion)
from synmandex_envs.robots.spec import load_builtin

TINY = dict(hidden=(32, 32), steps=3, batch_size=16, n_synthetic=64, n_reachable=256, chamfer_points=64, num_threads=1)


@pytest.mark.parametrize("name", ["xhand_right", "xhand_left", "shadow_right"])
def test_outputs_within_joint_limits(name):
    spec = load_builtin(name)
    model = GeoRTRetargeter(spec, GeoRTConfig(**TINY))
    with torch.no_grad():  # make the head large so the sigmoid saturates on wild inputs
        model.net.weights[-1].mul_(1e3)
    kp = synthesize_human_motion(32, spec.side or "right", seed=3)
    wild = kp + 0.5 * torch.randn_like(kp)
    wild[:, [0, 5, 9, 17]] = kp[:, [0, 5, 9, 17]]  # keep a valid palm frame
    q = model.joints(wild)
    lower, upper = (torch.as_tensor(v, dtype=torch.float32) for v in spec.joint_limits())
    assert q.shape == (32, spec.num_dofs)
    assert bool(((q >= lower - 1e-6) & (q <= upper + 1e-6)).all())
    assert float((q - lower).abs().min()) < 1e-3 or float((upper - q).abs().min()) < 1e-3  # saturation reached


def test_training_lowers_loss():
    spec = load_builtin("xhand_right")
    cfg = GeoRTConfig(**{**TINY, "steps": 25, "batch_size": 32, "lr": 3e-3})
    model = GeoRTRetargeter(spec, cfg)
    hist = model.fit(None, log_every=1)
    first = np.mean([h["total"] for h in hist[:10]])
    last = np.mean([h["total"] for h in hist[-5:]])
    assert last < first
    assert set(hist[0]) >= {"dir", "cov", "flat", "pinch", "self", "total"}


def test_checkpoint_round_trip(tmp_path):
    spec = load_builtin("xhand_right")
    model = GeoRTRetargeter(spec, GeoRTConfig(**TINY))
    model.fit(None)
    path = model.save(tmp_path / "g.pt")
    back = GeoRTRetargeter.load(path, spec)  # torch.load(weights_only=True) inside
    kp = synthesize_human_motion(8, "right", seed=5)
    assert torch.equal(model.joints(kp), back.joints(kp))
    assert back.cfg == model.cfg
    assert len(back.history) == len(model.history) == 1
    with pytest.raises(GeoRTError):
        GeoRTRetargeter.load(path, load_builtin("shadow_right"))


def test_load_or_train_caches(tmp_path):
    spec = load_builtin("xhand_right")
    cfg = GeoRTConfig(**TINY)
    a = load_or_train(spec, cfg, real_motion=None, cache_dir=tmp_path)
    files = list(tmp_path.glob("geort_xhand_right_*.pt"))
    assert len(files) == 1
    b = load_or_train(spec, cfg, real_motion=None, cache_dir=tmp_path)
    kp = synthesize_human_motion(4, "right", seed=6)
    assert torch.equal(a.joints(kp), b.joints(kp))


def test_real_motion_loads_and_mirrors(shared):
    path = shared / "data" / "human_hand_keypoints_mediapipe_right.npy"
    right = load_motion(path)
    left = load_motion(path, side="left")
    assert right.shape == (621, 21, 3)
    assert np.allclose(left[..., 0], -right[..., 0]) and np.allclose(left[..., 1:], right[..., 1:])


def test_training_is_deterministic_given_seed():
    spec = load_builtin("xhand_right")
    a, b = (GeoRTRetargeter(spec, GeoRTConfig(**TINY)) for _ in range(2))
    a.fit(None)
    b.fit(None)
    kp = synthesize_human_motion(4, "right", seed=9)
    assert torch.equal(a.joints(kp), b.joints(kp))
    assert a.history[-1]["total"] == b.history[-1]["total"]


def test_training_frames_leave_the_heldout_frames_out():
    from synmandex_data.retarget.geort import training_frames
    from synmandex_data.retarget.tipmetric import heldout_split

    motion = np.arange(621 * 63, dtype=np.float32).reshape(621, 21, 3)
    train = training_frames(motion, "train")
    held = set(heldout_split(621)[1].tolist())
    kept = {int(f[0, 0]) // 63 for f in train}
    assert kept and not kept & held
    assert len(training_frames(motion, "all")) == 621 and training_frames(motion, "none") is None
    with pytest.raises(GeoRTError):
        training_frames(motion, "some")
    with pytest.raises(GeoRTError):
        GeoRTConfig(input_frame="world")


def test_tip_term_trains_down_in_the_mcp_space():
    spec = load_builtin("xhand_right")
    cfg = GeoRTConfig(**{**TINY, "steps": 60, "batch_size": 32, "lr": 1e-2, "w_dir": 0.0, "w_cov": 0.0,
                         "w_flat": 0.0, "w_pinch": 0.0, "w_self": 0.0})
    hist = GeoRTRetargeter(spec, cfg).fit(None, log_every=1)
    assert np.mean([h["tip"] for h in hist[-10:]]) < 0.6 * np.mean([h["tip"] for h in hist[:10]])
