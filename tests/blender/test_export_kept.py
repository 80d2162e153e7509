# SPDX-License-Identifier: GPL-3.0-or-later
"""Nothing of the file is left behind: what no Blender object shows still goes back into the file.

- top-level Materials no mesh uses (3ds Max lists its materials at the top of the file) are
  kept with a fake user and written back at the top level;
- an AnimationSet that animates only frames the importer keys nothing on (the frame of a
  skinned mesh, which follows its bones) is kept as an action and written back with its keys.

Each file is exported in text and binary and read back with xfile_core.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from test_export_common import export, mod
from test_import_support import import_x, write_x

ENCODINGS = ("txt", "bin")
TRI = "3; 0.0;0.0;0.0;, 0.0;1.0;0.0;, 1.0;0.0;0.0;; 1; 3;0,1,2;;"

# Pillar.X-like (3ds Max, Panda exporter): both materials at the top, the mesh uses one.
TOP_MATERIALS = f"""
Material _02_-_Default {{ 0.588;0.588;0.588;1.0;; 10.0; 0.9;0.9;0.9;; 0.0;0.0;0.0;; }}
Material _03_-_Default {{ 0.2;0.4;0.8;1.0;; 20.0; 0.5;0.5;0.5;;
 0.0;0.0;0.0;; TextureFilename {{ "stone.png"; }} }}
