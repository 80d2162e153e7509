# SPDX-License-Identifier: GPL-3.0-or-later
"""What an artist animates plays the same after export and import: world points of the
evaluated meshes at whole frames and between them, within 1e-5 of the model's size.

Scenes built with bpy: keys off the frame grid, constant steps, sets that key only some
channels, objects moved by bones or empties that are not written, bones whose inheritance
is not Full."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from motion_helpers import armature, at_frame, cube, keys, reimport, sample, weighted_cube, worst
from test_export_common import export, mod

EXACT = 1e-5  # of the model's size


def scene_fps() -> float:
    render = bpy.context.scene.render
    return render.fps / render.fps_base


# --- case 12: a few keys between frames keep the frame rate ----------------------------------------


def mover(extra=(5.5,)) -> bpy.types.Object:
    """A cube with LINEAR location keys at frames 1..10 (x = 0.3 f), and keys at ``extra``
    frames with y = 1 (between whole frames)."""
    ob = cube("Mover")
    frames = sorted([*range(1, 11), *extra])
    keys(ob, "location", [(f, (0.3 * f, 1.0 if f in extra else 0.0, 0.0)) for f in frames])
    return ob


@pytest.mark.parametrize("extra", [(5.5,), (5.5, 7.5)])
def test_a_half_frame_key_keeps_the_scene_at_24_fps(addon, clean_scene, xdir, extra):
    mover(extra)
    probes = [1, 3, 5, 5.25, 5.5, 6, 7.5, 10]
    want = sample(["Mover"], probes)
    path = xdir / "mover.x"
    at_frame(1)
    export(addon, path)
    result = reimport(addon, path)
    assert scene_fps() == 24  # not 48: the keys on whole frames decide
    n = 10 + len(extra)
    line = next(i for i in result.infos if "Animation time base" in i)
    assert f"scene set to 24 fps: 10 of {n} key times are on its 200-tick grid" in line or \
        "every key on a whole frame" in line
    got = sample(["Mover"], probes)
    err, frame, _ = worst(want, got)  # frame for frame, not only at equal times
    assert err <= EXACT, f"frame {frame}: {err:.3g}"


def test_a_true_48_fps_file_still_plays_at_48(addon, clean_scene, xdir):
    ob = cube("Mover")
    keys(ob, "location", [(f, (0.3 * f, 0.0, 0.0)) for f in np.arange(1, 11, 0.5)])
    want = sample(["Mover"], [1, 2.5, 5, 10])
    path = xdir / "half.x"
    export(addon, path)
    reimport(addon, path)
    assert scene_fps() == 48
    # Frame f at 24 fps is frame 2 f at 48 fps.
    got = {f: {"Mover": sample(["Mover"], [2 * f])[2 * f]["Mover"]} for f in want}
    assert worst(want, got)[0] <= EXACT


# --- case 4: constant interpolation holds its value up to the step ---------------------------------

STEP_PROBES = [1, 3, 3.5, 3.99, 4, 5.5, 5.9, 5.99, 6, 8, 9.5, 10]


def steps_scene() -> None:
    """A cube and a bone, both keyed with CONSTANT interpolation."""
    hopper = cube("Hopper")
    keys(hopper, "location", [(1, (0, 0, 0)), (6, (1, 0, 0)), (10, (0.3, 0, 0))], interpolation="CONSTANT")
    rig = armature("Rig", [("Flag", (0, 0, 0), (0, 0, 1), None, False)])
    rig.location = (3, 0, 0)
    weighted_cube("FlagMesh", rig, "Flag", 0.4, (3, 0, 0.8))
    pb = rig.pose.bones["Flag"]
    pb.rotation_mode = "XYZ"
    keys(pb, "rotation_euler", [(1, (0, 0, 0)), (4, (1.2, 0, 0)), (10, (0, 0, 0))], interpolation="CONSTANT")


@pytest.mark.parametrize("fmt", ["txt", "bin"])
def test_constant_steps_are_held_up_to_the_change(addon, clean_scene, xdir, fmt):
    steps_scene()
    want = sample(["Hopper", "FlagMesh"], STEP_PROBES)
    path = xdir / f"steps.{fmt}.x"
    at_frame(1)
    result = export(addon, path, format=fmt)
    assert not any("ramp" in w for w in result.warnings)
    model = mod(addon, "xfile_core").read_file(str(path))
    times = {a.target: sorted({int(t) for k in a.keys for t in k.times})
             for s in model.animation_sets for a in s.animations}
    assert times["Hopper"] == [200, 1199, 1200, 1999, 2000]  # a key one tick before each step
    assert times["Flag"] == [200, 799, 800, 1999, 2000]
    reimport(addon, path)
    assert scene_fps() == 24  # the step partners do not make a finer grid
    got = sample(["Hopper", "FlagMesh"], STEP_PROBES)
    err, frame, name = worst(want, got)
    assert err <= EXACT, f"{name} at frame {frame}: {err:.3g}"


def test_frame_numbers_say_the_steps_ramp_and_keep_frames(addon, clean_scene, xdir):
    """GameGuru reads no AnimTicksPerSecond: frame numbers must stay frame numbers, a step can
    only ramp over one frame there, and the export says so in one line."""
    steps_scene()
    path = xdir / "steps.gg.x"
    at_frame(1)
    result = mod(addon, "exporter").export_file(
        bpy.context, str(path), mod(addon, "exporter.targets").options_for("GAMEGURU"))
    ramps = [w for w in result.warnings if "ramp" in w]
    assert ramps == ["4 constant-interpolation steps play as a one-frame ramp: Key Times is Frame "
                     "Numbers, so they are written in frame numbers, which have no time just before a frame"]
    model = mod(addon, "xfile_core").read_file(str(path))
    assert model.ticks_per_second in (None, 24)
    ticks = np.concatenate([k.times for s in model.animation_sets for a in s.animations for k in a.keys])
    assert ticks.max() <= 10 and np.array_equal(ticks, np.round(ticks))
    times = {a.target: sorted({int(t) for k in a.keys for t in k.times})
             for s in model.animation_sets for a in s.animations}
    # The value is held up to the frame before each step: a one-frame ramp, not one over the segment.
    assert times["Hopper"] == [1, 5, 6, 9, 10] and times["Flag"] == [1, 3, 4, 9, 10]


def test_frame_numbers_never_fall_back_to_ticks(addon, clean_scene, xdir):
    """A key between frames with Key Times 'Frame Numbers': the node is sampled at every whole
    frame (with a warning), not written in 4800 ticks a second behind the user's back."""
    mover((5.5,))
    path = xdir / "frames.x"
    result = export(addon, path, time_base="FRAMES")
    model = mod(addon, "xfile_core").read_file(str(path))
    assert model.ticks_per_second == 24
    (anim,) = model.animation_sets[0].animations
    assert sorted({int(t) for k in anim.keys for t in k.times}) == list(range(1, 11))
    assert any("keys between frames" in w and "Key Times is Frame Numbers" in w for w in result.warnings)


