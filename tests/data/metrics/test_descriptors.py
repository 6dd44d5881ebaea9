"""Grasp descriptors, the human-likeness proxy and Table 10 rows from refine-style result folders."""
from __future__ import annotations

import json

import numpy as np
import pytest

from synmandex_data.grasp.metrics import GraspMetrics
from synmandex_data.human_prior.records import HumanPreGrasp, save_records
from synmandex_data.metrics import evaluate as evaluate_mod
from synmandex_data.metrics.commands import format_table, run_diversity
from synmandex_data.metrics.config import DescriptorConfig, DiversityConfig
from synmandex_data.metrics.descriptors import DescriptorError, descriptors, hand_batch
from synmandex_data.metrics.human_likeness import (nearest_human_distance, robot_palm_scale,
                                                   scaled_human_keypoints)
from synmandex_data.records import HandPose, Provenance, RefinedGrasp, RobotSeed
from synmandex_envs.robots.spec import load_builtin

R = 0.04  # m, sphere object


def sphere_distance(points: np.ndarray) -> np.ndarray:
    return np.linalg.norm(points, axis=1) - R


def pose(hand: str, position, quat=(1.0, 0.0, 0.0, 0.0), joints=None) -> HandPose:
    spec = load_builtin(hand)
    q = spec.open_pose_vector() if joints is None else joints
    return HandPose(side=spec.side, position=np.asarray(position, float), quaternion=quat, joints=q, hand=hand)


def random_poses(hand: str, n: int, seed: int, radius: float = 0.12) -> list[HandPose]:
    rng = np.random.default_rng(seed)
    lo, hi = load_builtin(hand).joint_limits()
    out = []
    for _ in range(n):
        q = rng.normal(size=4)
        out.append(pose(hand, radius * rng.normal(size=3), q / np.linalg.norm(q), rng.uniform(lo, hi)))
    return out


def test_descriptor_layout_and_feature_ranges():
    spec = load_builtin("xhand_right")
    lo, _ = spec.joint_limits()
    far = hand_batch([pose("xhand_right", [0.5, 0.0, 0.0], joints=lo)])
    phi = descriptors([far], sphere_distance, R)
    assert phi.shape == (1, 3 + 6 + 3 + 12 + 5 + 6)
    joints, tips, contacts = phi[0, 12:24], phi[0, 24:29], phi[0, 29:35]
    assert np.allclose(joints, 0.0)  # at the lower limits
    assert np.allclose(tips, 1.0 / np.sqrt(5))  # far beyond the clip: +1 each, / sqrt(5)
    assert np.allclose(contacts, 0.0, atol=1e-12)
    touching = descriptors([far], lambda p: np.zeros(len(p)), R)
    assert np.allclose(touching[0, 29:35], 1.0 / np.sqrt(6)) and np.allclose(touching[0, 24:29], 0.0)
    assert phi[0, :3] == pytest.approx(np.array([0.5, 0, 0]) / R / np.sqrt(3), abs=0.02)
    weighted = descriptors([far], sphere_distance, R, DescriptorConfig(group_weights={"joints": 0.0}))
    assert np.allclose(weighted[0, 12:24], 0.0) and np.allclose(weighted[0, :12], phi[0, :12])


def test_approach_is_the_palmar_normal_for_both_sides():
    from synmandex_data.grasp.energies import HandModel
    from synmandex_envs.robots.transforms import quat_to_matrix_np

    q = np.array([0.8, 0.2, -0.5, 0.26])
    q /= np.linalg.norm(q)
    for hand in ("xhand_right", "xhand_left"):
        b = hand_batch([pose(hand, [0.1, 0.0, 0.05], tuple(q))])
        approach = descriptors([b], sphere_distance, R)[0, 9:12] * np.sqrt(3)
        palm_normal = quat_to_matrix_np(q) @ HandModel(load_builtin(hand)).palm_normal.numpy()
        assert approach @ palm_normal > 0.95


def test_bimanual_descriptor_is_left_then_right():
    left = hand_batch([pose("xhand_left", [0.0, 0.1, 0.0])])
    right = hand_batch([pose("xhand_right", [0.0, -0.1, 0.0])])
    both = descriptors([right, left], sphere_distance, R)
    assert np.allclose(both, np.concatenate([descriptors([left], sphere_distance, R),
                                             descriptors([right], sphere_distance, R)], axis=1))
    with pytest.raises(DescriptorError):
        hand_batch([pose("xhand_left", [0, 0, 0]), pose("xhand_right", [0, 0, 0])])


def test_human_proxy_zero_for_the_same_hand_and_undoes_the_size():
    b = hand_batch(random_poses("xhand_right", 3, seed=0))
    kp = b.keypoints
    assert np.allclose(nearest_human_distance(kp, kp), 0.0)
    shifted = kp + np.array([0.01, 0.0, 0.0])
    assert nearest_human_distance(kp, shifted[:1])[0] == pytest.approx(0.01)
    assert nearest_human_distance(kp[:1], np.concatenate([shifted, kp]))[0] == pytest.approx(0.0)
    # A human hand 1.3x the robot's size about the palm centre: the retargeting resize undoes it.
    centre = kp[:, [0, 5, 9, 13, 17]].mean(1, keepdims=True)
    big = centre + 1.3 * (kp - centre)
    resized = scaled_human_keypoints(big, robot_palm_scale("xhand_right"), "palm")
    assert np.abs(resized - kp).max() < 1e-6
    assert nearest_human_distance(kp, big).min() > 0.005


