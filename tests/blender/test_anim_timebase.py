# SPDX-License-Identifier: GPL-3.0-or-later
"""Time base, frame rate and interpolation of imported animation."""

from __future__ import annotations

import importlib

import bpy
import numpy as np
import pytest
from test_anim_keys import at_frame, fcurves_of, location_x, one_frame_scene, srt, to_blender, world

import xfile_core
from xfile_core import AnimationKey


@pytest.fixture
def importer(addon):
    return importlib.import_module(addon.__name__ + ".importer")


def scene_fps() -> float:
    r = bpy.context.scene.render
    return r.fps / r.fps_base


def key_frames(ob) -> list[float]:
    return sorted({k.co[0] for fc in fcurves_of(ob) for k in fc.keyframe_points})


def find(corpus_dir, name):
    return next(p for p in corpus_dir.rglob("*") if p.name == name)


def set_times(path) -> np.ndarray:
    scene = xfile_core.read_file(path)
    aset = scene.animation_sets[0]
    return np.unique(np.concatenate([np.asarray(k.times).ravel() for a in aset.animations for k in a.keys]))


@pytest.mark.parametrize("name", ["alien.X", "ninja.X", "mak_running.x", "kid.x"])
def test_frame_numbered_corpus_files_play_as_long_as_their_keys(importer, clean_scene, corpus_dir, name):
    path = find(corpus_dir, name)
    times = set_times(path)
    result = importer.import_file(bpy.context, str(path), importer.ImportOptions())
    act = bpy.data.actions[0]
    # Key times are frame numbers: 0..25 for alien.X and ninja.X, 0..23, 0..79.
    assert tuple(act.frame_range) == pytest.approx((times[0], times[-1]))
    assert times[-1] >= 23
    assert (bpy.context.scene.frame_start, bpy.context.scene.frame_end) == (times[0], times[-1])
    assert [i for i in result.infos if "time base" in i] == [
        "Animation time base: frame numbers (no AnimTicksPerSecond, and the key times step by 1); "
        f"key time = frame number (scene at {scene_fps():g} fps)"]
    assert not any("frames apart" in w for w in result.warnings)
    assert act["x_ticks_per_second"] == 0.0 and act["x_ticks_per_frame"] == 1.0
    assert act["x_anim_ticks_per_second"] == -1


def test_miko_is_4800_ticks_at_30_fps(importer, clean_scene, corpus_dir):
    path = find(corpus_dir, "miko.X")
    times = set_times(path)
    assert np.diff(times).min() == 160  # 1/30 s at 4800 ticks per second: not frame numbers
    result = importer.import_file(bpy.context, str(path), importer.ImportOptions())
    assert scene_fps() == 30
    assert tuple(bpy.data.actions[0].frame_range) == pytest.approx((0, times[-1] / 160))
    want = "4800 ticks per second (no AnimTicksPerSecond, keys 160 ticks apart"
    assert any(want in i for i in result.infos)


def test_tiny_keys_land_on_whole_frames(importer, clean_scene, corpus_dir):
    path = find(corpus_dir, "tiny.x")
    times = set_times(path)
    result = importer.import_file(bpy.context, str(path), importer.ImportOptions())
    # tiny.x keys every 80 ticks (one at 4960 after 4800): 60 fps puts all of them on whole frames.
    assert scene_fps() == 60
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    file_keys = {k.co[0] for fc in fcurves_of(arm) for k in fc.keyframe_points if k.type != "GENERATED"}
    assert file_keys == set((times / 80).tolist())
    assert any("scene set to 60 fps" in i for i in result.infos)


def test_4800_tick_file_without_anim_ticks_per_second(importer, clean_scene):
    keys = [AnimationKey(2, np.array([0, 160, 320, 4800]), np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0],
                                                                     [3, 0, 0]], float))]
    result = importer.import_scene(bpy.context, one_frame_scene(keys), importer.ImportOptions())
    assert scene_fps() == 30
    assert key_frames(bpy.data.objects["Door"]) == [0, 1, 2, 30]
    assert any(i.startswith("Animation time base: 4800 ticks per second (no AnimTicksPerSecond, keys 160")
               for i in result.infos)
    act = bpy.data.actions[0]
    assert act["x_ticks_per_second"] == 4800 and act["x_ticks_per_frame"] == 160


def test_anim_ticks_per_second_file(importer, clean_scene):
    keys = [AnimationKey(2, np.array([0, 1, 2, 48]), np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0],
                                                               [3, 0, 0]], float))]
    result = importer.import_scene(bpy.context, one_frame_scene(keys, tps=24), importer.ImportOptions())
    # Steps of 1 but AnimTicksPerSecond says 24: ticks, which at 24 fps are whole frames.
    assert key_frames(bpy.data.objects["Door"]) == [0, 1, 2, 48]
    assert any("24 ticks per second (the file's AnimTicksPerSecond)" in i for i in result.infos)
    assert bpy.data.actions[0]["x_anim_ticks_per_second"] == 24


@pytest.mark.parametrize(("opts", "want"), [
    ({"time_base": "FRAMES"}, [0, 160, 320]),
    ({"time_base": "TICKS", "ticks_per_second": 160}, [0, 24, 48]),
    ({"ticks_per_second": 160}, [0, 24, 48]),  # older callers: a rate alone means ticks
])
def test_explicit_time_bases(importer, clean_scene, opts, want):
    keys = [AnimationKey(2, np.array([0, 160, 320]), np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], float))]
    result = importer.import_scene(bpy.context, one_frame_scene(keys, tps=4800),
                                   importer.ImportOptions(**opts))
    assert key_frames(bpy.data.objects["Door"]) == want
    assert any("chosen in the import options" in i for i in result.infos)


