"""PNG gallery of pre-grasp records: the object mesh and the 21-keypoint hand skeleton(s), per grasp type.

``write_gallery(corpus_dir, png)`` draws a few records per grasp type and bimanual role (both hands
of a pair in one panel), in the object frame (m), with matplotlib's 3D axes (Agg backend, no display).
Pre-contact hands are drawn solid; with ``show_contact`` the contact frame stored in the record's
``meta`` is drawn faintly, so the back-off along the approach and the re-opening are visible.

``python -m synmandex_data.human_prior.gallery <corpus_dir> <out.png> [per_type]``.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from synmandex_data.human_prior.hand_model import BONES
from synmandex_data.human_prior.records import HumanPreGrasp

__all__ = ["GalleryError", "pick_records", "draw_records", "write_gallery", "main"]

_FINGER_COLOURS = ("tab:red", "tab:orange", "tab:green", "tab:blue", "tab:purple")


class GalleryError(ValueError):
    """Nothing to draw (empty corpus, unknown object)."""


def pick_records(records: Sequence[HumanPreGrasp], per_type: int = 3, seed: int = 0) -> list[list[HumanPreGrasp]]:
    """Panels: up to ``per_type`` single-hand records per grasp type and pairs per bimanual role,
    drawn at random (seeded) from different objects where possible. Each panel is a list of hands."""
    rng = np.random.default_rng(seed)
    groups: dict[str, list[list[HumanPreGrasp]]] = {}
    pairs: dict[tuple[str, int], list[HumanPreGrasp]] = {}
    for r in records:
        if r.pair_id >= 0:
            pairs.setdefault((r.object_id, r.pair_id), []).append(r)
        else:
            groups.setdefault(r.grasp_type, []).append([r])
    for members in pairs.values():
        groups.setdefault(members[0].meta.get("bimanual", members[0].hand_role), []).append(members)
    panels = []
    for key in sorted(groups):
        cands = groups[key]
        order = rng.permutation(len(cands))
        chosen, seen = [], set()
        for i in order:  # one per object first, then fill up
            if cands[i][0].object_id not in seen:
                chosen.append(cands[i])
                seen.add(cands[i][0].object_id)
            if len(chosen) == per_type:
                break
        for i in order:
            if len(chosen) >= per_type:
                break
            if not any(c is cands[i] for c in chosen):
                chosen.append(cands[i])
        panels.extend(chosen)
    return panels


def _draw_hand(ax, kp: np.ndarray, alpha: float = 1.0, lw: float = 1.6) -> None:
    for (a, b) in BONES:
        f = (b - 1) // 4
        ax.plot(*kp[[a, b]].T, color=_FINGER_COLOURS[f], alpha=alpha, lw=lw)
    ax.scatter(*kp.T, s=4, c="k", alpha=alpha, depthshade=False)


def draw_records(ax, mesh, hands: Sequence[HumanPreGrasp], show_contact: bool = True,
                 max_faces: int = 2500) -> None:
    """Draw ``mesh`` (object frame) and each record's skeleton on a matplotlib 3D axis."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    sel = np.arange(len(mesh.faces))
    if len(sel) > max_faces:  # thin the drawing only; the geometry is untouched
        sel = sel[np.linspace(0, len(sel) - 1, max_faces).astype(int)]
    tris = np.asarray(mesh.vertices)[np.asarray(mesh.faces)[sel]]
    light = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    n = np.asarray(mesh.face_normals)[sel]
    shade = 0.45 + 0.5 * np.clip(n @ light, 0, 1)
    coll = Poly3DCollection(tris, facecolors=np.c_[shade, shade, shade * 0.95, np.full_like(shade, 0.35)],
                            edgecolors="none")
    ax.add_collection3d(coll)
    pts = [np.asarray(mesh.vertices)]
    for r in hands:
        _draw_hand(ax, r.keypoints)
        pts.append(r.keypoints)
        if show_contact and "contact_theta" in r.meta:
            from synmandex_data.human_prior.synthesize import contact_keypoints

            kc = contact_keypoints(r)
            _draw_hand(ax, kc, alpha=0.25, lw=1.0)
            pts.append(kc)
        w = r.keypoints[0]
        ax.quiver(*(w - 0.04 * r.approach_dir), *(0.04 * r.approach_dir), color="k", lw=1.0)
    allp = np.concatenate(pts)
    c = 0.5 * (allp.max(0) + allp.min(0))
    h = 0.5 * float((allp.max(0) - allp.min(0)).max())
    ax.set_xlim(c[0] - h, c[0] + h)
    ax.set_ylim(c[1] - h, c[1] + h)
    ax.set_zlim(c[2] - h, c[2] + h)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])


def write_gallery(corpus_dir: str | Path | None, path: str | Path, per_type: int = 3, seed: int = 0,
                  records: Sequence[HumanPreGrasp] | None = None,
                  mesh_of: Callable[[str], object] | None = None, cols: int = 4) -> Path:
    """Write the gallery PNG; records come from ``corpus_dir`` (``load_corpus``) unless given, meshes
    from the object library unless ``mesh_of(object_id)`` is given. Returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if records is None:
        from synmandex_data.human_prior.corpus import load_corpus

        records = load_corpus(corpus_dir)
    if not records:
        raise GalleryError("no records to draw")
    if mesh_of is None:
        from synmandex_envs.objects import get_object

        def mesh_of(oid: str):
            return get_object(oid).mesh

    panels = pick_records(records, per_type, seed)
    rows = int(np.ceil(len(panels) / cols))
    fig = plt.figure(figsize=(4.0 * cols, 4.0 * rows), dpi=80)
    for i, hands in enumerate(panels):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        ax.view_init(elev=25, azim=-60 + 35 * (i % 3))
        draw_records(ax, mesh_of(hands[0].object_id), hands)
        label = hands[0].meta.get("bimanual", hands[0].grasp_type)
        sides = "+".join(f"{h.side[0].upper()}:{h.hand_role}" for h in hands)
        ax.set_title(f"{label}\n{hands[0].object_id} {sides}", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) < 2:
        print("usage: python -m synmandex_data.human_prior.gallery <corpus_dir> <out.png> [per_type]")
        return 2
    per = int(argv[2]) if len(argv) > 2 else 3
    print(write_gallery(argv[0], argv[1], per_type=per))
    return 0


if __name__ == "__main__":
    sys.exit(main())
