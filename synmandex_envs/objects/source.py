"""Where a stage's objects come from: the procedural manifest, or an external mesh folder.

One object id means one thing everywhere (commands, envs, ``generate``):

* ``object_dir=None``: a manifest id (``mug_007``), built by :func:`~.manifest.get_object`.
* ``object_dir=PATH``: an entry of that folder, imported with :func:`~.importer.import_mesh`
  exactly as :func:`~.importer.import_mesh_folder` does it: every sub-folder is one object (its
  main mesh, e.g. ``textured.obj`` of a YCB-style tree) and every mesh file directly in ``PATH``
  is one object. The id is the sub-folder name or the file stem, non-alphanumerics as ``_``
  (``002_master_chef_can``), which is also the id ``import_mesh_folder`` gives YCB-style trees.

Imports are slow for meshes that need a voxel remesh (seconds), so :func:`load_object` caches
the asset per process. :func:`select_objects` never imports: it lists ids and the entries it
can already tell are unusable (no mesh file, a duplicate id), each with its reason; an entry
whose mesh cannot be imported raises ``MeshImportError`` (or ``AssetError``) in
:func:`load_object`, which the generator's runner reports as a skipped object with that reason.
"""
from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np

from synmandex_envs.objects.asset import ObjectAsset
from synmandex_envs.objects.importer import MESH_SUFFIXES, MeshImportError, _main_mesh_in, import_mesh
from synmandex_envs.objects.manifest import get_object, list_objects

__all__ = ["load_object", "select_objects", "folder_entries", "spread"]


def _entry_id(name: str) -> str:
    return re.sub(r"[^0-9A-Za-z_]+", "_", name)


def folder_entries(object_dir: str | Path) -> list[tuple[str, Path | None, str]]:
    """``(object_id, main mesh path or None, reason unusable or "")`` per entry of ``object_dir``,
    sorted by entry name (non-mesh files such as ``LICENSE`` are not entries)."""
    root = Path(object_dir).expanduser().resolve()
    if not root.is_dir():
        raise MeshImportError(root, "object_dir is not a folder")
    rows, seen = [], set()
    for p in sorted(root.iterdir()):
        if p.is_dir():
            oid, mesh = _entry_id(p.name), _main_mesh_in(p)
            reason = "" if mesh is not None else f"no mesh file ({', '.join(MESH_SUFFIXES)}) in {p}"
        elif p.suffix.lower() in MESH_SUFFIXES:
            oid, mesh, reason = _entry_id(p.stem), p, ""
        else:
            continue  # LICENSE, README, textures: not objects
        if oid in seen:
            rows.append((f"{oid}@{p.name}", None, f"duplicate object id {oid!r} ({p} and an earlier entry)"))
            continue
        seen.add(oid)
        rows.append((oid, mesh, reason))
    return rows


@functools.lru_cache(maxsize=256)
def _import_cached(mesh_path: str, mtime_ns: int, object_id: str) -> ObjectAsset:
    return import_mesh(mesh_path, object_id=object_id)


def load_object(object_id: str, object_dir: str | Path | None = None) -> ObjectAsset:
    """The ``ObjectAsset`` of ``object_id``: a manifest object when ``object_dir`` is None, else the
    imported mesh of the ``object_dir`` entry with that id (see the module docstring). Cached per
    process: treat the asset as read-only. Raises ``ManifestError`` for an unknown manifest id,
    ``MeshImportError`` for a missing entry or a mesh that cannot be made a watertight object."""
    if object_dir is None:
        return get_object(str(object_id))
    for oid, mesh, reason in folder_entries(object_dir):
        if oid == object_id:
            if mesh is None:
                raise MeshImportError(Path(object_dir) / object_id, reason)
            return _import_cached(str(mesh), mesh.stat().st_mtime_ns, oid)  # a changed file is re-imported
    raise MeshImportError(Path(object_dir) / object_id, f"no entry with object id {object_id!r} in {object_dir}")


def spread(ids: list[str], n: int | None) -> list[str]:
    """``n`` ids spread evenly over ``ids`` (first and last included; all of them for None or
    ``n >= len``). Over the class-sorted manifest this picks across classes."""
    if n is None or int(n) >= len(ids):
        return list(ids)
    if int(n) < 1:
        return []
    pick = np.unique(np.linspace(0, len(ids) - 1, int(n)).round().astype(int))
    return [ids[i] for i in pick]


def select_objects(split: str | None = "train", n_objects: int | None = None, object_ids: list[str] | None = None,
                   object_dir: str | Path | None = None) -> tuple[list[str], dict[str, str]]:
    """The objects a stage runs on, and the ones it must skip: ``(ids, {skipped id: reason})``.

    Without ``object_dir``: ``object_ids`` if given (ids not in the manifest are skipped), else
    ``n_objects`` spread evenly over the manifest ``split`` (None: every split). With
    ``object_dir``: its entries (``split`` does not apply): ``object_ids`` if given (ids with no
    entry are skipped), else ``n_objects`` spread evenly over them; entries without a mesh file
    and duplicate ids are skipped. ``object_ids`` always overrides ``n_objects``. Meshes are not imported here (see the module docstring).
    """
    skipped: dict[str, str] = {}
    if object_dir is None:
        known = [r.object_id for r in list_objects(split)]  # also rejects an unknown split name
        if object_ids:
            every = {r.object_id for r in list_objects()}
            ids = [str(o) for o in object_ids if str(o) in every]
            skipped.update({str(o): "not an object id of the manifest" for o in object_ids if str(o) not in every})
            return ids, skipped
        return spread(known, n_objects), skipped
    entries = folder_entries(object_dir)
    usable = [oid for oid, mesh, _ in entries if mesh is not None]
    skipped.update({oid: why for oid, mesh, why in entries if mesh is None})
    if object_ids:
        wanted = [str(o) for o in object_ids]
        skipped = {o: why for o, why in skipped.items() if o in wanted}
        skipped.update({o: f"no entry with this id in {object_dir}" for o in wanted
                        if o not in usable and o not in skipped})
        return [o for o in wanted if o in usable], skipped
    return spread(usable, n_objects), skipped