# --- case 3: each set from the rest pose, never from what the previous set left --------------------

ARMS = ("Body", "ArmL", "ArmR", "Tail")
CHANNELS = ("location", "rotation_quaternion", "rotation_euler", "scale")


def rest_pose(arm) -> None:
    for pb in arm.pose.bones:
        pb.location, pb.rotation_quaternion, pb.scale = (0, 0, 0), (1, 0, 0, 0), (1, 1, 1)


def only_action(addon, arm, action):
    """Play ``action`` alone (no NLA) from the rest pose."""
    compat = mod(addon, "blender.compat")
    arm.animation_data.use_nla = False
    rest_pose(arm)
    compat.assign_action(arm, action, action.slots[0] if compat.HAS_SLOTTED_ACTIONS else None)


def walk_and_wave(addon):
    """Walk (playing) keys location, rotation and scale of Body, ArmL and ArmR, ArmL ending at
    scale 1.4; Wave, keyed from the rest pose in a muted NLA track, keys only the rotations of
    ArmL and Tail."""
    compat = mod(addon, "blender.compat")
    arm = armature("Rig", [("Body", (0, 0, 0), (0, 0, 1), None, False),
                           ("ArmL", (0.2, 0, 1), (1.0, 0, 1), "Body", False),
                           ("ArmR", (-0.2, 0, 1), (-1.0, 0, 1), "Body", False),
                           ("Tail", (0, -0.2, 0.2), (0, -1.0, 0.2), "Body", False)])
    for name, loc in zip(ARMS, ((0, 0, 0.5), (0.6, 0, 1), (-0.6, 0, 1), (0, -0.6, 0.2)), strict=True):
        weighted_cube(name + "Mesh", arm, name, 0.3, loc)
    for name in ARMS[:3]:
        pb = arm.pose.bones[name]
        for f, s, z in ((1, 1.0, 0.0), (10, 1.2, 0.1), (20, 1.4, 0.2)):
            pb.scale, pb.location = (s, s, s), (0, z, 0)
            pb.rotation_quaternion = (np.cos(z), np.sin(z), 0, 0)
            for ch in ("location", "rotation_quaternion", "scale"):
                pb.keyframe_insert(ch, frame=f)
    walk = arm.animation_data.action
    walk.name = "Walk"
    walk_slot = getattr(arm.animation_data, "action_slot", None)
    rest_pose(arm)
    arm.animation_data.action = None
    for f, a, b in ((1, 0.0, 0.0), (8, 0.8, 0.8), (15, 0.0, 0.4)):
        pl, pt = arm.pose.bones["ArmL"], arm.pose.bones["Tail"]
        pl.rotation_quaternion = (np.cos(a / 2), 0, np.sin(a / 2), 0)
        pt.rotation_quaternion = (np.cos(b / 2), 0, 0, np.sin(b / 2))
        pl.keyframe_insert("rotation_quaternion", frame=f)
        pt.keyframe_insert("rotation_quaternion", frame=f)
    wave = arm.animation_data.action
    wave.name = "Wave"
    wave_slot = getattr(arm.animation_data, "action_slot", None)
    arm.animation_data.action = None
    compat.stash_in_nla(arm, wave, wave_slot, mute=True)
    compat.assign_action(arm, walk, walk_slot)
    return arm, walk, wave


