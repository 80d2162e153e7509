# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad states: faceless meshes, no materials, missing images, bad names, bad paths, failed writes."""

from __future__ import annotations

import os
import shutil
import subprocess

import bpy
import numpy as np
import pytest
from test_export_common import (
    cube_object,
    export,
    link,
    mesh_object,
    mod,
    principled,
    set_point_colors,
    set_uvs,
)


def xfile_error(addon):
    return mod(addon, "xfile_core.errors").XFileError


def read(addon, path):
    return mod(addon, "xfile_core").read_file(str(path))


def test_mesh_without_faces_becomes_a_frame(addon, clean_scene, xdir):
    mesh_object("Points", [(0, 0, 0), (1, 0, 0)], [])
    link(bpy.data.objects.new("Nothing", bpy.data.meshes.new("Nothing")))
    cube_object("Box")
    path = xdir / "faceless.x"
    result = export(addon, path)
    assert result.warnings == [
        "object 'Nothing': its mesh has no faces; written as a frame without a mesh",
        "object 'Points': its mesh has no faces; written as a frame without a mesh",
    ]
    frames = {f.name: f for f, _ in read(addon, path).all_frames()}
    assert sorted(frames) == ["Box", "Nothing", "Points"]
    assert frames["Points"].meshes == [] and frames["Nothing"].meshes == []
    assert len(frames["Box"].meshes[0].faces) == 6


def test_object_without_materials_has_no_material_list(addon, clean_scene, xdir):
    cube_object("Plain")
    path = xdir / "plain.x"
    assert export(addon, path, format="bin").warnings == []
    (m,) = read(addon, path).all_meshes()
    assert m.material_list is None
    if shutil.which("assimp"):
        out = subprocess.run(["assimp", "info", str(path), "-r"], capture_output=True, text=True)
        assert out.returncode == 0
        assert "Meshes:             1" in out.stdout


def test_missing_image_is_named_in_a_warning(addon, clean_scene, xdir):
    ob = cube_object("Box")
    img = bpy.data.images.new("ghost", 2, 2)
    img.source = "FILE"
    img.filepath = str(xdir / "maps" / "ghost.png")
    ob.data.materials.append(principled("Haunted", image=img))
    path = xdir / "ghost.x"
    result = export(addon, path)
    missing = xdir / "maps" / "ghost.png"
    assert result.warnings == [
        f"material 'Haunted': image file '{missing}' is missing; its name is written anyway"]
    (m,) = read(addon, path).all_meshes()
    assert m.material_list.materials[0].texture_filename == "maps/ghost.png"


def test_missing_image_keeps_the_imported_texture_name(addon, clean_scene, xdir):
    ob = cube_object("Box")
    img = bpy.data.images.new("ghost", 2, 2)
    img.source = "FILE"
    img.filepath = "/nowhere/ghost.bmp"
    mat = principled("Old", image=img)
    mat["x_texture_filename"] = "textures\\ghost.bmp"  # what the importer kept from the file
    ob.data.materials.append(mat)
    path = xdir / "kept.x"
    result = export(addon, path, path_mode="COPY")
    assert len(result.warnings) == 1 and "'/nowhere/ghost.bmp' is missing" in result.warnings[0]
    (m,) = read(addon, path).all_meshes()
    assert m.material_list.materials[0].texture_filename == "textures\\ghost.bmp"
    assert sorted(os.listdir(xdir)) == ["kept.x"]  # nothing to copy, nothing copied


def test_generated_image_has_no_texture_filename(addon, clean_scene, xdir):
    ob = cube_object("Box")
    ob.data.materials.append(principled("Painted", image=bpy.data.images.new("paint", 2, 2)))
    path = xdir / "gen.x"
    result = export(addon, path)
    assert result.warnings == ["material 'Painted': image 'paint' has no file; no texture written"]
    (m,) = read(addon, path).all_meshes()
    assert m.material_list.materials[0].texture_filename is None


def test_invalid_names_are_made_valid_and_reimport(addon, clean_scene, xdir):
    a = cube_object("Würfel.001", data_name="mesh-1")
    b = cube_object("2nd box")
    b.parent = a
    a.data.materials.append(principled("Mat.Red"))
    path = xdir / "names.x"
    result = export(addon, path)
    dot = "has '.', which D3DX (Wine's d3dxof) reads in no text name"
    space = "has a space, which ends a name in .x text"
    # '-' and a leading digit are read by every reader: 'mesh-1' and '2nd...' stay.
    assert sorted(result.renamed) == sorted([
        ("object", "Würfel.001", "Würfel_001", dot),
        ("object", "2nd box", "2nd_box", space),
        ("mesh", "2nd box", "2nd_box", space),
        ("material", "Mat.Red", "Mat_Red", dot),
    ])
    # One warning sums them up, with the reason of its example.
    (line,) = result.warnings
    kind, name, out, why = result.renamed[0]
    assert line == (f"4 names changed to valid, unique .x identifiers (2 objects, 1 material, 1 mesh), "
                    f"e.g. {kind} '{name}' written as '{out}' (it {why})")
    bpy.ops.wm.read_homefile(use_empty=True)
    mod(addon, "importer").import_file(bpy.context, str(path))
    assert bpy.data.objects["2nd_box"].parent.name == "Würfel_001"
    assert bpy.data.objects["Würfel_001"].data.name == "mesh-1"
    assert "Mat_Red" in bpy.data.materials


