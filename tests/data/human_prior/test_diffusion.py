"""SynManDex-Human DDPM: normalisation, conditional 2-mode toy overfit, DDPM + DDIM sampling, checkpoints."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_data.human_prior.diffusion import (
    LAYOUT,
    DiffusionConfig,
    DiffusionError,
    NoiseSchedule,
    Normalizer,
    PreGraspDiffusion,
    draw_labels,
    labels_for,
    load_checkpoint,
    records_to_vectors,
    save_checkpoint,
    vectors_to_records,
)
from synmandex_data.human_prior.hand_model import HandModel
from synmandex_data.human_prior.train import TrainConfig, train_prior

BPS_DIM = 16
# Base pre-grasp vector in SI units, far from zero mean / unit scale on purpose (normalisation must handle it).
BASE = np.zeros(LAYOUT.dim, dtype=np.float32)
BASE[LAYOUT.wrist_pos] = [0.30, -0.20, 0.15]
BASE[LAYOUT.wrist_rot6d] = [1, 0, 0, 0, 1, 0]
BASE[LAYOUT.theta] = 0.4
# Object A: wrist x = base +- 0.08 m (two modes). Object B: wrist y = base +- 0.08 m.
MODES = {
    0: [np.array([0.08, 0, 0]), np.array([-0.08, 0, 0])],
    1: [np.array([0, 0.08, 0]), np.array([0, -0.08, 0])],
}


def _toy(n_per: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    codes = np.stack([np.linspace(0.01, 0.05, BPS_DIM), np.linspace(0.05, 0.01, BPS_DIM)]).astype(np.float32)
    xs, cs, ls, obj, mode = [], [], [], [], []
    for o in (0, 1):
        for m in (0, 1):
            x = np.repeat(BASE[None], n_per, 0)
            x[:, LAYOUT.wrist_pos] += MODES[o][m] + rng.normal(0, 0.004, (n_per, 3))
            # theta and the 6D rotation stay constant: they exercise the normaliser's std floor.
            xs.append(x)
            cs.append(np.repeat(codes[o][None], n_per, 0))
            ls.append(np.repeat(labels_for("right", "power_wrap", "single")[None], n_per, 0))
            obj += [o] * n_per
            mode += [m] * n_per
    return np.concatenate(xs), np.concatenate(ls), np.concatenate(cs), codes


@pytest.fixture(scope="module")
def toy_model():
    x, lab, code, codes = _toy(64)
    cfg = DiffusionConfig(bps_dim=BPS_DIM, hidden=128, n_blocks=3, cond_dim=64, timesteps=50, label_drop=0.0)
    res = train_prior(x, lab, code, cfg, TrainConfig(steps=1500, batch_size=128, lr=2e-3, log_every=250))
    return res, codes


def _assign(samples: np.ndarray, obj: int) -> tuple[np.ndarray, np.ndarray]:
    """Distance of each sample's wrist to the nearest mode of ``obj`` and which mode it is."""
    d = np.stack([np.linalg.norm(samples[:, LAYOUT.wrist_pos] - (BASE[LAYOUT.wrist_pos] + m), axis=1) for m in MODES[obj]], 1)
    return d.min(1), d.argmin(1)


def test_normalizer_round_trip_and_floor() -> None:
    x = torch.randn(100, 5) * torch.tensor([0.01, 1.0, 5.0, 0.0, 2.0]) + torch.tensor([3.0, -1.0, 0.0, 7.0, 0.5])
    nz = Normalizer(5, std_floor=1e-3).fit(x)
    z = nz.normalize(x)
    assert torch.allclose(z[:, [0, 1, 2, 4]].mean(0), torch.zeros(4), atol=1e-4)
    assert torch.allclose(z[:, [0, 1, 2, 4]].std(0), torch.ones(4), atol=1e-3)
    assert torch.allclose(z[:, 3], torch.zeros(100))  # constant dim: floored std, no division by zero
    assert torch.allclose(nz.denormalize(z), x, atol=1e-5)
    scalar = Normalizer(5, per_dim=False).fit(x)
    assert torch.allclose(scalar.std, scalar.std[0].expand(5))


