"""PNG gallery of the best refined grasps of one object (matplotlib 3-D, headless).

Each panel shows the object mesh (object frame, m) and the hand's collision spheres at the refined
pose, the active contact pads highlighted; panels are the ``top_k`` candidates by G1 (admitted
first). Titles give G1, max penetration (mm) and the number of active contact regions.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch


def _sphere_points(centers: np.ndarray, radii: np.ndarray, n: int = 6) -> np.ndarray:
    """Points on each sphere (S * n * n, 3), for a cheap scatter rendering of the sphere model."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n))
    unit = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1).reshape(-1, 3)
    return (centers[:, None, :] + radii[:, None, None] * unit[None]).reshape(-1, 3)


def grasp_gallery(asset, grasps: list, models: dict, path: str | Path, top_k: int = 4) -> Path | None:
    """Write ``path`` (PNG) with the ``top_k`` best grasps of ``asset``; None when there are none."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from synmandex_envs.robots.transforms import pose_from_pos_quat

    if not grasps:
        return None
    order = sorted(range(len(grasps)), key=lambda i: (grasps[i].failure is not None, -grasps[i].metrics.q1))[:top_k]
    mesh = asset.mesh
    fig = plt.figure(figsize=(4 * len(order), 4))
    for k, i in enumerate(order):
        g = grasps[i]
        ax = fig.add_subplot(1, len(order), k + 1, projection="3d")
        ax.plot_trisurf(*mesh.vertices.T, triangles=mesh.faces, color="lightgray", alpha=0.5, linewidth=0)
        for pose in g.poses:
            model = models[pose.side]
            root = pose_from_pos_quat(torch.as_tensor(pose.position, dtype=model.dtype)[None],
                                      torch.as_tensor(pose.quaternion, dtype=model.dtype)[None])
            geo = model.geometry(root, torch.as_tensor(pose.joints, dtype=model.dtype)[None])
            pts = _sphere_points(geo["spheres"][0].detach().numpy(), model.radii.numpy())
            ax.scatter(*pts.T, s=1, c="tab:blue" if pose.side == "right" else "tab:orange", alpha=0.3)
            ax.scatter(*geo["pads"][0].detach().numpy().T, s=6, c="red")
        lo, hi = mesh.bounds[0] - 0.03, mesh.bounds[1] + 0.03
        mid, half = (lo + hi) / 2, (hi - lo).max() / 2
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
        m = g.metrics
        status = "ok" if g.failure is None else g.failure.value
        ax.set_title(f"#{i} G1={max(m.q1, 0):.3f} pen={m.max_penetration_mm:.1f}mm\nregions={m.n_contact_regions} {status}",
                     fontsize=8)
        ax.set_axis_off()
    fig.suptitle(asset.object_id)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def summary_chart(table: dict[str, dict], path: str | Path) -> Path | None:
    """Write ``path`` (PNG): FC % and contact % per object class, one bar group per hand tag
    (``table``: tag -> summary row with a ``classes`` breakdown, as ``refine.write_summary``
    builds it); dashed lines mark the Optimization-only targets (FC 75 %, contact 70 %)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tags = [t for t, r in table.items() if r and r.get("classes")]
    if not tags:
        return None
    names = sorted({c for t in tags for c in table[t]["classes"]})
    fig, axes = plt.subplots(2, 1, figsize=(min(18.0, max(8.0, 0.18 * len(names) * len(tags) + 3)), 7), sharex=True)
    width = 0.8 / len(tags)
    x = np.arange(len(names))
    for ax, key, target, label in ((axes[0], "fc_pct", 75.0, "FC (%)"), (axes[1], "contact_pct", 70.0, "Contact (%)")):
        for k, t in enumerate(tags):
            vals = [table[t]["classes"].get(n, {}).get(key, np.nan) for n in names]
            ax.bar(x + (k - (len(tags) - 1) / 2) * width, vals, width,
                   label=f"{t} (all: {table[t][key]:.1f})")
        ax.axhline(target, color="k", ls="--", lw=0.8)
        ax.set_ylabel(label)
        ax.set_ylim(0, 100)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    axes[1].set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
