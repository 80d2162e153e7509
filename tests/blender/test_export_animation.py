# SPDX-License-Identifier: GPL-3.0-or-later
"""Animation export: what plays is sampled into one AnimationSet, and the importer plays it back."""

from __future__ import annotations

import subprocess

import bpy
import needs
import numpy as np
from test_export_common import cube_object, export, link, mod, rot
from test_export_skin import deformed_world, rig

TPF = 200  # ticks per frame of a new action: 4800 ticks per second at the default 24 fps


def key_object(ob, frame, loc, rot_deg, scale=(1.0, 1.0, 1.0)):
    ob.location = loc
    ob.rotation_euler = rot(*rot_deg)
    ob.scale = scale
    for path in ("location", "rotation_euler", "scale"):
        ob.keyframe_insert(path, frame=frame)


def worlds_at(frames, names):
    out = {}
    scene = bpy.context.scene
    for f in frames:
        scene.frame_set(f)
        out[f] = {n: np.array(bpy.data.objects[n].matrix_world) for n in names}
    return out


def reimport(addon, path):
    bpy.ops.wm.read_homefile(use_empty=True)
    result = mod(addon, "importer").import_file(bpy.context, str(path))
    bpy.context.view_layer.update()
    return result


def test_object_animation_round_trip(addon, clean_scene, xdir):
    parent = link(bpy.data.objects.new("Spinner", None))
    key_object(parent, 1, (0, 0, 0), (0, 0, 0))
    key_object(parent, 12, (2, 0, 1), (0, 0, 90))
    child = cube_object("Box")
    child.parent = parent
    key_object(child, 1, (1, 0, 0), (0, 0, 0))
    key_object(child, 6, (1, 2, 0), (30, 0, 0), (1.0, 2.0, 1.0))
    key_object(child, 12, (0, 0, 3), (0, 45, 0))
    still = cube_object("Still")
    still.location = (5, 5, 5)
    bpy.context.scene.frame_set(4)
    frames = [1, 3, 6, 9, 12]
    before = worlds_at(frames, ["Spinner", "Box", "Still"])
    bpy.context.scene.frame_set(4)
    path = xdir / "anim.x"
    result = export(addon, path, format="bin", float_size=64)
    assert result.warnings == []
    assert bpy.context.scene.frame_current == 4  # the user's frame is put back

    model = mod(addon, "xfile_core").read_file(str(path))
    (aset,) = model.animation_sets
    assert aset.name == "BoxAction"
    # A new action: 4800 ticks per second (200 a frame at 24 fps), with AnimTicksPerSecond.
    assert model.ticks_per_second == 4800
    targets = sorted(a.target for a in aset.animations)
    assert targets == ["Box", "Spinner"]  # Still is not animated
    anim = next(a for a in aset.animations if a.target == "Box")
    assert [k.key_type for k in anim.keys] == [0, 1, 2]
    # Bezier keys at 1, 6 and 12: the file interpolates linearly, so every whole frame between.
    assert anim.keys[0].times.tolist() == [TPF * f for f in range(1, 13)]
    np.testing.assert_allclose(np.linalg.norm(anim.keys[0].values, axis=1), 1.0, atol=1e-9)

    reimport(addon, path)
    after = worlds_at(frames, ["Spinner", "Box", "Still"])
    for f in frames:
        for n in ("Spinner", "Box", "Still"):
            np.testing.assert_allclose(after[f][n], before[f][n], atol=1e-5, err_msg=f"{n} at frame {f}")


def test_armature_animation_round_trip(addon, clean_scene, xdir):
    arm_ob, box = rig(pose=False)
    fore = arm_ob.pose.bones["Fore"]
    fore.rotation_mode = "XYZ"
    for f, angle in ((1, 0), (8, 60), (16, -30)):
        fore.rotation_euler = rot(angle, 0, 0)
        fore.keyframe_insert("rotation_euler", frame=f)
    upper = arm_ob.pose.bones["Upper"]
    for f, y in ((1, 0.0), (16, 1.0)):
        upper.location = (0.0, y, 0.0)
        upper.keyframe_insert("location", frame=f)
    frames = [1, 5, 8, 12, 16]
    before = {}
    for f in frames:
        bpy.context.scene.frame_set(f)
        before[f] = deformed_world(box)
    bpy.context.scene.frame_set(1)
    path = xdir / "rig_anim.x"
    export(addon, path, format="bin", float_size=64)
    model = mod(addon, "xfile_core").read_file(str(path))
    assert sorted(a.target for a in model.animation_sets[0].animations) == ["Fore", "Upper"]

    reimport(addon, path)
    box2 = bpy.data.objects["Arm"]
    for f in frames:
        bpy.context.scene.frame_set(f)
        np.testing.assert_allclose(deformed_world(box2), before[f], atol=1e-4, err_msg=f"frame {f}")


