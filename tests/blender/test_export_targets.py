# SPDX-License-Identifier: GPL-3.0-or-later
"""Export targets: one choice at the top of the exporter (and x_convert --target) sets the options."""

from __future__ import annotations

import shutil
from types import SimpleNamespace

import bpy
import pytest
from test_export_common import mod

import xfile_core


def _operator_defaults() -> SimpleNamespace:
    props = bpy.ops.export_scene.directx_x.get_rna_type().properties
    values = {p.identifier: p.default for p in props if p.type not in {"POINTER", "COLLECTION"}}
    return SimpleNamespace(**values)


def test_the_target_is_the_first_choice_and_lists_every_target(addon):
    prop = bpy.ops.export_scene.directx_x.get_rna_type().properties["target"]
    assert [i.identifier for i in prop.enum_items] == ["D3DX", "IRRLICHT", "GAMEGURU", "XNA", "MMD", "ASSIMP"]
    assert prop.default == "D3DX"
    assert addon.ui.operators.EXPORT_PANELS[0] == ("Target", ("target",))
    # The default target is the default options: choosing nothing changes nothing.
    targets = mod(addon, "exporter.targets")
    assert targets.options_for("D3DX") == mod(addon, "exporter.options").ExportOptions()


def test_choosing_a_target_sets_the_options_and_switching_back_resets_them(addon):
    op = _operator_defaults()
    op.target = "IRRLICHT"
    op.format = "bzip"  # Irrlicht reads no MSZIP: the target must take it back to text
    addon.ui.operators._apply_target(op, None)
    assert (op.format, op.float_size, op.global_scale, op.path_mode) == ("txt", "32", 10.0, "COPY")
    op.target = "MMD"
    addon.ui.operators._apply_target(op, None)
    assert (op.export_skin, op.export_animation, op.global_scale) == (False, False, 1.0)
    # The user may still change any option after choosing; the options follow the properties.
    op.export_animation = True
    options = addon.ui.operators.options_from_properties(op, mod(addon, "exporter.options").ExportOptions)
    assert (options.export_skin, options.export_animation, options.path_mode) == (False, True, "COPY")
    op.target = "D3DX"
    addon.ui.operators._apply_target(op, None)
    assert (op.export_skin, op.export_animation, op.path_mode, op.instance_meshes) == \
        (True, True, "AUTO", False)


def test_unknown_target_names_the_choices(addon):
    with pytest.raises(ValueError, match=r"unknown export target 'PS2'.*D3DX, IRRLICHT"):
        mod(addon, "exporter.targets").target_values("PS2")


def test_x_convert_target_sets_the_options(addon, sample_x, xdir, capsys):
    for name in (sample_x.name, "checker.bmp"):
        shutil.copy(sample_x.parent / name, xdir / name)
    blend = xdir / "sample.blend"
    assert addon.cli.main([str(xdir / sample_x.name), "-o", str(blend)]) == 0
    src = blend  # a target sets export options: it applies where Blender's scene is exported
    plain, accessory = xdir / "plain.x", xdir / "accessory.x"
    assert addon.cli.main([str(src), "-o", str(plain)]) == 0
    assert addon.cli.main([str(src), "--target", "MMD", "-o", str(accessory)]) == 0
    full, static = xfile_core.read_file(plain), xfile_core.read_file(accessory)
    assert any(m.skin_weights for m in full.all_meshes()) and full.animation_sets
    assert not any(m.skin_weights for m in static.all_meshes()) and not static.animation_sets
    assert len(static.all_meshes()) == len(full.all_meshes())
    assert addon.cli.main([str(src), "--target", "PS2", "-o", str(plain)]) == 2
    assert "invalid choice: 'PS2'" in capsys.readouterr().err


@pytest.mark.parametrize(("key", "want"), [
    ("IRRLICHT", {"triangulate": True, "time_base": "FRAMES", "max_bone_weights": 4, "format": "txt"}),
    ("GAMEGURU", {"triangulate": True, "time_base": "FRAMES", "max_bone_weights": 4, "path_mode": "COPY"}),
    ("XNA", {"triangulate": True, "time_base": "AUTO", "max_bone_weights": 4, "path_mode": "COPY"}),
    ("MMD", {"triangulate": True, "export_skin": False, "export_animation": False,
             "text_encoding": "shift-jis"}),
    ("ASSIMP", {"triangulate": False, "max_bone_weights": 0, "instance_meshes": False}),
    ("D3DX", {"triangulate": False, "max_bone_weights": 0, "time_base": "AUTO", "text_encoding": "auto"}),
])
def test_each_target_sets_what_its_reader_needs(addon, key, want):
    options = mod(addon, "exporter.targets").options_for(key)
    assert {name: getattr(options, name) for name in want} == want


