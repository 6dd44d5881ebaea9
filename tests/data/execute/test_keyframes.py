"""Keyframes: the env's object placement, grasp poses carried into the world, back-off and lift."""
import numpy as np
from scipy.spatial.transform import Rotation

from synmandex_data.execute.keyframes import make_keyframe, matrix_to_pq, object_world_pose, pose_matrix
from synmandex_data.records import HandPose, Provenance, RefinedGrasp


def _grasp():
    q = Rotation.from_euler("xyz", [0.3, -0.2, 1.0]).as_quat()
    pose = HandPose("right", [0.02, -0.08, 0.05], [q[3], q[0], q[1], q[2]], np.zeros(12), "xhand_right")
    return RefinedGrasp([pose], {}, None, Provenance("box_000", "random", 3, 7))


def test_object_pose_is_the_envs_placement():
    rest_q = Rotation.from_euler("x", 0.5).as_quat()
    rest_q = [rest_q[3], *rest_q[:3]]
    tf = object_world_pose([0.0, 0.0, 0.04], rest_q, (0.1, -0.2), yaw=0.7)
    np.testing.assert_allclose(tf[:3, 3], [0.1, -0.2, 0.04])
    want = Rotation.from_euler("z", 0.7).as_matrix() @ Rotation.from_euler("x", 0.5).as_matrix()
    np.testing.assert_allclose(tf[:3, :3], want, atol=1e-12)
    np.testing.assert_allclose(pose_matrix(matrix_to_pq(tf)[:3], matrix_to_pq(tf)[3:]), tf, atol=1e-12)


def test_keyframe_hand_is_world_from_object_times_object_from_hand():
    g = _grasp()
    kf = make_keyframe(g, [0, 0, 0.05], [1, 0, 0, 0], (0.0, 0.1), yaw=np.pi / 2)
    obj_from_hand = pose_matrix(g.poses[0].position, g.poses[0].quaternion)
    np.testing.assert_allclose(kf.hands["right"].world_from_root, kf.world_from_object @ obj_from_hand, atol=1e-12)
    assert kf.side == "right" and kf.roles == {"right": "grasp"}
    # yaw pi/2 maps object x onto world y
    np.testing.assert_allclose(kf.world_from_object[:3, 0], [0, 1, 0], atol=1e-12)
    assert kf.to_dict()["hands"]["right"]["hand"] == "xhand_right"


def test_backed_off_moves_against_the_approach_and_raised_moves_up():
    kf = make_keyframe(_grasp(), [0, 0, 0.05], [1, 0, 0, 0])
    h = kf.hands["right"]
    d = h.approach_direction()
    assert abs(np.linalg.norm(d) - 1) < 1e-9
    np.testing.assert_allclose(h.backed_off(0.06)[:3, 3], h.world_from_root[:3, 3] - 0.06 * d, atol=1e-12)
    np.testing.assert_allclose(h.backed_off(0.06)[:3, :3], h.world_from_root[:3, :3])
    np.testing.assert_allclose(h.raised(0.15)[:3, 3] - h.world_from_root[:3, 3], [0, 0, 0.15], atol=1e-12)
    # the palm faces the way it approaches: its centre lies ahead of the root along the palm normal
    assert np.dot(h.palm_centre() - h.world_from_root[:3, 3], d) > 0