def test_off_grid_keys_keep_fractional_frames(importer, clean_scene):
    t = np.array([0, 160, 320, 480, 490])
    keys = [AnimationKey(2, t, np.stack([t / 100.0, 0 * t, 0 * t], 1))]
    result = importer.import_scene(bpy.context, one_frame_scene(keys), importer.ImportOptions())
    assert scene_fps() == 30  # the most common step, 160 ticks
    assert key_frames(bpy.data.objects["Door"]) == pytest.approx([0, 1, 2, 3, 490 / 160])
    assert any("30 fps: 4 of 5 key times are on its 160-tick grid of whole frames; 1 keeps a fractional "
               "frame" in i for i in result.infos)


def test_frame_rate_option_off_keeps_the_scene_rate(importer, clean_scene):
    keys = [AnimationKey(2, np.array([0, 160, 320]), np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], float))]
    importer.import_scene(bpy.context, one_frame_scene(keys), importer.ImportOptions(set_frame_rate=False))
    assert scene_fps() == 24
    assert key_frames(bpy.data.objects["Door"]) == pytest.approx([0, 0.8, 1.6])


def slerp(a, b, f):
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a @ b < 0:
        b = -b
    th = np.arccos(np.clip(a @ b, -1, 1))
    return (np.sin((1 - f) * th) * a + np.sin(f * th) * b) / np.sin(th)


@pytest.mark.parametrize("angle", [0.3, 1.2, 2.9])
def test_rotation_between_keys_is_spherical(importer, clean_scene, angle):
    """Between two keys the imported rotation follows slerp (D3DX, Irrlicht), not Blender's
    component-wise lerp: keys are added where the two would differ."""
    q0 = np.array([1.0, 0, 0, 0])
    q1 = np.array([np.cos(angle / 2), 0, np.sin(angle / 2), 0])
    keys = [AnimationKey(0, np.array([0, 30]), np.stack([q0, q1])),
            AnimationKey(2, np.array([0, 30]), np.array([[0, 0, 0], [3, 0, 0]], float))]
    importer.import_scene(bpy.context, one_frame_scene(keys, tps=24), importer.ImportOptions())
    ob = bpy.data.objects["Door"]
    for f in np.linspace(0, 1, 23):
        at_frame(30 * f)
        want = to_blender(srt(q=slerp(q0, q1, f), t=(3 * f, 0, 0)))
        # A point one unit from the pivot moves along the engines' path within 1e-3.
        assert np.abs(world(ob) - want).max() < 1e-3, f
    fc = location_x(ob)
    types = [k.type for k in fc.keyframe_points]
    assert types[0] == types[-1] == "KEYFRAME"
    if angle > 0.5:
        assert "GENERATED" in types  # nlerp would stray: keys were added
    assert {k.interpolation for k in fc.keyframe_points} == {"LINEAR"}


def test_x_convert_animation_flags(addon, clean_scene, corpus_dir, tmp_path, capsys):
    arguments = importlib.import_module(addon.__name__ + ".cli.arguments")
    args = arguments.build_parser().parse_args(["a.x", "--time-base", "frames", "--sample-every-frame"])
    assert arguments.animation_options(args) == ({"time_base": "FRAMES", "ticks_per_second": 0.0,
                                            "set_frame_rate": True},
                                           {"sample_every_frame": True, "animation_sets": "ACTIONS"})
    src = find(corpus_dir, "kid.x")  # key times 0..79, frame numbers
    out = tmp_path / "kid.blend"
    assert addon.cli.main([str(src), "-o", str(out), "--time-base", "ticks", "--ticks-per-second", "12",
                     "--no-frame-rate"]) == 0
    assert "ok " in capsys.readouterr().out
    bpy.ops.wm.open_mainfile(filepath=str(out))
    # 12 ticks a second at the scene's 24 fps: two frames a tick.
    assert tuple(bpy.data.actions[0].frame_range) == pytest.approx((0, 158))
    assert bpy.data.actions[0]["x_ticks_per_second"] == 12


def test_clips_as_muted_strips_over_the_set(importer, clean_scene):
    """The API a clip list (an FPS Creator .fpe's anim0 = 0,10 ...) uses: one muted NLA strip per
    clip over the set's action, which plays just that part when unmuted."""
    animation = importlib.import_module(importer.__name__ + ".animation")
    compat = importlib.import_module(importer.__name__.rsplit(".", 1)[0] + ".blender.compat")
    t = np.arange(0, 21)
    keys = [AnimationKey(2, t, np.stack([t * 1.0, 0 * t, 0 * t], 1))]
    importer.import_scene(bpy.context, one_frame_scene(keys), importer.ImportOptions())
    ob = bpy.data.objects["Door"]
    act = ob.animation_data.action
    assert tuple(act.frame_range) == (0, 20) and act.use_frame_range
    slot = ob.animation_data.action_slot if compat.HAS_SLOTTED_ACTIONS else None
    walk = animation.add_clip_strip(ob, act, "walk", 5, 10, slot=slot)
    animation.add_clip_strip(ob, act, "idle", 12, 20, slot=slot)
    tracks = list(ob.animation_data.nla_tracks)
    assert [(tr.name, tr.mute) for tr in tracks] == [("walk", True), ("idle", True)]
    assert (walk.action_frame_start, walk.action_frame_end) == (5, 10)
    assert (walk.frame_start, walk.frame_end) == (5, 10)
    # Play the clip alone: the action's frame 7 shows at scene frame 7.
    compat.assign_action(ob, None)
    tracks[0].mute = False
    at_frame(7)
    np.testing.assert_allclose(world(ob)[:3, 3], [7, 0, 0], atol=1e-5)
