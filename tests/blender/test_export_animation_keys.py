# SPDX-License-Identifier: GPL-3.0-or-later
"""Animation export writes the keys that exist, in the file's time base, with its key types,
AnimationOptions and set names."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from test_anim_keys import srt
from test_export_animation import TPF, key_object
from test_export_common import cube_object, export, mod

from xfile_core import Animation, AnimationKey, AnimationSet, FaceList, Frame, Mesh, Scene


def tri_frame(name, matrix=None):
    mesh = Mesh(name=name + "Mesh", positions=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float),
                faces=FaceList.triangles([[0, 1, 2]]))
    return Frame(name, matrix, meshes=[mesh])


def quat(angle, axis=(0, 1, 0)):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.r_[np.cos(angle / 2), np.sin(angle / 2) * a]


def round_trip(addon, xdir, scene, **export_kw):
    """Import ``scene``, export it, read the written file back (the model)."""
    importer = mod(addon, "importer")
    importer.import_scene(bpy.context, scene, importer.ImportOptions())
    path = xdir / "again.x"
    export(addon, path, format="txt", **export_kw)
    return mod(addon, "xfile_core").read_file(str(path))


def by_target(aset):
    return {a.target: a for a in aset.animations}


@pytest.mark.parametrize("tps", [None, 24, 4800])
def test_key_times_and_time_base_come_back(addon, clean_scene, xdir, tps):
    times = {None: [0, 1, 2, 5, 9], 24: [0, 1, 2, 5, 9], 4800: [0, 160, 320, 800, 1440]}[tps]
    t = np.array(times)
    keys = [AnimationKey(0, t, np.stack([quat(0.4 * i) for i in range(len(t))])),
            AnimationKey(2, t[[0, 2, 4]], np.array([[0, 0, 0], [1, 2, 3], [4, 0, 0]], float))]
    scene = Scene(frames=[tri_frame("Door")], ticks_per_second=tps,
                  animation_sets=[AnimationSet("Open", [Animation(None, "Door", keys)])])
    model = round_trip(addon, xdir, scene)
    assert model.ticks_per_second == tps  # absent stays absent, 24 and 4800 come back
    (aset,) = model.animation_sets
    assert aset.name == "Open"
    anim = by_target(aset)["Door"]
    # The union of the animation's key times, nothing added (the importer's keys between are
    # GENERATED and stay out), nothing moved.
    assert [k.key_type for k in anim.keys] == [0, 2]  # no scale keys in the file: none written
    for k in anim.keys:
        assert k.times.tolist() == times
    rot = next(k for k in anim.keys if k.key_type == 0)
    want = np.stack([quat(0.4 * i) for i in range(len(t))])
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", rot.values, want)), 1.0, atol=1e-6)


def test_matrix_keys_options_and_several_sets_come_back(addon, clean_scene, xdir):
    mats = [srt(q=quat(a), t=(a, 0, 0)) for a in (0.0, 0.3, 0.9)]
    t2 = np.array([0, 80])
    walk = Animation(None, "Door", [AnimationKey(4, np.array([0, 160, 480]), np.stack(mats).reshape(3, 16))],
                     open_closed=0, position_quality=1)
    lamp = Animation(None, "Lamp", [AnimationKey(2, np.array([0, 320]), np.array([[0, 0, 0], [0, 5, 0.0]]))])
    run = Animation(None, "Door", [AnimationKey(0, t2, np.stack([quat(0), quat(1.0)])),
                                   AnimationKey(1, t2, np.array([[1, 1, 1], [2, 2, 2]], float)),
                                   AnimationKey(2, t2, np.array([[0, 0, 0], [0, 0, 1]], float))])
    scene = Scene(frames=[tri_frame("Door"), tri_frame("Lamp", srt(t=(3, 0, 0)))],
                  animation_sets=[AnimationSet("Walk", [walk, lamp]), AnimationSet("Run", [run])])
    model = round_trip(addon, xdir, scene)
    assert [s.name for s in model.animation_sets] == ["Walk", "Run"]
    walk2, run2 = (by_target(s) for s in model.animation_sets)
    door = walk2["Door"]
    assert [(k.key_type, k.times.tolist()) for k in door.keys] == [(4, [0, 160, 480])]
    np.testing.assert_allclose(door.keys[0].values.reshape(-1, 4, 4), np.array(mats), atol=1e-5)
    assert (door.open_closed, door.position_quality) == (0, 1)
    assert walk2["Lamp"].open_closed is None and walk2["Lamp"].position_quality is None
    assert [(k.key_type, k.times.tolist()) for k in walk2["Lamp"].keys] == [(2, [0, 320])]
    assert [(k.key_type, k.times.tolist()) for k in run2["Door"].keys] == [(0, [0, 80]), (1, [0, 80]),
                                                                             (2, [0, 80])]
    assert model.ticks_per_second is None


def test_new_action_keys_at_4800_and_subframes_stay_put(addon, clean_scene, xdir):
    ob = cube_object("Box")
    key_object(ob, 1, (0, 0, 0), (0, 0, 0))
    key_object(ob, 4.5, (1, 0, 0), (0, 0, 10))  # half a frame: 900 ticks at 4800/s
    key_object(ob, 9, (2, 0, 0), (0, 0, 20))
    _linear(ob)
    path = xdir / "new.x"
    export(addon, path, format="txt")
    model = mod(addon, "xfile_core").read_file(str(path))
    assert model.ticks_per_second == 4800
    (anim,) = model.animation_sets[0].animations
    assert anim.keys[0].times.tolist() == [TPF, 900, 9 * TPF]
    # A key a third of a frame in: no whole tick at 4800/s, so the base gets finer, not the key moved.
    key_object(ob, 1 + 1 / 3, (5, 0, 0), (0, 0, 0))
    _linear(ob)
    export(addon, path, format="txt")
    model = mod(addon, "xfile_core").read_file(str(path))
    assert model.ticks_per_second == 14400
    assert model.animation_sets[0].animations[0].keys[0].times.tolist() == [600, 800, 2700, 5400]
    # Sample Every Frame: every whole frame of the range instead.
    export(addon, path, format="txt", sample_every_frame=True)
    model = mod(addon, "xfile_core").read_file(str(path))
    assert model.animation_sets[0].animations[0].keys[0].times.tolist() == [TPF * f for f in range(1, 10)]


def _linear(ob):
    ad = ob.animation_data
    compat_fcurves = getattr(ad.action, "fcurves", None)
    if compat_fcurves is None or not len(compat_fcurves):
        compat_fcurves = [fc for layer in ad.action.layers for strip in layer.strips
                          for fc in strip.channelbag(ad.action_slot).fcurves]
    for fc in compat_fcurves:
        for k in fc.keyframe_points:
            k.interpolation = "LINEAR"


def _nearest(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance from a point of ``a`` to its nearest point of ``b`` (point sets)."""
    worst = 0.0
    for i in range(0, len(a), 512):
        d = np.linalg.norm(a[i:i + 512, None, :] - b[None, :, :], axis=2)
        worst = max(worst, float(d.min(axis=1).max()))
    return worst