def test_missing_folder_is_a_clear_error_and_writes_nothing(addon, clean_scene, xdir):
    cube_object("Box")
    target = xdir / "no" / "such" / "dir" / "out.x"
    with pytest.raises(xfile_error(addon), match=r"the folder '.*no/such/dir' does not exist"):
        export(addon, target)
    assert not (xdir / "no").exists()


def test_bad_encoding_and_float_size(addon, clean_scene, xdir):
    cube_object("Box")
    with pytest.raises(xfile_error(addon), match="unknown encoding 'zip'"):
        export(addon, xdir / "a.x", format="zip")
    with pytest.raises(xfile_error(addon), match="float size must be 32 or 64, not 16"):
        export(addon, xdir / "a.x", float_size=16)
    assert os.listdir(xdir) == []


def test_failed_write_leaves_the_existing_file_untouched(addon, clean_scene, xdir):
    ob = cube_object("Box")
    path = xdir / "keep.x"
    path.write_bytes(b"precious")
    co = np.zeros(len(ob.data.vertices) * 3, np.float32)
    ob.data.vertices.foreach_get("co", co)
    co[0] = np.nan  # .x readers cannot read NaN: the codec refuses to write it
    ob.data.vertices.foreach_set("co", co)
    ob.data.update()
    with pytest.raises(xfile_error(addon), match="NaN"):
        export(addon, path)
    assert path.read_bytes() == b"precious"
    assert os.listdir(xdir) == ["keep.x"]  # no temporary file left behind


def test_empty_scene_warns_and_writes_a_valid_file(addon, clean_scene, xdir):
    path = xdir / "empty.x"
    result = export(addon, path)
    assert result.warnings == ["nothing to export: no objects match the options; the file holds no frames"]
    assert read(addon, path).frames == []


def test_edit_mode_exports_the_edit_and_stays_in_edit_mode(addon, clean_scene, xdir):
    import bmesh

    ob = cube_object("Edited")
    uv = set_uvs(ob.data)
    col = set_point_colors(ob.data)
    ob.data.materials.append(principled("A"))
    ob.data.materials.append(principled("B"))
    ob.data.polygons.foreach_set("material_index", np.array([0, 1, 1, 1, 1, 1], np.int32))
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode="EDIT")
    bm = bmesh.from_edit_mesh(ob.data)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[0]], context="FACES_ONLY")
    bmesh.update_edit_mesh(ob.data)
    path = xdir / "edit.x"
    export(addon, path)
    assert ob.mode == "EDIT"
    bpy.ops.object.mode_set(mode="OBJECT")
    (m,) = read(addon, path).all_meshes()
    assert len(m.faces) == 5
    # UVs, colours and material indices come through the edit-mode fallbacks too
    u = m.uvs[m.faces.indices].copy()
    u[:, 1] = 1 - u[:, 1]
    # every exported corner UV is one of the cube's (text keeps 6 decimals)
    dist = np.abs(u[:, None, :] - uv[None, :, :]).max(axis=2).min(axis=1)
    assert len(u) == 20 and dist.max() < 2e-6
    cdist = np.abs(m.vertex_colors.colors[:, None, :] - col[None, :, :]).max(axis=2).min(axis=1)
    assert cdist.max() < 2e-6
    assert m.material_list.face_indexes.tolist() == [1] * 5


def test_curve_and_metaball_objects_are_exported_as_their_meshes(addon, clean_scene, xdir):
    cu = bpy.data.curves.new("Ring", "CURVE")
    cu.dimensions = "3D"
    cu.bevel_depth = 0.1
    spline = cu.splines.new("POLY")
    spline.points.add(3)
    for p, xy in zip(spline.points, [(0, 0), (1, 0), (1, 1), (0, 1)], strict=True):
        p.co = (xy[0], xy[1], 0.0, 1.0)
    spline.use_cyclic_u = True
    link(bpy.data.objects.new("Ring", cu))
    mb = bpy.data.metaballs.new("Blob")
    mb.elements.new()
    link(bpy.data.objects.new("Blob", mb))
    path = xdir / "curve.x"
    for apply in (True, False):  # curves and metaballs have geometry only once evaluated
        result = export(addon, path, apply_modifiers=apply)
        assert result.meshes == 2 and result.faces > 0 and result.warnings == []
    assert len(bpy.data.meshes) == 0  # the temporary meshes are gone


