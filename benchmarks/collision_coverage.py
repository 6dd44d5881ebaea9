"""How far the robot's simulated collision shapes lie outside the planner's sphere model.

The motion planner (``synmandex_data.execute.collision.RobotSphereModel``, used by the approach check and
the inward-move check of ``execute.grasp_motion``) sees the robot as the spec's collision spheres; PhysX
collides with the collision shapes SAPIEN builds from the robot URDF (boxes, capsules, spheres). This
script loads the robot in the env the trials use (``SynManDex-Lift-v0``, PhysX CPU), and, per
configuration, samples points on every link's collision shapes (area-uniform samples plus the shapes'
mesh vertices, so box corners are in), in the world from SAPIEN's own link poses, and measures each
point's distance outside the sphere model: ``max(0, min_s |p - c_s| - r_s)`` (m) over the spheres of
the point's own link (``own``) and over every sphere of the robot (``all``, what a clearance check of
the whole model sees). A point at distance ``d`` means the simulated robot reaches ``d`` closer to an
object than the sphere clearance says.

Configurations (36-D, ``BIMANUAL_JOINT_NAMES`` order): the arms at home with the hands at the open
pose, half-way open -> closed, closed (each hand joint at the limit on its closing side), and the
refined two-hand grasp joints of a task-eval grasp cache (``--grasps``: a pickle of
``{'both': [RefinedGrasp, ...]}``, e.g. ``/work/runs/s5/tasks/cache/*.pkl``; first ``--n-grasps``).

    python benchmarks/collision_coverage.py [--object cup_004] [--points 400] [--grasps PKL] [--json OUT]

Prints per link (worst over configurations): max / p95 outside (mm) and share of points > 5 mm, own and
all; plus the largest SAPIEN-vs-kinematics link position difference (m), a check that both agree on
where the links are.
"""
from __future__ import annotations

import argparse
import json
import pickle
from dataclasses import asdict, dataclass

import numpy as np
import torch

THRESHOLD = 0.005  # m: the "share > 5 mm" column


@dataclass
class LinkCoverage:
    """Outside distances (m) of one link's sampled collision-shape points: max over every configuration and
    point (shape vertices included); p95 and the share over ``THRESHOLD`` of the area samples, at the
    configuration with the worst p95."""

    link: str
    points: int
    own_max: float
    own_p95: float
    own_share_over: float
    all_max: float
    all_p95: float
    all_share_over: float


def hand_configurations(grasps_path: str | None = None, n_grasps: int = 2) -> dict[str, np.ndarray]:
    """Named 36-D configurations (rad): home arms with open / half-open / closed hands, and refined
    two-hand grasp joints from ``grasps_path`` (arms at home: only the hands' shapes move with them)."""
    from synmandex_envs.robots.bimanual import BIMANUAL_JOINT_NAMES, arm_home_pose, hand_spec

    home = arm_home_pose()
    configs = {}
    opened, closed = home.copy(), home.copy()
    for side in ("left", "right"):
        spec = hand_spec(side)
        open_pose = spec.open_pose_vector()
        for k, name in enumerate(spec.actuated_joint_names):
            i = BIMANUAL_JOINT_NAMES.index(name)
            j = spec.joint(name)
            opened[i] = open_pose[k]
            closed[i] = j.upper if abs(j.upper - open_pose[k]) >= abs(j.lower - open_pose[k]) else j.lower
    configs["open"], configs["half_open"], configs["closed"] = opened, 0.5 * (opened + closed), closed
    if grasps_path:
        grasps = pickle.loads(open(grasps_path, "rb").read()).get("both", [])
        for n, g in enumerate(grasps[:n_grasps]):
            q = home.copy()
            for pose in g.poses:
                names = hand_spec(pose.side).actuated_joint_names
                q[[BIMANUAL_JOINT_NAMES.index(nm) for nm in names]] = np.asarray(pose.joints, dtype=np.float64)
            configs[f"grasp_{n}"] = q
    return configs


def link_shape_samples(link, points: int, rng: np.random.Generator) -> np.ndarray:
    """(P, 3) points on one SAPIEN link's collision shapes in the link (body) frame (m): ``points``
    area-uniform samples first, then every shape mesh vertex (box corners); (0, 3) for a link without
    shapes."""
    import trimesh

    from synmandex_envs.observations import shape_to_mesh

    meshes = [m for m in (shape_to_mesh(s) for b in link._bodies for s in b.get_collision_shapes()) if m is not None]
    if not meshes:
        return np.zeros((0, 3))
    merged = trimesh.util.concatenate(meshes) if len(meshes) > 1 else meshes[0]
    samples, _ = trimesh.sample.sample_surface(merged, points, seed=int(rng.integers(2**31)))
    return np.concatenate([np.asarray(samples, np.float64), np.asarray(merged.vertices, np.float64)])


