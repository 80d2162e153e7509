# SPDX-License-Identifier: GPL-3.0-or-later
"""Scenes built the way artists build them: exported, read back, compared.

Each test makes the case in Blender, exports it, reads the file back with our reader and
importer, and checks that what comes back is exact, or that the user was told in one line.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from test_export_common import cube_object, deformed_world, export, link, mod, principled


def _reimport(addon, path):
    bpy.ops.wm.read_homefile(use_empty=True)
    return mod(addon, "importer").import_file(bpy.context, str(path))


def test_reserved_words_are_never_written_as_names(addon, clean_scene, xdir):
    lexer_mod = mod(addon, "xfile_core.text_lexer")
    reserved = mod(addon, "exporter.names").RESERVED
    # Every word the text lexer does not read as a name is avoided by the name rules.
    for word in sorted(lexer_mod._KEYWORDS | {"TEMPLATE", "ARRAY"}):
        assert word in reserved
        for spelt in (word, word.lower(), word.capitalize()):
            kind = lexer_mod.TextLexer(spelt.encode()).next()[0]
            assert kind != mod(addon, "xfile_core.tokens").NAME
    names = ["Array", "template", "TEMPLATE", "dword", "Float", "string"]
    for k, name in enumerate(names):
        ob = cube_object(name, size=1.0, data_name=name.swapcase())
        ob.location = (3.0 * k, 0.0, 0.0)
        ob.data.materials.append(principled("array" if k == 0 else f"M{k}"))
    for fmt in ("txt", "bin", "tzip"):
        path = xdir / f"reserved_{fmt}.x"
        result = export(addon, path, format=fmt)
        # Every rename is in result.renamed; the warnings sum them up in one line.
        assert ("object", "Array", "Array_", "is a reserved word of the .x format") in result.renamed
        assert [w for w in result.warnings if "names changed to valid, unique .x identifiers" in w]
        scene = mod(addon, "xfile_core").read_file(str(path))
        frame_names = sorted(f.name for f in scene.frames)
        assert frame_names == sorted(n + "_" for n in names)
    res = _reimport(addon, xdir / "reserved_txt.x")
    got = sorted(o.name for o in res.objects)
    assert got == sorted(n + "_" for n in names)
    # Every cube where it was.
    for k, name in enumerate(names):
        ob = bpy.data.objects[name + "_"]
        np.testing.assert_allclose(ob.matrix_world.translation, (3.0 * k, 0.0, 0.0), atol=1e-6)
        assert len(ob.data.polygons) == 6
    assert bpy.data.objects["Array_"].data.materials[0].name == "array_"
    # Exported again, the names are stable (no second rename).
    again = export(addon, xdir / "again.x")
    assert not [w for w in again.warnings if "reserved" in w]


def _bone(arm_ob, name, head, tail):
    bpy.context.view_layer.objects.active = arm_ob
    bpy.ops.object.mode_set(mode="EDIT")
    b = arm_ob.data.edit_bones.new(name)
    b.head, b.tail = head, tail
    bpy.ops.object.mode_set(mode="OBJECT")


def _grid_bar(name: str, n: int = 8) -> bpy.types.Object:
    """A bar along x from -2 to 2, cut every 0.5, so each half has its own vertices."""
    import bmesh

    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=n, y_segments=1, size=2.0)
    bm.to_mesh(me)
    bm.free()
    return link(bpy.data.objects.new(name, me))


def test_two_armature_modifiers_skin_to_both_rigs(addon, clean_scene, xdir):
    arm_a = link(bpy.data.objects.new("RigA", bpy.data.armatures.new("RigA")))
    arm_b = link(bpy.data.objects.new("RigB", bpy.data.armatures.new("RigB")))
    arm_b.location = (0.0, 0.0, 1.0)
    _bone(arm_a, "Left", (-2, 0, 0), (-1, 0, 0))
    _bone(arm_b, "Right", (2, 0, -1), (1, 0, -1))
    bar = _grid_bar("Bar")
    co = np.empty(len(bar.data.vertices) * 3, np.float32)
    bar.data.vertices.foreach_get("co", co)
    x = co.reshape(-1, 3)[:, 0]
    bar.vertex_groups.new(name="Left").add([int(i) for i in np.flatnonzero(x < 0)], 0.6, "REPLACE")
    bar.vertex_groups.new(name="Right").add([int(i) for i in np.flatnonzero(x >= 0)], 1.0, "REPLACE")
    bar.modifiers.new("A", "ARMATURE").object = arm_a
    bar.modifiers.new("B", "ARMATURE").object = arm_b
    arm_a.pose.bones["Left"].location = (0.0, 0.5, 0.0)
    arm_b.pose.bones["Right"].rotation_mode = "XYZ"
    arm_b.pose.bones["Right"].rotation_euler = (0.0, 0.0, 0.7)
    bpy.context.view_layer.update()
    want = deformed_world(bar, decimals=4)
    result = export(addon, xdir / "two_rigs.x")
    assert not [w for w in result.warnings if "several armatures" in w]
    scene = mod(addon, "xfile_core").read_file(str(xdir / "two_rigs.x"))
    mesh = next(m for m in scene.all_meshes())
    assert sorted(sw.bone for sw in mesh.skin_weights) == ["Left", "Right"]
    _reimport(addon, xdir / "two_rigs.x")
    bars = [o for o in bpy.data.objects if o.type == "MESH"]
    assert len(bars) == 1
    np.testing.assert_allclose(deformed_world(bars[0], decimals=4), want, atol=1e-4)


def test_a_vertex_two_armatures_share_is_reported(addon, clean_scene, xdir):
    arm_a = link(bpy.data.objects.new("RigA", bpy.data.armatures.new("RigA")))
    arm_b = link(bpy.data.objects.new("RigB", bpy.data.armatures.new("RigB")))
    _bone(arm_a, "Bone", (0, 0, 0), (0, 0, 1))
    _bone(arm_b, "Bone", (0, 0, 0), (0, 0, 1))
    bar = _grid_bar("Bar", 2)
    bar.vertex_groups.new(name="Bone").add(list(range(len(bar.data.vertices))), 1.0, "REPLACE")
    bar.modifiers.new("A", "ARMATURE").object = arm_a
    bar.modifiers.new("B", "ARMATURE").object = arm_b
    result = export(addon, xdir / "shared.x")
    n = len(bar.data.vertices)
    assert any(f"{n} vertices are deformed by several armatures ('RigA', 'RigB')" in w
               for w in result.warnings)


def test_ik_bones_without_keys_are_sampled_per_frame(addon, clean_scene, xdir):
    arm_ob = link(bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig")))
    bpy.context.view_layer.objects.active = arm_ob
    bpy.ops.object.mode_set(mode="EDIT")
    upper = arm_ob.data.edit_bones.new("Upper")
    upper.head, upper.tail = (0, 0, 0), (0, 0.2, 2)
    fore = arm_ob.data.edit_bones.new("Fore")
    fore.head, fore.tail = (0, 0.2, 2), (0, 0, 4)
    fore.parent = upper
    fore.use_connect = True
    bpy.ops.object.mode_set(mode="OBJECT")
    target = link(bpy.data.objects.new("Target", None))
    target.location = (0.0, 1.0, 3.5)
    target.keyframe_insert("location", frame=1)
    target.location = (1.5, 2.0, 1.0)
    target.keyframe_insert("location", frame=20)
    ik = arm_ob.pose.bones["Fore"].constraints.new("IK")
    ik.target = target
    ik.chain_count = 2
    assert arm_ob.animation_data is None  # the bones have no keys of their own
    box = cube_object("Arm", size=1.0)
    co = np.empty(len(box.data.vertices) * 3, np.float32)
    box.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, 2] = (co[:, 2] + 0.5) * 4.0
    box.data.vertices.foreach_set("co", co.ravel())
    box.data.update()
    box.vertex_groups.new(name="Upper").add([i for i, c in enumerate(co) if c[2] < 2], 1.0, "REPLACE")
    box.vertex_groups.new(name="Fore").add([i for i, c in enumerate(co) if c[2] >= 2], 1.0, "REPLACE")
    box.modifiers.new("Armature", "ARMATURE").object = arm_ob
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 20
    frames = (1, 7, 14, 20)
    want = {}
    for f in frames:
        scene.frame_set(f)
        want[f] = deformed_world(box, decimals=4)
    assert np.abs(want[1] - want[20]).max() > 0.5  # the IK really moves the mesh
    scene.frame_set(7)  # exported at another frame than the first: no frozen pose
    export(addon, xdir / "ik.x")
    model = mod(addon, "xfile_core").read_file(str(xdir / "ik.x"))
    animated = {a.target for s in model.animation_sets for a in s.animations}
    assert {"Upper", "Fore"} <= animated
    _reimport(addon, xdir / "ik.x")
    ob = next(o for o in bpy.data.objects if o.type == "MESH")
    for f in frames:
        bpy.context.scene.frame_set(f)
        np.testing.assert_allclose(deformed_world(ob, decimals=4), want[f], atol=1e-4, err_msg=f"frame {f}")


def _instance_on_points_tree() -> bpy.types.NodeTree:
    """Geometry Nodes: a cube of size 0.5 on every vertex of the object's mesh (its own
    geometry replaced by the instances)."""
    ng = bpy.data.node_groups.new("Scatter", "GeometryNodeTree")
    ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    gin, gout = ng.nodes.new("NodeGroupInput"), ng.nodes.new("NodeGroupOutput")
    inst = ng.nodes.new("GeometryNodeInstanceOnPoints")
    cube = ng.nodes.new("GeometryNodeMeshCube")
    cube.inputs["Size"].default_value = (0.5, 0.5, 0.5)
    ng.links.new(gin.outputs[0], inst.inputs["Points"])
    ng.links.new(cube.outputs["Mesh"], inst.inputs["Instance"])
    ng.links.new(inst.outputs["Instances"], gout.inputs[0])
    return ng


def _evaluated_points(ob) -> np.ndarray:
    """Distinct world points of everything the evaluated object shows, instances included."""
    dg = bpy.context.evaluated_depsgraph_get()
    rows = []
    for inst in dg.object_instances:
        src = inst.parent if inst.is_instance else inst.object
        if src is None or src.original != ob:
            continue
        me = inst.object.data if inst.is_instance else inst.object.to_mesh()
        if isinstance(me, bpy.types.Mesh) and len(me.vertices):
            co = np.empty(len(me.vertices) * 3, np.float32)
            me.vertices.foreach_get("co", co)
            if len(me.polygons):
                mw = np.array(inst.matrix_world)
                rows.append(co.reshape(-1, 3).astype(np.float64) @ mw[:3, :3].T + mw[:3, 3])
        if not inst.is_instance:
            inst.object.to_mesh_clear()
    return np.unique(np.round(np.vstack(rows), 4), axis=0)


def test_geometry_nodes_instances_are_written(addon, clean_scene, xdir):
    ob = _grid_bar("Scatter", 3)
    ob.location = (0.0, 1.0, 0.5)
    ob.rotation_euler = (0.0, 0.0, 0.4)
    ob.modifiers.new("GN", "NODES").node_group = _instance_on_points_tree()
    bpy.context.view_layer.update()
    want = _evaluated_points(ob)
    assert len(want) == 8 * 8  # 8 cubes of 8 corners
    n_objects, n_groups = len(bpy.data.objects), len(bpy.data.node_groups)
    result = export(addon, xdir / "gn.x")
    assert not [w for w in result.warnings if "no faces" in w]
    assert (len(bpy.data.objects), len(bpy.data.node_groups)) == (n_objects, n_groups)  # nothing left
    assert len(ob.modifiers) == 1
    _reimport(addon, xdir / "gn.x")
    got = next(o for o in bpy.data.objects if o.type == "MESH")
    assert len(got.data.polygons) == 8 * 6
    np.testing.assert_allclose(deformed_world(got, decimals=4), want, atol=1e-4)


def test_particle_instances_are_reported(addon, clean_scene, xdir):
    ob = _grid_bar("Emitter", 2)
    small = cube_object("Small", size=0.2)
    small.location = (5.0, 0.0, 0.0)
    ob.instance_type = "VERTS"
    small.parent = ob
    result = export(addon, xdir / "verts.x")
    assert any("object 'Emitter' shows" in w and "Make Instances Real" in w for w in result.warnings)


def test_shape_keys_are_reported_with_what_was_written(addon, clean_scene, xdir):
    face = cube_object("Face", size=2.0)
    face.shape_key_add(name="Basis")
    smile = face.shape_key_add(name="Smile")
    smile.data[0].co = (3.0, 3.0, 3.0)
    smile.value = 0.5
    bpy.context.view_layer.update()
    mix = deformed_world(face, decimals=4)
    result = export(addon, xdir / "keys.x")
    lines = [w for w in result.warnings if "shape keys" in w]
    assert lines == ["shape keys cannot be written (.x has no morph targets): the current shape-key mix "
                     "is written for 1 object, e.g. 'Face'"]
    _reimport(addon, xdir / "keys.x")
    np.testing.assert_allclose(deformed_world(bpy.data.objects["Face"], decimals=4), mix, atol=1e-5)
    bpy.ops.wm.read_homefile(use_empty=True)
    face = cube_object("Face", size=2.0)
    face.shape_key_add(name="Basis")
    face.shape_key_add(name="Smile").value = 1.0
    result = export(addon, xdir / "basis.x", apply_modifiers=False)
    assert [w for w in result.warnings if "shape keys" in w] == [
        "shape keys cannot be written (.x has no morph targets): the basis shape is written for 1 object "
        "(skinned, or Apply Modifiers off), e.g. 'Face'"]


def _color_values(me, name: str) -> np.ndarray:
    attr = me.color_attributes[name]
    n = len(me.vertices) if attr.domain == "POINT" else len(me.loops)
    c = np.empty(n * 4, np.float32)
    attr.data.foreach_get("color", c)
    return c.reshape(-1, 4)


def test_second_colour_attribute_and_bright_colours(addon, clean_scene, xdir):
    ob = cube_object("Paint", size=2.0)
    me = ob.data
    rng = np.random.default_rng(3)
    first = rng.random((len(me.vertices), 4)).astype(np.float32)
    first[0] = (2.5, 0.5, -0.25, 1.0)  # an HDR value: clipped in VertexColors, told
    first[1] = (1.5, 0.5, 0.5, 1.0)
    me.color_attributes.new("Col", "FLOAT_COLOR", "POINT").data.foreach_set("color", first.ravel())
    second = (rng.random((len(me.loops), 4)) * 3.0).astype(np.float32)  # per corner, beyond 1
    me.color_attributes.new("Dirt", "FLOAT_COLOR", "CORNER").data.foreach_set("color", second.ravel())
    me.color_attributes.render_color_index = 0
    cv = np.empty(len(me.loops), np.int32)
    me.loops.foreach_get("vertex_index", cv)
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    result = export(addon, xdir / "paint.x")
    clipped = [w for w in result.warnings if "clipped" in w]
    assert clipped == ["2 vertex colours beyond 0..1 are clipped to 0..1 (VertexColors hold 0..1; other "
                       "colour attributes keep them) in 1 mesh, e.g. 'Paint'"]
    model = mod(addon, "xfile_core").read_file(str(xdir / "paint.x"))
    mesh = next(iter(model.all_meshes()))
    assert [(e.usage, e.usage_index, e.type) for e in mesh.decl_data.elements] == [(10, 1, 3)]
    _reimport(addon, xdir / "paint.x")
    got = bpy.data.objects["Paint"].data
    assert sorted(a.name for a in got.color_attributes) == ["COLOR1", "Col"]
    # Every corner's second colour comes back exactly (file vertices split where corners differ).
    cv_got = np.empty(len(got.loops), np.int32)
    got.loops.foreach_get("vertex_index", cv_got)
    co_got = np.empty(len(got.vertices) * 3, np.float32)
    got.vertices.foreach_get("co", co_got)
    co_got = co_got.reshape(-1, 3)

    def rows(positions, corner_vert, colours):
        r = np.hstack([positions[corner_vert], colours])
        return r[np.lexsort(np.round(r, 5).T[::-1])]

    dirt = _color_values(got, "COLOR1")
    np.testing.assert_array_equal(rows(co_got, cv_got, dirt[cv_got]), rows(co, cv, second))
    np.testing.assert_allclose(rows(co_got, cv_got, _color_values(got, "Col")[cv_got]),
                               rows(co, cv, np.clip(first, 0, 1)[cv]), atol=1e-6)
    # Exported again, it is the same DeclData colour set.
    again = export(addon, xdir / "again.x")
    assert not [w for w in again.warnings if "clipped" in w]
    model2 = mod(addon, "xfile_core").read_file(str(xdir / "again.x"))
    mesh2 = next(iter(model2.all_meshes()))
    assert [(e.usage, e.usage_index) for e in mesh2.decl_data.elements] == [(10, 1)]


def test_loose_edges_are_reported_with_their_count(addon, clean_scene, xdir):
    import bmesh

    ob = cube_object("Wired", size=2.0)
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bm.verts.ensure_lookup_table()
    first = bm.verts[0]
    a, b, c = (bm.verts.new(p) for p in ((3, 0, 0), (4, 0, 0), (5, 1, 0)))
    bm.edges.new((a, b))
    bm.edges.new((b, c))
    bm.edges.new((c, first))
    bm.to_mesh(ob.data)
    bm.free()
    result = export(addon, xdir / "wire.x")
    assert [w for w in result.warnings if "loose edges" in w] == [
        "3 loose edges (in no face) are not written, .x meshes hold only faces: 1 mesh, e.g. 'Wired'"]


def _corner_normals(ob) -> tuple[np.ndarray, np.ndarray]:
    """(evaluated corner normals, evaluated face normal of every corner), world space."""
    dg = bpy.context.evaluated_depsgraph_get()
    ob_eval = ob.evaluated_get(dg)
    me = ob_eval.to_mesh()
    try:
        cn = np.empty(len(me.loops) * 3, np.float32)
        me.corner_normals.foreach_get("vector", cn)
        fn = np.empty(len(me.polygons) * 3, np.float32)
        me.polygons.foreach_get("normal", fn)
        sizes = np.empty(len(me.polygons), np.int32)
        me.polygons.foreach_get("loop_total", sizes)
    finally:
        ob_eval.to_mesh_clear()
    return cn.reshape(-1, 3), np.repeat(fn.reshape(-1, 3), sizes, axis=0)


def _flat_skinned_box():
    arm_ob = link(bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig")))
    _bone(arm_ob, "Root", (0, 0, 0), (0, 0, 2))
    bpy.context.view_layer.objects.active = arm_ob
    bpy.ops.object.mode_set(mode="EDIT")
    tip = arm_ob.data.edit_bones.new("Tip")
    tip.head, tip.tail = (0, 0, 2), (0, 0, 4)
    tip.parent = arm_ob.data.edit_bones["Root"]
    bpy.ops.object.mode_set(mode="OBJECT")
    import bmesh

    box = link(bpy.data.objects.new("Box", bpy.data.meshes.new("Box")))
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    bmesh.ops.subdivide_edges(bm, edges=[e for e in bm.edges if abs(e.verts[0].co.z - e.verts[1].co.z) > 0.5],
                              cuts=3)
    for v in bm.verts:
        v.co.z = (v.co.z + 0.5) * 4.0
    bm.to_mesh(box.data)
    bm.free()
    box.data.polygons.foreach_set("use_smooth", np.zeros(len(box.data.polygons), bool))  # flat shaded
    co = np.empty(len(box.data.vertices) * 3, np.float32)
    box.data.vertices.foreach_get("co", co)
    z = co.reshape(-1, 3)[:, 2]
    box.vertex_groups.new(name="Root").add([int(i) for i in np.flatnonzero(z <= 2)], 1.0, "REPLACE")
    box.vertex_groups.new(name="Tip").add([int(i) for i in np.flatnonzero(z >= 2)], 1.0, "REPLACE")
    box.vertex_groups["Root"].add([int(i) for i in np.flatnonzero(np.abs(z - 2) < 1e-6)], 0.5, "REPLACE")
    box.vertex_groups["Tip"].add([int(i) for i in np.flatnonzero(np.abs(z - 2) < 1e-6)], 0.5, "REPLACE")
    box.modifiers.new("Armature", "ARMATURE").object = arm_ob
    box.parent = arm_ob
    return arm_ob, box


def test_flat_shaded_skinned_mesh_stays_flat_when_posed(addon, clean_scene, xdir):
    _flat_skinned_box()
    export(addon, xdir / "flat.x")
    for merge in (False, True):
        bpy.ops.wm.read_homefile(use_empty=True)
        opts = mod(addon, "importer.options").ImportOptions(merge_duplicates=merge)
        mod(addon, "importer").import_file(bpy.context, str(xdir / "flat.x"), opts)
        ob = next(o for o in bpy.data.objects if o.type == "MESH")
        arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
        assert not ob.data.has_custom_normals, f"merge={merge}"
        tip = arm.pose.bones["Tip"]
        tip.rotation_mode = "XYZ"
        tip.rotation_euler = (0.9, 0.3, 0.0)
        bpy.context.view_layer.update()
        cn, fn = _corner_normals(ob)
        angles = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", cn, fn), -1, 1)))
        assert angles.max() < 0.1  # float32 noise: the posed mesh is flat-shaded


def test_smooth_with_sharp_edges_uses_flags_and_keeps_the_normals(addon, clean_scene, xdir):
    import bmesh

    ob = link(bpy.data.objects.new("Can", bpy.data.meshes.new("Can")))
    bm = bmesh.new()
    bmesh.ops.create_cone(bm, cap_ends=True, segments=12, radius1=1.0, radius2=1.0, depth=2.0)
    bm.to_mesh(ob.data)
    bm.free()
    me = ob.data
    me.polygons.foreach_set("use_smooth", np.ones(len(me.polygons), bool))
    flat = np.array([p.loop_total > 4 for p in me.polygons])  # the caps flat
    me.polygons.foreach_set("use_smooth", ~flat)
    sharp = me.attributes.new("sharp_edge", "BOOLEAN", "EDGE")
    marks = np.zeros(len(me.edges), bool)
    marks[:3] = True  # some seams down the side
    sharp.data.foreach_set("value", marks)
    me.update()
    want, _ = _corner_normals(ob)
    export(addon, xdir / "can.x")
    for merge in (False, True):
        bpy.ops.wm.read_homefile(use_empty=True)
        opts = mod(addon, "importer.options").ImportOptions(merge_duplicates=merge)
        mod(addon, "importer").import_file(bpy.context, str(xdir / "can.x"), opts)
        got = bpy.data.objects["Can"]
        assert not got.data.has_custom_normals, f"merge={merge}"
        if merge:
            assert len(got.data.vertices) == 24
            cn, _ = _corner_normals(got)
            # the same corner normals, as a set (corner order follows the file)
            a = np.unique(np.round(want, 4), axis=0)
            b = np.unique(np.round(cn, 4), axis=0)
            np.testing.assert_allclose(b, a, atol=2e-4)


def test_custom_normals_stay_custom(addon, clean_scene, xdir):
    ob = cube_object("Bent", size=2.0)
    me = ob.data
    rng = np.random.default_rng(5)
    n = rng.normal(size=(len(me.loops), 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    me.normals_split_custom_set(n.astype(np.float32))
    want, _ = _corner_normals(ob)
    export(addon, xdir / "bent.x")
    _reimport(addon, xdir / "bent.x")
    got = bpy.data.objects["Bent"]
    assert got.data.has_custom_normals
    cn, _ = _corner_normals(got)
    np.testing.assert_allclose(np.unique(np.round(cn, 2), axis=0), np.unique(np.round(want, 2), axis=0),
                               atol=0.02)


def grease_pencil(name: str) -> bpy.types.Object:
    """A Grease Pencil object with one 4-point stroke: GPv2 in 4.2, GPv3 from 4.3 (5.x: the only one)."""
    if bpy.app.version >= (4, 3, 0):
        pencils = bpy.data.grease_pencils if bpy.app.version >= (5, 0, 0) else bpy.data.grease_pencils_v3
        data = pencils.new(name)
        drawing = data.layers.new("Lines").frames.new(1).drawing
        drawing.add_strokes([4])
        drawing.attributes["position"].data.foreach_set("vector", [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0])
    else:
        data = bpy.data.grease_pencils.new(name)
        stroke = data.layers.new("Lines").frames.new(1).strokes.new()
        stroke.points.add(4)
        for p, co in zip(stroke.points, ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)), strict=True):
            p.co = co
    return link(bpy.data.objects.new(name, data))


def test_grease_pencil_objects_are_named_not_dropped(addon, clean_scene, xdir):
    cube_object("Box")
    assert grease_pencil("Sketch").type in ("GPENCIL", "GREASEPENCIL")
    holder = grease_pencil("Holder")
    child = cube_object("Child", 0.2)
    child.parent = holder
    result = export(addon, xdir / "gp.x")
    model = mod(addon, "xfile_core").read_file(str(xdir / "gp.x"))
    assert sorted(f.name for f, _ in model.all_frames()) == ["Box", "Child", "Holder"]
    lines = [w for w in result.warnings if "Grease Pencil" in w]
    assert lines == [
        "1 Grease Pencil object not written (.x holds meshes, not strokes; convert them to meshes to export "
        "them), e.g. 'Sketch'",
        "1 Grease Pencil object written as an empty frame for the objects parented to it, its strokes not "
        "(.x holds meshes; convert them to meshes to export them), e.g. 'Holder'"]
    # Object Types without Other: not chosen, so nothing to say.
    result = export(addon, xdir / "gp2.x", object_types={"MESH"})
    assert not any("Grease Pencil" in w for w in result.warnings)
    bpy.data.objects.remove(bpy.data.objects["Sketch"])
    bpy.data.objects.remove(holder)
    assert not any("Grease Pencil" in w for w in export(addon, xdir / "gp3.x").warnings)


@pytest.mark.parametrize(("target", "odd"), [("D3DX", "Box.001"), ("IRRLICHT", "Box 001")])
def test_a_name_made_safe_never_takes_another_datablocks(addon, clean_scene, xdir, target, odd):
    """D3DX text changes '.', every target a space: the safe name of 'Box.001' is 'Box_001',
    which the real Box_001 holds. The valid names keep theirs; only the invalid ones change,
    to names nobody holds (objects, meshes and materials alike)."""
    from bpy_extras.node_shader_utils import PrincipledBSDFWrapper

    for k, name in enumerate((odd, "Box_001", "Box")):
        ob = cube_object(name, 0.5 + 0.25 * k)
        mat = bpy.data.materials.new(name.replace("Box", "Mat"))
        if mat.node_tree is None:
            mat.use_nodes = True
        PrincipledBSDFWrapper(mat, is_readonly=False).base_color = (0.2 * k, 0.5, 0.5)
        ob.data.materials.append(mat)
    path = xdir / "names.x"
    options = mod(addon, "exporter.targets").options_for(target, global_scale=1.0)
    result = mod(addon, "exporter").export_file(bpy.context, str(path), options)
    model = mod(addon, "xfile_core").read_file(str(path))
    size = {f.name: round(float(np.ptp(np.asarray(f.meshes[0].positions)[:, 0])), 3) for f in model.frames}
    assert size == {"Box": 1.0, "Box_001": 0.75, "Box_001_1": 0.5}
    mats = {m.name: round(float(m.face_color[0]), 2)
            for me in model.all_meshes() for m in me.material_list.materials}
    assert mats == {"Mat": 0.4, "Mat_001": 0.2, "Mat_001_1": 0.0}
    assert sorted((kind, name, out) for kind, name, out, _ in result.renamed) == [
        ("material", odd.replace("Box", "Mat"), "Mat_001_1"), ("mesh", odd, "Box_001_1"),
        ("object", odd, "Box_001_1")]
    _reimport(addon, path)
    again = mod(addon, "exporter").export_file(bpy.context, str(xdir / "again.x"), options)
    assert again.renamed == []