# --------------------------------------------------------------------------------- Table 10 rows
def _grasp_record(object_id: str, poses: list[HandPose], q1: float) -> dict:
    grasps = [RefinedGrasp([p], GraspMetrics(q1, 0.0005, 4, q1 > 0, True), None,
                           Provenance(object_id, "random", i, 0)).to_dict() for i, p in enumerate(poses)]
    return {"object_id": object_id, "class_name": "ball", "grasps": grasps}


def _human_record(object_id: str, kp: np.ndarray) -> HumanPreGrasp:
    return HumanPreGrasp(object_id=object_id, side="right", grasp_type="power_wrap", hand_role="single",
                         approach_dir=np.array([0.0, 0.0, -1.0]), wrist_pos=kp[0], wrist_rot=np.eye(3),
                         theta=np.zeros(20), keypoints=kp)


@pytest.fixture()
def result_folders(tmp_path, monkeypatch):
    """Two rows on one object: ``near`` = refined poses at the anchors (human-like, FC),
    ``far`` = unrelated random poses (also FC); anchors and corpus from the anchor poses."""
    oid = "sphere_000"
    anchors = random_poses("xhand_right", 6, seed=1)
    (tmp_path / "anchors").mkdir()
    seeds = [RobotSeed([p], Provenance(oid, "human_prior", i, 0)).to_dict() for i, p in enumerate(anchors)]
    (tmp_path / "anchors" / f"{oid}.json").write_text(json.dumps(seeds))
    (tmp_path / "corpus").mkdir()
    kp = hand_batch(anchors).keypoints
    save_records(tmp_path / "corpus" / f"{oid}.npz", [_human_record(oid, k) for k in kp])
    for name, poses in (("near", anchors), ("far", random_poses("xhand_right", 6, seed=2))):
        (tmp_path / name).mkdir()
        (tmp_path / name / f"{oid}.json").write_text(json.dumps(_grasp_record(oid, poses, 0.05)))
    monkeypatch.setattr(evaluate_mod, "object_surface", lambda object_id, sdf_kwargs: (sphere_distance, R))
    return tmp_path


def test_rows_score_human_like_coverage(result_folders):
    c = {"rows": {"near": str(result_folders / "near"), "far": str(result_folders / "far")},
         "anchors_dir": str(result_folders / "anchors"), "corpus_dir": str(result_folders / "corpus"),
         "metrics": {"human_scale_anchor": "none", "human_frame": "pre_contact"}}
    out = run_diversity(c)
    near, far = out["rows"]
    assert near["human_mm"] == pytest.approx(0.0, abs=1e-3)  # float32 corpus keypoints
    assert far["human_mm"] > 30.0
    # Every anchor has a grasp at it of weight sigma((Q - tau_q) / T_q) sigma((H - tau_h) / T_h):
    # HMC is that weight.
    w = DiversityConfig().weights
    sig = lambda x: 1 / (1 + np.exp(-x))  # noqa: E731
    expected = sig((0.05 - w.tau_q) / w.temperature_q) * sig((0.0 - w.tau_h) / w.temperature_h)
    assert near["hmc"] == pytest.approx(expected, abs=0.002) and far["hmc"] < 0.3
    assert near["pcd"] > 2 * far["pcd"]
    assert near["mean_weight"] > 0.9 and far["mean_weight"] < 0.1
    assert near["fc_pct"] == 100.0 and near["objects_without_anchors"] == 0
    table = format_table(out["rows"])
    assert table.splitlines()[2].startswith("| near |") and "human mm" in table.splitlines()[0]
    # Without anchors or corpus the coverage columns are missing, not invented.
    bare = run_diversity({"rows": [str(result_folders / "near")], "metrics": {"human_frame": "pre_contact"}})["rows"][0]
    assert bare["hmc"] is None and bare["pcd"] is None and bare["human_mm"] is None
    assert bare["entropy"] > 0 and bare["objects_without_corpus"] == 1


def test_weights_gate_failed_candidates(result_folders):
    path = result_folders / "far" / "sphere_000.json"
    rec = json.loads(path.read_text())
    for g in rec["grasps"]:
        g["failure"] = "penetration"
    scores = evaluate_mod.evaluate_object(rec, sphere_distance, R, [], [], DiversityConfig())
    assert scores.mean_weight == 0.0 and scores.dpp == 0.0 and np.isnan(scores.entropy)


def test_corpus_references_frames(result_folders):
    from synmandex_data.metrics.anchors import AnchorError, CorpusReferences

    pre = CorpusReferences(result_folders / "corpus", frame="pre_contact")
    assert len(pre.records("sphere_000")) == 6 and pre.records("other_000") == []
    # These hand-made records carry no contact frame in meta: asking for it is an error, not a guess.
    with pytest.raises(AnchorError, match="contact frame"):
        CorpusReferences(result_folders / "corpus", frame="contact").records("sphere_000")
    with pytest.raises(AnchorError):
        CorpusReferences(result_folders / "corpus", frame="during")
