# SPDX-License-Identifier: GPL-3.0-or-later
"""Every encoding we write loads in Assimp (`assimp info -r`) with the counts we wrote.

How Assimp 5.2 counts a `.x` file without post-processing (``-r``):
- it splits every Mesh into one aiMesh per material it uses (a mesh without a
  MeshMaterialList stays one);
- it gives every face corner its own vertex, so "Vertices" is the number of corners;
- faces stay polygons; nodes are our frames (plus ``$dummy_root`` over several top frames);
- positions are made right-handed by negating z, which the bounding box shows.
"""

from __future__ import annotations

import re
import subprocess

import bpy
import needs
import numpy as np
import pytest
from test_export_common import cone_object, cube_object, export, link, mod, principled, set_uvs


@pytest.fixture(autouse=True)
def _needs_assimp():
    needs.assimp()


def assimp_info(path) -> dict[str, str]:
    out = subprocess.run(["assimp", "info", str(path), "-r"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    info = {}
    for line in out.stdout.splitlines():
        m = re.match(r"^(Nodes|Meshes|Materials|Vertices|Faces|Minimum point|Maximum point):?\s+(.*)$", line)
        if m and m.group(1) not in info:
            info[m.group(1)] = m.group(2).strip()
    return info


def _point(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.strip("()").split()])


def gather_scene():
    cone = cone_object("Cone", segments=7)
    set_uvs(cone.data)
    cone.data.materials.append(principled("Red", (1, 0, 0, 1)))
    cone.data.materials.append(principled("Blue", (0, 0, 1, 0.5), roughness=0.2))
    cone.data.polygons.foreach_set("material_index", np.array([0] * 7 + [1, 1], np.int32))
    cone.data.update()
    box = cube_object("Box")  # no materials
    box.parent = cone
    box.location = (3, 0, 0)
    marker = link(bpy.data.objects.new("Marker", None))
    marker.location = (0, 0, 5)
    bpy.context.view_layer.update()


@pytest.mark.parametrize("float_size", [32, 64])
@pytest.mark.parametrize("fmt", ["txt", "bin", "bzip", "tzip"])
def test_assimp_reads_what_we_wrote(addon, clean_scene, xdir, fmt, float_size):
    gather_scene()
    path = xdir / f"scene_{fmt}_{float_size}.x"
    result = export(addon, path, format=fmt, float_size=float_size)
    assert result.warnings == []
    assert path.read_bytes()[:16] == f"xof 0303{fmt:<4}00{float_size}".encode()
    assert (result.frames, result.meshes, result.materials) == (3, 2, 2)

    model = mod(addon, "xfile_core").read_file(str(path))
    meshes = model.all_meshes()
    corners = sum(int(m.faces.sizes.sum()) for m in meshes)
    faces = sum(len(m.faces) for m in meshes)
    per_material = sum(len(np.unique(m.material_list.per_face(len(m.faces)))) if m.material_list else 1
                       for m in meshes)
    assert faces == result.faces == 9 + 6

    info = assimp_info(path)
    assert int(info["Meshes"]) == per_material == 3  # the cone is split by its two materials
    assert int(info["Faces"]) == faces
    assert int(info["Vertices"]) == corners
    assert int(info["Materials"]) == 2
    assert int(info["Nodes"]) == 3 + 1  # Cone (with Box) and Marker under $dummy_root

    # bounding box of all world vertices, right-handed as Assimp makes it (z negated)
    world = []
    for frame, _ in model.all_frames():
        w = frame_world(model, frame)
        for m in frame.meshes:
            p = np.hstack([np.asarray(m.positions, dtype=np.float64), np.ones((len(m.positions), 1))]) @ w
            world.append(p[:, :3])
    pts = np.vstack(world) * [1, 1, -1]
    np.testing.assert_allclose(_point(info["Minimum point"]), pts.min(axis=0), atol=1e-4)
    np.testing.assert_allclose(_point(info["Maximum point"]), pts.max(axis=0), atol=1e-4)


def frame_world(model, target) -> np.ndarray:
    """World matrix (row-vector) of a frame: Local . ParentWorld."""
    parents = {id(f): p for f, p in model.all_frames()}
    m = np.eye(4)
    f = target
    while f is not None:
        m = m @ (f.matrix if f.matrix is not None else np.eye(4))
        f = parents[id(f)]
    return m


def test_assimp_reads_a_triangulated_export(addon, clean_scene, xdir):
    gather_scene()
    path = xdir / "tri.x"
    result = export(addon, path, format="bin", triangulate=True)
    info = assimp_info(path)
    assert int(info["Faces"]) == result.faces == 7 * 2 + 2 * 5 + 12
    assert int(info["Vertices"]) == 3 * result.faces


def test_assimp_reads_instances_written_as_copies(addon, clean_scene, xdir):
    # Assimp cannot read {Name} mesh references inside a Frame (it skips the reference and
    # swallows the next sibling: docs/format.md#mesh-references-in-frames), so Assimp pipelines
    # export with copies.
    a = cube_object("A", data_name="Shared")
    for i, x in enumerate((3.0, 6.0)):
        link(bpy.data.objects.new(f"Copy{i}", a.data)).location = (x, 0.0, 0.0)
    bpy.context.view_layer.update()
    path = xdir / "copies.x"
    result = export(addon, path, format="bin", instance_meshes=False)
    assert result.meshes == 3 and result.warnings == []
    model = mod(addon, "xfile_core").read_file(str(path))
    assert len(model.all_meshes()) == 3  # three inline meshes, no references
    info = assimp_info(path)
    assert int(info["Meshes"]) == 3 and int(info["Faces"]) == 18 and int(info["Nodes"]) == 4
    np.testing.assert_allclose(_point(info["Maximum point"]), [7, 1, 1], atol=1e-5)
    # with references (Instance Shared Meshes on) the file is one mesh and three frames
    path2 = xdir / "refs.x"
    assert export(addon, path2, format="bin", instance_meshes=True).meshes == 1
    assert len(mod(addon, "xfile_core").read_file(str(path2)).all_meshes()) == 1


def test_a_material_in_two_slots_is_listed_once(addon, clean_scene, xdir):
    """Imported files often list one material twice in a mesh (two subsets, one look); Assimp
    fails its validation on such a list, so the export lists the material once."""
    cone = cone_object("Cone", segments=7)
    red, blue = principled("Red", (1, 0, 0, 1)), principled("Blue", (0, 0, 1, 1))
    for mat in (red, blue, red):
        cone.data.materials.append(mat)
    cone.data.polygons.foreach_set("material_index", np.array([0] * 5 + [1, 1, 2, 2], np.int32))
    cone.data.update()
    path = xdir / "slots.x"
    result = export(addon, path)
    assert "1 mesh holds a material in several slots (1 repeated, e.g. 'Cone')" in " ".join(result.infos)
    assert not any("several slots" in w for w in result.warnings)
    mesh = mod(addon, "xfile_core").read_file(str(path)).all_meshes()[0]
    assert [m.name for m in mesh.material_list.materials] == ["Red", "Blue"]
    assert mesh.material_list.face_indexes.tolist() == [0] * 5 + [1, 1, 0, 0]
    assert assimp_info(path)["Materials"] == "2"
