# SPDX-License-Identifier: GPL-3.0-or-later
"""Action F-curves on every Blender line: 4.2's flat list, 4.4/4.5's channelbags without
``group_name``, 5.x's channelbags with it. Each path must make grouped F-curves."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import bpy
import pytest
from test_import_support import import_x

TINY = Path(__file__).resolve().parents[3] / "shared/corpus/directx-sdk-legacy-samples/Media/Tiny/tiny.x"


@pytest.fixture
def compat(addon):
    return importlib.import_module(addon.__name__ + ".blender.compat")


def test_detected_capabilities_match_this_blender(compat):
    # The capabilities are read from RNA; they must agree with what the versions are known to have.
    version = bpy.app.version
    assert (version >= (4, 4, 0)) == compat.HAS_SLOTTED_ACTIONS
    assert (version >= (5, 0, 0)) == compat.FCURVES_NEW_TAKES_GROUP


def test_new_fcurves_land_in_their_groups(compat, clean_scene):
    ob = bpy.data.objects.new("Target", None)
    bpy.context.scene.collection.objects.link(ob)
    action = bpy.data.actions.new("Move")
    new_fcurve, slot = compat.action_fcurves(action, ob)
    made = [new_fcurve("location", i, "Object Transforms") for i in range(3)]
    made.append(new_fcurve('pose.bones["Arm"].location', 0, "Arm"))
    made.append(new_fcurve('pose.bones["Arm"].location', 1, "Arm"))
    assert [fc.group.name for fc in made] == ["Object Transforms"] * 3 + ["Arm"] * 2
    played = compat.slot_fcurves(action, slot)
    assert [(fc.data_path, fc.array_index) for fc in played] == [
        (fc.data_path, fc.array_index) for fc in made]
    assert ob.animation_data.action == action


def test_animated_corpus_import_groups_channels_by_bone(addon, clean_scene):
    result = import_x(addon, TINY)
    assert result.objects
    arm = next(ob for ob in bpy.data.objects if ob.type == "ARMATURE")
    ad = arm.animation_data
    fcurves = importlib.import_module(addon.__name__ + ".blender.compat").slot_fcurves(
        ad.action, getattr(ad, "action_slot", None))
    assert len(fcurves) > 100
    for fc in fcurves:
        bone = re.match(r'pose\.bones\["(.+)"\]\.', fc.data_path).group(1)
        assert fc.group is not None and fc.group.name == bone, fc.data_path


def test_nla_strips_keep_the_name_they_are_given(compat, clean_scene):
    # 4.4's strips.new names the strip after the action, whatever name it is given.
    ob = bpy.data.objects.new("Target", None)
    bpy.context.scene.collection.objects.link(ob)
    action = bpy.data.actions.new("Walk")
    track = ob.animation_data_create().nla_tracks.new()
    strip = compat.new_nla_strip(track, "anim0", 10, action)
    assert (strip.name, strip.frame_start, strip.action) == ("anim0", 10.0, action)
