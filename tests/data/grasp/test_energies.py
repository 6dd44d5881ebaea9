"""Energies of grasp refinement on a sphere object whose answers are known by construction."""
from __future__ import annotations

import math

import numpy as np

import pytest
import torch

from synmandex_data.grasp import energies as E
from synmandex_envs.robots.spec import load_builtin

R = 0.04  # sphere object radius (m) = SPHERE_RADIUS of the sphere_on_table fixture (conftest.py)


@pytest.fixture(scope="module")
def sphere_obj(sphere_on_table):
    mesh, sdf, rest = sphere_on_table
    return E.ObjectGeometry.from_mesh(mesh, sdf, rest, n_points=128)


@pytest.fixture(scope="module")
def hand():
    return E.HandModel(load_builtin("xhand_right"))


def _root_at(x: float, bsz: int = 1, z: float = 0.0) -> torch.Tensor:
    root = torch.eye(4).repeat(bsz, 1, 1)
    root[:, 0, 3] = x
    root[:, 2, 3] = z
    return root


def test_penetration_zero_far_positive_inside(sphere_obj, hand):
    far = torch.tensor([[[0.5, 0.0, 0.0], [0.0, 0.3, 0.0]]])
    inside = torch.tensor([[[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]]])
    r = torch.tensor([0.01, 0.01])
    assert float(E.penetration_energy(sphere_obj.sdf, far, r)) == 0.0
    # centre at the object centre: depth = R + r for that sphere
    assert float(E.penetration_energy(sphere_obj.sdf, inside, r)) == pytest.approx(R + 0.01, abs=1.5e-3)


def test_object_in_hand_counts_object_points_inside_spheres(sphere_obj):
    c = torch.tensor([[[R, 0.0, 0.0]], [[1.0, 0.0, 0.0]]])
    r = torch.tensor([0.01])
    e = E.object_in_hand_energy(sphere_obj.points, c, r)
    assert e[0] > 0 and e[1] == 0


def test_self_collision_pairs_apart_at_open_pose_and_detect_overlap(hand):
    q = hand.open_pose[None]
    c, r = hand.kin.collision_spheres(q)
    assert float(E.self_collision_energy(c, r, hand.pairs)) == 0.0
    i, j = hand.pairs[0].tolist()
    c2 = c.clone()
    c2[0, j] = c2[0, i]  # put a checked pair on top of each other
    # that pair alone contributes r_i + r_j (sphere j may now also touch i's neighbours)
    assert float(E.self_collision_energy(c2, r, hand.pairs)) >= float(r[i] + r[j]) - 1e-6
    # spheres of adjacent links are never checked
    links = hand.sphere_links
    parent = {j.child: j.parent for j in hand.spec.joints}
    names = hand.kin.link_names
    for a, b in hand.pairs.tolist()[:200]:
        la, lb = names[links[a]], names[links[b]]
        assert la != lb and parent.get(la) != lb and parent.get(lb) != la


def test_table_energy_only_below_plane(sphere_obj):
    r = torch.tensor([0.01])
    above = torch.tensor([[[0.0, 0.0, 0.0]]])  # object centre is R above the table
    below = torch.tensor([[[0.0, 0.0, -R - 0.005]]])
    assert float(E.table_energy(sphere_obj, above, r)) == 0.0
    assert float(E.table_energy(sphere_obj, below, r)) == pytest.approx(0.015, abs=1e-6)


def test_friction_fc_energy_antipodal_zero_one_sided_positive():
    pts = torch.tensor([[[R, 0, 0], [-R, 0, 0], [0, R, 0], [0, -R, 0]]], dtype=torch.float32)
    nrm = pts / R
    e_ok = E.friction_fc_energy(pts, nrm, R, mu=0.5)
    one_sided = torch.tensor([[[R, 0, 0], [R * math.cos(0.3), R * math.sin(0.3), 0]]], dtype=torch.float32)
    e_bad = E.friction_fc_energy(one_sided, one_sided / R, R, mu=0.5)
    assert float(e_ok) < 1e-4
    assert float(e_bad) > 0.2  # both push the same way: at least 2 * min_force, less friction


def test_friction_fc_energy_gradient_moves_contacts_toward_balance():
    pts = torch.tensor([[[R, 0, 0], [0, R, 0]]], requires_grad=True)
    e = E.friction_fc_energy(pts, pts / pts.norm(dim=-1, keepdim=True), R, mu=0.2)
    e.sum().backward()
    assert torch.isfinite(pts.grad).all() and pts.grad.abs().sum() > 0