def test_each_set_is_sampled_from_the_rest_pose(addon, clean_scene, xdir):
    arm, walk, wave = walk_and_wave(addon)
    meshes = [n + "Mesh" for n in ARMS]
    probes = [1, 5, 8, 12, 15]
    want = {}
    for action in (walk, wave):
        only_action(addon, arm, action)
        want[action.name] = sample(meshes, probes)
    compat = mod(addon, "blender.compat")
    compat.assign_action(arm, walk, walk.slots[0] if compat.HAS_SLOTTED_ACTIONS else None)
    arm.animation_data.use_nla = True
    arm.pose.bones["Tail"].rotation_quaternion = (0.9, 0.1, 0.3, 0.2)  # a pose no action gives
    at_frame(1)
    def pose():
        return np.concatenate([np.ravel(getattr(pb, c)) for pb in arm.pose.bones for c in CHANNELS])

    before = pose()
    path = xdir / "sets.x"
    export(addon, path)
    # The export leaves the user's pose as it was (Tail's is keyed by Wave only, not playing).
    np.testing.assert_array_equal(pose(), before)
    model = mod(addon, "xfile_core").read_file(str(path))
    wave_set = next(s for s in model.animation_sets if s.name == "Wave")
    arm_l = next(a for a in wave_set.animations if a.target == "ArmL")
    for key in arm_l.keys:
        if key.key_type == 1:  # Walk ends at scale 1.4: Wave must not inherit it
            np.testing.assert_allclose(key.values, 1.0, atol=1e-6)
    reimport(addon, path)
    rig = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    for name in ("Walk", "Wave"):
        only_action(addon, rig, bpy.data.actions[name])
        err, frame, mesh = worst(want[name], sample(meshes, probes))
        assert err <= EXACT, f"{name}: {mesh} at frame {frame}: {err:.3g}"


# --- case 2: what moves an object but is not written -------------------------------------------