def test_copied_images_with_one_name_do_not_collide(addon, clean_scene, xdir):
    from test_export_roundtrip import make_image

    (xdir / "a").mkdir()
    (xdir / "b").mkdir()
    red = make_image(xdir / "a" / "skin.png", (1.0, 0.0, 0.0, 1.0))
    blue = make_image(xdir / "b" / "skin.png", (0.0, 0.0, 1.0, 1.0))
    ob = cube_object("Box")
    ob.data.materials.append(principled("Red", image=red))
    ob.data.materials.append(principled("Blue", image=blue))
    out = xdir / "out"
    out.mkdir()
    export(addon, out / "two.x", path_mode="COPY")
    (m,) = read(addon, out / "two.x").all_meshes()
    assert [mt.texture_filename for mt in m.material_list.materials] == ["skin.png", "skin_1.png"]
    assert (out / "skin.png").read_bytes() == (xdir / "a" / "skin.png").read_bytes()
    assert (out / "skin_1.png").read_bytes() == (xdir / "b" / "skin.png").read_bytes()


def test_packed_image_without_a_file(addon, clean_scene, xdir):
    from test_export_roundtrip import make_image

    src = make_image(xdir / "paint.png", (0.0, 1.0, 0.0, 1.0))
    src.pack()
    src.filepath_raw = ""  # as glTF's importer leaves embedded images
    (xdir / "paint.png").unlink()
    ob = cube_object("Box")
    ob.data.materials.append(principled("Painted", image=src))
    out = xdir / "out"
    out.mkdir()
    result = export(addon, out / "a.x")
    assert result.warnings == ["material 'Painted': image 'paint' is packed into the .blend and not on disk; "
                               "set Path Mode to Copy to write it beside the .x file"]
    assert os.listdir(out) == ["a.x"]
    result = export(addon, out / "b.x", path_mode="COPY")
    assert result.warnings == []
    (m,) = read(addon, out / "b.x").all_meshes()
    assert m.material_list.materials[0].texture_filename == "paint.png"
    assert (out / "paint.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_copy_images_keeps_an_identical_file_and_never_replaces_another(addon, clean_scene, xdir):
    from test_export_roundtrip import make_image

    (xdir / "src").mkdir()
    red = make_image(xdir / "src" / "skin.png", (1.0, 0.0, 0.0, 1.0))
    ob = cube_object("Box")
    ob.data.materials.append(principled("Red", image=red))
    out = xdir / "out"
    out.mkdir()
    assert export(addon, out / "a.x", path_mode="COPY").warnings == []
    first = (out / "skin.png").stat()
    assert export(addon, out / "a.x", path_mode="COPY").warnings == []  # same bytes: left alone
    assert (out / "skin.png").stat().st_mtime_ns == first.st_mtime_ns
    (out / "skin.png").write_bytes(b"someone else's texture")
    result = export(addon, out / "a.x", path_mode="COPY")
    assert result.warnings == [f"material 'Red': '{out / 'skin.png'}' is another file or an output, and is "
                               f"kept; the image '{xdir / 'src' / 'skin.png'}' is copied as 'skin_1.png'"]
    assert (out / "skin.png").read_bytes() == b"someone else's texture"
    assert (out / "skin_1.png").read_bytes() == (xdir / "src" / "skin.png").read_bytes()
    (m,) = read(addon, out / "a.x").all_meshes()
    assert m.material_list.materials[0].texture_filename == "skin_1.png"
    assert sorted(os.listdir(out)) == ["a.x", "skin.png", "skin_1.png"]  # no temporary file left behind
    assert oct((out / "skin_1.png").stat().st_mode & 0o777) != oct(0o600)


def test_a_copied_image_never_replaces_the_export_itself(addon, clean_scene, xdir):
    """A texture file named like the output (``tex/c.x``, a PNG) is copied under another name."""
    from test_export_roundtrip import make_image

    (xdir / "tex").mkdir()
    png = make_image(xdir / "tex" / "skin.png", (1.0, 0.0, 0.0, 1.0))
    os.rename(xdir / "tex" / "skin.png", xdir / "tex" / "c.x")
    png.filepath = str(xdir / "tex" / "c.x")
    png.reload()
    assert tuple(png.size) == (4, 4)
    cube_object("Box").data.materials.append(principled("Red", image=png))
    out = xdir / "out"
    out.mkdir()
    result = bpy.ops.export_scene.directx_x(filepath=str(out / "c.x"), path_mode="COPY")
    assert result == {"FINISHED"}
    assert (out / "c.x").read_bytes()[:4] == b"xof "
    assert (out / "c_1.x").read_bytes() == (xdir / "tex" / "c.x").read_bytes()
    (m,) = read(addon, out / "c.x").all_meshes()
    assert m.material_list.materials[0].texture_filename == "c_1.x"