def _plain_friction_fc(points, normals, scale, mu, min_force, iters):
    """Reference: the frictional FC energy written out plainly (new tensors every step, cat-based
    cone projection, wrenches built twice), as it was before the in-place inner loop."""
    n = -normals
    t1, t2 = E._tangents(n)
    basis = torch.stack([n, t1, t2], -2)
    arms = points / scale

    def wrenches(a, b):
        return torch.cat([b, torch.cross(a[..., None, :].expand_as(b), b, dim=-1)], -1)

    def project(c):
        a = c[..., 0].clamp(min_force, 1.0)
        t = c[..., 1:]
        t = t * torch.clamp(mu * a[..., None] / t.norm(dim=-1, keepdim=True).clamp_min(1e-12), max=1.0)
        return torch.cat([a[..., None], t], -1)

    with torch.no_grad():
        wr = wrenches(arms.detach(), basis.detach())
        coef = torch.zeros(*n.shape[:2], 3)
        coef[..., 0] = 1.0
        lip = wr.square().sum((1, 2, 3)).clamp_min(1e-9)[:, None, None]
        for _ in range(iters):
            net = (coef[..., None] * wr).sum((1, 2))
            coef = project(coef - (wr * net[:, None, None, :]).sum(-1) / lip)
    return (coef[..., None] * wrenches(arms, basis)).sum((1, 2)).norm(dim=-1)


@pytest.mark.parametrize("mu,min_force,iters", [(0.5, 0.2, 30), (0.2, 0.0, 7)])
def test_friction_fc_energy_equals_plain_reference_with_gradient(mu, min_force, iters):
    # The refinement is chaotic, so the fast inner loop must reproduce the plain one exactly
    # (same sums in the same order), values and gradients, not just to a tolerance.
    g = torch.Generator().manual_seed(1)
    pts = (torch.randn(64, 5, 3, generator=g) * 0.05).requires_grad_(True)
    nrm = torch.nn.functional.normalize(torch.randn(64, 5, 3, generator=g), dim=-1).requires_grad_(True)
    fast = E.friction_fc_energy(pts, nrm, 0.1, mu, min_force, iters)
    ref = _plain_friction_fc(pts, nrm, 0.1, mu, min_force, iters)
    assert float(ref.detach().min()) > 0.0 and float(ref.detach().max()) > 0.1  # non-trivial contacts
    assert torch.equal(fast, ref)
    g_fast = torch.autograd.grad((fast * torch.arange(64.0)).sum(), [pts, nrm])
    g_ref = torch.autograd.grad((ref * torch.arange(64.0)).sum(), [pts, nrm])
    assert all(torch.equal(a, b) for a, b in zip(g_fast, g_ref))
    assert all(bool(x.abs().sum() > 0) for x in g_fast)


def test_project_cone_clamps_into_cone_in_place_or_copy():
    c = torch.tensor([[[1.5, 3.0, 4.0], [0.1, 0.01, 0.0], [0.5, 0.0, 0.0]]])
    out = E._project_cone(c, 0.5, 0.2)
    assert torch.equal(c[0, 0], torch.tensor([1.5, 3.0, 4.0]))  # input untouched without out
    # normal part into [0.2, 1]; tangent scaled onto the disk |t| <= 0.5 a, or kept when inside
    assert torch.allclose(out[0], torch.tensor([[1.0, 0.3, 0.4], [0.2, 0.01, 0.0], [0.5, 0.0, 0.0]]))
    again = c.clone()
    assert E._project_cone(again, 0.5, 0.2, out=again) is again and torch.equal(again, out)


def test_joint_limits_and_regularizer(hand):
    q = torch.stack([hand.lower - 0.1, hand.upper])
    e = E.joint_limit_energy(q, hand.lower, hand.upper)
    assert float(e[0]) == pytest.approx(0.1 * hand.num_dofs, rel=1e-5) and float(e[1]) == 0.0
    root = _root_at(0.0, 2)
    root2 = _root_at(0.1, 2)
    reg = E.regularizer(root2, q, root, q)
    assert torch.allclose(reg, torch.full((2,), 0.01), atol=1e-6)


def test_grasp_energy_far_hand_has_no_collision_terms(sphere_obj, hand):
    bsz = 3
    root = _root_at(0.5, bsz, z=0.5)  # fingers point down (-z): keep them above the table
    q = hand.open_pose.expand(bsz, -1)
    contacts = torch.zeros(bsz, 4, dtype=torch.long)
    h = E.HandTerms(hand, root, q, root, q, contacts)
    total, terms = E.grasp_energy(sphere_obj, [h], E.EnergyWeights())
    assert total.shape == (bsz,) and set(terms) == set(E.TERMS)
    for k in ("penetration", "object_in_hand", "self_collision", "table", "inter_hand", "reg"):
        assert float(terms[k].abs().max()) == 0.0, k
    assert float(terms["contact"].min()) > 1.0  # four pads about 0.6 m from the surface


