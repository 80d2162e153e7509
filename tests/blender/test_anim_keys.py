# SPDX-License-Identifier: GPL-3.0-or-later
"""AnimationSets as actions: key types, times, options, several sets."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

import xfile_core
from xfile_core import Animation, AnimationKey, AnimationSet, FaceList, Frame, Mesh, Scene, SkinWeights

CONV = np.array([[1.0, 0, 0], [0, 0, 1], [0, 1, 0]])
C4 = np.eye(4)
C4[:3, :3] = CONV


def ham(w, x, y, z):
    """The file's row-vector rotation for a stored (w, x, y, z) key (docs/format.md#rotation-keys)."""
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def srt(s=(1, 1, 1), q=(1, 0, 0, 0), t=(0, 0, 0)):
    m = np.eye(4)
    m[:3, :3] = np.diag(s) @ ham(*q)
    m[3, :3] = t
    return m


def to_blender(m):
    return C4 @ m.T @ np.linalg.inv(C4)


@pytest.fixture
def importer(addon):
    return importlib.import_module(addon.__name__ + ".importer")


def at_frame(f):
    bpy.context.scene.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))


def world(ob):
    bpy.context.view_layer.update()
    return np.array(ob.matrix_world)


def fcurves_of(ob):
    ad = ob.animation_data
    act = ad.action
    if hasattr(act, "layers") and act.layers:
        return list(act.layers[0].strips[0].channelbag(ad.action_slot).fcurves)
    return list(act.fcurves)


def location_x(ob):
    return next(f for f in fcurves_of(ob) if f.data_path == "location" and f.array_index == 0)


def one_frame_scene(anim_keys, rest=None, options=None, tps=None, name="Door"):
    door = Frame(name, rest)
    anim = Animation(None, name, anim_keys)
    if options:
        anim.open_closed, anim.position_quality = options
    return Scene(frames=[door], animation_sets=[AnimationSet("Open", [anim])], ticks_per_second=tps)


def test_rotation_keys_match_frame_matrices_in_the_corpus(corpus_dir):
    """The stored (w, x, y, z) through the Hamilton formula gives the file's FrameTransformMatrix."""
    hits = misses = conj_hits = 0
    for rel in ("assimp/test/models/X/BCN_Epileptic.X", "assimp/test/models/X/Testwuson.X",
                "blitz3d/_release/samples/Hi-Toro/Death Island/msh/747.X"):
        scene = xfile_core.read_file(corpus_dir / rel)
        frames = {f.name: f for f, _ in scene.all_frames()}
        for anim in scene.animation_sets[0].animations:
            frame = frames.get(anim.target)
            if frame is None or frame.matrix is None:
                continue
            for key in anim.keys:
                if key.key_type != 0:
                    continue
                a = frame.matrix[:3, :3] / np.linalg.norm(frame.matrix[:3, :3], axis=1)[:, None]
                w, x, y, z = key.values[0][:4]
                if np.abs(ham(w, x, y, z) - a).max() < 1e-3:
                    hits += 1
                else:
                    misses += 1
                symmetric = np.abs(ham(w, x, y, z) - ham(w, -x, -y, -z)).max() < 1e-3  # 0 or 180 degrees
                if np.abs(ham(w, -x, -y, -z) - a).max() < 1e-3 and not symmetric:
                    conj_hits += 1
    assert hits >= 20
    assert conj_hits == 0


def test_mixed_key_types_and_times_are_resampled_exactly(importer, clean_scene):
    q1 = (np.cos(0.4), 0, np.sin(0.4), 0)
    keys = [AnimationKey(0, np.array([0, 4800]), np.array([[1, 0, 0, 0], q1], float)),
            AnimationKey(1, np.array([2400]), np.array([[2, 2, 2]], float)),
            AnimationKey(2, np.array([0, 1200, 4800]), np.array([[0, 0, 0], [1, 2, 3], [4, 0, 0]], float))]
    scene = one_frame_scene(keys, srt(t=(9, 9, 9)), tps=4800)
    importer.import_scene(bpy.context, scene, importer.ImportOptions())
    ob = bpy.data.objects["Door"]
    assert ob.rotation_mode == "QUATERNION"
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base

    def slerp(f):
        th = 0.4 * f
        return (np.cos(th), 0, np.sin(th), 0)

    for tick, pos in ((0, (0, 0, 0)), (1200, (1, 2, 3)), (2400, (2, 4 / 3, 2)), (4800, (4, 0, 0))):
        at_frame(tick * fps / 4800)
        want = to_blender(srt((2, 2, 2), slerp(tick / 4800), pos))
        np.testing.assert_allclose(world(ob), want, atol=1e-5, err_msg=f"tick {tick}")
    assert bpy.data.actions[0].name == "Open"