@pytest.mark.parametrize("kind", ["linear", "cosine"])
def test_schedules_are_monotone_and_end_near_pure_noise(kind: str) -> None:
    s = NoiseSchedule(100, kind)
    assert (s.abar[1:] < s.abar[:-1]).all()
    assert s.abar[0] > 0.98 and s.abar[-1] < 0.01
    with pytest.raises(DiffusionError):
        NoiseSchedule(100, "quadratic")


def test_training_loss_decreases(toy_model) -> None:
    res, _ = toy_model
    assert res.losses[-1] < 0.5 * res.losses[0]


def test_ddpm_samples_both_modes_of_the_right_object(toy_model) -> None:
    res, codes = toy_model
    gen = torch.Generator().manual_seed(0)
    lab = labels_for("right", "power_wrap", "single")
    for obj in (0, 1):
        s = res.model.sample(torch.tensor(codes[obj]), torch.tensor(lab), 200, generator=gen).numpy()
        dist, which = _assign(s, obj)
        assert (dist < 0.02).mean() > 0.9, (obj, np.median(dist))
        frac = which[dist < 0.02].mean()
        assert 0.25 < frac < 0.75, frac  # both modes, not a collapse onto one
        other, _ = _assign(s, 1 - obj)
        assert (other < 0.02).mean() < 0.05  # conditioning matters
        # Constant dims come back at their (SI) value: normalisation is undone correctly.
        assert np.abs(s[:, LAYOUT.wrist_rot6d] - BASE[LAYOUT.wrist_rot6d]).max() < 0.02
        assert np.abs(s[:, LAYOUT.theta] - 0.4).max() < 0.02


def test_ddim_few_steps_lands_on_the_data(toy_model) -> None:
    res, codes = toy_model
    gen = torch.Generator().manual_seed(1)
    lab = torch.tensor(labels_for("right", "power_wrap", "single"))
    s = res.model.sample_ddim(torch.tensor(codes[0]), lab, 200, steps=10, generator=gen).numpy()
    dist, which = _assign(s, 0)
    assert (dist < 0.02).mean() > 0.75 and np.median(dist) < 0.01
    assert 0.2 < which[dist < 0.02].mean() < 0.8
    with pytest.raises(DiffusionError):
        res.model.sample_ddim(torch.tensor(codes[0]), lab, 4, steps=0)


def test_checkpoint_round_trip(toy_model, tmp_path) -> None:
    res, codes = toy_model
    path = save_checkpoint(tmp_path / "prior.pt", res.model, extra={"note": "toy"})
    # weights_only=True must accept the file as written.
    torch.load(path, weights_only=True)
    model2, extra = load_checkpoint(path)
    assert extra == {"note": "toy"}
    lab = torch.tensor(labels_for("right", "power_wrap", "single"))
    a = res.model.sample_ddim(torch.tensor(codes[1]), lab, 16, steps=5, generator=torch.Generator().manual_seed(3))
    b = model2.sample_ddim(torch.tensor(codes[1]), lab, 16, steps=5, generator=torch.Generator().manual_seed(3))
    assert torch.allclose(a, b, atol=1e-5)
    assert torch.equal(model2.normalizer.mean, res.model.normalizer.mean)


def test_vector_record_round_trip_and_bad_shapes() -> None:
    gen = torch.Generator().manual_seed(0)
    h = np.repeat(BASE[None], 3, 0)
    h[:, LAYOUT.theta] = torch.rand(3, 20, generator=gen).numpy() * 0.5
    lab = np.stack([labels_for("left", "tripod", "pinch")] * 3)
    recs = vectors_to_records(h, lab, object_id="toy")
    assert recs[0].side == "left" and recs[0].grasp_type == "tripod" and recs[0].hand_role == "pinch"
    kp = HandModel().keypoints(torch.tensor(recs[0].theta[None], dtype=torch.float32), side="left")[0].numpy()
    assert np.allclose(recs[0].keypoints - recs[0].wrist_pos, kp, atol=1e-5)  # identity rotation
    h2, lab2 = records_to_vectors(recs)
    assert np.allclose(h2, h, atol=1e-5) and np.array_equal(lab2, lab)
    model = PreGraspDiffusion(DiffusionConfig(bps_dim=BPS_DIM, hidden=32, cond_dim=16, n_blocks=1, timesteps=10))
    with pytest.raises(DiffusionError):
        model.sample(torch.zeros(BPS_DIM + 1), torch.zeros(11), 2)
    with pytest.raises(DiffusionError):
        labels_for(side="middle")


