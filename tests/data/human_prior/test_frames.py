"""Table-frame prior: records and vectors carried object frame <-> table frame, yaw augmentation, and
samples of a table-frame prior returned in the object frame."""
from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh

from synmandex_data.human_prior.commands import (HumanPrior, SampleConfig, keypoint_heights, load_prior, sample_object,
                                                 table_training_set)
from synmandex_data.human_prior.bps import BPSEncoder
from synmandex_data.human_prior.diffusion import (DiffusionConfig, PreGraspDiffusion, records_to_vectors,
                                                  save_checkpoint, vectors_to_records)
from synmandex_data.human_prior.frames import (TABLE_Z, FrameError, check_frame, inverse, table_from_object,
                                               transform_records, transform_vectors, yaw)
from synmandex_data.human_prior.hand_model import JOINT_LOWER, JOINT_UPPER, HandModel
from synmandex_data.human_prior.records import HumanPreGrasp
from synmandex_envs.objects.asset import compute_rest_pose


class _Asset:
    """A lying, tilted box: its rest pose turns and lifts it (a non-trivial table frame)."""

    def __init__(self) -> None:
        box = trimesh.creation.box(extents=[0.16, 0.06, 0.03])
        turn = trimesh.transformations.rotation_matrix(1.1, [1.0, 0.4, 0.2])
        turn[:3, 3] = [0.01, -0.02, 0.015]
        self.mesh = box.apply_transform(turn)
        self.rest_pose = compute_rest_pose(self.mesh)
        self.object_id = "box_tilted"


def _records(n: int, seed: int = 0) -> list[HumanPreGrasp]:
    """Hand-model-consistent right-hand pre-grasps around the origin (object frame), joints in range."""
    rng = np.random.default_rng(seed)
    model = HandModel()
    out = []
    for _ in range(n):
        rot = trimesh.transformations.random_rotation_matrix(rng.random(3))[:3, :3]
        wrist = rng.normal(size=3) * 0.08
        theta = rng.uniform(JOINT_LOWER.numpy(), JOINT_UPPER.numpy()).astype(np.float64)
        kp = model.keypoints(torch.tensor(theta[None], dtype=torch.float32), torch.tensor(wrist[None], dtype=torch.float32),
                             torch.tensor(rot[None], dtype=torch.float32))[0].numpy()
        out.append(HumanPreGrasp(object_id="box_tilted", side="right", grasp_type="power_wrap", hand_role="single",
                                 approach_dir=rot[:, 0], wrist_pos=wrist, wrist_rot=rot, theta=theta, keypoints=kp))
    return out


def test_table_frame_puts_the_rested_object_on_the_plane_z_table_z() -> None:
    asset = _Asset()
    T = table_from_object(asset)
    z = (asset.mesh.vertices @ T[:3, :3].T + T[:3, 3])[:, 2]
    assert z.min() == pytest.approx(TABLE_Z, abs=1e-9)
    np.testing.assert_allclose(T @ inverse(T), np.eye(4), atol=1e-12)
    with pytest.raises(FrameError):
        check_frame("world")
    with pytest.raises(FrameError):
        table_from_object(object())


def test_record_to_table_frame_and_back_is_unchanged_and_matches_the_vector_transform() -> None:
    asset = _Asset()
    recs = _records(5)
    T = yaw(0.7) @ table_from_object(asset)
    there = transform_records(recs, T)
    back = transform_records(there, inverse(T))
    for a, b in zip(recs, back):
        for f in ("wrist_pos", "wrist_rot", "approach_dir", "keypoints", "theta"):
            np.testing.assert_allclose(getattr(b, f), getattr(a, f), atol=1e-9)
    # The 29-D vectors carry the same way as the records, and decoding the carried vector with the
    # hand model gives the carried keypoints (the 6D part holds rotation columns, turned as directions).
    h, lab = records_to_vectors(recs)
    h_there = transform_vectors(h, T)
    np.testing.assert_allclose(h_there, records_to_vectors(there)[0], atol=1e-5)
    decoded = vectors_to_records(h_there, lab, object_id="box_tilted")
    np.testing.assert_allclose(np.stack([d.keypoints for d in decoded]), np.stack([r.keypoints for r in there]),
                               atol=2e-5)
    # Heights above the table: in the table frame, z - TABLE_Z is what keypoint_heights measures.
    np.testing.assert_allclose(np.stack([r.keypoints[:, 2].min() for r in there]) - TABLE_Z,
                               keypoint_heights(recs, asset), atol=1e-9)


