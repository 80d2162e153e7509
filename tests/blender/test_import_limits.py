# SPDX-License-Identifier: GPL-3.0-or-later
"""Legal values Blender cannot hold as they are: huge tick rates, key frames and clip ranges past
Blender's frame limit, NaN and infinite matrices. Each imports, fitted to Blender, with one warning."""

from __future__ import annotations

import struct

import bpy
import numpy as np
from test_export_common import export, mod
from test_import_support import import_text, write_x

TRI = "3; 0.0;0.0;0.0;, 0.0;1.0;0.0;, 1.0;0.0;0.0;; 1; 3;0,1,2;;"
MAX_FRAME = 1048574  # Blender's MAXFRAME


def fcurve_keys(addon, ob) -> list[list[float]]:
    """The key frames of each of the object's F-curves."""
    ad = ob.animation_data
    fcurves = mod(addon, "blender.compat").slot_fcurves(ad.action, getattr(ad, "action_slot", None))
    return [[k.co[0] for k in fc.keyframe_points] for fc in fcurves]


def operator_import(path) -> set[str]:
    """File > Import on ``path`` in a fresh scene: the operator's result."""
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.ops.import_scene.directx_x(filepath=str(path))


def test_the_largest_tick_rate_is_kept(addon, clean_scene, xdir):
    body = f"""
AnimTicksPerSecond {{ 4294967295; }}
Frame Box {{ Mesh {{ {TRI} }} }}
AnimationSet Move {{ Animation {{ {{ Box }} AnimationKey {{ 2; 2; 0;3;0,0,0;;, 4800;3;1,0,0;;; }} }} }}
"""
    result = import_text(addon, xdir, body)
    act = bpy.data.objects["Box"].animation_data.action
    assert act["x_anim_ticks_per_second"] == 4294967295
    assert act["x_ticks_per_second"] == 4294967295
    # Its keys land a fraction of a frame apart, which the import says (Blender merges such keys).
    assert [w for w in result.warnings if "frames apart at 4.29497e+09 ticks per second" in w]
    export(addon, xdir / "again.x")
    assert mod(addon, "xfile_core").read_file(str(xdir / "again.x")).ticks_per_second == 4294967295
    assert operator_import(write_x(xdir, body, "op.x")) == {"FINISHED"}


def test_key_frames_past_blenders_frame_limit(addon, clean_scene, xdir):
    body = f"""
Frame Box {{ Mesh {{ {TRI} }} }}
AnimationSet Move {{ Animation {{ {{ Box }}
  AnimationKey {{ 2; 3; 0;3;0,0,0;;, 1;3;1,0,0;;, 4000000000;3;2,0,0;;; }} }} }}
"""
    result = import_text(addon, xdir, body)
    assert [w for w in result.warnings if "past Blender's frame limit" in w] == [
        "AnimationSet 'Move': its keys reach frame 4000000000 (from 0), past Blender's frame limit "
        f"{MAX_FRAME}; the keys are kept, but the action's and the scene's frame ranges stop at the limit"]
    scene = bpy.context.scene
    assert (scene.frame_start, scene.frame_end) == (0, MAX_FRAME)
    box = bpy.data.objects["Box"]
    assert tuple(box.animation_data.action.frame_range) == (0.0, MAX_FRAME)
    assert max(max(keys) for keys in fcurve_keys(addon, box)) == np.float32(4e9)
    assert operator_import(write_x(xdir, body, "op.x")) == {"FINISHED"}


MODEL = f"""
Frame Body {{ FrameTransformMatrix {{ 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;; }} Mesh M {{ {TRI} }} }}
AnimationSet Action {{ Animation {{ {{ Body }} AnimationKey {{ 2; 2; 0;3;0,0,0;;, 100;3;9.41,0,0;;; }} }} }}
"""


def strips(ob) -> dict[str, tuple[float, float, float, float]]:
    return {s.name: (s.frame_start, s.frame_end, s.action_frame_start, s.action_frame_end)
            for t in ob.animation_data.nla_tracks for s in t.strips}


