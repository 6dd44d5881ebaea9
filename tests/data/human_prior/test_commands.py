"""train-prior / sample-prior / eval-prior commands end to end on a tiny corpus of library objects."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from synmandex_data.human_prior.hand_model import HandModel
from synmandex_data.human_prior.records import HumanPreGrasp, load_records, save_records


def _records(object_id: str, n: int, radius: float) -> list[HumanPreGrasp]:
    model = HandModel()
    out = []
    for k in range(n):
        phi = 2 * np.pi * k / n
        radial = np.array([np.cos(phi), np.sin(phi), 0.0])
        x, z = -radial, np.array([0.0, 0.0, 1.0])
        rot = np.stack([x, np.cross(z, x), z], axis=1)
        wrist = radial * (radius + 0.06)
        kp = model.keypoints(torch.zeros(1, 20), torch.tensor(wrist[None], dtype=torch.float32),
                             torch.tensor(rot[None], dtype=torch.float32))[0].numpy()
        out.append(HumanPreGrasp(object_id=object_id, side="right", grasp_type="power_wrap", hand_role="single",
                                 approach_dir=x, wrist_pos=wrist, wrist_rot=rot, theta=np.zeros(20), keypoints=kp))
    return out


@pytest.mark.slow
def test_train_sample_eval_commands(tmp_path, capsys) -> None:
    pytest.importorskip("synmandex_envs.objects")
    from synmandex_data.human_prior import commands

    corpus = save_records(tmp_path / "train.npz", _records("bottle_000", 16, 0.03) + _records("can_000", 16, 0.04))
    bps = {"n_points": 64, "radius": 0.2, "seed": 0}
    ckpt = tmp_path / "prior.pt"
    commands.train_prior(OmegaConf.create({
        "corpus": str(corpus), "checkpoint": str(ckpt), "device": "cpu", "bps": bps,
        "model": {"hidden": 32, "n_blocks": 1, "cond_dim": 16, "timesteps": 20},
        "train": {"steps": 30, "batch_size": 16, "log_every": 10},
    }))
    assert ckpt.exists()
    out = tmp_path / "samples"
    sample_cfg = {"checkpoint": str(ckpt), "object_ids": ["can_000", "bottle_000", "no_such_000"], "split": "heldout",
                  "out_dir": str(out), "n": 5, "ddim_steps": 4, "side": "left", "grasp_type": None, "hand_role": None,
                  "seed": 0, "device": "cpu", "bps": bps}
    summary = commands.sample_prior(OmegaConf.create(sample_cfg))
    samples = load_records(out / "can_000.npz")
    assert len(samples) == 5 and all(s.side == "left" and s.object_id == "can_000" for s in samples)
    assert summary["samples"] == 10 and "no_such_000" in summary["run"]["skipped"]  # unknown id: skipped, run goes on
    # Per-object seeds: an object's samples do not depend on which other objects are sampled.
    alone = commands.sample_prior(OmegaConf.create({**sample_cfg, "object_ids": ["can_000"], "out_dir": str(tmp_path / "one")}))
    assert alone["samples"] == 5
    np.testing.assert_allclose(np.stack([s.wrist_pos for s in load_records(tmp_path / "one" / "can_000.npz")]),
                               np.stack([s.wrist_pos for s in samples]), atol=1e-6)
    capsys.readouterr()
    commands.eval_prior(OmegaConf.create({
        "checkpoint": str(ckpt), "corpus": str(corpus), "reference": str(corpus), "n": 6, "ddim_steps": 4,
        "seed": 0, "device": "cpu", "bps": bps,
    }))
    scores = json.loads(capsys.readouterr().out)
    assert set(scores) >= {"prior", "nn", "reference"} and scores["n_objects"]["value"] == 2.0
    assert scores["reference"]["wrist_w1_mm"] < 1e-6


class _Rest:
    """A rest pose lifting the object frame by ``z`` m (table-from-object = translation)."""

    def __init__(self, z: float) -> None:
        self.z = z

    def matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[2, 3] = self.z
        return m


class _Asset:
    def __init__(self, z: float) -> None:
        self.rest_pose = _Rest(z)


def test_above_table_keeps_clear_records_in_draw_order_and_tops_up_with_the_highest() -> None:
    from synmandex_data.human_prior.commands import above_table, keypoint_heights

    recs = _records("can_000", 6, 0.04)
    for r, low_z in zip(recs, [-0.10, 0.01, -0.05, 0.02, -0.30, 0.03]):  # lowest keypoint z, object frame
        r.keypoints = r.keypoints + np.array([0.0, 0.0, low_z - r.keypoints[:, 2].min()])
    asset = _Asset(0.04)  # the table 4 cm below the object-frame origin: heights = low_z + 0.04
    low = keypoint_heights(recs, asset)
    expect = np.array([r.keypoints[:, 2].min() for r in recs]) + 0.04
    np.testing.assert_allclose(low, expect, atol=1e-9)
    kept = above_table(recs, asset, 4, 0.008)
    clear = [i for i in range(6) if low[i] >= 0.008]
    assert clear == [1, 3, 5]  # 5 / 6 / 7 cm above the table
    assert [next(i for i, x in enumerate(recs) if x is r) for r in kept] == clear + [2]  # then the highest of the others (1 cm below)
    assert keypoint_heights(recs, object()).tolist() == [np.inf] * 6  # no rest pose: no table


def test_turned_frame_samples_are_grasps_of_the_same_object() -> None:
    """A proposal for the object turned by T, turned back, equals the proposal the prior makes for
    the turned mesh itself, rotated by T^T (same noise): the turn changes which grasps the prior
    proposes, never their geometry relative to the object."""
    import trimesh

    from synmandex_data.human_prior.bps import BPSEncoder
    from synmandex_data.human_prior.commands import FRAME_TURNS, HumanPrior, SampleConfig, _sample_turned
    from synmandex_data.human_prior.diffusion import LAYOUT, DiffusionConfig, PreGraspDiffusion, labels_for

    torch.manual_seed(0)
    model = PreGraspDiffusion(DiffusionConfig(bps_dim=32, hidden=32, n_blocks=1, cond_dim=16, timesteps=10)).eval()
    prior = HumanPrior(model, BPSEncoder(n_points=32, radius=0.2, cache=False))
    box = trimesh.creation.box(extents=[0.12, 0.05, 0.03])

    class Asset:
        object_id, mesh = "box", box

    turn = FRAME_TURNS[2]  # half turn about x
    lab = np.repeat(labels_for("right", "power_wrap", "single")[None], 6, 0)
    cfg = SampleConfig(n=6, ddim_steps=4)
    back = _sample_turned(prior, Asset(), turn, lab, cfg, torch.Generator().manual_seed(5))
    turned = trimesh.Trimesh(box.vertices @ turn.T, box.faces, process=False)

    class Turned:
        object_id, mesh = "box_turned", turned

    direct = _sample_turned(prior, Turned(), np.eye(3), lab, cfg, torch.Generator().manual_seed(5))
    for sl in (LAYOUT.wrist_pos, slice(3, 6), slice(6, 9)):
        np.testing.assert_allclose(back[:, sl], direct[:, sl] @ turn, atol=1e-5)
    np.testing.assert_allclose(back[:, LAYOUT.theta], direct[:, LAYOUT.theta], atol=1e-6)
    assert all(abs(np.linalg.det(t) - 1) < 1e-9 for t in FRAME_TURNS)  # proper rotations: a right hand stays right


@pytest.mark.slow
def test_train_prior_in_the_table_frame_and_sample_in_the_object_frame(tmp_path, capsys) -> None:
    """frame=table: the checkpoint records its frame and yaw copies, and sample-prior's records of a
    library object come back in its object frame (above its table, as the training records are)."""
    pytest.importorskip("synmandex_envs.objects")
    from synmandex_data.human_prior import commands
    from synmandex_envs.objects.source import load_object

    recs = _records("can_000", 16, 0.04)
    can = load_object("can_000", None)
    lift = commands.keypoint_heights(recs, can).min()  # put the training hands 2 cm above the can's table
    for r in recs:
        r.keypoints, r.wrist_pos = r.keypoints + [0, 0, 0.02 - lift], r.wrist_pos + [0, 0, 0.02 - lift]
    corpus = save_records(tmp_path / "train.npz", recs)
    bps = {"n_points": 64, "radius": 0.2, "seed": 0}
    ckpt = tmp_path / "prior.pt"
    commands.train_prior(OmegaConf.create({
        "corpus": str(corpus), "checkpoint": str(ckpt), "device": "cpu", "bps": bps, "frame": "table", "yaw_augment": 2,
        "model": {"hidden": 32, "n_blocks": 1, "cond_dim": 16, "timesteps": 20},
        "train": {"steps": 30, "batch_size": 16, "log_every": 10},
    }))
    extra = torch.load(ckpt, weights_only=True)["extra"]
    assert extra["frame"] == "table" and extra["yaw_augment"] == 2 and extra["n_records"] == 16
    assert extra["object_ids"] == ["can_000"]
    prior = commands.load_prior(ckpt, bps)
    assert prior.frame == "table"
    out = commands.sample_object(prior, can, commands.SampleConfig(n=6, ddim_steps=4, side="right", oversample=1,
                                                                   frames=2), seed=0)
    assert len(out) == 6 and all(s.object_id == "can_000" for s in out)
    capsys.readouterr()
    commands.eval_prior(OmegaConf.create({  # the prior conditioned on the rested can, scored in its object frame
        "checkpoint": str(ckpt), "corpus": str(corpus), "reference": str(corpus), "n": 6, "ddim_steps": 4,
        "seed": 0, "device": "cpu", "bps": bps,
    }))
    scores = json.loads(capsys.readouterr().out)
    assert scores["n_objects"]["value"] == 1.0 and scores["reference"]["wrist_w1_mm"] < 1e-6


def test_sample_temperature_reaches_the_sampler() -> None:
    """SampleConfig.temperature is what the sampler uses: 1.0 equals the default config's draw with the
    same generator, 0 gives the same vectors for any generator (noise-free), for DDIM and DDPM."""
    import trimesh

    from synmandex_data.human_prior.bps import BPSEncoder
    from synmandex_data.human_prior.commands import HumanPrior, SampleConfig, _sample_turned
    from synmandex_data.human_prior.diffusion import DiffusionConfig, PreGraspDiffusion, labels_for

    torch.manual_seed(0)
    model = PreGraspDiffusion(DiffusionConfig(bps_dim=32, hidden=32, n_blocks=1, cond_dim=16, timesteps=10)).eval()
    prior = HumanPrior(model, BPSEncoder(n_points=32, radius=0.2, cache=False))

    class Asset:
        object_id, mesh = "box", trimesh.creation.box(extents=[0.12, 0.05, 0.03])

    lab = np.repeat(labels_for("right", "power_wrap", "single")[None], 4, 0)
    assert SampleConfig().temperature == 1.0
    for steps in (4, 0):
        def draw(seed, **kw):
            cfg = SampleConfig(n=4, ddim_steps=steps, **kw)
            return _sample_turned(prior, Asset(), np.eye(3), lab, cfg, torch.Generator().manual_seed(seed))

        np.testing.assert_array_equal(draw(5, temperature=1.0), draw(5))
        np.testing.assert_allclose(draw(5, temperature=0.0), draw(6, temperature=0.0), atol=1e-6)
        assert np.abs(draw(5) - draw(6)).max() > 1e-3  # at 1 the generator matters