def test_yaw_augmented_records_keep_their_heights_above_the_table() -> None:
    asset = _Asset()
    recs = _records(4)
    enc = BPSEncoder(n_points=48, radius=0.2, cache=False)
    rows, codes, keys = table_training_set(recs, {"box_tilted": asset}, enc, n_yaw=3, seed=1)
    assert len(rows) == 12 and sorted(codes) == ["box_tilted@yaw0", "box_tilted@yaw1", "box_tilted@yaw2"]
    heights = keypoint_heights(recs, asset)
    for k in range(3):
        copy = [r for r, key in zip(rows, keys) if key == f"box_tilted@yaw{k}"]
        kp = np.stack([r.keypoints for r in copy])
        np.testing.assert_allclose(kp[..., 2].min(1) - TABLE_Z, heights, atol=1e-9)
        # Same hand relative to the object: the rested mesh turned by the same yaw has the same code.
        assert np.linalg.norm(codes[f"box_tilted@yaw{k}"] - codes["box_tilted@yaw0"]) > 1e-3 or k == 0
    first = np.stack([r.wrist_pos[:2] for r, key in zip(rows, keys) if key == "box_tilted@yaw0"])
    second = np.stack([r.wrist_pos[:2] for r, key in zip(rows, keys) if key == "box_tilted@yaw1"])
    assert np.abs(first - second).max() > 1e-3  # the copies are turned, not repeated
    np.testing.assert_allclose(np.linalg.norm(first, axis=1), np.linalg.norm(second, axis=1), atol=1e-9)


def _point_prior(h_mean: np.ndarray, frame: str) -> HumanPrior:
    """A prior whose every sample is ``h_mean`` (its own frame) to ~1e-6: zero noise prediction and a
    normaliser of that mean with a 1e-7 spread (a real PreGraspDiffusion, weights set)."""
    model = PreGraspDiffusion(DiffusionConfig(bps_dim=32, hidden=16, n_blocks=1, cond_dim=8, timesteps=10)).eval()
    with torch.no_grad():
        last = model.net.out[-1]
        last.weight.zero_()
        last.bias.zero_()
        model.normalizer.mean.copy_(torch.as_tensor(h_mean, dtype=torch.float32))
        model.normalizer.std.fill_(1e-7)
    return HumanPrior(model, BPSEncoder(n_points=32, radius=0.2, cache=False), [], frame)


def test_samples_of_a_table_frame_prior_come_back_in_the_object_frame() -> None:
    asset = _Asset()
    rec = _records(1, seed=3)[0]
    cfg = SampleConfig(n=4, ddim_steps=3, side="right", grasp_type="power_wrap", hand_role="single", oversample=1,
                       frames=1)
    # The prior proposes the record as it sits in the table frame; the sample is the record itself.
    h_table = transform_vectors(records_to_vectors([rec])[0], table_from_object(asset))[0]
    out = sample_object(_point_prior(h_table, "table"), asset, cfg, seed=0)
    for s in out:
        np.testing.assert_allclose(s.wrist_pos, rec.wrist_pos, atol=1e-4)
        np.testing.assert_allclose(s.wrist_rot, rec.wrist_rot, atol=1e-4)
        np.testing.assert_allclose(s.keypoints, rec.keypoints, atol=2e-4)
    # The same vector read as an object-frame proposal stays where it is (the frame is what differs).
    obj = sample_object(_point_prior(h_table, "object"), asset, cfg, seed=0)
    np.testing.assert_allclose(obj[0].wrist_pos, h_table[:3], atol=1e-4)
    # Yaw frames: the proposal turned about the table's up axis, at the same height above the table.
    turned = sample_object(_point_prior(h_table, "table"), asset, SampleConfig(**{**cfg.__dict__, "frames": 4}), seed=0)
    np.testing.assert_allclose(keypoint_heights(turned, asset), keypoint_heights([rec], asset)[0], atol=2e-4)
    assert len({tuple(np.round(s.wrist_pos, 3)) for s in turned}) == 4


def test_checkpoint_frame_is_loaded_and_old_checkpoints_are_object_frame(tmp_path) -> None:
    model = PreGraspDiffusion(DiffusionConfig(bps_dim=32, hidden=16, n_blocks=1, cond_dim=8, timesteps=10))
    save_checkpoint(tmp_path / "old.pt", model, extra={"label_combos": []})
    save_checkpoint(tmp_path / "table.pt", model, extra={"frame": "table", "table_z": -0.04})
    old, new = load_prior(tmp_path / "old.pt", {"n_points": 32}), load_prior(tmp_path / "table.pt", {"n_points": 32})
    assert old.frame == "object" and new.frame == "table" and new.table_z == pytest.approx(-0.04)
    assert table_from_object(_Asset(), new.table_z)[2, 3] == pytest.approx(new.frame_turns(_Asset(), 1)[0][2, 3])
