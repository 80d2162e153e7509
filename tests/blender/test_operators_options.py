# SPDX-License-Identifier: GPL-3.0-or-later
"""The options Blender users know from FBX/glTF/OBJ, through the real operators."""

from __future__ import annotations

import shutil

import bpy
import numpy as np
import pytest
from test_export_common import cube_object, mod, principled

pytestmark = pytest.mark.needs_exporter


def read(addon, path):
    return mod(addon, "xfile_core").read_file(str(path))


def frame_names(addon, path) -> list[str]:
    return sorted(f.name for f, _ in read(addon, path).all_frames())


def export(path, **kw) -> set:
    return bpy.ops.export_scene.directx_x(filepath=str(path), **kw)


def test_limit_to_active_collection(addon, clean_scene, xdir):
    cube_object("Outside")
    col = bpy.data.collections.new("Props")
    clean_scene.collection.children.link(col)
    inner = bpy.data.collections.new("Inner")
    col.children.link(inner)
    for name, where in (("Crate", col), ("Barrel", inner)):
        ob = cube_object(name)
        clean_scene.collection.objects.unlink(ob)
        where.objects.link(ob)
    view_layer = bpy.context.view_layer
    view_layer.active_layer_collection = view_layer.layer_collection.children["Props"]
    assert export(xdir / "a.x", use_active_collection=True) == {'FINISHED'}
    assert frame_names(addon, xdir / "a.x") == ["Barrel", "Crate"]  # children collections included
    assert export(xdir / "all.x") == {'FINISHED'}
    assert frame_names(addon, xdir / "all.x") == ["Barrel", "Crate", "Outside"]


def test_object_types(addon, clean_scene, xdir):
    empty = bpy.data.objects.new("Holder", None)
    clean_scene.collection.objects.link(empty)
    box = cube_object("Box")
    box.parent = empty
    empty.location = (0.0, 0.0, 5.0)
    curve = bpy.data.objects.new("Path", bpy.data.curves.new("PathCurve", "CURVE"))
    clean_scene.collection.objects.link(curve)
    bpy.context.view_layer.update()
    assert export(xdir / "mesh.x", object_types={'MESH'}) == {'FINISHED'}
    scene = read(addon, xdir / "mesh.x")
    (top,) = scene.frames
    assert top.name == "Box"  # hangs at the top level without its empty, at its world place
    np.testing.assert_allclose(top.matrix[3, :3], [0.0, 5.0, 0.0], atol=1e-6)
    assert export(xdir / "empties.x", object_types={'EMPTY', 'MESH'}) == {'FINISHED'}
    assert frame_names(addon, xdir / "empties.x") == ["Box", "Holder"]
    prop = bpy.ops.export_scene.directx_x.get_rna_type().properties["object_types"]
    assert set(prop.default_flag) == {"EMPTY", "CAMERA", "LIGHT", "ARMATURE", "MESH", "OTHER"}


def _rig(scene) -> tuple[bpy.types.Object, bpy.types.Object]:
    """root (no deform) > spine (deforms) > ctrl (no deform), and MCH (no deform) beside root;
    a mesh skinned to spine, and a prop parented to the ctrl bone."""
    arm = bpy.data.armatures.new("Rig")
    rig = bpy.data.objects.new("Rig", arm)
    scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    bones = {}
    for name, head, tail, parent, deform in (("root", (0, 0, 0), (0, 0, 1), None, False),
                                             ("spine", (0, 0, 1), (0, 0, 2), "root", True),
                                             ("ctrl", (0, 0, 2), (0, 0, 3), "spine", False),
                                             ("MCH", (1, 0, 0), (1, 0, 1), None, False)):
        b = arm.edit_bones.new(name)
        b.head, b.tail, b.use_deform = head, tail, deform
        if parent:
            b.parent = bones[parent]
        bones[name] = b
    bpy.ops.object.mode_set(mode='OBJECT')
    body = cube_object("Body", size=0.5)
    body.parent = rig
    body.modifiers.new("Armature", "ARMATURE").object = rig
    group = body.vertex_groups.new(name="spine")
    group.add(list(range(len(body.data.vertices))), 1.0, "REPLACE")
    prop = cube_object("Prop", size=0.2)
    prop.parent, prop.parent_type, prop.parent_bone = rig, "BONE", "ctrl"
    bpy.context.view_layer.update()
    return rig, prop


def test_only_deform_bones(addon, clean_scene, xdir):
    _rig(clean_scene)
    assert export(xdir / "all.x") == {'FINISHED'}
    assert frame_names(addon, xdir / "all.x") == ["Body", "MCH", "Prop", "ctrl", "root", "spine"]
    assert export(xdir / "deform.x", deform_bones_only=True) == {'FINISHED'}
    scene = read(addon, xdir / "deform.x")
    frames = {f.name: parent for f, parent in scene.all_frames()}
    # spine deforms; root stays as its parent; ctrl and MCH go; Prop hangs below the nearest kept bone.
    assert sorted(frames) == ["Body", "Prop", "root", "spine"]
    assert frames["spine"].name == "root" and frames["Prop"].name == "spine"
    (mesh,) = next(f for f, _ in scene.all_frames() if f.name == "Body").meshes
    assert [sw.bone for sw in mesh.skin_weights] == ["spine"]
    # Prop stays where it is in the world: compare the world translation of both files.
    def prop_world(path):
        worlds = {}
        for f, parent in read(addon, path).all_frames():
            worlds[f.name] = f.matrix @ (worlds[parent.name] if parent is not None else np.eye(4))
        return worlds["Prop"]
    np.testing.assert_allclose(prop_world(xdir / "deform.x"), prop_world(xdir / "all.x"), atol=1e-5)