def outside_distance(points: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """(P,) distance (m) of each point (P, 3) outside the union of spheres (S, 3), (S,); 0 inside."""
    if len(centres) == 0:
        return np.full(len(points), np.inf)
    d = np.linalg.norm(points[:, None] - centres[None], axis=-1) - radii[None]
    return np.maximum(d.min(1), 0.0)


def measure(object_id: str = "cup_004", points: int = 400, configs: dict[str, np.ndarray] | None = None,
            seed: int = 0) -> tuple[list[LinkCoverage], float]:
    """(per-link coverage, worst over configurations; largest SAPIEN-vs-kinematics link origin gap, m)."""
    import gymnasium as gym

    import synmandex_envs  # noqa: F401  (registers the envs)
    from synmandex_data.execute.collision import RobotSphereModel

    configs = configs if configs is not None else hand_configurations()
    model = RobotSphereModel()
    kin = model.kin
    link_of = kin.sphere_link_ids.cpu().numpy()
    radii = model.radii.cpu().numpy().astype(np.float64)
    env = gym.make("SynManDex-Lift-v0", object_id=object_id, obs_mode="state", control_mode="pd_joint_pos",
                   sim_backend="physx_cpu")
    rng = np.random.default_rng(seed)
    try:
        env.reset(seed=seed)
        agent = env.unwrapped.agent
        links = {lk.name: lk for lk in agent.robot.get_links()}
        local = {n: link_shape_samples(lk, points, rng) for n, lk in links.items()}
        local = {n: p for n, p in local.items() if len(p)}
        per_link: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {n: [] for n in local}
        # statistics over the area samples (the first ``points``), the max over the vertices too
        pose_gap = 0.0
        for q in configs.values():
            agent.set_qpos_ordered(torch.as_tensor(q, dtype=torch.float32)[None])
            qt = torch.as_tensor(q, dtype=model.dtype)[None]
            kin_poses = kin.link_poses(qt)[0].cpu().numpy().astype(np.float64)
            centres = model.spheres(qt)[0].cpu().numpy().astype(np.float64)
            for name, pts in local.items():
                world = links[name].pose.to_transformation_matrix()[0].cpu().numpy().astype(np.float64)
                li = kin.link_index(name)
                pose_gap = max(pose_gap, float(np.linalg.norm(world[:3, 3] - kin_poses[li][:3, 3])))
                p = pts @ world[:3, :3].T + world[:3, 3]
                own = link_of == li
                per_link[name].append((outside_distance(p, centres[own], radii[own]),
                                       outside_distance(p, centres, radii)))
    finally:
        env.close()
    out = []
    for name, rows in per_link.items():
        own = max(rows, key=lambda r: float(np.percentile(r[0][:points], 95)))[0]
        every = max(rows, key=lambda r: float(np.percentile(r[1][:points], 95)))[1]
        out.append(LinkCoverage(name, points, max(float(r[0].max()) for r in rows),
                                float(np.percentile(own[:points], 95)), float((own[:points] > THRESHOLD).mean()),
                                max(float(r[1].max()) for r in rows), float(np.percentile(every[:points], 95)),
                                float((every[:points] > THRESHOLD).mean())))
    return out, pose_gap


def table(rows: list[LinkCoverage], only: tuple[str, ...] = ("hand", "wrist", "forearm")) -> str:
    """Text table (mm, %) of the links whose name contains one of ``only``, worst ``all_p95`` first."""
    sel = sorted((r for r in rows if any(k in r.link for k in only)), key=lambda r: -r.all_p95)
    lines = [f"{'link':34s} {'n':>5s} | own: max  p95  >5mm% | all: max  p95  >5mm%"]
    for r in sel:
        lines.append(f"{r.link:34s} {r.points:5d} | {1e3 * r.own_max:8.1f} {1e3 * r.own_p95:4.1f} "
                     f"{100 * r.own_share_over:6.1f} | {1e3 * r.all_max:8.1f} {1e3 * r.all_p95:4.1f} "
                     f"{100 * r.all_share_over:6.1f}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--object", default="cup_004")
    ap.add_argument("--points", type=int, default=400, help="area samples per link (plus shape vertices)")
    ap.add_argument("--grasps", default=None, help="task-eval grasp cache pickle for grasp configurations")
    ap.add_argument("--n-grasps", type=int, default=2)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    configs = hand_configurations(args.grasps, args.n_grasps)
    rows, gap = measure(args.object, args.points, configs)
    print(f"configurations: {', '.join(configs)}; SAPIEN vs kinematics link origin gap {1e3 * gap:.3f} mm")
    print(table(rows))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"configs": list(configs), "pose_gap_m": gap, "links": [asdict(r) for r in rows]}, fh, indent=1)


if __name__ == "__main__":
    main()
