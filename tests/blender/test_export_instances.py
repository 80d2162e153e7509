"""Collection instances: the collection's objects become frames below the instancing empty,
their meshes written once and referenced; import gives real objects at the same places."""

from __future__ import annotations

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
    result = export(addon, path)
    assert result.warnings == []  # instanced copies are renamed quietly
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