def test_no_animation_option_and_static_scene(addon, clean_scene, xdir):
    ob = cube_object("Box")
    key_object(ob, 1, (0, 0, 0), (0, 0, 0))
    key_object(ob, 5, (1, 0, 0), (0, 0, 0))
    path = xdir / "off.x"
    export(addon, path, export_animation=False)
    assert mod(addon, "xfile_core").read_file(str(path)).animation_sets == []
    bpy.ops.wm.read_homefile(use_empty=True)
    cube_object("Static")
    export(addon, path)
    model = mod(addon, "xfile_core").read_file(str(path))
    assert model.animation_sets == [] and model.ticks_per_second is None


WALK_KEYS = [(1, (0, 0, 0), (0, 0, 0)), (10, (4, 0, 0), (0, 0, 0))]
JUMP_KEYS = [(1, (0, 0, 0), (0, 0, 0)), (20, (0, 0, 2), (0, 0, 180))]


def keyed_action(ob, name: str, keys) -> bpy.types.Action:
    """A new action on ``ob`` with (frame, location, rotation in degrees) keys, left unassigned."""
    for frame, loc, rot_deg in keys:
        key_object(ob, frame, loc, rot_deg)
    action = ob.animation_data.action
    action.name = name
    ob.animation_data.action = None
    return action


def play_with_stashed(addon, ob, playing, stashed) -> None:
    """``playing`` assigned, ``stashed`` in a muted NLA track: how the importer leaves two sets."""
    compat = mod(addon, "blender.compat")

    def slot(action):
        return action.slots[0] if compat.HAS_SLOTTED_ACTIONS else None

    compat.stash_in_nla(ob, stashed, slot(stashed), mute=True)
    compat.assign_action(ob, playing, slot(playing))


def _play(addon, ob, action):
    """Make ``action`` play on ``ob`` alone (test helper, as a user would)."""
    compat = mod(addon, "blender.compat")
    slot = None
    if compat.HAS_SLOTTED_ACTIONS and len(action.slots):
        slot = action.slots[0]
    ob.animation_data.use_nla = False
    compat.assign_action(ob, action, slot)


def test_stashed_actions_become_more_animation_sets(addon, clean_scene, xdir):
    ob = cube_object("Walker")
    walk = keyed_action(ob, "Walk", WALK_KEYS)
    jump = keyed_action(ob, "Jump", JUMP_KEYS)
    # Jump plays; Walk waits in a muted NLA track, as the importer leaves a second set
    play_with_stashed(addon, ob, jump, walk)
    want_jump = worlds_at([1, 7, 20], ["Walker"])
    bpy.context.scene.frame_set(3)
    path = xdir / "sets.x"
    export(addon, path, format="bin", float_size=64)
    # the user's assignment is back
    assert ob.animation_data.action == jump and ob.animation_data.use_nla
    assert bpy.context.scene.frame_current == 3
    model = mod(addon, "xfile_core").read_file(str(path))
    assert [a.name for a in model.animation_sets] == ["Jump", "Walk"]
    assert model.animation_sets[1].animations[0].keys[0].times.tolist() == [TPF * f for f in range(1, 11)]
    _play(addon, ob, walk)
    want_walk = worlds_at([1, 5, 10], ["Walker"])

    reimport(addon, path)
    ob2 = bpy.data.objects["Walker"]
    assert ob2.animation_data.action.name == "Jump"
    got = worlds_at([1, 7, 20], ["Walker"])
    for f in (1, 7, 20):
        np.testing.assert_allclose(got[f]["Walker"], want_jump[f]["Walker"], atol=1e-5)
    _play(addon, ob2, bpy.data.actions["Walk"])
    got = worlds_at([1, 5, 10], ["Walker"])
    for f in (1, 5, 10):
        np.testing.assert_allclose(got[f]["Walker"], want_walk[f]["Walker"], atol=1e-5)