@pytest.mark.parametrize("name", ["kid.x", "mak_running.x", "tiny.x"])
def test_irrlicht_plays_the_export_as_the_file(addon, clean_scene, corpus_dir, xdir, name):
    """Irrlicht ignores AnimTicksPerSecond and plays key times as frames: the exported file must
    move the same at the same Irrlicht frames (at keys: Irrlicht 1.8 lerps nearby rotation keys
    without normalizing, so between keys its motion depends on the frames' axes, which the
    exporter may write turned; D3DX's does not, test_export_corpus_animation checks it)."""
    import interop_clients
    import needs

    needs.require("Irrlicht (irr_probe)" not in interop_clients.missing_clients(),
                  "irr_probe (bash ../shared/tools/clients/setup.sh)")
    src = next(p for p in corpus_dir.rglob("*") if p.name == name)
    mod(addon, "importer").import_file(bpy.context, str(src))
    out = xdir / "again.x"
    export(addon, out, format="txt", instance_meshes=False)
    ticks = sorted({int(t) for s in mod(addon, "xfile_core").read_file(str(src)).animation_sets[:1]
                    for a in s.animations for k in a.keys for t in np.asarray(k.times).ravel()})
    picks = sorted({ticks[0], ticks[len(ticks) // 3], ticks[len(ticks) // 2], ticks[-1]})
    want = interop_clients.irr_frames(src, picks)
    got = interop_clients.irr_frames(out, picks)
    size = float(np.linalg.norm(np.ptp(want[picks[0]], axis=0)))
    for f in picks:
        assert _nearest(got[f], want[f]) < 1e-4 * size, f
        assert _nearest(want[f], got[f]) < 1e-4 * size, f


def test_frame_numbers_for_irrlicht(addon, clean_scene, xdir):
    ob = cube_object("Box")
    key_object(ob, 1, (0, 0, 0), (0, 0, 0))
    key_object(ob, 9, (2, 0, 0), (0, 0, 20))
    _linear(ob)
    targets = mod(addon, "exporter.targets")
    path = xdir / "irr.x"
    mod(addon, "exporter").export_file(bpy.context, str(path), targets.options_for("IRRLICHT"))
    model = mod(addon, "xfile_core").read_file(str(path))
    # Key times are the frames; AnimTicksPerSecond is the scene's rate for D3DX.
    assert model.ticks_per_second == 24
    assert model.animation_sets[0].animations[0].keys[0].times.tolist() == [1, 9]