def test_grasp_energy_inside_hand_penetrates_and_two_hands_collide(sphere_obj, hand):
    left = E.HandModel(load_builtin("xhand_left"))
    root = _root_at(0.0)
    q = hand.open_pose[None]
    contacts = torch.zeros(1, 4, dtype=torch.long)
    hr = E.HandTerms(hand, root, q, root, q, contacts)
    hl = E.HandTerms(left, root, left.open_pose[None], root, left.open_pose[None], contacts)
    _, terms = E.grasp_energy(sphere_obj, [hr, hl], E.EnergyWeights())
    assert float(terms["penetration"]) > 0.01
    assert float(terms["inter_hand"]) > 0.01  # both palms at the same place


def test_weights_from_dict_rejects_unknown():
    assert E.EnergyWeights.from_dict({"contact": 5}).contact == 5.0
    with pytest.raises(E.EnergyError):
        E.EnergyWeights.from_dict({"nope": 1})


def _brute_self_collision(centers, radii, pairs):
    """Every listed pair, no prefilter: sum_pairs relu(r_i + r_j - |c_i - c_j|)."""
    ci, cj = centers[:, pairs[:, 0]], centers[:, pairs[:, 1]]
    dist = ((ci - cj) ** 2).sum(-1).clamp_min(1e-12).sqrt()
    return torch.relu(radii[pairs[:, 0]] + radii[pairs[:, 1]] - dist).sum(-1)


def test_self_collision_prefilter_keeps_every_overlap():
    hand = E.HandModel(load_builtin("xhand_right"))
    rng = np.random.default_rng(0)
    lo, hi = hand.lower.numpy(), hand.upper.numpy()
    q = torch.as_tensor(lo + (hi - lo) * rng.random((64, hand.num_dofs)), dtype=torch.float32)
    root = torch.eye(4).expand(64, 4, 4).clone()
    root[:, :3, 3] = torch.as_tensor(rng.normal(size=(64, 3)) * 0.2, dtype=torch.float32)
    c = hand.geometry(root, q)["spheres"]
    # Jitter the centres so that many listed pairs overlap, some only barely.
    c = (c + torch.as_tensor(rng.normal(size=c.shape) * 0.006, dtype=torch.float32)).requires_grad_(True)
    got = E.self_collision_energy(c, hand.radii, hand.pairs)
    (g_got,) = torch.autograd.grad((got * torch.linspace(1, 2, 64)).sum(), c)
    want = _brute_self_collision(c, hand.radii, hand.pairs)
    (g_want,) = torch.autograd.grad((want * torch.linspace(1, 2, 64)).sum(), c)
    assert int((want > 0).sum()) > 32
    assert torch.allclose(got, want, atol=1e-6, rtol=1e-6)
    assert torch.allclose(g_got, g_want, atol=1e-5)


def test_geometry_equals_per_point_pose_gather():
    hand = E.HandModel(load_builtin("xhand_right"))
    rng = np.random.default_rng(1)
    lo, hi = hand.lower.numpy(), hand.upper.numpy()
    q = torch.as_tensor(lo + (hi - lo) * rng.random((8, hand.num_dofs)), dtype=torch.float32).requires_grad_(True)
    root = torch.eye(4).expand(8, 4, 4)
    got = hand.geometry(root, q)
    poses = hand.kin.link_poses(q, root)
    ps, pp = poses[:, hand.sphere_links], poses[:, hand.pad_links]
    want = {"spheres": E._apply(ps, hand._sph_local), "pads": E._apply(pp, hand._pad_local),
            "pad_normals": (pp[..., :3, :3] @ hand._pad_nlocal[..., None]).squeeze(-1)}
    for k in want:
        assert torch.allclose(got[k], want[k], atol=1e-6)
        g1 = torch.autograd.grad(got[k].sum(), q, retain_graph=True)[0]
        g2 = torch.autograd.grad(want[k].sum(), q, retain_graph=True)[0]
        assert torch.allclose(g1, g2, atol=1e-5)