def test_entity_clips_past_the_action_and_past_the_frame_limit(addon, clean_scene, xdir):
    write_x(xdir, MODEL, "m.x")
    fields = "model = m.x\nanim0 = 0,99999999999\nanim1 = 200,300\nanim2 = 350,360\nanim3 = 99999999999,5\n"
    (xdir / "Far.fpe").write_text(fields)
    fpe = mod(addon, "fpe.build")
    result = fpe.import_fpe(bpy.context, str(xdir / "Far.fpe"))
    (body,) = result.objects
    # Past the action's end (0..100) a clip plays the held last pose, at its own frames.
    assert strips(body) == {"anim0": (0.0, MAX_FRAME, 0.0, MAX_FRAME),
                            "anim1": (200.0, 300.0, 200.0, 300.0),
                            "anim2": (350.0, 360.0, 350.0, 360.0),
                            "anim3": (MAX_FRAME - 1, MAX_FRAME, MAX_FRAME - 1, MAX_FRAME)}
    assert [w for w in result.warnings if "frame limit" in w] == [
        f"entity 'Far': clip anim0 = 0,99999999999 runs past Blender's frame limit ({MAX_FRAME}); its strip "
        f"plays 0-{MAX_FRAME} (the entity keeps its range)",
        f"entity 'Far': clip anim3 = 99999999999,5 runs past Blender's frame limit ({MAX_FRAME}); its strip "
        f"plays {MAX_FRAME - 1}-{MAX_FRAME} (the entity keeps its range)"]
    # Written back, the entity keeps the ranges the strips could not hold.
    out = xdir / "out"
    out.mkdir()
    export(addon, out / "m.x", write_fpe=True)
    assert (out / "Far.fpe").read_text() == fields
    assert operator_import(xdir / "Far.fpe") == {"FINISHED"}


def nan_file(addon, xdir) -> bytes:
    """A binary file whose frame 'Box' matrix and bone 'Arm' offset hold NaN and infinity."""
    x = mod(addon, "xfile_core")
    frame_mark, offset_mark = 0.123456, 0.654321
    mesh = x.Mesh(name="Skin", positions=np.eye(3), faces=x.FaceList.triangles([[0, 1, 2]]))
    offset = np.array([[offset_mark, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, -2, 0, 1.0]])
    mesh.skin_weights = [x.SkinWeights(bone="Arm", indices=np.array([0, 1, 2]), weights=np.ones(3),
                                       offset=offset)]
    arm = x.Frame(name="Arm", matrix=np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 2, 0, 1.0]]))
    box = x.Frame(name="Box", matrix=np.diag([frame_mark, 1, 1, 1]), meshes=[mesh], children=[arm])
    data = x.write_bytes(x.Scene(frames=[box]), "bin", 32)
    for mark, bad in ((frame_mark, "nan"), (offset_mark, "inf")):
        assert data.count(struct.pack("<f", mark)) == 1
        data = data.replace(struct.pack("<f", mark), struct.pack("<f", float(bad)))
    path = xdir / "nan.x"
    path.write_bytes(data)
    return path


def test_nan_and_infinite_matrices_are_replaced_with_one_warning(addon, clean_scene, xdir):
    path = nan_file(addon, xdir)
    result = mod(addon, "importer").import_file(bpy.context, str(path))
    assert [w for w in result.warnings if "NaN" in w] == [
        "2 matrices hold NaN or infinite numbers, replaced: frame 'Box' (by the identity), the SkinWeights "
        "offset of bone 'Arm' in mesh 'Skin' (by the bone frame's rest pose)"]
    for ob in result.objects:
        assert np.isfinite(np.array(ob.matrix_world)).all(), ob.name
    (arm,) = [o for o in result.objects if o.type == "ARMATURE"]
    bone = arm.data.bones["Arm"]
    # The bone rests where its frame puts it: file y 2 is Blender z 2.
    np.testing.assert_allclose(np.array(arm.matrix_world @ bone.matrix_local)[:3, 3], [0, 0, 2], atol=1e-6)
    assert operator_import(path) == {"FINISHED"}