def test_a_longer_muted_set_does_not_stretch_what_plays(addon, clean_scene, xdir):
    # Walk (frames 1-10) plays; Jump (1-20) waits in a muted track, as the importer stashes
    # a file's further sets. The first set is Walk's 10 frames, not 20 (Testwuson.X had its
    # 24-frame set written 88 frames long, holding the last pose).
    ob = cube_object("Walker")
    jump = keyed_action(ob, "Jump", JUMP_KEYS)
    walk = keyed_action(ob, "Walk", WALK_KEYS)
    play_with_stashed(addon, ob, walk, jump)
    path = xdir / "sets.x"
    export(addon, path, format="bin", float_size=64)
    sets = mod(addon, "xfile_core").read_file(str(path)).animation_sets
    assert [a.name for a in sets] == ["Walk", "Jump"]
    assert [k.times.tolist() for k in sets[0].animations[0].keys] == [[TPF * f for f in range(1, 11)]] * 3
    assert sets[1].animations[0].keys[0].times.tolist() == [TPF * f for f in range(1, 21)]
    # An NLA strip that is not muted does play: its place in the scene counts.
    ob.animation_data.nla_tracks[0].mute = False
    ob.animation_data.nla_tracks[0].strips[0].frame_start_ui = 30  # moves the strip to 30-49
    bpy.context.view_layer.update()
    export(addon, path, format="bin", float_size=64)
    first = mod(addon, "xfile_core").read_file(str(path)).animation_sets[0]
    assert first.animations[0].keys[0].times.tolist() == [TPF * f for f in range(1, 50)]


