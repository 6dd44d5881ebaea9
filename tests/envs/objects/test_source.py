"""Object sources: manifest ids or the entries of a mesh folder, unusable entries skipped with a reason."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from synmandex_envs.objects import MeshImportError, get_object, import_mesh_folder, list_objects
from synmandex_envs.objects.source import folder_entries, load_object, select_objects, spread


@pytest.fixture()
def mesh_dir(tmp_path):
    """A YCB-style folder: two good sub-folders, a good top-level file, an empty sub-folder, a broken
    file, and a non-mesh file."""
    root = tmp_path / "meshes"
    (root / "001_red_box").mkdir(parents=True)
    trimesh.creation.box((0.05, 0.04, 0.12)).export(root / "001_red_box" / "textured.obj")
    (root / "001_red_box" / "contact0.stl").write_bytes(b"")  # not the main mesh: textured.obj wins
    (root / "002 ball").mkdir()
    trimesh.creation.icosphere(2, 0.03).export(root / "002 ball" / "textured.obj")
    trimesh.creation.cylinder(0.02, 0.1).export(root / "can.stl")
    (root / "003_empty").mkdir()
    (root / "broken.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
    (root / "LICENSE").write_text("not a mesh")
    return root


def test_folder_entries_and_selection(mesh_dir):
    ids = [e[0] for e in folder_entries(mesh_dir)]
    assert ids == ["001_red_box", "002_ball", "003_empty", "broken", "can"]
    chosen, skipped = select_objects(object_dir=mesh_dir)
    assert chosen == ["001_red_box", "002_ball", "broken", "can"]  # broken is only found out on import
    assert list(skipped) == ["003_empty"] and "no mesh file" in skipped["003_empty"]
    chosen, skipped = select_objects(object_ids=["can", "nope", "003_empty"], object_dir=mesh_dir)
    assert chosen == ["can"] and set(skipped) == {"nope", "003_empty"}
    assert select_objects(n_objects=2, object_dir=mesh_dir)[0] == ["001_red_box", "can"]  # first and last
    with pytest.raises(MeshImportError, match="not a folder"):
        select_objects(object_dir=mesh_dir / "missing")


def test_load_object_imports_and_caches_folder_entries(mesh_dir):
    box = load_object("001_red_box", mesh_dir)
    assert box.object_id == "001_red_box" and box.class_name == "red_box" and box.mesh.is_watertight
    np.testing.assert_allclose(sorted(box.extents), [0.04, 0.05, 0.12], atol=1e-6)
    assert load_object("001_red_box", str(mesh_dir)) is box  # cached per process
    assert load_object("002_ball", mesh_dir).object_id == "002_ball"
    assert load_object("can", mesh_dir).volume == pytest.approx(np.pi * 0.02**2 * 0.1, rel=0.05)
    with pytest.raises(MeshImportError, match="no entry with object id 'nope'"):
        load_object("nope", mesh_dir)
    with pytest.raises(MeshImportError, match="no mesh file"):
        load_object("003_empty", mesh_dir)
    with pytest.raises(MeshImportError):
        load_object("broken", mesh_dir)


def test_folder_ids_match_import_mesh_folder(mesh_dir):
    (mesh_dir / "broken.obj").unlink()
    assert [a.object_id for a in import_mesh_folder(mesh_dir)] == \
        [oid for oid, mesh, _ in folder_entries(mesh_dir) if mesh is not None]


def test_manifest_selection_and_loading():
    held = [r.object_id for r in list_objects("heldout")]
    ids, skipped = select_objects("heldout", 4)
    assert len(ids) == 4 and ids[0] == held[0] and ids[-1] == held[-1] and not skipped
    assert len({i.rsplit("_", 1)[0] for i in ids}) == 4  # spread over classes
    ids, skipped = select_objects("heldout", object_ids=["ball_000", "unicorn_000"])
    assert ids == ["ball_000"] and "unicorn_000" in skipped  # object_ids overrides the split
    assert select_objects(None)[0] == [r.object_id for r in list_objects()]
    assert load_object("ball_000") is get_object("ball_000")
    assert spread(["a", "b", "c"], None) == ["a", "b", "c"] and spread(["a", "b", "c"], 0) == []


def test_dexycb_folder(shared):
    root = shared / "objects" / "dexycb"
    if not root.is_dir():
        pytest.skip("no DexYCB meshes in ../shared")
    ids, skipped = select_objects(object_dir=root)
    assert len(ids) == 21 and not skipped and "025_mug" in ids
    mug = load_object("025_mug", root)
    assert mug.mesh.is_watertight and mug.class_name == "mug" and 0.05 < mug.extents.max() < 0.2
