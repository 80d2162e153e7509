# SPDX-License-Identifier: GPL-3.0-or-later
"""Which actions become AnimationSets: what plays now, the NLA tracks' actions, and (Animation
Sets "All Actions", the default) the actions of exported objects kept only by a fake user; one
info line names the sets written and the actions left out."""

from __future__ import annotations

import math

import bpy
import pytest
from motion_helpers import armature, reimport, sample, weighted_cube, worst
from test_export_common import export, link, mod

EXACT = 1e-5
PROBES = [1, 4, 8, 12]


def character(addon):
    """Rig with one bone and a skinned cube; actions Idle (playing), Run and Jump (a fake user,
    no NLA track), each turning the bone about another axis; an empty Spinner playing its own
    SpinnerAction, whose rotation_euler path resolves on Rig too."""
    compat = mod(addon, "blender.compat")
    arm = armature("Rig", [("Bone", (0, 0, 0), (0, 0, 1), None, False)])
    weighted_cube("Box", arm, "Bone", 0.5, (0, 0, 0.75))
    pb = arm.pose.bones["Bone"]
    made = {}
    for name, axis, end in (("Idle", 0, 4), ("Run", 1, 8), ("Jump", 2, 12)):
        arm.animation_data_create().action = None
        for f, a in ((1, 0.0), (end, 0.9)):
            q = [math.cos(a / 2), 0, 0, 0]
            q[1 + axis] = math.sin(a / 2)
            pb.rotation_quaternion = q
            pb.keyframe_insert("rotation_quaternion", frame=f)
        act = arm.animation_data.action
        act.name = name
        act.use_fake_user = True
        made[name] = (act, getattr(arm.animation_data, "action_slot", None))
    spinner = link(bpy.data.objects.new("Spinner", None))
    spinner.keyframe_insert("rotation_euler", frame=1)
    spinner.rotation_euler = (0, 0, 1)
    spinner.keyframe_insert("rotation_euler", frame=5)
    spinner.animation_data.action.name = "SpinnerAction"
    pb.rotation_quaternion = (1, 0, 0, 0)
    compat.assign_action(arm, *made["Idle"])
    return arm, made


def alone(addon, arm, action, slot=None):
    """``action`` alone on ``arm``, from the rest pose (the truth for its set)."""
    compat = mod(addon, "blender.compat")
    for pb in arm.pose.bones:
        pb.rotation_quaternion = (1, 0, 0, 0)
    if compat.HAS_SLOTTED_ACTIONS and slot is None:
        slot = next(s for s in action.slots if s.identifier == "OB" + arm.name)
    compat.assign_action(arm, action, slot)


def sets_line(infos):
    (line,) = [i for i in infos if "animation set" in i and "written" in i]
    return line


def test_actions_kept_by_a_fake_user_are_written(addon, clean_scene, xdir):
    arm, made = character(addon)
    want = {}
    for name, (act, slot) in made.items():
        alone(addon, arm, act, slot)
        want[name] = sample(["Box"], PROBES)
    alone(addon, arm, *made["Idle"])
    path = xdir / "character.x"
    result = export(addon, path)
    assert arm.animation_data.action == made["Idle"][0]  # the assignment is put back
    model = mod(addon, "xfile_core").read_file(str(path))
    assert [s.name for s in model.animation_sets] == ["Idle", "Jump", "Run"]
    idle = model.animation_sets[0]
    assert {a.target for a in idle.animations} == {"Bone", "Spinner"}  # Spinner plays now: in Idle
    assert all({a.target for a in s.animations} == {"Bone"} for s in model.animation_sets[1:])
    line = sets_line(result.infos)
    assert line == "3 animation sets written: 'Idle' (what plays now), 'Jump', 'Run' (in no NLA track)"
    assert not any("animation set" in w for w in result.warnings)
    reimport(addon, path)
    rig = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    for name in made:
        alone(addon, rig, bpy.data.actions[name])
        err, frame, _ = worst(want[name], sample(["Box"], PROBES))
        assert err <= EXACT, f"{name} at frame {frame}: {err:.3g}"