def helper_rig(interpolation: str) -> None:
    """Root (deforms Body) and Helper (does not deform, keyed Euler X 0 -> 1.5), and Prop
    parented to Helper, hanging out to the side."""
    rig = armature("Rig", [("Root", (0, 0, 0), (0, 0, 1), None, False),
                           ("Helper", (0, 0, 1), (0, 0, 1.5), "Root", False)])
    rig.data.bones["Helper"].use_deform = False
    weighted_cube("Body", rig, "Root", 0.5, (0, 0, 0.5))
    prop = cube("Prop", 0.3)
    prop.parent, prop.parent_type, prop.parent_bone = rig, "BONE", "Helper"
    prop.location = (0.0, 0.5, 0.0)
    pb = rig.pose.bones["Helper"]
    pb.rotation_mode = "XYZ"
    keys(pb, "rotation_euler", [(1, (0, 0, 0)), (10, (1.5, 0, 0))], interpolation=interpolation)


def spinner_with_prop() -> None:
    """An empty turning about Z (0 -> 1.5 rad), Prop hanging on it one unit out."""
    spinner = bpy.data.objects.new("Spinner", None)
    bpy.context.scene.collection.objects.link(spinner)
    keys(spinner, "rotation_euler", [(1, (0, 0, 0)), (10, (0, 0, 1.5))])
    prop = cube("Prop", 0.3)
    prop.parent = spinner
    prop.location = (1.0, 0, 0)


def prop_keys(addon, path) -> int:
    model = mod(addon, "xfile_core").read_file(str(path))
    return max((len(k.times) for s in model.animation_sets for a in s.animations if a.target == "Prop"
                for k in a.keys), default=0)


@pytest.mark.parametrize("interpolation", ["BEZIER", "LINEAR"])
def test_an_object_on_a_left_out_bone_follows_it(addon, clean_scene, xdir, interpolation):
    helper_rig(interpolation)
    probes = [1, 4, 7, 10]
    want = sample(["Prop", "Body"], probes)
    at_frame(1)
    path = xdir / "helper.x"
    export(addon, path, deform_bones_only=True)
    assert prop_keys(addon, path) >= 10  # every frame: Helper turns it along an arc
    reimport(addon, path)
    err, frame, name = worst(want, sample(["Prop", "Body"], probes))
    assert err <= EXACT, f"{name} at frame {frame}: {err:.3g}"


def test_an_object_on_a_left_out_empty_follows_it(addon, clean_scene, xdir):
    spinner_with_prop()
    probes = [1, 4, 7, 10]
    want = sample(["Prop"], probes)
    at_frame(1)
    path = xdir / "spinner.x"
    export(addon, path, object_types={"MESH"})
    assert prop_keys(addon, path) >= 10
    reimport(addon, path)
    err, frame, _ = worst(want, sample(["Prop"], probes))
    assert err <= EXACT, f"frame {frame}: {err:.3g}"


def test_a_still_left_out_bone_adds_no_animation(addon, clean_scene, xdir):
    helper_rig("LINEAR")
    rig = bpy.data.objects["Rig"]
    rig.animation_data_clear()
    path = xdir / "still.x"
    export(addon, path, deform_bones_only=True)
    assert mod(addon, "xfile_core").read_file(str(path)).animation_sets == []


# --- case 1: bones that do not inherit fully -------------------------------------------------------


def two_bones(inherit_scale: str = "FULL", inherit_rotation: bool = True) -> None:
    """Upper (scale keyed (1,1,1) -> (2,0.5,1), or with ``inherit_rotation`` off its Euler X
    0 -> 1.2) and Lower, connected, keyed once 40 degrees about its z (which mixes the axes
    Upper scales differently), a cube skinned to Lower."""
    rig = armature("Rig", [("Upper", (0, 0, 0), (0, 0, 0.3), None, False),
                           ("Lower", (0, 0, 0.3), (0, 0, 0.6), "Upper", True)])
    lower = rig.data.bones["Lower"]
    lower.inherit_scale = inherit_scale
    lower.use_inherit_rotation = inherit_rotation
    pu, pl = rig.pose.bones["Upper"], rig.pose.bones["Lower"]
    if inherit_rotation:
        keys(pu, "scale", [(1, (1, 1, 1)), (10, (2, 0.5, 1))], interpolation="BEZIER")
    else:
        pu.rotation_mode = "XYZ"
        keys(pu, "rotation_euler", [(1, (0, 0, 0)), (10, (1.2, 0, 0))], interpolation="BEZIER")
    pl.rotation_quaternion = (np.cos(0.35), 0, 0, np.sin(0.35))
    pl.keyframe_insert("rotation_quaternion", frame=1)
    weighted_cube("Box", rig, "Lower", 0.3, (0, 0, 0.45))


