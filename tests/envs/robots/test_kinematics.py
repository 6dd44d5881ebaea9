"""HandKinematics: agreement with the vendor URDF's FK, root poses, shapes and gradients."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_envs.robots import HandKinematics, KinematicsError, load_builtin, pose_from_pos_quat
from synmandex_envs.robots.transforms import matrix_to_quat, pose_to_pos_quat, quat_to_matrix

TIPS = ["thumb_rota_tip", "index_rota_tip", "mid_tip", "ring_tip", "pinky_tip"]


def _random_q(spec, n, seed=0):
    lower, upper = spec.joint_limits()
    rng = np.random.default_rng(seed)
    return torch.as_tensor(lower + (upper - lower) * rng.random((n, len(lower))), dtype=torch.float64)


@pytest.mark.parametrize("side", ["right", "left"])
def test_fingertips_match_vendor_urdf(shared, side):
    pk = pytest.importorskip("pytorch_kinematics")
    spec = load_builtin(f"xhand_{side}")
    chain = pk.build_chain_from_urdf((shared / f"assets/xhand/xhand_{side}.urdf").read_bytes()).to(dtype=torch.float64)
    q = _random_q(spec, 100)
    order = [spec.actuated_joint_names.index(n) for n in chain.get_joint_parameter_names()]
    ref = chain.forward_kinematics(q[:, order])
    kin = HandKinematics(spec, dtype=torch.float64)
    poses = kin.link_poses(q)
    worst = 0.0
    for tip in TIPS:
        name = f"{side}_hand_{tip}"
        err = (poses[:, kin.link_index(name), :3, 3] - ref[name].get_matrix()[:, :3, 3]).norm(dim=-1)
        worst = max(worst, float(err.max()))
    assert worst <= 0.002  # the brief's bound; the kinematics are transcribed, so in practice ~1e-8
    assert worst < 1e-6


def test_root_pose_moves_everything_rigidly():
    spec = load_builtin("xhand_right")
    kin = HandKinematics(spec, dtype=torch.float64)
    q = _random_q(spec, 4, seed=1)
    quat = torch.nn.functional.normalize(torch.randn(4, 4, dtype=torch.float64), dim=-1)
    root = pose_from_pos_quat(torch.randn(4, 3, dtype=torch.float64), quat)
    local = kin.link_poses(q)
    world = kin.link_poses(q, root)
    assert torch.allclose(world, root[:, None] @ local, atol=1e-12)
    kp = kin.keypoints(q, root)
    assert kp.shape == (4, 21, 3)
    pts, nrm, regions = kin.contact_points(q, root)
    assert pts.shape == nrm.shape == (4, len(spec.contact_pads), 3)
    assert torch.allclose(nrm.norm(dim=-1), torch.ones(4, len(spec.contact_pads), dtype=torch.float64), atol=1e-9) and regions.shape == (len(spec.contact_pads),)
    centres, radii = kin.collision_spheres(q, root)
    assert centres.shape == (4, len(radii), 3) and bool((radii > 0).all())
    surf = kin.surface_points(q, root)
    assert surf.shape == (4, len(kin.surface_link_ids), 3)
    # keypoint 0 is the wrist = the root link origin
    assert torch.allclose(kp[:, 0], root[:, :3, 3], atol=1e-12)


def test_gradients_flow_to_q_and_root_pose():
    spec = load_builtin("xhand_left")
    kin = HandKinematics(spec)
    q = torch.as_tensor(spec.open_pose_vector(), dtype=torch.float32)[None].repeat(3, 1).requires_grad_(True)
    pos = torch.zeros(3, 3, requires_grad=True)
    root = pose_from_pos_quat(pos, torch.tensor([[1.0, 0, 0, 0]]).repeat(3, 1))
    loss = kin.keypoints(q, root).sum() + kin.surface_points(q, root).square().sum() + kin.contact_points(q, root)[0].sum()
    loss.backward()
    assert q.grad is not None and torch.isfinite(q.grad).all() and q.grad.abs().sum() > 0
    assert pos.grad is not None and pos.grad.abs().sum() > 0
    # every finger joint moves some keypoint
    q2 = q.detach().clone().requires_grad_(True)
    kin.keypoints(q2).square().sum().backward()
    assert bool((q2.grad.abs() > 0).all())


def test_bad_shapes_are_named():
    kin = HandKinematics(load_builtin("ur5e"))
    with pytest.raises(KinematicsError, match=r"\(B, 6\)"):
        kin.link_poses(torch.zeros(2, 5))
    with pytest.raises(KinematicsError, match="root_pose"):
        kin.link_poses(torch.zeros(2, 6), torch.eye(4)[None])
    with pytest.raises(KinematicsError, match="no keypoints"):
        kin.keypoints(torch.zeros(1, 6))


def test_ur5e_matches_vendor_urdf(shared):
    pk = pytest.importorskip("pytorch_kinematics")
    spec = load_builtin("ur5e")
    chain = pk.build_chain_from_urdf((shared / "assets/ur5e_xhand/ur5e.urdf").read_bytes()).to(dtype=torch.float64)
    q = _random_q(spec, 20, seed=3)
    order = [spec.actuated_joint_names.index(n) for n in chain.get_joint_parameter_names()]
    ref = chain.forward_kinematics(q[:, order])["tool0"].get_matrix()
    kin = HandKinematics(spec, dtype=torch.float64)
    assert torch.allclose(kin.link_poses(q)[:, kin.link_index("tool0")], ref, atol=1e-9)


def test_quaternion_round_trip():
    quat = torch.nn.functional.normalize(torch.randn(64, 4, dtype=torch.float64), dim=-1)
    quat = torch.where(quat[:, :1] < 0, -quat, quat)
    assert torch.allclose(matrix_to_quat(quat_to_matrix(quat)), quat, atol=1e-9)
    pose = pose_from_pos_quat(torch.ones(64, 3, dtype=torch.float64), quat)
    p, q = pose_to_pos_quat(pose)
    assert torch.allclose(q, quat, atol=1e-9) and torch.equal(p, torch.ones(64, 3, dtype=torch.float64))


def test_point_sets_follow_their_links():
    spec = load_builtin("shadow_right")
    kin = HandKinematics(spec, dtype=torch.float64, surface_points_per_link=16)
    q = _random_q(spec, 3, seed=5)
    poses = kin.link_poses(q)
    pts, nrm = kin.surface_points(q, with_normals=True)
    local_pts, local_nrm = kin.surface_points(torch.zeros_like(q[:1]), with_normals=True)
    zero = kin.link_poses(torch.zeros_like(q[:1]))
    # undo the q=0 pose to get link-frame points, then apply the random-q poses point by point
    ids = kin.surface_link_ids
    inv0 = torch.linalg.inv(zero[0, ids])
    link_local = (inv0[:, :3, :3] @ local_pts[0, :, :, None]).squeeze(-1) + inv0[:, :3, 3]
    want = (poses[:, ids, :3, :3] @ link_local[None, :, :, None]).squeeze(-1) + poses[:, ids, :3, 3]
    assert torch.allclose(pts, want, atol=1e-12)
    assert torch.allclose(nrm.norm(dim=-1), torch.ones_like(nrm[..., 0]), atol=1e-9)
    assert len(ids) == 16 * sum(1 for lk in spec.links if lk.collision)


def test_left_xhand_mirrors_right():
    """The left XHand is the right one reflected through its xz-plane, for the same joint vector."""
    right, left = load_builtin("xhand_right"), load_builtin("xhand_left")
    np.testing.assert_allclose(np.stack(right.joint_limits()), np.stack(left.joint_limits()))
    q = _random_q(right, 50, seed=7)
    flip = torch.tensor([1.0, -1.0, 1.0], dtype=torch.float64)
    kr, kl = HandKinematics(right, dtype=torch.float64), HandKinematics(left, dtype=torch.float64)
    # the vendor files differ by 0.4 mm in the middle fingertip offset (42.107 vs 42.5 mm)
    assert float((kl.keypoints(q) - kr.keypoints(q) * flip).norm(dim=-1).max()) < 1e-3
    pr, nr, rr = kr.contact_points(q)
    pl, nl, rl = kl.contact_points(q)
    assert torch.equal(rr, rl)
    assert float((pl - pr * flip).norm(dim=-1).max()) < 0.003  # pads are fitted to each side's mesh
    # the two sides' distal meshes are not exact mirrors: their fitted capsules tilt ~5 deg apart
    assert float((nl - nr * flip).norm(dim=-1).max()) < 0.12


def _reference_link_poses(spec, q: torch.Tensor, root: torch.Tensor) -> torch.Tensor:
    """Joint-by-joint FK with full 4x4 products (parent @ origin @ motion), the textbook form the
    level-batched link_poses must equal."""
    from synmandex_envs.robots.transforms import pose_np

    qi = {n: i for i, n in enumerate(spec.actuated_joint_names)}
    world = {spec.root_link: root}
    eye = torch.eye(4, dtype=q.dtype)
    for j in spec.topological_joints():
        origin = torch.as_tensor(pose_np(j.origin_xyz, j.origin_rpy), dtype=q.dtype)
        axis = torch.as_tensor(np.asarray(j.axis, float) / max(np.linalg.norm(j.axis), 1e-12), dtype=q.dtype)
        motion = eye.expand(len(q), 4, 4).clone()
        if j.type == "revolute":
            skew = torch.zeros(3, 3, dtype=q.dtype)
            skew[0, 1], skew[0, 2], skew[1, 2] = -axis[2], axis[1], -axis[0]
            skew = skew - skew.T
            motion[:, :3, :3] = torch.linalg.matrix_exp(q[:, qi[j.name], None, None] * skew)
        elif j.type == "prismatic":
            motion[:, :3, 3] = q[:, qi[j.name], None] * axis
        world[j.child] = world[j.parent] @ origin @ motion
    return torch.stack([world[n] for n in spec.link_names], 1)


@pytest.mark.parametrize("name", ["xhand_right", "shadow_right", "ur5e"])
@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_link_poses_match_joint_by_joint_reference(name, dtype):
    """Values and gradients (w.r.t. q and the root pose) of the batched FK equal the reference."""
    spec = load_builtin(name)
    kin = HandKinematics(spec, dtype=dtype)
    q = _random_q(spec, 16, seed=7).to(dtype).requires_grad_(True)
    rng = np.random.default_rng(8)
    root = pose_from_pos_quat(torch.as_tensor(rng.normal(size=(16, 3)) * 0.3),
                              torch.nn.functional.normalize(torch.as_tensor(rng.normal(size=(16, 4))), dim=-1))
    root = root.to(dtype).requires_grad_(True)
    weights = torch.as_tensor(rng.normal(size=(16, len(spec.links), 4, 4)), dtype=dtype)
    got = kin.link_poses(q, root)
    g_q, g_root = torch.autograd.grad((got * weights).sum(), (q, root))
    want = _reference_link_poses(spec, q, root)
    w_q, w_root = torch.autograd.grad((want * weights).sum(), (q, root))
    tol = 1e-10 if dtype == torch.float64 else 2e-5
    assert torch.allclose(got, want, atol=tol, rtol=0)
    assert torch.allclose(g_q, w_q, atol=tol * 10, rtol=tol)
    # A pose's bottom row is taken as [0 0 0 1] (no gradient there); compare the [R | t] rows.
    assert torch.allclose(g_root[:, :3], w_root[:, :3], atol=tol * 10, rtol=tol)
    assert float(g_root[:, 3].abs().max()) == 0.0


def test_point_set_equals_per_point_pose_gather():
    spec = load_builtin("xhand_right")
    kin = HandKinematics(spec, dtype=torch.float64)
    rng = np.random.default_rng(9)
    links = torch.as_tensor(rng.integers(0, len(spec.links), size=40))
    local = torch.as_tensor(rng.normal(size=(40, 3)) * 0.02)
    mover = kin.point_set(links, local)
    local.add_(1.0)  # the mover keeps its own copy
    local.sub_(1.0)
    q = _random_q(spec, 5, seed=10).requires_grad_(True)
    poses = kin.link_poses(q)
    for translate in (True, False):
        got = mover.apply(poses, translate)
        want = (poses[:, links, :3, :3] @ local[None, :, :, None]).squeeze(-1)
        if translate:
            want = want + poses[:, links, :3, 3]
        assert got.shape == (5, 40, 3) and torch.allclose(got, want, atol=1e-12)
        g = torch.autograd.grad(got.sum(), q, retain_graph=True)[0]
        w = torch.autograd.grad(want.sum(), q, retain_graph=True)[0]
        assert torch.allclose(g, w, atol=1e-10)
