"""Per-dataset demo statistics of a generator-built LeRobot dataset: coverage, grasp spread, actions.

For each dataset root (``python -m synmandex_data generate ... out_dir=X`` -> ``X/dataset``) prints:

* coverage: episodes, objects, classes, demos per object (mean / min / max), frames per episode;
* grasp at the keyframe, one row per episode, from ``meta/synmandex/episodes.jsonl`` (hand poses in
  the object frame): the palmar normal (``approach``, object frame, the same palm landmark frame as
  the grasp descriptors, :mod:`synmandex_data.metrics.descriptors`), its tilt from straight down
  in the world (deg, 0 = top-down grasp, 90 = side grasp), the wrist keypoint's height above the
  table top (m, world z; the table top is z = 0), finger closure (mean of the hand's joints mapped
  to [0, 1] by the spec's limits);
* multimodality per object (objects with >= 2 demos): mean / max pairwise angle (deg) between the
  demos' approach directions, and the number of approach modes (greedy clusters whose members lie
  within ``--mode-deg`` of the cluster's first demo);
* actions (frames read with pyarrow, :func:`synmandex_data.dataset.read_frames`): per-dimension std
  over all frames (rad; mean and max over the joints that move), per-step increment
  ``|a_{t+1} - a_t|`` and second difference ``|a_{t+1} - 2 a_t + a_{t-1}|`` (36-D norms, rad, within
  episodes), the action lead ``|a_t - q_t|`` and the chunk motion ``|a_{t+H-1} - q_t|`` (H =
  ``--horizon``, what a state-relative chunk head must predict; rad).

    python benchmarks/dataset_stats.py ROOT [ROOT ...] [--per-object] [--json OUT.json] [--mode-deg 45] [--no-contacts]

Nothing here trains or simulates; a 12k-frame dataset takes seconds (no point clouds read; the
first use of an object may build its mesh into the asset cache).
"""
from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from synmandex_data.dataset import read_episode_meta, read_frames
from synmandex_data.dataset import schema as S
from synmandex_envs.robots.spec import CONTACT_REGIONS


REGIONS = CONTACT_REGIONS  # the hand specs' contact-region order (HandBatch.pad_regions indexes it)
PALM = REGIONS.index("palm")
TOUCH_M = 0.005  # a region touches when its nearest pad is within this of the surface (m)
MeshFor = Callable[[str], Any]  # object id -> trimesh.Trimesh in the object frame


class StatsError(ValueError):
    """A dataset these statistics cannot describe (no episodes, a hand without a spec)."""


