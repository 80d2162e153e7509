# SPDX-License-Identifier: GPL-3.0-or-later
"""File > Export > DirectX through the real operator (and Blender's Collection Exporters)."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from test_export_common import cube_object, mod


def frame_names(addon, path) -> list[str]:
    return sorted(f.name for f, _ in mod(addon, "xfile_core").read_file(str(path)).all_frames())


def test_operator_exports_selection_in_binary(addon, clean_scene, xdir):
    a, b = cube_object("Keep"), cube_object("Skip")
    bpy.context.view_layer.update()
    a.select_set(True)
    b.select_set(False)
    path = xdir / "op.x"
    assert bpy.ops.export_scene.directx_x(filepath=str(path), format="bin", float_size="64",
                                          selection_only=True) == {"FINISHED"}
    assert path.read_bytes()[:16] == b"xof 0303bin 0064"
    assert frame_names(addon, path) == ["Keep"]


def test_operator_axes_and_scale_reach_the_exporter(addon, clean_scene, xdir):
    ob = cube_object("Box")
    ob.location = (1.0, 2.0, 3.0)
    path = xdir / "axes.x"
    bpy.ops.export_scene.directx_x(filepath=str(path), axis_forward="Y", axis_up="Z", global_scale=10.0)
    (frame,) = mod(addon, "xfile_core").read_file(str(path)).frames
    # the inverse of the importer's conversion for the same axes, translation scaled
    conv = mod(addon, "common.axes").conversion("Y", "Z")
    np.testing.assert_allclose(frame.matrix[3, :3], (np.linalg.inv(conv) @ [10.0, 20.0, 30.0]), atol=1e-4)


def test_operator_reports_a_missing_folder_and_writes_nothing(addon, clean_scene, xdir):
    cube_object("Box")
    target = xdir / "missing" / "out.x"
    with pytest.raises(RuntimeError, match="does not exist"):
        bpy.ops.export_scene.directx_x(filepath=str(target))
    assert not (xdir / "missing").exists()


def test_collection_exporter(addon, clean_scene, xdir):
    cube_object("Outside")
    col = bpy.data.collections.new("Props")
    bpy.context.scene.collection.children.link(col)
    inside = cube_object("Inside")
    bpy.context.scene.collection.objects.unlink(inside)
    col.objects.link(inside)
    bpy.context.view_layer.update()
    path = xdir / "props.x"
    with bpy.context.temp_override(collection=col):
        bpy.ops.collection.exporter_add(name="IO_FH_directx_x")
        col.exporters[0].export_properties.filepath = str(path)
        bpy.ops.collection.exporter_export(index=0)
    assert frame_names(addon, path) == ["Inside"]


def test_instance_meshes_says_assimp_tools_need_it_off(addon, clean_scene, xdir):
    props = bpy.ops.export_scene.directx_x.get_rna_type().properties
    prop = props["instance_meshes"]
    assert prop.default is False  # a copy per object: no reader but ours and D3DX's mesh loader reads refs
    assert "Assimp" in prop.description and "OFF" in prop.description
    # The property reaches the exporter: off (the default) writes a copy per object, on one reference.
    a = cube_object("A", data_name="Shared")
    b = bpy.data.objects.new("B", a.data)
    bpy.context.scene.collection.objects.link(b)
    path = xdir / "copies.x"
    assert bpy.ops.export_scene.directx_x(filepath=str(path)) == {"FINISHED"}
    assert len(mod(addon, "xfile_core").read_file(str(path)).all_meshes()) == 2
    assert bpy.ops.export_scene.directx_x(filepath=str(path), instance_meshes=True) == {"FINISHED"}
    assert len(mod(addon, "xfile_core").read_file(str(path)).all_meshes()) == 1