def test_object_in_hand_sparse_pass_equals_dense_sum_and_gradient():
    # The no-grad prefilter must keep every overlapping (sphere, point) pair: value and gradient
    # equal the dense sum over all near spheres and all points.
    g = torch.Generator().manual_seed(0)
    points = torch.randn(300, 3, generator=g) * 0.03
    centers = (torch.randn(16, 20, 3, generator=g) * 0.03).requires_grad_(True)
    radii = 0.004 + 0.01 * torch.rand(20, generator=g)
    near = torch.rand(16, 20, generator=g) < 0.7
    got = E.object_in_hand_energy(points, centers, radii, near)
    (g_got,) = torch.autograd.grad(got.sum(), centers)
    dist = (centers[:, :, None, :] - points[None, None]).norm(dim=-1)  # (B, S, N)
    want = (torch.relu(radii[None, :, None] - dist) * near[..., None]).sum((-1, -2))
    (g_want,) = torch.autograd.grad(want.sum(), centers)
    assert float(want.detach().min()) >= 0 and int((want > 0).sum()) > 8
    assert torch.allclose(got, want, atol=1e-7)
    assert torch.allclose(g_got, g_want, atol=1e-6)


def test_penetration_knee_costs_depth_times_one_plus_depth_over_knee(sphere_obj, hand):
    root = _root_at(0.0)  # palm at the object centre: many spheres deep inside
    q = hand.open_pose[None]
    h = E.HandTerms(hand, root, q, root, q, torch.zeros(1, 4, dtype=torch.long))
    depth = torch.relu(hand.radii - E._distance(sphere_obj.sdf, hand.geometry(root, q)["spheres"]))
    _, linear = E.grasp_energy(sphere_obj, [h], E.EnergyWeights())
    _, kneed = E.grasp_energy(sphere_obj, [h], E.EnergyWeights(), E.EnergyOptions(penetration_knee=0.005))
    assert float(linear["penetration"]) == pytest.approx(float(depth.sum()), rel=1e-5)
    assert float(kneed["penetration"]) == pytest.approx(float((depth * (1 + depth / 0.005)).sum()), rel=1e-5)
    assert float(kneed["penetration"]) > 2 * float(linear["penetration"])  # centimetre depths: much dearer


# ------------------------------------------------------------------ per-hand force closure (bimanual)
def _pinch_pair(model: E.HandModel, q: torch.Tensor, width: float) -> tuple[int, int]:
    """(thumb pad, other-finger pad) of ``model`` at joints ``q`` whose distance is closest to ``width`` (m)."""
    pads = model.geometry(torch.eye(4)[None], q[None])["pads"][0]
    thumb = model.pad_regions == 0
    gap = torch.where(thumb[:, None] & ~thumb[None, :], (torch.cdist(pads, pads) - width).abs(), torch.inf)
    i, j = divmod(int(gap.argmin()), len(pads))
    return i, j