@pytest.mark.parametrize("key_type", [3, 4])
def test_matrix_keys_are_decomposed(importer, clean_scene, key_type):
    mats = [srt((1, 1, 1), (1, 0, 0, 0), (0, 0, 0)),
            srt((1, 2, 1), (np.cos(0.3), 0, 0, np.sin(0.3)), (1, 0, 5))]
    keys = [AnimationKey(key_type, np.array([0, 480]), np.array([m.ravel() for m in mats]))]
    importer.import_scene(bpy.context, one_frame_scene(keys, tps=4800), importer.ImportOptions())
    ob = bpy.data.objects["Door"]
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    for tick, m in ((0, mats[0]), (480, mats[1])):
        at_frame(tick * fps / 4800)
        np.testing.assert_allclose(world(ob), to_blender(m), atol=1e-5)


@pytest.mark.parametrize(("tps", "opts", "expected_last"), [
    (None, {}, 4800 / 4800),  # no AnimTicksPerSecond: 4800 ticks per second
    (24, {}, 4800 / 24),
    (4800, {"ticks_per_second": 480.0}, 4800 / 480),  # the option wins over the file
    (4800, {"time_base": "FRAMES"}, None),  # FPS Creator: times are frame numbers
])
def test_tick_rates(importer, clean_scene, tps, opts, expected_last):
    keys = [AnimationKey(2, np.array([0, 4800]), np.array([[0, 0, 0], [1, 0, 0]], float))]
    importer.import_scene(bpy.context, one_frame_scene(keys, tps=tps), importer.ImportOptions(**opts))
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    fc = location_x(bpy.data.objects["Door"])
    frames = [k.co[0] for k in fc.keyframe_points]
    want = 4800.0 if expected_last is None else expected_last * fps
    assert frames == pytest.approx([0.0, want])
    assert bpy.context.scene.frame_end == int(np.ceil(want))


def test_dense_ticks_warn(importer, clean_scene):
    keys = [AnimationKey(2, np.arange(5), np.arange(15, dtype=float).reshape(5, 3))]
    result = importer.import_scene(bpy.context, one_frame_scene(keys),
                                   importer.ImportOptions(time_base="TICKS", ticks_per_second=4800))
    assert any("Time Base 'Frame Numbers'" in w for w in result.warnings)


@pytest.mark.parametrize(("options", "cyclic"), [((0, 0), True), ((1, 1), False), (None, False)])
def test_animation_options(importer, clean_scene, options, cyclic):
    # D3DX and Irrlicht interpolate positions linearly whatever positionquality says: so do we,
    # and the options are kept on the action for the export.
    keys = [AnimationKey(2, np.array([0, 100, 200]), np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], float))]
    importer.import_scene(bpy.context, one_frame_scene(keys, options=options, tps=100),
                          importer.ImportOptions())
    fc = location_x(bpy.data.objects["Door"])
    assert {k.interpolation for k in fc.keyframe_points} == {"LINEAR"}
    assert any(m.type == "CYCLES" for m in fc.modifiers) == cyclic
    act = bpy.data.objects["Door"].animation_data.action
    if options is None:
        assert "x_animation_options" not in act
    else:
        assert list(act["x_animation_options"]["Door"]) == list(options)
    assert act["x_keys"]["Door"] == "2"


def test_quaternion_signs_are_continuous(importer, clean_scene):
    qs = np.array([[1, 0, 0, 0], [-0.99, 0, -0.141, 0], [0.96, 0, 0.28, 0], [-0.92, 0, -0.39, 0]], float)
    keys = [AnimationKey(0, np.array([0, 100, 200, 300]), qs)]
    importer.import_scene(bpy.context, one_frame_scene(keys, tps=100), importer.ImportOptions())
    fcs = {f.array_index: f for f in fcurves_of(bpy.data.objects["Door"])
           if f.data_path == "rotation_quaternion"}
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    q = np.array([[fcs[i].evaluate(t * fps / 100) for i in range(4)] for t in (0, 100, 200, 300)])
    assert (np.einsum("ij,ij->i", q[1:], q[:-1]) > 0).all()


