# SPDX-License-Identifier: GPL-3.0-or-later
"""Odd but valid files import without a traceback: deep nesting, singular matrices, degenerate keys."""

from __future__ import annotations

import importlib

import bpy
import numpy as np
from test_import_support import import_text, world

TRI = "3; 0.0;0.0;0.0;, 0.0;1.0;0.0;, 1.0;0.0;0.0;; 1; 3;0,1,2;;"
MOVE_X = "1,0,0,0, 0,1,0,0, 0,0,1,0, 1,0,0,1;;"


def deep_chain(depth: int) -> str:
    """Frames F0 > F1 > ... each one unit along x from its parent, the last holding a mesh."""
    body = "".join(f"Frame F{i} {{ FrameTransformMatrix {{ {MOVE_X} }}\n" for i in range(depth))
    return body + f"Mesh Tip {{ {TRI} }}\n" + "}\n" * depth


def test_thousands_of_nested_frames(addon, clean_scene, xdir):
    depth = 1500
    result = import_text(addon, xdir, deep_chain(depth))
    assert len(result.objects) == depth
    deepest = bpy.data.objects[f"F{depth - 1}"]
    assert deepest.type == "MESH"
    np.testing.assert_allclose(world(deepest)[:3, 3], [depth, 0, 0], atol=1e-3)


def test_zero_scale_frame_above_folded_frames(addon, clean_scene, xdir):
    # Leaf's parent object is Flat (Mid is folded away), whose world matrix has no inverse.
    body = f"""
Frame Flat {{ FrameTransformMatrix {{ 0,0,0,0, 0,0,0,0, 0,0,0,0, 2,0,0,1;; }} Mesh {{ {TRI} }}
  Frame Mid {{ FrameTransformMatrix {{ {MOVE_X} }}
    Frame Leaf {{ FrameTransformMatrix {{ {MOVE_X} }} Mesh {{ {TRI} }} }} }} }}
"""
    result = import_text(addon, xdir, body, empties_for_frames=False)
    leaf = bpy.data.objects["Leaf"]
    assert leaf.parent == bpy.data.objects["Flat"]
    assert np.isfinite(world(leaf)).all()
    assert any("'Flat' has a singular matrix" in w for w in result.warnings)


def test_zero_rotation_keys_are_no_rotation(addon, clean_scene, xdir):
    body = f"""
Frame Bone {{ Mesh {{ {TRI} }} }}
AnimationSet Spin {{ Animation {{ {{ Bone }}
  AnimationKey {{ 0; 3; 0;4;1,0,0,0;;, 10;4;0,0,0,0;;, 20;4;0.7071068,0,0.7071068,0;;; }} }} }}
"""
    result = import_text(addon, xdir, body)
    action = bpy.data.objects["Bone"].animation_data.action
    from importlib import import_module

    compat = import_module(addon.__name__ + ".blender.compat")
    ad = bpy.data.objects["Bone"].animation_data
    fcurves = compat.slot_fcurves(action, getattr(ad, "action_slot", None))
    assert len(fcurves) >= 4
    for fc in fcurves:
        values = [k.co[1] for k in fc.keyframe_points]
        assert np.isfinite(values).all(), fc.data_path
    assert any("1 rotation keys are zero quaternions" in w for w in result.warnings)


def test_non_positive_tick_rate_falls_back(addon, clean_scene, xdir):
    body = f"""
AnimTicksPerSecond {{ 0; }}
Frame Box {{ Mesh {{ {TRI} }} }}
AnimationSet Move {{ Animation {{ {{ Box }}
  AnimationKey {{ 2; 2; 0;3;0,0,0;;, 4800;3;1,0,0;;; }} }} }}
"""
    result = import_text(addon, xdir, body)
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    start, end = bpy.data.objects["Box"].animation_data.action.frame_range
    assert end - start == np.float32(fps)  # 4800 ticks at the 4800-per-second default: one second
    assert any("AnimTicksPerSecond is 0" in w for w in result.warnings)


