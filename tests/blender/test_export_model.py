# SPDX-License-Identifier: GPL-3.0-or-later
"""The exporter's model: what a Blender scene becomes before the codec writes it.

These tests need no writer: they call ``exporter.gather_scene`` and check the model's
numbers against the Blender data (file space: x, z, y with the default axes).
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from test_export_common import cone_object, cube_object, link, mesh_object, mod, options, set_point_colors

QUAD = ([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], [(0, 1, 2, 3)])


def build(addon, path="/tmp/unused.x", **kw):
    exporter = mod(addon, "exporter")
    model, b = exporter.gather_scene(bpy.context, path, options(addon, **kw))
    return model, b


def test_quad_positions_winding_and_normals(addon, clean_scene):
    mesh_object("Quad", *QUAD)
    model, _ = build(addon)
    (frame,) = model.frames
    assert frame.name == "Quad"
    (m,) = frame.meshes
    # Blender (x, y, z) -> file (x, z, y); the mirror reverses the corner order.
    np.testing.assert_allclose(m.positions, [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)], atol=1e-6)
    assert m.faces.sizes.tolist() == [4]
    assert m.faces.indices.tolist() == [3, 2, 1, 0]
    # +z in Blender is +y in the file.
    np.testing.assert_allclose(m.normals.vectors, np.tile([0, 1, 0], (4, 1)), atol=1e-6)
    assert m.normals.faces.indices.tolist() == [3, 2, 1, 0]
    assert m.uvs is None and m.vertex_colors is None and m.material_list is None
    assert m.duplication_indices is None  # nothing was split


def test_flat_cube_splits_per_face_and_records_originals(addon, clean_scene):
    cube_object("Box")
    model, _ = build(addon)
    m = model.frames[0].meshes[0]
    # 8 vertices, 6 flat faces: each corner has its face's normal -> 24 file vertices.
    assert len(m.positions) == 24
    assert m.duplication_indices.n_original == 8
    dup = m.duplication_indices.indices
    assert dup[:8].tolist() == list(range(8))
    assert np.bincount(dup).tolist() == [3] * 8
    # every split copy sits where its original does
    np.testing.assert_allclose(m.positions, m.positions[dup], atol=0)
    # each face's four normals are equal and axis-aligned
    n = m.normals.vectors[m.normals.faces.indices].reshape(6, 4, 3)
    assert np.allclose(n, n[:, :1])
    assert np.allclose(np.abs(n[:, 0]).sum(axis=1), 1.0)


def test_smooth_cube_is_not_split(addon, clean_scene):
    ob = cube_object("Ball")
    ob.data.polygons.foreach_set("use_smooth", np.ones(6, bool))
    ob.data.update()
    model, _ = build(addon)
    m = model.frames[0].meshes[0]
    assert len(m.positions) == 8
    assert m.duplication_indices is None
    np.testing.assert_allclose(np.linalg.norm(m.normals.vectors, axis=1), 1.0, atol=1e-6)


def test_uv_seam_splits_only_seam_vertices_and_flips_v(addon, clean_scene):
    ob = mesh_object("Strip", [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0)],
                     [(0, 1, 4, 3), (1, 2, 5, 4)])
    me = ob.data
    uv = np.array([[0, 0], [0.5, 0], [0.5, 1], [0, 1],  # face 0
                   [0.6, 0], [1, 0], [1, 1], [0.6, 1]], np.float32)  # face 1: seam at x=1
    me.uv_layers.new(name="UVMap").data.foreach_set("uv", uv.ravel())
    model, _ = build(addon, export_normals=False)
    m = model.frames[0].meshes[0]
    assert len(m.positions) == 8  # 6 + the two seam vertices copied
    assert sorted(m.duplication_indices.indices[6:].tolist()) == [1, 4]
    # per corner, the file UV is (u, 1 - v) of the Blender corner (winding reversed)
    corner_uv = m.uvs[m.faces.indices]
    expect = uv.reshape(2, 4, 2)[:, ::-1].reshape(-1, 2).astype(np.float64)
    expect[:, 1] = 1 - expect[:, 1]
    np.testing.assert_allclose(corner_uv, expect, atol=1e-7)


def test_ngons_kept_or_triangulated(addon, clean_scene):
    cone_object("Cone", segments=7)
    model, _ = build(addon)
    sizes = sorted(model.frames[0].meshes[0].faces.sizes.tolist())
    assert sizes == [4] * 7 + [7] * 2  # 7 side quads, two 7-gon caps
    model, _ = build(addon, triangulate=True)
    m = model.frames[0].meshes[0]
    assert set(m.faces.sizes.tolist()) == {3}
    assert len(m.faces) == 7 * 2 + 2 * 5


def test_material_slots_and_indices(addon, clean_scene):
    ob = cube_object("Dice")
    a, b = bpy.data.materials.new("Red"), bpy.data.materials.new("Blue")
    ob.data.materials.append(a)
    ob.data.materials.append(b)
    ob.data.materials.append(None)  # an empty slot: a white default material
    idx = np.array([0, 1, 2, 1, 0, 5], np.int32)  # 5 is beyond the slots: Blender draws the last
    ob.data.polygons.foreach_set("material_index", idx)
    ob.data.update()
    model, _ = build(addon)
    ml = model.frames[0].meshes[0].material_list
    assert ml.n_materials == 3
    assert [m.name for m in ml.materials] == ["Red", "Blue", "DefaultMaterial"]
    assert ml.face_indexes.tolist() == [0, 1, 2, 1, 0, 2]
    model, _ = build(addon, export_materials=False)
    assert model.frames[0].meshes[0].material_list is None


def test_point_colors_follow_their_vertex(addon, clean_scene):
    ob = cube_object("Tinted")
    col = set_point_colors(ob.data)
    model, _ = build(addon)
    m = model.frames[0].meshes[0]
    vc = m.vertex_colors
    assert vc.indices.tolist() == list(range(len(m.positions)))
    np.testing.assert_allclose(vc.colors, col[m.duplication_indices.indices], atol=1e-6)
    model, _ = build(addon, export_colors=False)
    assert model.frames[0].meshes[0].vertex_colors is None


def test_hierarchy_matrices_relative_to_parent(addon, clean_scene):
    root = link(bpy.data.objects.new("Root", None))
    root.location = (1, 2, 3)
    child = cube_object("Child")
    child.parent = root
    child.location = (0, 0, 4)
    child.rotation_euler = (0.0, 0.0, np.pi / 2)
    model, _ = build(addon, global_scale=2.0)
    (top,) = model.frames
    assert top.name == "Root" and top.meshes == []
    assert [c.name for c in top.children] == ["Child"]
    np.testing.assert_allclose(top.matrix[3], [2, 6, 4, 1], atol=1e-6)  # scaled, (x, z, y)
    cm = top.children[0].matrix
    np.testing.assert_allclose(cm[3], [0, 8, 0, 1], atol=1e-6)
    # world = local . parent_world (row vectors); rotation part stays orthonormal (no scale)
    np.testing.assert_allclose(cm[:3, :3] @ cm[:3, :3].T, np.eye(3), atol=1e-6)
    # positions carry the global scale: a 2-unit cube becomes 4 units wide
    p = top.children[0].meshes[0].positions
    np.testing.assert_allclose(p.max(axis=0) - p.min(axis=0), [4, 4, 4], atol=1e-6)


def test_shared_mesh_is_one_model_mesh(addon, clean_scene):
    a = cube_object("A", data_name="Shared")
    b = link(bpy.data.objects.new("B", a.data))
    b.location = (5, 0, 0)
    c = link(bpy.data.objects.new("C", a.data))
    c.modifiers.new("Bevel", "BEVEL")
    model, _ = build(addon, instance_meshes=True)
    frames = {f.name: f for f, _ in model.all_frames()}
    assert frames["A"].meshes[0] is frames["B"].meshes[0]
    assert frames["C"].meshes[0] is not frames["A"].meshes[0]  # evaluated with its modifier
    assert len(frames["C"].meshes[0].faces) > 6
    assert frames["A"].meshes[0].name == "Shared"
    model, _ = build(addon, apply_modifiers=False, instance_meshes=True)
    frames = {f.name: f for f, _ in model.all_frames()}
    assert frames["C"].meshes[0] is frames["A"].meshes[0]
    model, _ = build(addon)  # the default: a copy per object
    frames = {f.name: f for f, _ in model.all_frames()}
    assert frames["A"].meshes[0] is not frames["B"].meshes[0]
    assert frames["B"].meshes[0].name != "Shared" and len(frames["B"].meshes[0].faces) == 6


def test_selection_visible_and_collection_filters(addon, clean_scene):
    a, b, c = cube_object("A"), cube_object("B"), cube_object("C")
    col = bpy.data.collections.new("Props")
    bpy.context.scene.collection.children.link(col)
    col.objects.link(c)
    bpy.context.view_layer.update()
    a.select_set(True)
    b.select_set(False)
    c.select_set(False)
    b.hide_set(True)
    names = lambda model: sorted(f.name for f, _ in model.all_frames())  # noqa: E731
    assert names(build(addon)[0]) == ["A", "B", "C"]
    assert names(build(addon, selection_only=True)[0]) == ["A"]
    assert names(build(addon, visible_only=True)[0]) == ["A", "C"]
    assert names(build(addon, collection="Props")[0]) == ["C"]
    xfile_error = mod(addon, "xfile_core.errors").XFileError
    with pytest.raises(xfile_error, match="no collection named 'Nope'"):
        build(addon, collection="Nope")


def test_child_of_unexported_parent_keeps_its_world(addon, clean_scene):
    cam = link(bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam")))
    cam.location = (0, 0, 10)
    lamp = link(bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT")))
    lamp.location = (3, 3, 3)
    child = cube_object("Held")
    child.parent = cam
    child.location = (1, 0, 0)
    cam.select_set(False)
    child.select_set(True)
    model, _ = build(addon, selection_only=True)
    (top,) = model.frames
    assert top.name == "Held"
    np.testing.assert_allclose(top.matrix[3], [1, 10, 0, 1], atol=1e-6)  # world (1, 0, 10)
    model, _ = build(addon)
    assert sorted(f.name for f, _ in model.all_frames()) == ["Cam", "Held"]  # the light is not kept


def test_names_made_safe_once_with_one_warning(addon, clean_scene):
    cube_object("Crate.001", data_name="3d mesh")
    cube_object("Crate 001")
    model, b = build(addon)
    names = sorted(f.name for f, _ in model.all_frames())
    assert names == ["Crate_001", "Crate_001_1"]
    assert model.frames[0].meshes[0].name == "3d_mesh" or model.frames[1].meshes[0].name == "3d_mesh"
    renamed = b.warn.renames
    space = "has a space, which ends a name in .x text"
    dot = "has '.', which D3DX (Wine's d3dxof) reads in no text name"
    # frames are made in name order: ' ' sorts before '.'
    assert ("object", "Crate 001", "Crate_001", space) in renamed
    assert ("object", "Crate.001", "Crate_001_1", dot) in renamed
    assert ("mesh", "3d mesh", "3d_mesh", space) in renamed
    assert ("mesh", "Crate 001", "Crate_001", space) in renamed
    assert len(renamed) == 4
    assert list(b.warn) == ["4 names changed to valid, unique .x identifiers (2 objects, 2 meshes), "
                            f"e.g. object 'Crate 001' written as 'Crate_001' (it {space})"]


def test_scene_is_left_unchanged(addon, clean_scene):
    ob = cube_object("Keep")
    mod_ = ob.modifiers.new("Sub", "SUBSURF")
    mod_.show_viewport = True
    mod_.show_render = False
    before = (len(bpy.data.meshes), len(bpy.data.objects), len(bpy.data.materials), ob.mode,
              [(m.name, m.show_viewport, m.show_render) for m in ob.modifiers], len(ob.data.vertices))
    model, _ = build(addon)
    assert len(model.frames[0].meshes[0].faces) == 24  # subdivided once
    after = (len(bpy.data.meshes), len(bpy.data.objects), len(bpy.data.materials), ob.mode,
             [(m.name, m.show_viewport, m.show_render) for m in ob.modifiers], len(ob.data.vertices))
    assert before == after


def test_extra_uv_maps_and_point_sets_go_to_decl_data(addon, clean_scene):
    ob = mesh_object("Sky", *QUAD)
    me = ob.data
    me.uv_layers.new(name="UVMap")
    second = np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8]], np.float32)
    me.uv_layers.new(name="TEXCOORD3").data.foreach_set("uv", second.ravel())
    cube = np.arange(12, dtype=np.float32).reshape(4, 3) / 10
    me.attributes.new("TEXCOORD1", "FLOAT_VECTOR", "POINT").data.foreach_set("vector", cube.ravel())
    model, _ = build(addon)
    m = model.frames[0].meshes[0]
    d = m.decl_data
    assert [(e.type, e.usage, e.usage_index) for e in d.elements] == [(1, 5, 3), (2, 5, 1)]
    table = d.data.view(np.float32).reshape(len(m.positions), 5)
    order = m.duplication_indices.indices if m.duplication_indices else np.arange(4)
    # UV set 3: per file vertex, v flipped; the cube-map set: the point values as they are
    corner_uv = table[m.faces.indices, :2]
    expect = second[::-1].copy()
    expect[:, 1] = 1 - expect[:, 1]
    np.testing.assert_allclose(corner_uv, expect, atol=1e-7)
    np.testing.assert_allclose(table[:, 2:], cube[order], atol=0)
