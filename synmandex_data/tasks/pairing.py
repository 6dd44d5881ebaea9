"""Two-hand keyframes paired from one-hand keyframes (DESIGN.md "Keyframe: left/right RefinedGrasp pair").

A left grasp and a right grasp of the same object, each placed at the same table yaw with its own
valid IK solution (the other arm at home), make a two-hand keyframe when the merged configuration
(left arm + hand from the left solution, right arm + hand from the right one) passes the full
collision check (left-right, self, table, arm-object margins of the IK config) AND its two hands keep
``hand_margin`` m between their collision spheres: the IK's left-right check leaves hand-vs-hand pairs
to the grasp stage (the inter-hand term of a bimanual refinement), but two one-hand grasps were
refined apart and may overlap. Pairs are taken best summed Q1 first, each grasp in at most one pair.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import torch

from synmandex_data.execute.keyframes import Keyframe
from synmandex_data.execute.phases import hand_slices
from synmandex_data.records import RefinedGrasp

from .trials import Solved, _q1


def merge_configurations(q_left: np.ndarray, q_right: np.ndarray) -> np.ndarray:
    """(36,): the left arm + hand of ``q_left`` and the right arm + hand of ``q_right``."""
    q = np.asarray(q_right, dtype=np.float64).copy()
    for sl in hand_slices("left"):
        q[sl] = np.asarray(q_left, dtype=np.float64)[sl]
    return q


HAND_MARGIN = 0.005
"""m, least clearance between the two hands' collision spheres of a paired keyframe"""


def hand_clearance(collision, q: np.ndarray) -> np.ndarray:
    """(B,) least clearance (m) between left-hand and right-hand collision spheres at ``q`` (B, 36)."""
    with torch.no_grad():
        c = collision.spheres(torch.as_tensor(np.asarray(q), dtype=collision.dtype, device=collision.device))
    hand = ~collision.sphere_is_arm
    left = torch.nonzero(hand & (collision.sphere_side == 0)).flatten()
    right = torch.nonzero(hand & (collision.sphere_side == 1)).flatten()
    r = collision.radii
    d = torch.cdist(c[:, left], c[:, right]) - r[left][:, None] - r[right][None, :]
    return d.flatten(1).amin(1).cpu().numpy()


def pair_grasp(left: RefinedGrasp, right: RefinedGrasp, il: int, ir: int) -> RefinedGrasp:
    """A two-hand RefinedGrasp from two one-hand ones (per-hand metrics kept in ``extras``)."""
    metrics = {"left": dataclasses.asdict(left.metrics) if left.metrics is not None else None,
               "right": dataclasses.asdict(right.metrics) if right.metrics is not None else None}
    return RefinedGrasp(list(left.poses) + list(right.poses), right.metrics, None, right.provenance,
                        {"paired_from": {"left": il, "right": ir}, "hand_metrics": metrics})


def pair_keyframes(left: list[Solved], right: list[Solved], left_grasps: list[RefinedGrasp],
                   right_grasps: list[RefinedGrasp], collision, margins, points_of, max_pairs: int,
                   hand_margin: float = HAND_MARGIN) -> list[tuple[Keyframe, object]]:
    """Up to ``max_pairs`` compatible (two-hand keyframe, merged IK solution) pairs.

    ``collision``: a :class:`~synmandex_data.execute.collision.RobotSphereModel`; ``points_of(keyframe)``:
    the object (and obstacle) world points of a keyframe's yaw."""
    out, used_l, used_r = [], set(), set()
    for yaw in sorted({s.keyframe.object_yaw for s in left} & {s.keyframe.object_yaw for s in right}):
        ls = [s for s in left if s.keyframe.object_yaw == yaw]
        rs = [s for s in right if s.keyframe.object_yaw == yaw]
        qs = np.stack([merge_configurations(a.sol.q, b.sol.q) for a in ls for b in rs])
        ok = collision.is_collision_free(qs, points_of(ls[0].keyframe), margins) & (hand_clearance(collision, qs)
                                                                                     >= hand_margin)
        ok = ok.reshape(len(ls), len(rs))
        cand = [(_q1(left_grasps[a.grasp_index]) + _q1(right_grasps[b.grasp_index]), i, j)
                for i, a in enumerate(ls) for j, b in enumerate(rs) if ok[i, j]]
        for score, i, j in sorted(cand, reverse=True):
            a, b = ls[i], rs[j]
            if a.grasp_index in used_l or b.grasp_index in used_r:
                continue
            used_l.add(a.grasp_index)
            used_r.add(b.grasp_index)
            grasp = pair_grasp(left_grasps[a.grasp_index], right_grasps[b.grasp_index], a.grasp_index, b.grasp_index)
            kf = Keyframe(b.keyframe.object_id, b.keyframe.world_from_object, yaw,
                          {"left": a.keyframe.hands["left"], "right": b.keyframe.hands["right"]}, grasp,
                          {"score": score})
            sol = dataclasses.replace(b.sol, q=merge_configurations(a.sol.q, b.sol.q),
                                      wrist_pos_err={**a.sol.wrist_pos_err, **b.sol.wrist_pos_err},
                                      wrist_rot_err={**a.sol.wrist_rot_err, **b.sol.wrist_rot_err})
            out.append((kf, sol))
    out.sort(key=lambda p: -p[0].extras["score"])
    return out[:max_pairs]
