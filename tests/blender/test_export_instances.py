# SPDX-License-Identifier: GPL-3.0-or-later
"""Collection instances: the collection's objects become frames below the instancing empty,
their meshes written once and referenced; import gives real objects at the same places."""

from __future__ import annotations

import subprocess

import bpy
import numpy as np
from test_export_common import cube_object, export, link, mod, rot


def instanced_scene():
    col = bpy.data.collections.new("Tree")
    col.instance_offset = (0.0, 0.0, 1.0)
    trunk = cube_object("Trunk", size=1.0)
    leaves = cube_object("Leaves", size=2.0)
    for ob in (trunk, leaves):
        bpy.context.scene.collection.objects.unlink(ob)
        col.objects.link(ob)
    leaves.parent = trunk
    leaves.location = (0.0, 0.0, 2.0)
    trunk.modifiers.new("Bevel", "BEVEL")  # evaluated once, still shared by both instances
    placements = [((5.0, 0.0, 0.0), (0, 0, 0)), ((-5.0, 2.0, 0.0), (0, 0, 45))]
    for i, (loc, r) in enumerate(placements):
        e = link(bpy.data.objects.new(f"TreeAt{i}", None))
        e.instance_type = "COLLECTION"
        e.instance_collection = col
        e.location = loc
        e.rotation_euler = rot(*r)
    bpy.context.view_layer.update()


def instance_points() -> dict[str, np.ndarray]:
    """World vertex positions of every instanced object, as the depsgraph shows them."""
    dg = bpy.context.evaluated_depsgraph_get()
    out: dict[str, list] = {}
    for inst in dg.object_instances:
        if not inst.is_instance or inst.object.type != "MESH":
            continue
        me = inst.object.data
        co = np.empty(len(me.vertices) * 3, np.float32)
        me.vertices.foreach_get("co", co)
        mw = np.array(inst.matrix_world)
        w = co.reshape(-1, 3) @ mw[:3, :3].T + mw[:3, 3]
        out.setdefault(f"{inst.parent.name}/{inst.object.name}", []).append(w)
    return {k: np.unique(np.round(np.vstack(v), 4), axis=0) for k, v in out.items()}


def test_collection_instances_are_frames_with_shared_meshes(addon, clean_scene, xdir):
    instanced_scene()
    want = instance_points()
    path = xdir / "trees.x"
    result = export(addon, path, instance_meshes=True)
    # Instanced copies are renamed quietly; the only warning is the one about Assimp and references.
    assert result.warnings == ["meshes shown by several objects are written once and referenced; "
                               "Assimp-based tools cannot read that: turn off Instance Meshes for them"]
    assert result.meshes == 2  # Trunk and Leaves, each written once for both instances
    model = mod(addon, "xfile_core").read_file(str(path))
    tops = {f.name: f for f in model.frames}
    assert sorted(tops) == ["TreeAt0", "TreeAt1"]
    t0, t1 = (tops[n].children[0] for n in ("TreeAt0", "TreeAt1"))
    assert t0.meshes[0] is t1.meshes[0]  # the reader resolves the {Trunk} reference to one mesh
    assert [c.name for c in t0.children] and t0.children[0].meshes[0] is t1.children[0].meshes[0]

    bpy.ops.wm.read_homefile(use_empty=True)
    mod(addon, "importer").import_file(bpy.context, str(path))
    bpy.context.view_layer.update()
    got = {}
    for ob in bpy.data.objects:
        if ob.type != "MESH":
            continue
        top = ob
        while top.parent is not None:
            top = top.parent
        co = np.empty(len(ob.data.vertices) * 3, np.float32)
        ob.data.vertices.foreach_get("co", co)
        mw = np.array(ob.matrix_world)
        w = co.reshape(-1, 3) @ mw[:3, :3].T + mw[:3, 3]
        base = "Trunk" if ob.data == bpy.data.objects[t0.name].data else "Leaves"
        got[f"{top.name}/{base}"] = np.unique(np.round(w, 4), axis=0)
    assert sorted(got) == sorted(want)
    for k in want:
        np.testing.assert_allclose(got[k], want[k], atol=2e-4, err_msg=k)


def shared_mesh_scene() -> None:
    """One mesh datablock shown by three objects: A at the origin, Copy0 and Copy1 along x."""
    a = cube_object("A", data_name="Shared")
    for i, x in enumerate((3.0, 6.0)):
        link(bpy.data.objects.new(f"Copy{i}", a.data)).location = (x, 0.0, 0.0)
    bpy.context.view_layer.update()


def test_instance_meshes_references_read_back_as_one_shared_mesh(addon, clean_scene, xdir):
    # On: the mesh is written once, in A's frame, and referenced as {Shared} by the
    # other two frames (as the format's docs show). Our reader and importer resolve it.
    shared_mesh_scene()
    path = xdir / "refs.x"
    result = export(addon, path, instance_meshes=True)
    assert (result.frames, result.meshes, result.faces) == (3, 1, 6)
    assert path.read_text().count("{ Shared }") == 2
    model = mod(addon, "xfile_core").read_file(str(path))
    frames = {f.name: f for f in model.frames}
    assert sorted(frames) == ["A", "Copy0", "Copy1"]
    assert frames["A"].meshes[0] is frames["Copy0"].meshes[0] is frames["Copy1"].meshes[0]
    assert len(model.all_meshes()) == 1
    bpy.ops.wm.read_homefile(use_empty=True)
    mod(addon, "importer").import_file(bpy.context, str(path))
    obs = {o.name: o for o in bpy.data.objects}
    assert sorted(obs) == ["A", "Copy0", "Copy1"]
    assert len(bpy.data.meshes) == 1 and obs["A"].data is obs["Copy0"].data is obs["Copy1"].data
    np.testing.assert_allclose([tuple(obs[n].matrix_world.translation) for n in sorted(obs)],
                               [(0, 0, 0), (3, 0, 0), (6, 0, 0)], atol=1e-6)


def test_instance_meshes_off_writes_copies_that_assimp_loads(addon, clean_scene, xdir):
    import needs
    from test_export_assimp import _point, assimp_info

    needs.assimp()
    shared_mesh_scene()
    refs, copies = xdir / "refs.x", xdir / "copies.x"
    assert any("turn off Instance Meshes" in w for w in export(addon, refs, instance_meshes=True).warnings)
    # Why the option exists: Assimp cannot read a {Name} mesh reference inside a Frame
    # (docs/format.md#mesh-references-in-frames), and 5.2.5 rejects this file outright.
    out = subprocess.run(["assimp", "info", str(refs), "-r"], capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    result = export(addon, copies)  # the default
    assert (result.frames, result.meshes, result.faces, result.warnings) == (3, 3, 18, [])
    assert "{ Shared" not in copies.read_text()
    model = mod(addon, "xfile_core").read_file(str(copies))
    assert len(model.all_meshes()) == 3  # three inline meshes with equal data
    info = assimp_info(copies)
    # Meshes per material: none here, so one each; Assimp gives every corner its own vertex.
    assert (int(info["Nodes"]), int(info["Meshes"]), int(info["Faces"]), int(info["Vertices"])) == \
        (4, 3, 18, 72)
    np.testing.assert_allclose(_point(info["Minimum point"]), [-1, -1, -1], atol=1e-5)
    np.testing.assert_allclose(_point(info["Maximum point"]), [7, 1, 1], atol=1e-5)
    # And our importer reads the copies as three meshes.
    bpy.ops.wm.read_homefile(use_empty=True)
    mod(addon, "importer").import_file(bpy.context, str(copies))
    assert len(bpy.data.meshes) == 3 and len(bpy.data.objects) == 3