def skinned_two_sets():
    root = Frame("Root", np.eye(4))
    arm_frame = Frame("Arm", srt(t=(0, 1, 0)))
    root.children.append(arm_frame)
    mesh = Mesh(name="Skin", positions=np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0]], float),
                faces=FaceList.triangles([[0, 1, 2]]))
    inv = np.linalg.inv(srt(t=(0, 1, 0)))
    mesh.skin_weights = [SkinWeights("Root", np.array([0, 1]), np.array([1.0, 1.0]), np.eye(4)),
                         SkinWeights("Arm", np.array([2]), np.array([1.0]), inv)]
    body = Frame("Body", None, meshes=[mesh])
    lift = Animation(None, "Arm", [AnimationKey(2, np.array([0, 10]),
                                                np.array([[0, 1, 0], [0, 3, 0]], float))])
    turn = Animation(None, "Arm", [AnimationKey(0, np.array([0, 10]),
                                                np.array([[1, 0, 0, 0], [np.cos(0.5), 0, 0, np.sin(0.5)]]))])
    slide = Animation(None, "Body", [AnimationKey(2, np.array([0, 10]),
                                                  np.array([[0, 0, 0], [5, 0, 0]], float))])
    lamp = Frame("Lamp", srt(t=(2, 0, 0)))
    glow = Animation(None, "Lamp", [AnimationKey(2, np.array([0, 10]),
                                                 np.array([[2, 0, 0], [2, 4, 0]], float))])
    return Scene(frames=[body, root, lamp], animation_sets=[AnimationSet("Lift", [lift, glow]),
                                                            AnimationSet("Turn", [turn, slide])],
                 ticks_per_second=10)


def test_several_sets_first_plays_others_wait_in_muted_nla(importer, clean_scene):
    result = importer.import_scene(bpy.context, skinned_two_sets(), importer.ImportOptions())
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    lamp = bpy.data.objects["Lamp"]
    names = sorted(a.name for a in bpy.data.actions)
    assert "Lift" in names and "Turn" in names
    assert all(a.use_fake_user for a in bpy.data.actions)
    assert arm.animation_data.action.name == "Lift"
    assert lamp.animation_data.action.name.split("|")[0] == "Lift"
    tracks = list(arm.animation_data.nla_tracks)
    assert [t.strips[0].action.name for t in tracks] == ["Turn"] and tracks[0].mute
    # The skinned mesh's frame animation is not applied to the skin (it follows its bones).
    assert any("skinned mesh" in w for w in result.warnings)
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    at_frame(fps)  # tick 10 at 10 ticks per second
    head = np.array(arm.matrix_world) @ np.array(arm.pose.bones["Arm"].matrix)[:, 3]
    np.testing.assert_allclose(head[:3], [0, 0, 3], atol=1e-5)
    np.testing.assert_allclose(world(lamp)[:3, 3], [2, 0, 4], atol=1e-5)
    # Play the second set: the arm turns in place.
    ad = arm.animation_data
    strip = tracks[0].strips[0]
    ad.action = strip.action
    if hasattr(ad, "action_slot"):
        ad.action_slot = strip.action_slot
    at_frame(fps)
    pb = np.array(arm.matrix_world) @ np.array(arm.pose.bones["Arm"].matrix)
    np.testing.assert_allclose(pb[:3, 3], [0, 0, 1], atol=1e-5)


def test_bench_runs_tiny(tmp_path):
    script = Path(__file__).resolve().parents[2] / "bench" / "bench_skinned_import.py"
    proc = subprocess.run([sys.executable, str(script), "--triangles", "300", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "x bin" in proc.stdout and "x txt" in proc.stdout and "gltf" in proc.stdout
    assert "fbx py" in proc.stdout
    # The C++ FBX importer (4.5+) is timed and is the base of the ratios only where it exists.
    cpp = bpy.app.version >= (4, 5, 0)
    assert ("  fbx C++: 162 verts, 64 bones, 64 groups" in proc.stdout) is cpp, proc.stdout
    assert ("x fbx C++" if cpp else "x fbx py") in proc.stdout


def test_axis_conversion_equals_blenders(addon):
    """common.axes computes bpy_extras.io_utils.axis_conversion in numpy, for all 24 choices."""
    from bpy_extras.io_utils import axis_conversion

    axes = importlib.import_module(addon.__name__ + ".common.axes")
    names = ("X", "Y", "Z", "-X", "-Y", "-Z")
    pairs = [(f, u) for f in names for u in names if f.lstrip("-") != u.lstrip("-")]
    assert len(pairs) == 24
    for forward, up in pairs:
        ref = np.array(axis_conversion(from_forward=forward, from_up=up).to_3x3())
        np.testing.assert_array_equal(axes.axis_conversion(forward, up), ref)