def test_assimp_reads_the_animation(addon, clean_scene, xdir):
    needs.assimp()
    arm_ob, _ = rig(pose=False)
    fore = arm_ob.pose.bones["Fore"]
    for f, angle in ((1, 0), (10, 90)):
        fore.rotation_euler = rot(angle, 0, 0)
        fore.keyframe_insert("rotation_euler", frame=f)
    path = xdir / "anim.x"
    export(addon, path, format="txt")
    out = subprocess.run(["assimp", "info", str(path), "-r"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    counts = dict(line.split(":", 1) for line in out.stdout.splitlines()
                  if line.startswith(("Animations:", "Animation Channels:", "Bones:")))
    # Only the bone with keys is animated (the other keeps its frame matrix).
    assert {k: int(v) for k, v in counts.items()} == {"Animations": 1, "Animation Channels": 1, "Bones": 2}


# --- F-curve sampling (exporter/fcurve_pose.py) against frame_set sampling --------------------


def _model_keys(addon, path) -> dict:
    """{(set, target, key type): (times, values)} of an exported file."""
    model = mod(addon, "xfile_core").read_file(str(path))
    return {(s.name, a.target, k.key_type): (np.asarray(k.times), np.asarray(k.values))
            for s in model.animation_sets for a in s.animations for k in a.keys}


def _export_both_ways(addon, monkeypatch, xdir, name: str) -> tuple[dict, dict, int]:
    """Keys exported as shipped and with every node forced through frame_set, and how many
    frame changes the shipped export made."""
    changes = []

    def count(scene, *args):
        changes.append(scene.frame_current)

    bpy.app.handlers.frame_change_pre.append(count)
    try:
        export(addon, xdir / f"{name}.x", format="bin", float_size=64)
    finally:
        bpy.app.handlers.frame_change_pre.remove(count)
    fast = _model_keys(addon, xdir / f"{name}.x")
    monkeypatch.setattr(mod(addon, "exporter.fcurve_pose").FCurvePoser, "local", lambda self, key: None)
    export(addon, xdir / f"{name}_slow.x", format="bin", float_size=64)
    monkeypatch.undo()
    return fast, _model_keys(addon, xdir / f"{name}_slow.x"), len(changes)


def _assert_same_keys(fast: dict, slow: dict) -> None:
    assert sorted(fast) == sorted(slow)
    for k in slow:
        np.testing.assert_array_equal(fast[k][0], slow[k][0], err_msg=str(k))
        np.testing.assert_allclose(fast[k][1], slow[k][1], atol=2e-6, err_msg=str(k))


def _chain_rig() -> bpy.types.Object:
    """Three bones: Root (quaternion), Mid (ZXY Euler, bent), Hand (axis-angle, connected)."""
    arm = bpy.data.armatures.new("Chain")
    arm_ob = link(bpy.data.objects.new("Chain", arm))
    bpy.context.view_layer.objects.active = arm_ob
    bpy.ops.object.mode_set(mode="EDIT")
    root = arm.edit_bones.new("Root")
    root.head, root.tail = (0, 0, 0), (0, 0, 1)
    mid = arm.edit_bones.new("Mid")
    mid.head, mid.tail, mid.roll = (0, 0.2, 1.2), (0.5, 0.5, 2.0), 0.4
    mid.parent = root
    hand = arm.edit_bones.new("Hand")
    hand.head, hand.tail = mid.tail, (1.0, 0.5, 2.5)
    hand.parent, hand.use_connect = mid, True
    bpy.ops.object.mode_set(mode="OBJECT")
    pb = arm_ob.pose.bones
    pb["Root"].rotation_mode = "QUATERNION"
    pb["Mid"].rotation_mode = "ZXY"
    pb["Hand"].rotation_mode = "AXIS_ANGLE"
    for f, a in ((1, 0.0), (7, 0.8), (13, -0.5)):
        pb["Root"].rotation_quaternion = (np.cos(a / 2), np.sin(a / 2) * 0.6, 0.0, np.sin(a / 2) * 0.8)
        pb["Root"].scale = (1.0 + 0.2 * a, 1.0, 1.0 - 0.1 * a)
        pb["Mid"].rotation_euler = (a, 0.5 * a, -a)
        pb["Mid"].location = (0.1 * a, 0.0, 0.3 * a)
        pb["Hand"].rotation_axis_angle = (a * 2, 1.0, 1.0, 0.0)
        pb["Hand"].location = (0.0, 1.0, 0.0)  # connected: Blender ignores it
        for b, paths in (("Root", ("rotation_quaternion", "scale")), ("Mid", ("rotation_euler", "location")),
                         ("Hand", ("rotation_axis_angle", "location"))):
            for p in paths:
                pb[b].keyframe_insert(p, frame=f)
        arm_ob.location = (a, 0.0, 0.5)
        arm_ob.keyframe_insert("location", frame=f)  # the armature moves too
    return arm_ob


def test_fcurve_sampling_matches_frame_set_sampling(addon, clean_scene, xdir, monkeypatch):
    _chain_rig()
    spinner = link(bpy.data.objects.new("Spinner", None))
    spinner.delta_rotation_euler = (0.0, 0.0, 0.3)
    spinner.delta_scale = (1.0, 2.0, 1.0)
    key_object(spinner, 1, (0, 0, 0), (0, 0, 0))
    key_object(spinner, 13, (2, 0, 1), (0, 0, 90), (1.5, 1.0, 1.0))
    spinner.location = (3.0, 1.0, 0.0)
    bpy.context.view_layer.update()
    box = cube_object("Box")
    box.parent = spinner
    box.matrix_parent_inverse = np.linalg.inv(np.array(spinner.matrix_world)).T.tolist()
    box.rotation_mode = "QUATERNION"
    for f, q in ((1, (1, 0, 0, 0)), (9, (0.0, 0.0, 1.0, 0.0))):  # a half turn: long way avoided
        box.rotation_quaternion = q
        box.location = (f * 0.1, 0.0, 0.0)
        box.keyframe_insert("rotation_quaternion", frame=f)
        box.keyframe_insert("location", frame=f)
    bpy.context.scene.frame_set(5)

    fast, slow, changes = _export_both_ways(addon, monkeypatch, xdir, "fcurves")
    # 13 frames sampled: only the first and last are evaluated (the check), and the user's back.
    assert changes <= 3
    assert bpy.context.scene.frame_current == 5
    targets = sorted({t for _, t, _ in fast})
    assert targets == ["Box", "Hand", "Mid", "Root", "Spinner"]
    assert {s for s, _, _ in fast} == {"BoxAction"}  # what plays: one set, named by the first object
    assert fast[("BoxAction", "Root", 0)][0].tolist() == [TPF * f for f in range(1, 14)]
    _assert_same_keys(fast, slow)


def test_constraints_and_drivers_are_sampled_per_frame(addon, clean_scene, xdir, monkeypatch):
    target = cube_object("Target")
    key_object(target, 1, (0, 0, 0), (0, 0, 0))
    key_object(target, 10, (0, 0, 0), (0, 0, 90))
    follower = cube_object("Follower")
    key_object(follower, 1, (1, 0, 0), (0, 0, 0))
    key_object(follower, 10, (1, 3, 0), (0, 0, 0))
    con = follower.constraints.new("COPY_ROTATION")
    con.target = target
    driven = cube_object("Driven")
    fc = driven.driver_add("location", 0)
    fc.driver.type = "SCRIPTED"
    fc.driver.expression = "frame * 0.5"
    bpy.context.scene.frame_set(1)

    fast, slow, changes = _export_both_ways(addon, monkeypatch, xdir, "constraints")
    assert changes >= 10  # the F-curves do not give these: every frame is evaluated
    _assert_same_keys(fast, slow)
    # What plays, not what the F-curves say: the target's turn, the driver's value.
    set_name = next(s for s, t, _ in fast if t == "Follower")
    times, q = fast[(set_name, "Follower", 0)]
    # The target's 90-degree turn about Blender's Z (the file's Y): |q| = (cos 45, 0, sin 45, 0).
    np.testing.assert_allclose(np.abs(q[times.tolist().index(10 * TPF)]),
                               [np.sqrt(0.5), 0, np.sqrt(0.5), 0], atol=1e-5)
    times, t = fast[(set_name, "Driven", 2)]
    np.testing.assert_allclose(t[:, 0], times / TPF * 0.5, atol=1e-6)