@dataclass
class GraspRow:
    """One episode's keyframe grasp (first hand of the keyframe). Units: m, deg; object frame."""

    episode_index: int
    object_id: str
    class_name: str
    side: str
    num_frames: int
    object_yaw: float | None
    approach: tuple[float, float, float]
    tilt_deg: float
    wrist_height_m: float
    wrist_above_top_m: float
    closure: float
    palm_gap_m: float = math.nan
    touching_regions: int = -1


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (deg) between unit vectors, broadcast over leading dims."""
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def grasp_rows(rows: Sequence[dict], mesh_for: MeshFor | None = None,
               touch_m: float = TOUCH_M) -> list[GraspRow]:
    """Keyframe grasp of each episodes.jsonl row (see the module docstring for each quantity);
    with ``mesh_for`` (object id -> object-frame mesh) also the contact figures (:func:`region_gaps`)."""
    from synmandex_data.metrics.descriptors import _palm_axes, hand_batch
    from synmandex_data.records import HandPose
    from synmandex_envs.robots.transforms import quat_to_matrix_np

    if not rows:
        raise StatsError("no episodes")
    hands = [HandPose.from_dict(r["keyframe"]["hands"][0]) for r in rows]
    out: list[GraspRow | None] = [None] * len(rows)
    for name in sorted({h.hand for h in hands}):
        idx = [i for i, h in enumerate(hands) if h.hand == name]
        if not name:
            raise StatsError(f"episodes {idx[:5]}: keyframe hand has no 'hand' name (needed for its kinematics)")
        batch = hand_batch([hands[i] for i in idx])
        _, palmar, wrist = _palm_axes(batch.keypoints, batch.side)
        span = np.where(batch.upper > batch.lower, batch.upper - batch.lower, 1.0)
        closure = np.clip((batch.joints - batch.lower) / span, 0.0, 1.0).mean(axis=1)
        gaps = region_gaps(batch, [rows[i]["object_id"] for i in idx], mesh_for) if mesh_for else None
        for k, i in enumerate(idx):
            r = rows[i]
            pose = r["keyframe"]["object_pose"]  # world pose of the object (table top at world z = 0)
            rot = quat_to_matrix_np(pose["quaternion"])
            n = palmar[k] / np.linalg.norm(palmar[k])
            down = np.array([0.0, 0.0, -1.0])
            height = float((rot @ wrist[k])[2] + pose["position"][2])
            out[i] = GraspRow(int(r["episode_index"]), r["object_id"], r["class_name"], hands[i].side,
                              int(r["num_frames"]), (r.get("extras") or {}).get("object_yaw"),
                              tuple(float(x) for x in n), float(_angle_deg(rot @ n, down)), height,
                              height - 2.0 * float(pose["position"][2]), float(closure[k]),
                              *((float(gaps[k, PALM]), int((gaps[k] < touch_m).sum())) if gaps is not None else ()))
    return out  # type: ignore[return-value]


def region_gaps(batch, object_ids: Sequence[str], mesh_for: MeshFor) -> np.ndarray:
    """(B, 6) unsigned distance (m) from each contact region's nearest pad to the object surface
    (regions thumb, index, middle, ring, pinky, palm; NaN where the hand has no pad of a region);
    ``batch``: a :class:`~synmandex_data.metrics.descriptors.HandBatch` in the object frame."""
    import trimesh

    out = np.full((len(object_ids), len(REGIONS)), np.nan)
    for i, oid in enumerate(object_ids):
        _, d, _ = trimesh.proximity.closest_point(mesh_for(oid), batch.pads[i])
        for k in range(len(REGIONS)):
            sel = batch.pad_regions == k
            if sel.any():
                out[i, k] = d[sel].min()
    return out


def manifest_meshes() -> MeshFor:
    """Object id -> its mesh (object frame) from the procedural manifest (cached per id)."""
    import functools

    from synmandex_envs.objects import get_object
    from synmandex_envs.objects.manifest import ManifestError

    @functools.lru_cache(maxsize=None)
    def mesh_for(object_id: str):
        try:
            return get_object(object_id).mesh
        except ManifestError as e:
            raise StatsError(f"{object_id}: not a manifest object ({e}); run with --no-contacts") from e

    return mesh_for


def approach_modes(vectors: np.ndarray, mode_deg: float) -> int:
    """Greedy clusters of unit vectors (K, 3): each vector joins the first cluster whose seed lies
    within ``mode_deg`` degrees, else seeds a new one. Order-dependent but deterministic."""
    seeds: list[np.ndarray] = []
    for v in vectors:
        if not any(_angle_deg(v, s) <= mode_deg for s in seeds):
            seeds.append(v)
    return len(seeds)


def per_object(grasps: Sequence[GraspRow], mode_deg: float) -> dict[str, dict]:
    """Per object: demos, class, mean tilt / height / closure, pairwise approach angles, modes."""
    out = {}
    for obj in sorted({g.object_id for g in grasps}):
        gs = [g for g in grasps if g.object_id == obj]
        v = np.array([g.approach for g in gs])
        iu = np.triu_indices(len(gs), 1)
        pair = _angle_deg(v[:, None], v[None])[iu]
        out[obj] = {"class": gs[0].class_name, "demos": len(gs), "frames": float(np.mean([g.num_frames for g in gs])),
                    "tilt_deg": float(np.mean([g.tilt_deg for g in gs])),
                    "tilt_sd_deg": float(np.std([g.tilt_deg for g in gs])),
                    "wrist_height_m": float(np.mean([g.wrist_height_m for g in gs])),
                    "wrist_above_top_m": float(np.mean([g.wrist_above_top_m for g in gs])),
                    "palm_touch": float(np.mean([g.palm_gap_m < TOUCH_M for g in gs])),
                    "palm_gap_m": float(np.median([g.palm_gap_m for g in gs])),
                    "closure": float(np.mean([g.closure for g in gs])),
                    "pair_deg_mean": float(pair.mean()) if pair.size else math.nan,
                    "pair_deg_max": float(pair.max()) if pair.size else math.nan,
                    "modes": approach_modes(v, mode_deg)}
    return out


def action_stats(root: str | Path, horizon: int = 16) -> dict[str, float]:
    """Action statistics over all frames (rad; see the module docstring)."""
    f = read_frames(root, columns=(S.STATE, S.ACTION, "episode_index"))
    a, q, ep = f[S.ACTION].astype(np.float64), f[S.STATE].astype(np.float64), f["episode_index"]
    std = a.std(axis=0)
    moving = std > 1e-6
    same1 = ep[1:] == ep[:-1]
    d1 = np.linalg.norm(np.diff(a, axis=0), axis=1)[same1]
    same2 = same1[1:] & same1[:-1]
    d2 = np.linalg.norm(a[2:] - 2 * a[1:-1] + a[:-2], axis=1)[same2]
    h = horizon - 1
    same_h = ep[h:] == ep[:-h] if h > 0 else np.ones(len(ep), bool)
    chunk = np.linalg.norm(a[h:] - q[:len(q) - h], axis=1)[same_h]
    return {"frames": int(len(a)), "moving_dims": int(moving.sum()),
            "std_mean": float(std[moving].mean()), "std_max": float(std.max()),
            "step_mean": float(d1.mean()), "step_p95": float(np.percentile(d1, 95)),
            "jerk_mean": float(d2.mean()), "jerk_p95": float(np.percentile(d2, 95)),
            "lead_mean": float(np.linalg.norm(a - q, axis=1).mean()),
            "chunk_motion_mean": float(chunk.mean()), "horizon": horizon}


def _mean_sd(values: Sequence[float]) -> dict[str, float]:
    return {"mean": float(np.mean(values)), "sd": float(np.std(values))}


def dataset_stats(root: str | Path, mode_deg: float = 45.0, horizon: int = 16,
                  mesh_for: MeshFor | None = None) -> dict:
    """Everything this module reports for one dataset root, as plain JSON-able values (contact
    figures NaN / -1 without ``mesh_for``)."""
    rows = read_episode_meta(root)
    grasps = grasp_rows(rows, mesh_for)
    objs = per_object(grasps, mode_deg)
    demos = np.array([o["demos"] for o in objs.values()])
    frames = np.array([g.num_frames for g in grasps])
    multi = [o for o in objs.values() if o["demos"] >= 2]
    return {"root": str(root), "episodes": len(grasps), "objects": len(objs),
            "classes": len({g.class_name for g in grasps}),
            "demos_per_object": {"mean": float(demos.mean()), "min": int(demos.min()), "max": int(demos.max())},
            "frames": {"mean": float(frames.mean()), "sd": float(frames.std()), "min": int(frames.min()),
                       "max": int(frames.max())},
            "tilt_deg": _mean_sd([g.tilt_deg for g in grasps]),
            "wrist_height_m": _mean_sd([g.wrist_height_m for g in grasps]),
            "wrist_above_top_m": _mean_sd([g.wrist_above_top_m for g in grasps]),
            "closure": _mean_sd([g.closure for g in grasps]),
            "palm_touch": float(np.mean([g.palm_gap_m < TOUCH_M for g in grasps])),
            "palm_gap_median_m": float(np.median([g.palm_gap_m for g in grasps])),
            "touching_regions": float(np.mean([g.touching_regions for g in grasps])),
            "pair_deg_mean": float(np.mean([o["pair_deg_mean"] for o in multi])) if multi else math.nan,
            "modes_per_object": float(np.mean([o["modes"] for o in multi])) if multi else math.nan,
            "mode_deg": mode_deg,
            "actions": action_stats(root, horizon), "per_object": objs,
            "grasps": [asdict(g) for g in grasps]}


def _print(st: dict, per_obj: bool) -> None:
    d, fr, ac = st["demos_per_object"], st["frames"], st["actions"]
    print(f"## {st['root']}\n")
    print(f"episodes {st['episodes']}, objects {st['objects']}, classes {st['classes']}, demos/object "
          f"{d['mean']:.2f} ({d['min']}-{d['max']}), frames {fr['mean']:.1f} +- {fr['sd']:.1f} ({fr['min']}-{fr['max']})")
    print(f"grasp: tilt from top-down {st['tilt_deg']['mean']:.1f} +- {st['tilt_deg']['sd']:.1f} deg, wrist height "
          f"{st['wrist_height_m']['mean']:.3f} +- {st['wrist_height_m']['sd']:.3f} m (above the object top "
          f"{st['wrist_above_top_m']['mean']:+.3f} +- {st['wrist_above_top_m']['sd']:.3f} m), closure "
          f"{st['closure']['mean']:.3f} +- {st['closure']['sd']:.3f}; same-object pairwise approach angle "
          f"{st['pair_deg_mean']:.1f} deg, modes/object {st['modes_per_object']:.2f} (at {st['mode_deg']:.0f} deg)")
    if st["touching_regions"] >= 0:
        print(f"contacts (within {TOUCH_M * 1e3:.0f} mm): palm touches in {100 * st['palm_touch']:.0f} % of demos, palm gap "
              f"median {100 * st['palm_gap_median_m']:.1f} cm, touching regions {st['touching_regions']:.2f} of 6")
    print(f"actions ({ac['frames']} frames, {ac['moving_dims']} moving dims): std mean {ac['std_mean']:.3f} / max "
          f"{ac['std_max']:.3f} rad; step |da| {ac['step_mean']:.4f} (p95 {ac['step_p95']:.4f}); second diff "
          f"{ac['jerk_mean']:.4f} (p95 {ac['jerk_p95']:.4f}); lead |a-q| {ac['lead_mean']:.3f}; "
          f"{ac['horizon']}-step chunk motion |a_t+{ac['horizon'] - 1} - q_t| {ac['chunk_motion_mean']:.3f} rad\n")
    if per_obj:
        print("| object | class | demos | frames | tilt (deg) | tilt sd | wrist h (m) | wrist above top (m) | closure "
              "| palm touch % | palm gap median (cm) | pair angle mean / max (deg) | modes |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for obj, o in st["per_object"].items():
            print(f"| {obj} | {o['class']} | {o['demos']} | {o['frames']:.0f} | {o['tilt_deg']:.0f} | {o['tilt_sd_deg']:.0f} "
                  f"| {o['wrist_height_m']:.3f} | {o['wrist_above_top_m']:+.3f} | {o['closure']:.2f} "
                  f"| {100 * o['palm_touch']:.0f} | {100 * o['palm_gap_m']:.1f} "
                  f"| {o['pair_deg_mean']:.0f} / {o['pair_deg_max']:.0f} "
                  f"| {o['modes']} |")
        print()


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("roots", nargs="+", type=Path, help="dataset roots (the generator's out_dir/dataset)")
    ap.add_argument("--per-object", action="store_true", help="print the per-object table too")
    ap.add_argument("--mode-deg", type=float, default=45.0, help="approach-mode cluster radius (deg)")
    ap.add_argument("--horizon", type=int, default=16, help="chunk length for the chunk-motion figure (steps)")
    ap.add_argument("--no-contacts", action="store_true",
                    help="skip the contact figures (they need the manifest objects' meshes)")
    ap.add_argument("--json", type=Path, default=None, help="write every figure (and per-episode grasps) here")
    args = ap.parse_args(argv)
    mesh_for = None if args.no_contacts else manifest_meshes()
    stats = [dataset_stats(r, args.mode_deg, args.horizon, mesh_for) for r in args.roots]
    for st in stats:
        _print(st, args.per_object)
    if args.json:
        args.json.write_text(json.dumps(stats, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