def test_draw_labels_respects_fixed_parts_and_counts() -> None:
    combos = [["right", "power_wrap", "single", 30], ["right", "tripod", "single", 10], ["left", "hook", "cage", 60]]
    rng = np.random.default_rng(0)
    lab = draw_labels(combos, 2000, rng)
    frac_left = lab[:, LAYOUT.side][:, 0].mean()  # SIDES = (left, right)
    assert abs(frac_left - 0.6) < 0.05
    right = draw_labels(combos, 400, rng, side="right")
    assert (right[:, LAYOUT.side][:, 1] == 1).all()
    assert abs(right[:, LAYOUT.grasp_type][:, 2].mean() - 0.25) < 0.07  # tripod = 10 / 40
    none = draw_labels(combos, 3, rng, side="left", grasp_type="lateral")
    assert np.array_equal(none, np.repeat(labels_for("left", "lateral")[None], 3, 0))


def test_loss_with_code_table_equals_per_row_codes() -> None:
    """Training feeds a (K,bps) table + per-row object index; the loss and its gradients must equal the
    per-row-code loss for the same noise (same method, the object MLP just runs once per object)."""
    x, lab, code, codes = _toy(8)
    model = PreGraspDiffusion(DiffusionConfig(bps_dim=BPS_DIM, hidden=32, n_blocks=2, cond_dim=16, timesteps=20))
    model.fit_normalizers(torch.as_tensor(x), torch.as_tensor(code))
    idx = torch.as_tensor([0, 9, 17, 25, 31, 3])
    obj = torch.as_tensor([0, 0, 1, 1, 1, 0])  # _toy: rows 0..15 are object 0, 16..31 object 1
    losses, grads = [], []
    for kwargs in ({"bps": torch.as_tensor(code)[idx]}, {"bps": torch.as_tensor(codes), "obj_index": obj}):
        model.zero_grad()
        loss = model.loss(torch.as_tensor(x)[idx], labels=torch.as_tensor(lab)[idx],
                          generator=torch.Generator().manual_seed(3), **kwargs)
        loss.backward()
        losses.append(loss.detach())
        grads.append(torch.cat([p.grad.flatten() for p in model.net.obj_mlp.parameters()]))
    torch.testing.assert_close(losses[0], losses[1], rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(grads[0], grads[1], rtol=1e-4, atol=1e-6)
    with pytest.raises(DiffusionError, match="obj_index"):
        model.loss(torch.as_tensor(x)[idx], torch.as_tensor(codes), torch.as_tensor(lab)[idx], obj_index=obj[:2])


def test_sampling_temperature(toy_model) -> None:
    # temperature 1 is the old sampler exactly (same generator, same draws); 0 is noise-free, so the
    # output no longer depends on the generator and every row is the same; in between the samples
    # concentrate (smaller spread about their mode than at 1).
    res, codes = toy_model
    code, lab = torch.tensor(codes[0]), torch.tensor(labels_for("right", "power_wrap", "single"))
    for sampler, kw in ((res.model.sample, {}), (res.model.sample_ddim, {"steps": 10, "eta": 1.0})):
        plain = sampler(code, lab, 64, generator=torch.Generator().manual_seed(3), **kw)
        one = sampler(code, lab, 64, generator=torch.Generator().manual_seed(3), temperature=1.0, **kw)
        assert torch.equal(plain, one)
        zero_a = sampler(code, lab, 8, generator=torch.Generator().manual_seed(3), temperature=0.0, **kw)
        zero_b = sampler(code, lab, 8, generator=torch.Generator().manual_seed(4), temperature=0.0, **kw)
        assert torch.allclose(zero_a, zero_b, atol=1e-6)
        assert torch.allclose(zero_a, zero_a[:1].expand_as(zero_a), atol=1e-6)
        assert not torch.allclose(plain[:8], zero_a, atol=1e-3)
        cold = sampler(code, lab, 200, generator=torch.Generator().manual_seed(5), temperature=0.3, **kw).numpy()
        warm = sampler(code, lab, 200, generator=torch.Generator().manual_seed(5), **kw).numpy()
        spread = [np.median(_assign(s, 0)[0]) for s in (cold, warm)]
        assert spread[0] < spread[1], spread
    with pytest.raises(DiffusionError, match="temperature"):
        res.model.sample(code, lab, 4, temperature=-0.1)
