"""Policy variants, registry, processor (normalization, point selection), and the segment-id contract."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from synmandex_policy.config import POLICY_CONFIGS, PolicyConfigError, config_from_dict, make_config
from synmandex_policy.model import ChunkPolicy
from synmandex_policy.processor import SEGMENT_IDS, NormalizationStats, compute_stats, select_points


def toy_stats(num_points: int = 128) -> NormalizationStats:
    rng = np.random.default_rng(0)
    limits = np.tile([-2.0, 2.0], (36, 1))
    return compute_stats(rng.normal(size=(50, 36)) * 0.3, rng.normal(size=(50, 36)) * 0.3,
                         rng.uniform(-0.5, 0.5, size=(5, num_points, 3)), limits)


def toy_batch(b: int = 2, n: int = 128, seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    seg = torch.tensor([0] * (n // 4) + [1] * (n // 2) + [2] * (n - n // 4 - n // 2)).expand(b, n).clone()
    return {"observation.pointcloud": torch.rand(b, n, 3, generator=g) - 0.5, "observation.pointcloud_segment": seg,
            "observation.state": torch.randn(b, 36, generator=g) * 0.3}


def test_registry_has_the_three_variants():
    assert {"pointnet", "scene_only", "pooled"} <= set(POLICY_CONFIGS)
    assert make_config("scene_only").use_robot_points is False
    assert make_config("pooled").readout == "pooled"
    assert make_config("pointnet").horizon == 16 and make_config("pointnet").num_points == 2048
    with pytest.raises(PolicyConfigError, match="unknown policy"):
        make_config("transformer9000")
    with pytest.raises(PolicyConfigError, match="no field"):
        make_config("pointnet", hidden_size=3)
    with pytest.raises(PolicyConfigError, match="readout"):
        make_config("pointnet", readout="lstm")


def test_config_round_trip(tiny_policy):
    cfg = make_config("pooled", **tiny_policy)
    again = config_from_dict(cfg.to_dict())
    assert again == cfg and type(again) is type(cfg)


def test_segment_ids_mirror_the_env_enum():
    from synmandex_envs.observations import Segment

    assert SEGMENT_IDS == {s.name: int(s) for s in Segment}


@pytest.mark.parametrize("name", ["pointnet", "scene_only", "pooled"])
def test_variants_predict_bounded_chunks(name, tiny_policy):
    torch.manual_seed(0)
    policy = ChunkPolicy(make_config(name, **tiny_policy), toy_stats()).eval()
    batch = toy_batch()
    loc, scale = policy(batch)
    assert loc.shape == scale.shape == (2, 16, 36) and bool((scale > 0).all())
    for mode in ("mode", "mean", "sample"):
        a = policy.predict_chunk(batch, mode=mode)
        assert a.shape == (2, 16, 36)
        assert bool((a >= -2.0).all() and (a <= 2.0).all())
    # the zero-initialized head starts at the current joint state (state-relative location), or at the mean
    # training action for the scene-only ablation (absolute location: it must not see the joints)
    start = batch["observation.state"][0] if policy.config.loc_param == "state" else policy.normalizer.action_mean
    torch.testing.assert_close(policy.predict_chunk(batch)[0, 0], start, rtol=0, atol=1e-5)


def perturb_robot(batch: dict) -> dict:
    out = {k: v.clone() for k, v in batch.items()}
    robot = out["observation.pointcloud_segment"] == SEGMENT_IDS["ROBOT"]
    out["observation.pointcloud"][robot] += 0.2
    return out


@pytest.mark.parametrize("name,sees_robot", [("pointnet", True), ("scene_only", False), ("pooled", True)])
def test_scene_only_ignores_robot_points(name, sees_robot, tiny_policy):
    torch.manual_seed(0)
    policy = ChunkPolicy(make_config(name, **tiny_policy), toy_stats()).eval()
    torch.nn.init.normal_(policy.head.weight, std=0.5)  # a non-trivial head, so outputs depend on the input
    batch = toy_batch()
    with torch.no_grad():
        delta = (policy(batch)[0] - policy(perturb_robot(batch))[0]).abs().max()
    assert (float(delta) > 1e-4) == sees_robot


def test_select_points_keeps_and_resamples():
    xyz = torch.arange(2 * 10 * 3, dtype=torch.float32).view(2, 10, 3)
    seg = torch.tensor([[2, 0, 1, 2, 1, 0, 2, 2, 1, 0], [2] * 8 + [1, 0]])
    out, oseg = select_points(xyz, seg, keep_robot=False, n_out=6)
    assert out.shape == (2, 6, 3) and not bool((oseg == 2).any())
    # cloud 0 keeps 6 points: exactly those, in order; cloud 1 keeps 2: repeated cyclically
    assert out[0, :, 0].tolist() == xyz[0, [1, 2, 4, 5, 8, 9], 0].tolist()
    assert out[1, :, 0].tolist() == xyz[1, [8, 9] * 3, 0].tolist()
    full, fseg = select_points(xyz, seg, keep_robot=True, n_out=5)
    assert full.shape == (2, 5, 3) and bool((fseg == 2).any())
    shuffled, _ = select_points(xyz, seg, keep_robot=True, n_out=10, shuffle=True,
                                generator=torch.Generator().manual_seed(0))
    assert sorted(shuffled[0, :, 0].tolist()) == sorted(xyz[0, :, 0].tolist())
    with pytest.raises(ValueError, match="no points left"):
        select_points(xyz, torch.full((2, 10), 2), keep_robot=False, n_out=4)


def test_normalizer_maps_limits_and_round_trips(tiny_policy):
    stats = toy_stats()
    policy = ChunkPolicy(make_config("pointnet", **tiny_policy), stats)
    a = torch.randn(4, 36)
    torch.testing.assert_close(policy.normalizer.unnorm_action(policy.normalizer.norm_action(a)), a)
    low, high = policy.normalizer.action_bounds()
    torch.testing.assert_close(policy.normalizer.unnorm_action(low), torch.full((36,), -2.0))
    torch.testing.assert_close(policy.normalizer.unnorm_action(high), torch.full((36,), 2.0))
    assert bool((policy.normalizer.action_std >= 0.05).all())


def test_bad_inputs_name_the_key(tiny_policy):
    policy = ChunkPolicy(make_config("pointnet", **tiny_policy), toy_stats()).eval()
    batch = toy_batch()
    with pytest.raises(ValueError, match="observation.pointcloud_segment"):
        policy({**batch, "observation.pointcloud_segment": batch["observation.pointcloud_segment"][:, :5]})
    with pytest.raises(ValueError, match="observation.pointcloud"):
        policy({"observation.state": batch["observation.state"]})
    for kw in (dict(use_state=True, loc_param="absolute"), dict(use_state=False, loc_param="state")):
        state_policy = ChunkPolicy(make_config("pointnet", **kw, **tiny_policy), toy_stats()).eval()
        with pytest.raises(ValueError, match="observation.state"):
            state_policy({k: v for k, v in batch.items() if k != "observation.state"})
        assert state_policy.predict_chunk(batch).shape == (2, 16, 36)
    blind = ChunkPolicy(make_config("scene_only", **tiny_policy), toy_stats()).eval()
    assert blind.predict_chunk({k: v for k, v in batch.items() if k != "observation.state"}).shape == (2, 16, 36)


def test_loss_masks_padding_and_backprops(tiny_policy):
    torch.manual_seed(0)
    policy = ChunkPolicy(make_config("pointnet", **tiny_policy), toy_stats()).train()
    batch = toy_batch()
    batch["action"] = torch.randn(2, 16, 36) * 0.3
    batch["action_is_pad"] = torch.zeros(2, 16, dtype=torch.bool)
    batch["action_is_pad"][1, 8:] = True
    loss, figures = policy.loss(batch)
    loss.backward()
    assert torch.isfinite(loss) and set(figures) == {"nll", "nll_per_step", "l2_rad"}
    assert all(p.grad is not None for p in policy.head.parameters())
    policy.eval()
    # padded steps do not move the loss
    changed = {**batch, "action": batch["action"].clone()}
    changed["action"][1, 8:] = 1.9
    with torch.no_grad():
        torch.testing.assert_close(policy.loss(batch)[0], policy.loss(changed)[0])


def test_fixed_joints_are_predicted_at_their_value_and_not_modelled(tiny_policy):
    rng = np.random.default_rng(0)
    actions = rng.normal(size=(50, 36)) * 0.3
    actions[:, :18] = 0.25  # an idle arm + hand, as in one-hand demos
    stats = compute_stats(actions, actions, rng.uniform(-0.5, 0.5, size=(5, 128, 3)), np.tile([-2.0, 2.0], (36, 1)))
    assert stats.action_active.tolist() == [False] * 18 + [True] * 18
    torch.manual_seed(0)
    policy = ChunkPolicy(make_config("pointnet", **tiny_policy), stats).eval()
    torch.nn.init.normal_(policy.head.weight, std=0.5)
    batch = toy_batch()
    a = policy.predict_chunk(batch)
    torch.testing.assert_close(a[..., :18], torch.full_like(a[..., :18], 0.25))
    batch["action"] = torch.zeros(2, 16, 36)
    moved = {**batch, "action": batch["action"].clone()}
    moved["action"][..., :18] = 1.5
    with torch.no_grad():
        torch.testing.assert_close(policy.loss(batch)[0], policy.loss(moved)[0])
    assert policy.normalizer.stats().action_active.tolist() == stats.action_active.tolist()


def test_location_stays_inside_the_limits(tiny_policy):
    torch.manual_seed(0)
    policy = ChunkPolicy(make_config("pointnet", loc_param="absolute", **tiny_policy), toy_stats()).eval()
    torch.nn.init.normal_(policy.head.weight, std=50.0)  # drive the raw outputs far out
    loc, _ = policy(toy_batch())
    low, high = policy.normalizer.action_bounds()
    assert bool((loc >= low).all() and (loc <= high).all())
    free = ChunkPolicy(make_config("pointnet", loc_param="absolute", loc_in_box=False, **tiny_policy),
                       toy_stats()).eval()
    free.load_state_dict(policy.state_dict())
    assert not bool(((free(toy_batch())[0] >= low) & (free(toy_batch())[0] <= high)).all())


def _with_head(policy: ChunkPolicy, raw_loc: float | None) -> ChunkPolicy:
    """Head weights zeroed and its location bias set to ``raw_loc`` (None: random weights, std 0.5)."""
    with torch.no_grad():
        if raw_loc is None:
            torch.nn.init.normal_(policy.head.weight, std=0.5)
        else:
            policy.head.weight.zero_()
            policy.head.bias[: policy.config.action_dim] = raw_loc
    return policy


@pytest.mark.parametrize("name", ["pointnet", "pooled"])
def test_state_relative_location_holds_the_current_pose(name, tiny_policy):
    """Zero head output -> the predicted chunk is the current joint state for every step (active joints),
    clamped to the limits; fixed joints stay at their training value. Fails if the location were absolute
    (it would give the mean action) or the state were normalized with the state's instead of the action's map."""
    rng = np.random.default_rng(0)
    actions = rng.normal(size=(50, 36)) * 0.3
    actions[:, :6] = 0.25  # fixed joints
    states = rng.normal(size=(50, 36)) * 0.5 + 0.4  # other mean / std than the actions
    stats = compute_stats(states, actions, rng.uniform(-0.5, 0.5, size=(5, 128, 3)), np.tile([-2.0, 2.0], (36, 1)))
    policy = _with_head(ChunkPolicy(make_config(name, **tiny_policy), stats), 0.0).eval()
    batch = toy_batch()
    batch["observation.state"][0, 10] = 3.0  # outside the limits: the chunk is clamped onto them
    batch["observation.state"][1, 11] = -2.5
    for mode in ("mode", "mean"):
        a = policy.predict_chunk(batch, mode=mode)
        expect = batch["observation.state"].clamp(-2.0, 2.0).unsqueeze(1).expand_as(a).clone()
        expect[..., :6] = 0.25
        tol = 1e-4 if mode == "mode" else 0.35  # the TN mean is pulled inward by the unit initial scale
        torch.testing.assert_close(a, expect, rtol=0, atol=tol)
    # a head offset of +0.1 normalized units moves every active joint by 0.1 action std, all steps alike
    shifted = _with_head(ChunkPolicy(make_config(name, **tiny_policy), stats), 0.1).eval().predict_chunk(batch)
    base = policy.predict_chunk(batch)
    inner = (base.abs() < 1.9) & policy.normalizer.action_active
    torch.testing.assert_close((shifted - base)[inner], (0.1 * policy.normalizer.action_std).expand_as(base)[inner],
                               rtol=0, atol=1e-4)


def test_state_relative_location_is_softly_bounded(tiny_policy):
    torch.manual_seed(0)
    policy = _with_head(ChunkPolicy(make_config("pointnet", **tiny_policy), toy_stats()), 1e3).eval()
    low, high = policy.normalizer.action_bounds()
    margin = policy.config.loc_margin * (high - low)
    loc, _ = policy(toy_batch())
    assert bool((loc <= high + margin + 1e-5).all()) and bool((loc > high).all())
    # identity inside the box, positive slope everywhere
    from synmandex_policy.model import soft_clamp

    x = torch.linspace(-3.0, 3.0, 601, requires_grad=True)
    y = soft_clamp(x, torch.tensor(-2.2), torch.tensor(2.2), band=torch.tensor(0.02))  # margin / 10, as in the policy
    inside = x.abs() <= 2.0
    torch.testing.assert_close(y[inside], x[inside], rtol=0, atol=1e-5)
    assert float(y.max()) <= 2.2 + 1e-6 and float(y.min()) >= -2.2 - 1e-6
    (grad,) = torch.autograd.grad(y.sum(), x)
    assert bool((grad > 0).all())


@pytest.mark.parametrize("name,kw,reads_state", [("pointnet", {}, True), ("pointnet", {"state_in_queries": True}, True),
                                                 ("pooled", {}, True), ("scene_only", {}, False)])
def test_only_robot_aware_variants_read_the_joint_state(name, kw, reads_state, tiny_policy):
    torch.manual_seed(0)
    policy = _with_head(ChunkPolicy(make_config(name, **kw, **tiny_policy), toy_stats()), None).eval()
    batch = toy_batch()
    moved = {**batch, "observation.state": batch["observation.state"] + 0.3}
    with torch.no_grad():
        delta = (policy(batch)[0] - policy(moved)[0]).abs().max()
    assert (float(delta) > 1e-4) == reads_state


def test_scene_only_refuses_robot_awareness_and_old_configs_stay_absolute(tiny_policy):
    for kw in (dict(use_state=True), dict(loc_param="state"), dict(use_robot_points=True)):
        with pytest.raises(PolicyConfigError, match="scene_only must not see the robot"):
            make_config("scene_only", **kw, **tiny_policy)
    with pytest.raises(PolicyConfigError, match="loc_param"):
        make_config("pointnet", loc_param="delta")
    old = make_config("pointnet", **tiny_policy).to_dict()
    del old["loc_param"]  # a checkpoint written before the option: its head predicted absolute locations
    assert config_from_dict(old).loc_param == "absolute"


@pytest.mark.parametrize("state_in_queries", [False, True])
def test_pool_in_queries_adds_the_pooled_feature_to_every_query(state_in_queries, tiny_policy):
    """``pool_in_queries``: every query gets ``Linear(LayerNorm(max over the point tokens))`` added; with that map
    zeroed the policy is the plain queries policy with the same weights, and the map gets gradient."""
    torch.manual_seed(0)
    kw = dict(state_in_queries=state_in_queries, **tiny_policy)
    pooled_q = _with_head(ChunkPolicy(make_config("pointnet", pool_in_queries=True, **kw), toy_stats()), None).eval()
    plain = ChunkPolicy(make_config("pointnet", **kw), toy_stats()).eval()
    plain.load_state_dict({k: v for k, v in pooled_q.state_dict().items() if not k.startswith("pool_query.")})
    batch = toy_batch()
    with torch.no_grad():
        differs = (pooled_q(batch)[0] - plain(batch)[0]).abs().max()
        linear = pooled_q.pool_query[1]
        linear.weight.zero_()
        linear.bias.zero_()
        same = (pooled_q(batch)[0] - plain(batch)[0]).abs().max()
    assert float(differs) > 1e-3 and float(same) < 1e-6
    torch.nn.init.normal_(linear.weight, std=0.1)
    pooled_q.train()
    batch["action"] = torch.randn(2, 16, 36) * 0.3
    pooled_q.loss(batch)[0].backward()
    assert float(linear.weight.grad.abs().sum()) > 0 and float(pooled_q.pool_query[0].weight.grad.abs().sum()) > 0
    with pytest.raises(PolicyConfigError, match="pool_in_queries needs readout='queries'"):
        make_config("pooled", pool_in_queries=True)
    old = make_config("pointnet", **tiny_policy).to_dict()
    del old["pool_in_queries"]  # checkpoints written before the option: no pooled feature in the queries
    assert config_from_dict(old).pool_in_queries is False