def test_an_unexpected_error_is_one_line_not_a_traceback(addon, clean_scene, xdir, monkeypatch):
    import pytest
    from test_import_support import importer, write_x

    def broken(context, filepath, options, progress=None):
        raise ZeroDivisionError("simulated bug")

    monkeypatch.setattr(importer(addon), "import_file", broken)
    path = write_x(xdir, f"Mesh {{ {TRI} }}")
    with pytest.raises(RuntimeError, match=r"unexpected ZeroDivisionError: simulated bug \(this is a bug"):
        bpy.ops.import_scene.directx_x(filepath=str(path))


def test_running_out_of_memory_is_said_as_such(addon, clean_scene, xdir, monkeypatch, capfd):
    """Not a bug of ours and not the file's fault: the panel and x_convert say what it is."""
    import pytest
    from test_import_support import importer, write_x

    def starved(context, filepath, options, progress=None):
        raise MemoryError

    monkeypatch.setattr(importer(addon), "import_file", starved)
    path = write_x(xdir, f"Mesh {{ {TRI} }}")
    with pytest.raises(RuntimeError, match=r"not enough memory for this file \(close other programs"):
        bpy.ops.import_scene.directx_x(filepath=str(path))
    capfd.readouterr()
    assert addon.cli.main(["--to", ".obj", "--out-dir", str(xdir / "out"), str(path)]) == 1
    assert f"FAILED {path}: not enough memory for this file" in capfd.readouterr().err


def test_progress_runs_from_zero_to_one(addon, clean_scene, xdir):
    from test_import_support import write_x

    body = "".join(f"Frame F{i} {{ Mesh {{ {TRI} }} }}\n" for i in range(5))
    seen: list[float] = []
    imp = __import__("importlib").import_module(addon.__name__ + ".importer")
    imp.import_file(bpy.context, str(write_x(xdir, body)), imp.ImportOptions(), progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) >= 5


def test_a_failure_late_in_the_import_restores_the_frame_range(addon, clean_scene, xdir, monkeypatch):
    import pytest
    from test_import_support import datablock_names, importer

    body = f"""
Frame Box {{ Mesh {{ {TRI} }} }}
AnimationSet Move {{ Animation {{ {{ Box }} AnimationKey {{ 2; 2; 0;3;0,0,0;;, 48000;3;1,0,0;;; }} }} }}
"""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 7, 77
    before = datablock_names()
    run = importlib.import_module(importer(addon).__name__ + ".run")

    def fail(context, objects):
        raise RuntimeError("late failure")

    monkeypatch.setattr(run, "_select", fail)
    with pytest.raises(RuntimeError, match="late failure"):
        import_text(addon, xdir, body)
    assert (scene.frame_start, scene.frame_end) == (7, 77)
    assert datablock_names() == before


def test_nan_material_values_in_a_binary_file(addon, clean_scene, xdir):
    import struct

    from test_import_support import import_x

    xfile = __import__("importlib").import_module(addon.__name__ + ".xfile_core")
    marker = 0.123456
    mesh = xfile.Mesh(name="m", positions=np.eye(3), faces=xfile.FaceList.triangles([[0, 1, 2]]))
    mat = xfile.Material(name="Bad", face_color=np.array([marker, 0.5, 0.5, 1.0]), power=marker,
                         emissive_color=np.array([marker, 0.0, 0.0]))
    mesh.material_list = xfile.MaterialList(1, np.array([0]), [mat])
    data = xfile.write_bytes(xfile.Scene(meshes=[mesh]), "bin", 32)
    nan = struct.pack("<f", float("nan"))
    data = data.replace(struct.pack("<f", marker), nan)
    assert data.count(nan) == 3
    path = xdir / "nan.x"
    path.write_bytes(data)
    import_x(addon, path)
    tree = bpy.data.materials["Bad"].node_tree
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    values = [bsdf.inputs["Roughness"].default_value, *bsdf.inputs["Base Color"].default_value,
              *bsdf.inputs["Emission Color"].default_value]
    assert np.isfinite(values).all()