def _rotation_onto(u: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """A rotation (3, 3) taking unit vector ``u`` onto unit vector ``v`` (Rodrigues)."""
    axis, c = torch.cross(u, v, dim=0), float(u @ v)
    s = float(axis.norm())
    if s < 1e-9:
        return torch.eye(3) if c > 0 else -torch.eye(3)  # antiparallel: -I is not a rotation, unused here
    k = axis / s
    kx = torch.tensor([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return torch.eye(3) + s * kx + (1 - c) * kx @ kx


def _pinch_hand(model: E.HandModel, pair: tuple[int, int], a: torch.Tensor, b: torch.Tensor) -> E.HandTerms:
    """The hand (open pose) placed rigidly so that its pads ``pair`` lie at object-frame points ``a``, ``b``
    (their distance must equal the pads' distance), those two pads chosen as its contacts."""
    q = model.open_pose[None]
    pads = model.geometry(torch.eye(4)[None], q)["pads"][0]
    pi, pj = pads[pair[0]], pads[pair[1]]
    rot = _rotation_onto((pj - pi) / (pj - pi).norm(), (b - a) / (b - a).norm())
    root = torch.eye(4)
    root[:3, :3] = rot
    root[:3, 3] = (a + b) / 2 - rot @ ((pi + pj) / 2)
    placed = model.geometry(root[None], q)["pads"][0]
    assert torch.allclose(placed[list(pair)], torch.stack([a, b]), atol=1e-3)  # the pads are where asked
    return E.HandTerms(model, root[None], q, root[None], q, torch.tensor([list(pair)]))


@pytest.fixture(scope="module")
def pinches(sphere_obj, hand):
    """Two bimanual configurations on the sphere (radius R, centred at the object origin), each hand a
    thumb-finger pinch of two pads ON the surface:

    - ``both_hold``: right pinch along x through the centre (+-R x), left pinch along y through the centre:
      each pinch is antipodal, so each hand alone holds the sphere (equal opposite forces);
    - ``right_only``: the same right pinch; the left pinches a chord of 5.5 cm parallel to y, off the centre
      along +x: its two inward normals lean 47 deg from the chord, outside the friction cone (atan 0.5 =
      27 deg), so the left alone cannot hold it, while the right's contacts balance the left's net push
      along -x: together the four contacts still reach equilibrium.
    """
    left = E.HandModel(load_builtin("xhand_left"))
    x, y = torch.tensor([1.0, 0.0, 0.0]), torch.tensor([0.0, 1.0, 0.0])
    right_pair = _pinch_pair(hand, hand.open_pose, 2 * R)
    rp = hand.geometry(torch.eye(4)[None], hand.open_pose[None])["pads"][0]
    half_r = float((rp[right_pair[0]] - rp[right_pair[1]]).norm()) / 2  # ~R
    right = _pinch_hand(hand, right_pair, half_r * x, -half_r * x)
    lp = left.geometry(torch.eye(4)[None], left.open_pose[None])["pads"][0]
    wide = _pinch_pair(left, left.open_pose, 2 * R)
    half_w = float((lp[wide[0]] - lp[wide[1]]).norm()) / 2
    narrow = _pinch_pair(left, left.open_pose, 0.055)
    half_n = float((lp[narrow[0]] - lp[narrow[1]]).norm()) / 2
    off = math.sqrt(R * R - half_n * half_n)  # the chord's distance from the centre: its ends on the surface
    return {"both_hold": [right, _pinch_hand(left, wide, half_w * y, -half_w * y)],
            "right_only": [right, _pinch_hand(left, narrow, off * x + half_n * y, off * x - half_n * y)]}


def test_force_closure_hand_zero_weight_is_neutral(sphere_obj, hand, pinches):
    """Weight 0 (the default): the term is not computed (0) and the total is the other terms' sum; weight
    w > 0 adds exactly w times the term; for one hand the term is 0 at any weight."""
    assert E.EnergyWeights().force_closure_hand == 0.0
    hands = pinches["right_only"]
    total0, t0 = E.grasp_energy(sphere_obj, hands, E.EnergyWeights())
    assert float(t0["force_closure_hand"]) == 0.0
    w = E.EnergyWeights.from_dict({"force_closure_hand": 30.0})
    total1, t1 = E.grasp_energy(sphere_obj, hands, w)
    for k in E.TERMS:
        if k != "force_closure_hand":
            assert torch.allclose(t0[k], t1[k], rtol=1e-6, atol=1e-9), k
    assert float(t1["force_closure_hand"]) > 0.0
    assert torch.allclose(total1, total0 + 30.0 * t1["force_closure_hand"], rtol=1e-6)
    one0, _ = E.grasp_energy(sphere_obj, hands[:1], E.EnergyWeights())
    one1, t_one = E.grasp_energy(sphere_obj, hands[:1], w)
    assert float(t_one["force_closure_hand"]) == 0.0 and torch.allclose(one0, one1, rtol=1e-6)


def test_force_closure_hand_penalises_a_hand_that_cannot_hold_alone(sphere_obj, pinches):
    """The union force closure cannot tell the two configurations apart (both ~0); the per-hand term is
    ~0 where each hand holds alone and clearly positive where the left alone cannot, so with its
    weight > 0 the energy of ``right_only`` is higher; its gradient moves the left hand."""
    w = E.EnergyWeights(**{f: 0.0 for f in E.TERMS})
    w.force_closure_hand = 30.0
    (tot_ok, t_ok), (tot_bad, t_bad) = (E.grasp_energy(sphere_obj, pinches[k], w) for k in ("both_hold", "right_only"))
    for t in (t_ok, t_bad):
        assert float(t["contact"]) < 4e-3  # the four pads lie on the surface (grid SDF error ~1 mm each)
    assert float(t_bad["force_closure_hand"]) > 0.05
    assert float(t_ok["force_closure_hand"]) < 0.2 * float(t_bad["force_closure_hand"])
    assert float(t_bad["force_closure"]) < 0.2 * float(t_bad["force_closure_hand"])  # union blind to it
    assert float(tot_bad) > float(tot_ok)
    # the left hand's pads depend on its root: the term's gradient reaches it
    left = pinches["right_only"][1]
    root = left.root.clone().requires_grad_(True)
    moved = [pinches["right_only"][0], E.HandTerms(left.model, root, left.q, left.root_init, left.q_init, left.contacts)]
    E.grasp_energy(sphere_obj, moved, w)[0].sum().backward()
    assert float(root.grad.abs().sum()) > 0.0