def _textured_cube(image_path, xdir) -> None:
    img = bpy.data.images.new(image_path.stem, 2, 2)
    img.filepath_raw = str(image_path)
    img.file_format = "PNG"
    image_path.parent.mkdir(parents=True, exist_ok=True)
    img.save()
    ob = cube_object("Box")
    ob.data.uv_layers.new(name="UVMap")
    ob.data.materials.append(principled("Painted", image=img))


def _texture(addon, path) -> str:
    (mesh,) = read(addon, path).all_meshes()
    return mesh.material_list.materials[0].texture_filename


@pytest.mark.parametrize(("mode", "inside", "outside"), [
    ("AUTO", "tex/inside.png", "../images/outside.png"),
    ("RELATIVE", "tex/inside.png", "../images/outside.png"),
    ("ABSOLUTE", "{abs}", "{abs}"),
    ("STRIP", "inside.png", "outside.png"),
])
def test_path_mode(addon, clean_scene, xdir, mode, inside, outside):
    out = xdir / "out"
    for image, expect in ((out / "tex" / "inside.png", inside), (xdir / "images" / "outside.png", outside)):
        bpy.ops.wm.read_homefile(use_empty=True)
        _textured_cube(image, xdir)
        out.mkdir(exist_ok=True)
        assert export(out / "a.x", path_mode=mode) == {'FINISHED'}
        assert _texture(addon, out / "a.x") == expect.format(abs=str(image).replace("\\", "/"))


def test_path_mode_copy(addon, clean_scene, xdir):
    _textured_cube(xdir / "images" / "outside.png", xdir)
    out = xdir / "out"
    out.mkdir()
    assert export(out / "a.x", path_mode="COPY") == {'FINISHED'}
    assert _texture(addon, out / "a.x") == "outside.png"
    assert (out / "outside.png").read_bytes() == (xdir / "images" / "outside.png").read_bytes()


def test_panels_draw_every_option_once_and_the_collection_exporter_fewer(addon):
    ops = addon.ui.operators
    props = bpy.ops.export_scene.directx_x.get_rna_type().properties
    visible = {p.identifier for p in props if not p.is_hidden and p.identifier != "rna_type"}
    # filepath and check_existing belong to the file browser itself.
    visible -= {"filepath", "check_existing"}
    browser = [n for _, names in ops.export_panels(True) for n in names] + list(ops.EXPORT_TOP)
    assert sorted(browser) == sorted(visible)
    assert len(browser) == len(set(browser))
    assert ops.EXPORT_TOP == ("format", "float_size")  # the Format choice at the top
    collection = {n for _, names in ops.export_panels(False) for n in names}
    assert collection == set(browser) - {"format", "float_size", "selection_only", "visible_only",
                                         "use_active_collection", "collection"}
    assert "object_types" in collection and "path_mode" in collection
    # Outside a file browser (a Collection Exporter, or no window at all) the short list is drawn.
    assert ops.is_file_browser(bpy.context) is False


@pytest.mark.parametrize("op", ["import_scene", "export_scene"])
def test_forward_and_up_tooltips_say_the_file_is_mirrored_first(addon, op):
    props = getattr(bpy.ops, op).directx_x.get_rna_type().properties
    for name in ("axis_forward", "axis_up"):
        text = props[name].description
        assert "left-handed" in text and "mirrored first" in text
    # Still the orientation helper's choice of axes.
    assert props["axis_forward"].default == "-Z" and props["axis_up"].default == "Y"


def test_collection_exporter_creates_a_missing_folder(addon, clean_scene, xdir):
    col = bpy.data.collections.new("Props")
    clean_scene.collection.children.link(col)
    ob = cube_object("Crate")
    clean_scene.collection.objects.unlink(ob)
    col.objects.link(ob)
    path = xdir / "new" / "folder" / "props.x"
    with bpy.context.temp_override(collection=col):
        bpy.ops.collection.exporter_add(name="IO_FH_directx_x")
        col.exporters[0].export_properties.filepath = str(path)
        assert bpy.ops.collection.exporter_export(index=0) == {'FINISHED'}
    assert frame_names(addon, path) == ["Crate"]


@pytest.mark.needs_importer
def test_import_into_a_new_collection_named_after_the_file(addon, clean_scene, sample_x, xdir):
    src = xdir / "crate.x"
    shutil.copy(sample_x, src)
    shutil.copy(sample_x.parent / "checker.bmp", xdir / "checker.bmp")
    for _ in range(2):
        assert bpy.ops.import_scene.directx_x(filepath=str(src), new_collection=True) == {'FINISHED'}
    names = [c.name for c in clean_scene.collection.children]
    assert names == ["crate", "crate.001"]
    first, second = clean_scene.collection.children
    kinds = sorted(o.type for o in first.objects)
    assert 'MESH' in kinds and kinds == sorted(o.type for o in second.objects)
    assert not [o for o in clean_scene.collection.objects]  # nothing in the scene collection itself
    # Off (the default) imports into the active collection, as before.
    assert bpy.ops.import_scene.directx_x(filepath=str(src)) == {'FINISHED'}
    assert len(clean_scene.collection.children) == 2
    assert sorted(o.type for o in clean_scene.collection.objects) == kinds
