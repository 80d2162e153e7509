# SPDX-License-Identifier: GPL-3.0-or-later
"""An asset's tags and description from its summary (no bpy)."""

from __future__ import annotations

from io_scene_x.cli.library.text import MAX_SETS, AnimationSetInfo, AssetSummary, description, tags


def test_tags_say_what_the_model_is():
    static = AssetSummary("props/crate.x", encoding="bin", triangles=12, meshes=1, materials=1)
    assert tags(static) == ["static", "bin"]
    rig = AssetSummary("c/tiny.x", encoding="txt", bones=35, images=1,
                       animation_sets=[AnimationSetInfo("Walk", 160, 6.667)])
    assert tags(rig) == ["animated", "skinned", "textured", "txt"]
    entity = AssetSummary("c/guard.fpe", encoding="bzip", entity={"desc": "guard"})
    assert tags(entity) == ["static", "bzip", "entity"]
    assert tags(AssetSummary("odd.x")) == ["static"]


def test_description_gives_source_geometry_bones_and_sets():
    s = AssetSummary("characters/tiny/tiny.x", encoding="txt", float_bits=32, meshes=1, triangles=6841,
                     materials=1, images=1, bones=35,
                     animation_sets=[AnimationSetInfo("Walk", 160, 6.667), AnimationSetInfo("", 1, 0.042)])
    assert description(s) == (
        "Source: characters/tiny/tiny.x (DirectX .x, txt, 32-bit floats). 6,841 triangles in 1 mesh, "
        "1 material, 1 texture. 35 bones. Animation sets: Walk (160 frames, 6.67 s), (unnamed) "
        "(1 frame, 0.04 s).")
    plain = AssetSummary("a.x", meshes=2, triangles=1, materials=0)
    assert description(plain) == ("Source: a.x (DirectX .x). 1 triangle in 2 meshes, 0 materials. "
                                  "No animation.")
    many = AssetSummary("m.x", animation_sets=[AnimationSetInfo(f"S{i}", 10, 1) for i in range(MAX_SETS + 3)])
    text = description(many)
    assert f"S{MAX_SETS - 1} (10 frames" in text and f"S{MAX_SETS} " not in text and "and 3 more." in text


def test_an_entitys_description_has_its_model_clips_and_fields():
    s = AssetSummary("bank/guard.fpe", encoding="txt", float_bits=32, meshes=1, triangles=2, materials=1,
                     animation_sets=[AnimationSetInfo("Action", 941, 39.208)],
                     entity={"desc": "ai (assault)", "scale": "80", "empty": " ", "aimain": "x" * 200},
                     entity_model="AI.X", clips=6)
    text = description(s)
    assert text.startswith("Source: bank/guard.fpe, an FPS Creator / GameGuru entity over AI.X "
                           "(DirectX .x, txt")
    assert "6 clip ranges as muted NLA strips." in text
    assert "Entity: desc = ai (assault); scale = 80; aimain = " + "x" * 77 + "...." in text
    assert "empty =" not in text