Frame Pillar {{
 FrameTransformMatrix {{ 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;; }}
 Mesh Pillar01 {{ {TRI} MeshMaterialList {{ 1; 1; 0;; {{ _02_-_Default }} }} }}
}}
"""


def reread(addon, path):
    return mod(addon, "xfile_core").read_file(str(path))


@pytest.mark.parametrize("fmt", ENCODINGS)
def test_top_level_material_no_mesh_uses_is_kept_and_written_back(addon, clean_scene, xdir, fmt):
    result = import_x(addon, write_x(xdir, TOP_MATERIALS, "Pillar.X"))
    unused = bpy.data.materials["_03_-_Default"]
    assert unused.use_fake_user and unused.users == 2  # the fake user and the scene's list
    assert list(bpy.context.scene["x_materials"]) == [unused]
    assert not bpy.data.materials["_02_-_Default"].use_fake_user
    assert result.infos[-1] == ("1 top-level material that no mesh uses kept with a fake user "
                                "(written back on export): _03_-_Default")
    out = xdir / f"again.{fmt}.x"
    result = export(addon, out, format=fmt)
    assert result.materials == 2 and result.renamed == []  # 3ds Max's names stay as they are
    model = reread(addon, out)
    (top,) = model.materials
    assert top.name == "_03_-_Default"
    assert top.power == pytest.approx(20.0, rel=1e-5) and top.texture_filename == "stone.png"
    np.testing.assert_allclose(top.face_color, [0.2, 0.4, 0.8, 1.0], atol=1e-6)
    (mesh,) = model.all_meshes()
    assert [m.name for m in mesh.material_list.materials] == ["_02_-_Default"]
    # Imported again, the file keeps both materials: nothing vanishes on a second round trip.
    bpy.ops.wm.read_homefile(use_empty=True)
    import_x(addon, out)
    assert sorted(m.name for m in bpy.data.materials) == ["_02_-_Default", "_03_-_Default"]
    again = xdir / f"third.{fmt}.x"
    export(addon, again, format=fmt)
    assert [m.name for m in reread(addon, again).materials] == ["_03_-_Default"]


def test_a_kept_material_a_mesh_now_uses_is_written_once(addon, clean_scene, xdir):
    import_x(addon, write_x(xdir, TOP_MATERIALS, "Pillar.X"))
    ob = bpy.data.objects["Pillar"]
    ob.data.materials.append(bpy.data.materials["_03_-_Default"])
    out = xdir / "used.x"
    assert export(addon, out).materials == 2
    model = reread(addon, out)
    assert model.materials == []
    (mesh,) = model.all_meshes()
    assert [m.name for m in mesh.material_list.materials] == ["_02_-_Default", "_03_-_Default"]


def test_two_imports_into_one_scene_keep_both_files_materials(addon, clean_scene, xdir):
    import_x(addon, write_x(xdir, TOP_MATERIALS, "Pillar.X"))
    other = TOP_MATERIALS.replace("_03_-_Default", "Moss").replace("Pillar", "Column")
    import_x(addon, write_x(xdir, other, "Column.X"))
    assert [m.name for m in bpy.context.scene["x_materials"]] == ["_03_-_Default", "Moss"]
    out = xdir / "both.x"
    export(addon, out)
    assert [m.name for m in reread(addon, out).materials] == ["_03_-_Default", "Moss"]
    # Without materials, none are written.
    export(addon, out, export_materials=False)
    assert reread(addon, out).materials == []


# mobs_zombie.x-like (Luanti mobs, Blender's old exporter): the second set keys only the frame
# of the skinned mesh, which follows its bones.
IDENTITY = "1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;;"
MOB = f"""
Frame Root {{
 FrameTransformMatrix {{ 1,0,0,0, 0,0,1,0, 0,1,0,0, 0,0,0,1;; }}
 Frame Armature {{
  FrameTransformMatrix {{ {IDENTITY} }}
  Frame Armature_Body {{
   FrameTransformMatrix {{ {IDENTITY} }}
   Frame Armature_Head {{ FrameTransformMatrix {{ 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,1,0,1;; }} }}
  }}
 }}
 Frame Zombie {{
  FrameTransformMatrix {{ {IDENTITY} }}
  Mesh {{
   4; -0.5;0;0;, 0.5;0;0;, 0.5;2;0;, -0.5;2;0;;
   2; 3;0,1,2;, 3;0,2,3;;
   XSkinMeshHeader {{ 1; 3; 2; }}
   SkinWeights {{ "Armature_Body"; 2; 0,1; 1.0,1.0; {IDENTITY} }}
   SkinWeights {{ "Armature_Head"; 2; 2,3; 1.0,1.0; 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,-1,0,1;; }}
  }}
 }}
}}
AnimationSet ArmatureAction {{
 Animation {{ {{Armature_Head}}
  AnimationKey {{ 0; 3; 0;4;1,0,0,0;;, 1;4;0.9238795,0,0,0.3826834;;, 2;4;1,0,0,0;;; }}
 }}
}}
AnimationSet Default_Action {{
 Animation {{ {{Zombie}}
  AnimationKey {{ 0; 2; 0;4;1,0,0,0;;, 40;4;1,0,0,0;;; }}
  AnimationKey {{ 1; 2; 0;3;1,1,1;;, 40;3;1,1,1;;; }}
  AnimationKey {{ 2; 3; 0;3;0,0,0;;, 20;3;0,0.5,0;;, 40;3;0,0,0;;; }}
 }}
}}
"""


def sets(model) -> dict[str, tuple]:
    """Set name -> (animated frames, first and last key time)."""
    out = {}
    for s in model.animation_sets:
        times = np.concatenate([k.times for a in s.animations for k in a.keys])
        out[s.name] = (sorted(a.target for a in s.animations), int(times.min()), int(times.max()))
    return out


@pytest.mark.parametrize("fmt", ENCODINGS)
def test_a_set_that_keys_only_a_skinned_meshs_frame_comes_back(addon, clean_scene, xdir, fmt):
    result = import_x(addon, write_x(xdir, MOB, "mobs_zombie.x"))
    assert ("AnimationSet 'Default_Action' animates only the frame of skinned mesh 'Zombie', which "
            "follows its bones: its keys are kept in a muted NLA track (not played) and exported"
            ) in result.warnings
    zombie = bpy.data.objects["Zombie"]
    (track,) = zombie.animation_data.nla_tracks
    assert track.mute and zombie.animation_data.action is None
    assert track.strips[0].action.name == "Default_Action"
    (rig,) = [ob for ob in bpy.data.objects if ob.type == "ARMATURE"]
    assert rig.animation_data.action.name == "ArmatureAction"
    before = np.array(zombie.matrix_world)
    bpy.context.scene.frame_set(20)
    np.testing.assert_allclose(np.array(zombie.matrix_world), before, atol=1e-6)  # the set does not play
    out = xdir / f"again.{fmt}.x"
    export(addon, out, format=fmt)
    model = reread(addon, out)
    assert sets(model) == {"ArmatureAction": (["Armature_Head"], 0, 2), "Default_Action": (["Zombie"], 0, 40)}
    (anim,) = model.animation_sets[1].animations
    position = next(k for k in anim.keys if k.key_type == 2)
    assert position.times.tolist() == [0, 20, 40]
    np.testing.assert_allclose(position.values, [[0, 0, 0], [0, 0.5, 0], [0, 0, 0]], atol=1e-5)
    assert [m.name for m in model.all_meshes() if m.skin_weights] == [anim.target]  # the mesh's frame


def test_sets_come_back_in_the_files_order(addon, clean_scene, xdir):
    # Default_Action first: it cannot play, so the second set plays, but the file's order stays.
    head, armature_set = MOB.split("AnimationSet ArmatureAction")
    armature_set, default_set = armature_set.split("AnimationSet Default_Action")
    swapped = f"{head}AnimationSet Default_Action{default_set}AnimationSet ArmatureAction{armature_set}"
    import_x(addon, write_x(xdir, swapped, "first.x"))
    (rig,) = [ob for ob in bpy.data.objects if ob.type == "ARMATURE"]
    assert rig.animation_data.action.name == "ArmatureAction"
    for fmt in ENCODINGS:
        out = xdir / f"first.{fmt}.x"
        export(addon, out, format=fmt)
        assert [s.name for s in reread(addon, out).animation_sets] == ["Default_Action", "ArmatureAction"]
    # On one timeline (Irrlicht, Luanti) too: Default_Action takes frames 0-40, ArmatureAction
    # follows and holds the mesh's frame at rest (Irrlicht would keep Default_Action's last key).
    out = xdir / "first.irr.x"
    export(addon, out, **{**mod(addon, "exporter.targets").target_values("IRRLICHT"), "path_mode": "AUTO"})
    assert sets(reread(addon, out)) == {"Default_Action": (["Zombie"], 0, 40),
                                        "ArmatureAction": (["Armature_Body", "Armature_Head", "Zombie"],
                                                           41, 43)}