def key_types(addon, path) -> dict:
    model = mod(addon, "xfile_core").read_file(str(path))
    return {a.target: {k.key_type: len(k.times) for k in a.keys}
            for s in model.animation_sets for a in s.animations}


PROBES_1 = [1, 4, 7, 10]


@pytest.mark.parametrize("mode", ["NONE", "ALIGNED", "AVERAGE"])
def test_a_sheared_local_is_written_as_matrix_keys(addon, clean_scene, xdir, mode):
    """Inherit Scale None (Aligned, Average) under a non-uniformly scaled parent: Lower's local
    matrix is sheared. Its Animation alone gets matrix keys at every frame over Upper's keys;
    the file, played as the format says, is Blender's motion; the info line says that readers
    which split matrix keys into rotation, scale and position lose the shear."""
    from motion_helpers import file_points

    two_bones(mode)
    want = sample(["Box"], PROBES_1)
    at_frame(1)
    path = xdir / f"shear_{mode}.x"
    result = export(addon, path)
    kinds = key_types(addon, path)
    assert set(kinds["Lower"]) == {4} and kinds["Lower"][4] >= 10
    assert set(kinds["Upper"]) <= {0, 1, 2}
    (line,) = [i for i in result.infos if i.startswith("matrix keys")]
    set_name = mod(addon, "xfile_core").read_file(str(path)).animation_sets[0].name
    assert line.startswith(f"matrix keys written for 1 animation ('Lower' in '{set_name}'): the local matrix "
                           f"has shear (Inherit Scale {mode.title()} under a non-uniformly scaled parent)")
    assert "Irrlicht" in line and "lose the shear" in line
    assert not any("matrix keys" in w for w in result.warnings)
    got = {f: {"Box": file_points(addon, path, f)["Box"]} for f in PROBES_1}
    err, frame, _ = worst(want, got)
    assert err <= EXACT, f"frame {frame}: {err:.3g}"


@pytest.mark.parametrize(("mode", "rotation"), [("FULL", True), ("FIX_SHEAR", True), ("FULL", False)])
def test_bones_without_shear_keep_their_keys_and_round_trip(addon, clean_scene, xdir, mode, rotation):
    """Full and Fix Shear: no matrix keys anywhere (other files keep their keys). Inherit
    Rotation off under a rotating parent (a hinge) needs no shear, but Lower's local changes at
    Upper's keys: it gets every frame over them and comes back exact (it was 29 % off)."""
    two_bones(mode, rotation)
    want = sample(["Box"], PROBES_1)
    at_frame(1)
    path = xdir / "full.x"
    result = export(addon, path)
    kinds = key_types(addon, path)
    assert all(4 not in k for k in kinds.values())
    assert not any(i.startswith("matrix keys") for i in result.infos)
    if not rotation:
        assert max(kinds["Lower"].values()) >= 10
    reimport(addon, path)
    err, frame, _ = worst(want, sample(["Box"], PROBES_1))
    assert err <= EXACT, f"frame {frame}: {err:.3g}"


def test_what_only_bones_move_gets_no_frame_keys(addon, clean_scene, xdir):
    """A skinned mesh and a prop parented to a rig whose bone a constraint turns: the bone is
    sampled at every frame, but neither the skin's frame (readers play skins by their bones) nor
    the prop's (the rig object itself does not move) is keyed."""
    helper_rig("LINEAR")
    rig = bpy.data.objects["Rig"]
    body = bpy.data.objects["Body"]
    body.parent = rig
    target = bpy.data.objects.new("Target", None)
    bpy.context.scene.collection.objects.link(target)
    keys(target, "location", [(1, (0, 1, 2)), (10, (1, 1, 2))])
    con = rig.pose.bones["Root"].constraints.new("DAMPED_TRACK")
    con.target = target
    prop = cube("Side", 0.2)
    prop.parent = rig
    path = xdir / "constrained.x"
    export(addon, path)
    model = mod(addon, "xfile_core").read_file(str(path))
    targets = {a.target for s in model.animation_sets for a in s.animations}
    assert "Root" in targets
    assert not targets & {"Body", "Side"}
