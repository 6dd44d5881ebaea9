"""Self-collision of a robot hand from its spec's collision spheres (the L_self term of Eq. 2-3).

Sphere pairs are checked only between *non-adjacent* links: links joined by a joint (fixed joints
merge links first, so a fingertip frame and its phalanx count as one body) never count. On top of
that, any sphere pair that already overlaps at the reference pose (all joints 0, clipped) is ignored:
such overlaps are modelling slack of the sphere fit (e.g. neighbouring finger bases sitting closer
than two sphere radii), present in every posture, so penalising them would only push the hand to
odd poses. This is the "always in collision at the default pose" rule of MoveIt's collision matrix,
applied per sphere pair rather than per link pair so that real finger-finger crossings still count.
"""
from __future__ import annotations

import numpy as np
import torch

from synmandex_envs.robots.kinematics import HandKinematics


class SelfCollisionError(ValueError):
    """The spec has no collision spheres to check."""


def _body_of_links(kin: HandKinematics) -> list[int]:
    """Per link, the index of its body after merging links connected by fixed joints."""
    names = kin.link_names
    parent = {n: n for n in names}

    def find(n: str) -> str:
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for j in kin.spec.joints:
        if j.type == "fixed":
            parent[find(j.child)] = find(j.parent)
    roots = {find(n) for n in names}
    body_id = {r: i for i, r in enumerate(sorted(roots))}
    return [body_id[find(n)] for n in names]


class SelfCollisionModel:
    """Penetration depth of the active sphere pairs of a hand, batched in torch.

    ``margin`` (m) inflates every sphere: pairs closer than ``r_a + r_b + margin`` count.
    """

    def __init__(self, kin: HandKinematics, margin: float = 0.0):
        if len(kin.sphere_radii) == 0:
            raise SelfCollisionError(f"{kin.spec.name}: spec has no collision spheres")
        self.kin = kin
        self.margin = float(margin)
        body = _body_of_links(kin)
        adjacent = set()
        for j in kin.spec.joints:
            a, b = body[kin.link_index(j.parent)], body[kin.link_index(j.child)]
            adjacent.add((min(a, b), max(a, b)))
        sph_body = np.array([body[i] for i in kin.sphere_link_ids.tolist()])
        ia, ib = np.triu_indices(len(sph_body), k=1)
        ba, bb = sph_body[ia], sph_body[ib]
        keep = ba != bb
        keep &= np.array([(min(x, y), max(x, y)) not in adjacent for x, y in zip(ba, bb)], dtype=bool)
        ia, ib = ia[keep], ib[keep]
        dev = kin.device
        self.pair_a = torch.as_tensor(ia, dtype=torch.long, device=dev)
        self.pair_b = torch.as_tensor(ib, dtype=torch.long, device=dev)
        lower, upper = kin.spec.joint_limits()
        q_ref = torch.as_tensor(np.clip(0.0, lower, upper), dtype=kin.dtype, device=dev)[None]
        with torch.no_grad():
            rest = self._depth(q_ref)[0]
        active = rest <= 0.0
        self.pair_a, self.pair_b = self.pair_a[active], self.pair_b[active]
        self._set_pair_tables()

    def _set_pair_tables(self) -> None:
        # Flat indices into the (S, S) distance matrix and the summed radii: cdist + one gather is
        # several times faster on CPU than gathering both sphere centres per pair.
        n_sph = len(self.kin.sphere_radii)
        self._flat = self.pair_a * n_sph + self.pair_b
        self._rsum = self.kin.sphere_radii[self.pair_a] + self.kin.sphere_radii[self.pair_b] + self.margin

    @property
    def pair_radius_sum(self) -> torch.Tensor:
        """(P,) summed radii (+ margin) of the active pairs (m): a pair overlaps when closer than this."""
        return self._rsum

    @property
    def num_pairs(self) -> int:
        return int(self.pair_a.numel())

    def _depth(self, q: torch.Tensor, root_pose: torch.Tensor | None = None) -> torch.Tensor:
        centers, radii = self.kin.collision_spheres(q, root_pose)
        if not hasattr(self, "_flat"):  # during __init__, before the active pairs are known
            dist = (centers[:, self.pair_a] - centers[:, self.pair_b]).norm(dim=-1)
            return radii[self.pair_a] + radii[self.pair_b] + self.margin - dist
        dist = torch.index_select(torch.cdist(centers, centers).flatten(1), 1, self._flat)
        return self._rsum - dist

    def signed_depths_of_centres(self, centers: torch.Tensor) -> torch.Tensor:
        """(B, P) signed depth (m) of each active pair from sphere centres (B, S, 3) already computed
        (in the kinematics' sphere order), e.g. from link poses a caller has anyway."""
        return self._rsum - torch.index_select(torch.cdist(centers, centers).flatten(1), 1, self._flat)

    def signed_depths(self, q: torch.Tensor) -> torch.Tensor:
        """(B, P) signed depth (m) of each active pair: > 0 overlap, < 0 the gap between the spheres."""
        return self._depth(q)

    def depths_of(self, q: torch.Tensor, pairs: torch.Tensor) -> torch.Tensor:
        """(B, K) penetration depth (m, >= 0) of the chosen active-pair indices ``pairs`` (B, K) only:
        cheap when K is much smaller than the number of pairs (the Eq. 3 Jacobian uses it)."""
        centers, radii = self.kin.collision_spheres(q)
        a, b = self.pair_a[pairs], self.pair_b[pairs]
        ca = torch.gather(centers, 1, a[..., None].expand(-1, -1, 3))
        cb = torch.gather(centers, 1, b[..., None].expand(-1, -1, 3))
        return (self._rsum[pairs] - (ca - cb).norm(dim=-1)).clamp_min(0.0)

    def depths(self, q: torch.Tensor) -> torch.Tensor:
        """(B, P) penetration depth (m, >0 means overlap) of each active sphere pair at joints ``q`` (B, n)."""
        return self._depth(q).clamp_min(0.0)

    def loss(self, q: torch.Tensor) -> torch.Tensor:
        """(B,) sum of squared penetration depths (m^2), differentiable in ``q``."""
        return self.depths(q).square().sum(-1)

    def max_depth(self, q: torch.Tensor) -> torch.Tensor:
        """(B,) deepest active-pair penetration (m); 0 when collision-free."""
        d = self.depths(q)
        return d.max(dim=-1).values if d.shape[1] else torch.zeros(q.shape[0], device=q.device)