def test_a_scene_imported_from_x_keeps_its_size_with_every_target(addon, clean_scene, xdir, capfd):
    """The Irrlicht / Luanti target's Scale 10 is for models made at one Blender unit a node: a
    Luanti mob (10 units a node in its file) imported as it is comes back at its own size, from
    the panel and from x_convert; a Scale the user changes is said in a warning."""
    from test_import_support import write_x

    body = "Frame Mob { Mesh { 3; 0;0;0;, 17.7;0;0;, 0;4;0;; 1; 3;0,1,2;; } }"
    path = write_x(xdir, body)
    bpy.ops.import_scene.directx_x(filepath=str(path), global_scale=0.1)
    op = _operator_defaults()
    op.target = "IRRLICHT"
    addon.ui.operators._apply_target(op, bpy.context)
    assert op.global_scale == pytest.approx(10.0)  # back to the file's units from Scale 0.1
    exporter, targets = mod(addon, "exporter"), mod(addon, "exporter.targets")
    result = exporter.export_file(bpy.context, str(xdir / "tenth.x"), targets.options_for("IRRLICHT", 0.1))
    assert not any("Scale" in w for w in result.warnings)
    assert xfile_core.read_file(xdir / "tenth.x").all_meshes()[0].positions[:, 0].max() == pytest.approx(17.7)
    result = exporter.export_file(bpy.context, str(xdir / "tenth.x"), targets.options_for("D3DX"))
    assert any("imported from .x at Scale 0.1 and is exported at Scale 1: what came from that file is "
               "written 0.1 times its size" in w for w in result.warnings)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.directx_x(filepath=str(path))
    addon.ui.operators._apply_target(op, bpy.context)
    assert op.global_scale == 1.0
    out = xdir / "out.x"
    result = exporter.export_file(bpy.context, str(out), targets.options_for("IRRLICHT", 1.0))
    assert not any("Scale" in w for w in result.warnings)
    assert xfile_core.read_file(out).all_meshes()[0].positions[:, 0].max() == pytest.approx(17.7)
    result = exporter.export_file(bpy.context, str(out), targets.options_for("IRRLICHT"))
    assert any("imported from .x at Scale 1 and is exported at Scale 10: what came from that file is "
               "written 10 times its size" in w and "Luanti" in w for w in result.warnings)
    capfd.readouterr()
    converted = xdir / "converted.x"
    assert addon.cli.main(["--target", "IRRLICHT", str(path), "-o", str(converted)]) == 0
    assert xfile_core.read_file(converted).all_meshes()[0].positions[:, 0].max() == pytest.approx(17.7)
    assert "times its size" not in capfd.readouterr().err
    # A scene made in Blender (no .x import) is written at the target's Scale 10.
    assert targets.options_for("IRRLICHT").global_scale == 10.0


def names_scene() -> None:
    """Names 3ds Max, Blender and Mixamo write: '-', a leading digit, '.', ':' and a space."""
    from test_export_common import cube_object, principled

    box = cube_object("Box.001", data_name="2nd-mesh")
    box.data.materials.append(principled("_02_-_Default"))
    arm = cube_object("mixamorig:Arm L", size=0.5)
    arm.parent = box


DOT = "has '.', which D3DX (Wine's d3dxof) reads in no text name"
COLON = "has ':', which D3DX, Panda3D and io_scene_x's own reader read in no name"


@pytest.mark.parametrize(("key", "fmt", "frames", "renamed"), [
    # Wine's d3dxof reads A-Z a-z 0-9 _ - in a text name: '.' is changed for the d3dxof targets.
    ("D3DX", "txt", ["Box_001", "mixamorig_Arm_L"], [("object", "Box.001", "Box_001", DOT)]),
    ("GAMEGURU", "txt", ["Box_001", "mixamorig_Arm_L"], [("object", "Box.001", "Box_001", DOT)]),
    ("MMD", "txt", ["Box_001", "mixamorig_Arm_L"], [("object", "Box.001", "Box_001", DOT)]),
    # Irrlicht and Assimp read '.' (and more, which our own reader does not: ':', ' ').
    ("IRRLICHT", "txt", ["Box.001", "mixamorig_Arm_L"], []),
    ("ASSIMP", "txt", ["Box.001", "mixamorig_Arm_L"], []),
    # In binary every reader reads any byte; names stay what a text file holds too.
    ("D3DX", "bin", ["Box.001", "mixamorig_Arm_L"], []),
])
def test_names_keep_what_the_targets_readers_read(addon, clean_scene, xdir, key, fmt, frames, renamed):
    names_scene()
    path = xdir / f"names_{key}_{fmt}.x"
    options = mod(addon, "exporter.targets").options_for(key, format=fmt)
    result = mod(addon, "exporter").export_file(bpy.context, str(path), options)
    model = xfile_core.read_file(path)
    assert sorted(f.name for f, _ in model.all_frames()) == frames
    (mesh,) = [m for m in model.all_meshes() if m.material_list and
               m.material_list.materials[0].name == "_02_-_Default"]
    assert mesh.name == "2nd-mesh"  # '-' and a leading digit: every reader reads them
    space = ("object", "mixamorig:Arm L", "mixamorig_Arm_L", COLON)
    assert sorted(result.renamed) == sorted([*renamed, space, ("mesh", *space[1:])])
    assert result.warnings[0].endswith(f"(it {result.renamed[0][3]})")
