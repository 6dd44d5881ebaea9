"""PointNet++ pieces (FPS, ball query, set abstraction) and the one-way action-query readout."""
from __future__ import annotations

import pytest
import torch

from synmandex_policy.pointnet2 import (PointNet2Encoder, SetAbstraction, SetAbstractionConfig, ball_query,
                                        farthest_point_sample, fpsample_available, gather_points)
from synmandex_policy.readout import ActionQueryReadout, PooledReadout, one_way_mask


def reference_fps(xyz: torch.Tensor, npoint: int) -> list[int]:
    """Textbook FPS of one cloud (python loop), start index 0."""
    chosen = [0]
    dist = ((xyz - xyz[0]) ** 2).sum(-1)
    for _ in range(npoint - 1):
        nxt = int(dist.argmax())
        chosen.append(nxt)
        dist = torch.minimum(dist, ((xyz - xyz[nxt]) ** 2).sum(-1))
    return chosen


@pytest.mark.parametrize("backend", ["torch", "fpsample"])
def test_fps_matches_reference(backend):
    if backend == "fpsample" and not fpsample_available():
        pytest.skip("fpsample not installed")
    g = torch.Generator().manual_seed(0)
    xyz = torch.rand(3, 300, 3, generator=g)
    idx = farthest_point_sample(xyz, 40, backend)
    assert idx.shape == (3, 40) and idx.dtype == torch.long
    for b in range(3):
        assert idx[b].tolist() == reference_fps(xyz[b], 40)


def test_fps_auto_and_errors():
    xyz = torch.rand(2, 50, 3)
    assert farthest_point_sample(xyz, 10, "auto").shape == (2, 10)
    with pytest.raises(ValueError, match="npoint"):
        farthest_point_sample(xyz, 51)
    with pytest.raises(ValueError, match="backend"):
        farthest_point_sample(xyz, 5, "cuda-magic")
    with pytest.raises(ValueError, match=r"\(B, N, 3\)"):
        farthest_point_sample(xyz[..., :2], 5)


def test_ball_query_against_brute_force():
    g = torch.Generator().manual_seed(1)
    xyz = torch.rand(2, 200, 3, generator=g)
    centres_idx = farthest_point_sample(xyz, 16, "torch")
    centres = gather_points(xyz, centres_idx)
    radius, k = 0.2, 8
    idx = ball_query(xyz, centres, radius, k)
    assert idx.shape == (2, 16, k)
    for b in range(2):
        for s in range(16):
            d = ((xyz[b] - centres[b, s]) ** 2).sum(-1).sqrt()
            inside = torch.nonzero(d <= radius).flatten()
            nearest = inside[torch.argsort(d[inside])][:k].tolist()
            got = idx[b, s].tolist()
            # the in-radius nearest points first, then the nearest one repeated
            assert got[: len(nearest)] == nearest
            assert all(i == nearest[0] for i in got[len(nearest):])


def test_set_abstraction_shapes_and_locality():
    sa = SetAbstraction(SetAbstractionConfig(npoint=16, radius=0.3, nsample=8, mlp=[8, 12]), in_channels=2).eval()
    xyz, feats = torch.rand(2, 64, 3), torch.rand(2, 64, 2)
    centres, out = sa(xyz, feats)
    assert centres.shape == (2, 16, 3) and out.shape == (2, 16, 12)
    # features of a point far from every centre's ball cannot change any output
    xyz2 = torch.cat([xyz, torch.full((2, 1, 3), 50.0)], dim=1)
    feats2 = torch.cat([feats, torch.zeros(2, 1, 2)], dim=1)
    feats3 = feats2.clone()
    feats3[:, -1] = 1e3
    c2, o2 = sa(xyz2, feats2)
    c3, o3 = sa(xyz2, feats3)
    far = (c2 == 50.0).all(-1)
    assert far.sum() == 2  # FPS picks the far point (one per cloud); its ball holds only itself
    torch.testing.assert_close(c2, c3)
    torch.testing.assert_close(o2[~far], o3[~far])
    assert (o2[far] - o3[far]).abs().max() > 0


def test_encoder_batches_consistently():
    torch.manual_seed(0)
    enc = PointNet2Encoder([SetAbstractionConfig(32, 0.2, 8, [16]), SetAbstractionConfig(8, 0.5, 8, [24])], 3).eval()
    xyz, feats = torch.rand(4, 128, 3), torch.rand(4, 128, 3)
    with torch.no_grad():
        c, f = enc(xyz, feats)
        c1, f1 = enc(xyz[2:3], feats[2:3])
    assert f.shape == (4, 8, 24)
    torch.testing.assert_close(f[2:3], f1, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(c[2:3], c1)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_encoder_cuda_matches_cpu():
    torch.manual_seed(0)
    enc = PointNet2Encoder([SetAbstractionConfig(64, 0.2, 16, [16, 32]), SetAbstractionConfig(16, 0.5, 8, [32])],
                           3, fps_backend="auto").eval()
    xyz, feats = torch.rand(2, 512, 3), torch.rand(2, 512, 3)
    with torch.no_grad():
        c_cpu, f_cpu = enc(xyz, feats)
        c_gpu, f_gpu = enc.cuda()(xyz.cuda(), feats.cuda())
    torch.testing.assert_close(c_gpu.cpu(), c_cpu)
    torch.testing.assert_close(f_gpu.cpu(), f_cpu, rtol=1e-4, atol=1e-4)


def test_one_way_mask_layout():
    m = one_way_mask(3, 2)
    assert m[:3, 3:].all() and not m[:3, :3].any() and not m[3:].any()


def test_queries_read_points_but_points_never_read_queries():
    torch.manual_seed(0)
    readout = ActionQueryReadout(d_model=16, horizon=4, num_layers=2, num_heads=2).eval()
    tokens = torch.randn(2, 10, 16)
    with torch.no_grad():
        base = readout(tokens, return_all=True)
        readout.queries.add_(torch.randn_like(readout.queries))
        moved = readout(tokens, return_all=True)
        other = readout(tokens + torch.randn_like(tokens), return_all=True)
    # new queries: point-token outputs identical, query outputs changed
    torch.testing.assert_close(base[:, :10], moved[:, :10])
    assert (base[:, 10:] - moved[:, 10:]).abs().max() > 1e-3
    # new points: query outputs change (the queries do read the points)
    assert (other[:, 10:] - moved[:, 10:]).abs().max() > 1e-3
    assert readout(tokens).shape == (2, 4, 16)


def test_pooled_readout_is_permutation_invariant():
    torch.manual_seed(0)
    readout = PooledReadout(d_model=8, horizon=3, hidden=16).eval()
    tokens = torch.randn(2, 7, 8)
    with torch.no_grad():
        a = readout(tokens)
        b = readout(tokens[:, torch.randperm(7)])
    assert a.shape == (2, 3, 8)
    torch.testing.assert_close(a, b)