@pytest.mark.parametrize(("choice", "sets", "left"), [
    ("NLA", ["Idle"], "'Jump' (in no NLA track; Animation Sets 'All Actions' writes it), "
                      "'Run' (in no NLA track; Animation Sets 'All Actions' writes it)"),
    ("ACTIVE", ["Idle"], "'Jump' (in no NLA track; Animation Sets 'All Actions' writes it), "
                         "'Run' (in no NLA track; Animation Sets 'All Actions' writes it)"),
])
def test_fewer_sets_name_the_actions_left_out(addon, clean_scene, xdir, choice, sets, left):
    character(addon)
    path = xdir / "character.x"
    result = export(addon, path, animation_sets=choice)
    model = mod(addon, "xfile_core").read_file(str(path))
    assert [s.name for s in model.animation_sets] == sets
    assert sets_line(result.infos) == f"1 animation set written: 'Idle' (what plays now); left out: {left}"


def test_nla_tracks_only_with_active(addon, clean_scene, xdir):
    arm, made = character(addon)
    compat = mod(addon, "blender.compat")
    compat.stash_in_nla(arm, *made["Run"], mute=True)
    path = xdir / "nla.x"
    result = export(addon, path, animation_sets="NLA")
    model = mod(addon, "xfile_core").read_file(str(path))
    assert [s.name for s in model.animation_sets] == ["Idle", "Run"]
    assert sets_line(result.infos).startswith("2 animation sets written: 'Idle' (what plays now), 'Run' "
                                              "(in an NLA track); left out: 'Jump' (in no NLA track")
    result = export(addon, path, animation_sets="ACTIVE")
    assert "'Run' (in an NLA track; Animation Sets 'NLA Tracks' or 'All Actions' writes it)" in \
        sets_line(result.infos)


def test_actions_that_are_not_the_exports_are_told_or_left_alone(addon, clean_scene, xdir):
    """A pose asset and an action no exported object fits are named in the left-out list; the
    action an object that is not exported plays is not this export's business."""
    _, made = character(addon)
    pose = made["Jump"][0]
    pose.asset_mark()
    other = link(bpy.data.objects.new("Other", None))
    other.keyframe_insert("location", frame=1)
    other.animation_data.action.name = "OtherAction"
    ghost = bpy.data.actions.new("Ghost")
    ghost.use_fake_user = True
    fcurves, _ = mod(addon, "blender.compat").action_fcurves(ghost, other)
    fcurves('pose.bones["Nobody"].location', 0, "Nobody").keyframe_points.insert(1, 0.0)
    other.animation_data.action = made_other = bpy.data.actions["OtherAction"]
    assert made_other is not None
    path = xdir / "character.x"
    result = export(addon, path, object_types={"ARMATURE", "MESH"})
    model = mod(addon, "xfile_core").read_file(str(path))
    assert [s.name for s in model.animation_sets] == ["Idle", "Run"]
    line = sets_line(result.infos)
    assert "'Ghost' (animates no exported object)" in line
    assert "'Jump' (a pose asset)" in line
    assert "OtherAction" not in line and "SpinnerAction" not in line


def test_x_convert_and_the_operator_offer_the_choice(addon, clean_scene, xdir, capfd):
    character(addon)
    blend = xdir / "character.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    arguments = mod(addon, "cli.arguments")
    parse = arguments.build_parser().parse_args
    assert arguments.animation_options(parse(["a.blend"]))[1]["animation_sets"] == "ACTIONS"
    nla = parse(["a.blend", "--animation-sets", "nla"])
    assert arguments.animation_options(nla)[1]["animation_sets"] == "NLA"
    for choice, want in (("actions", ["Idle", "Jump", "Run"]), ("active", ["Idle"])):
        out = xdir / f"{choice}.x"
        assert addon.cli.main([str(blend), "-o", str(out), "--animation-sets", choice]) == 0
        assert [s.name for s in mod(addon, "xfile_core").read_file(str(out)).animation_sets] == want
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    path = xdir / "op.x"
    capfd.readouterr()
    assert bpy.ops.export_scene.directx_x(filepath=str(path), animation_sets="NLA") == {'FINISHED'}
    assert [s.name for s in mod(addon, "xfile_core").read_file(str(path)).animation_sets] == ["Idle"]
    said = capfd.readouterr()
    assert "Info: 1 animation set written: 'Idle' (what plays now); left out: 'Jump'" in said.out + said.err
