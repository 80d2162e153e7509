# SPDX-License-Identifier: GPL-3.0-or-later
"""Armatures and skinned meshes: bone frames, SkinWeights, offsets, and the round trip."""

from __future__ import annotations

import subprocess

import bpy
import needs
import numpy as np
from mathutils import Matrix
from test_export_common import cube_object, deformed_world, export, link, mod, rot


def rig(pose: bool = True) -> tuple[bpy.types.Object, bpy.types.Object]:
    """A two-bone arm along +z, a 1x1x4 box skinned to it (lower half 'Upper', upper half 'Fore')."""
    arm = bpy.data.armatures.new("Rig")
    arm_ob = link(bpy.data.objects.new("Rig", arm))
    arm_ob.location = (1.0, 0.0, 0.0)
    bpy.context.view_layer.objects.active = arm_ob
    bpy.ops.object.mode_set(mode="EDIT")
    upper = arm.edit_bones.new("Upper")
    upper.head, upper.tail = (0, 0, 0), (0, 0, 2)
    fore = arm.edit_bones.new("Fore")
    fore.head, fore.tail = (0, 0, 2), (0, 0, 4)
    fore.parent = upper
    bpy.ops.object.mode_set(mode="OBJECT")

    box = cube_object("Arm", size=1.0)
    me = box.data
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, 2] = (co[:, 2] + 0.5) * 4.0  # z from 0 to 4
    me.vertices.foreach_set("co", co.ravel())
    me.update()
    low = [i for i, c in enumerate(co) if c[2] < 2.0]
    high = [i for i, c in enumerate(co) if c[2] >= 2.0]
    box.vertex_groups.new(name="Upper").add(low, 1.0, "REPLACE")
    box.vertex_groups.new(name="Fore").add(high, 0.75, "REPLACE")
    box.vertex_groups["Upper"].add(high, 0.25, "REPLACE")
    box.parent = arm_ob
    box.modifiers.new("Armature", "ARMATURE").object = arm_ob
    if pose:
        arm_ob.pose.bones["Fore"].rotation_mode = "XYZ"
        arm_ob.pose.bones["Fore"].rotation_euler = rot(40, 0, 0)
        arm_ob.pose.bones["Upper"].location = (0.0, 0.5, 0.0)
    bpy.context.view_layer.update()
    return arm_ob, box


def test_bones_become_frames_with_skin_weights(addon, clean_scene, xdir):
    _, box = rig()
    path = xdir / "rig.x"
    result = export(addon, path)
    assert result.warnings == []
    model = mod(addon, "xfile_core").read_file(str(path))
    frames = {f.name: (f, p) for f, p in model.all_frames()}
    assert sorted(frames) == ["Arm", "Fore", "Upper"]  # no frame for the armature object itself
    assert frames["Fore"][1].name == "Upper" and frames["Upper"][1] is None
    (m,) = frames["Arm"][0].meshes
    assert m.skin_header.n_bones == 2
    assert m.skin_header.max_weights_per_vertex == 2
    sw = {s.bone: s for s in m.skin_weights}
    assert sorted(sw) == ["Fore", "Upper"]
    # weights normalized per vertex: the upper half is 0.75/0.25 of 1.0 total
    assert np.allclose(sorted(set(np.round(sw["Fore"].weights, 6))), [0.75])
    assert np.allclose(sorted(set(np.round(sw["Upper"].weights, 6))), [0.25, 1.0])
    # D3DX skinning: v' = sum w * v . Offset . FrameWorld (row vectors) gives Blender's deformation
    parents = {id(f): p for f, p in model.all_frames()}

    def world(frame):
        out = np.eye(4)
        while frame is not None:
            out = out @ frame.matrix
            frame = parents[id(frame)]
        return out

    pos = np.hstack([m.positions.astype(np.float64), np.ones((len(m.positions), 1))])
    skinned = np.zeros_like(pos)
    for s in m.skin_weights:
        skinned[s.indices] += s.weights[:, None] * (pos[s.indices] @ s.offset @ world(frames[s.bone][0]))
    conv = mod(addon, "common.axes").conversion()
    blender = skinned[:, :3] @ conv.T  # file -> Blender axes
    got = blender[np.lexsort(np.round(blender, 4).T[::-1])]
    expect = deformed_world(box)
    assert {tuple(r) for r in np.round(got, 4)} == {tuple(r) for r in np.round(expect, 4)}


def test_skin_round_trip(addon, clean_scene, xdir):
    _, box = rig()
    before = deformed_world(box)
    rest_before = {b.name: np.array(b.matrix_local) for b in bpy.data.armatures["Rig"].bones}
    path = xdir / "rig.x"
    export(addon, path, format="bin", float_size=64)
    bpy.ops.wm.read_homefile(use_empty=True)
    result = mod(addon, "importer").import_file(bpy.context, str(path))
    assert result.warnings == []
    bpy.context.view_layer.update()
    arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    assert len(arms) == 1
    assert sorted(b.name for b in arms[0].data.bones) == ["Fore", "Upper"]
    box = bpy.data.objects["Arm"]
    assert any(m.type == "ARMATURE" and m.object == arms[0] for m in box.modifiers)
    np.testing.assert_allclose(deformed_world(box), before, atol=1e-4)
    # the bind (rest) pose survives too: the file's offsets are the inverse binds
    arm_world = np.array(arms[0].matrix_world)
    for name, rest in rest_before.items():
        got = arm_world @ np.array(arms[0].data.bones[name].matrix_local)
        want = np.array(Matrix.Translation((1.0, 0.0, 0.0))) @ rest
        np.testing.assert_allclose(got[:3, 3], want[:3, 3], atol=1e-4)


def test_skin_off_writes_the_posed_mesh(addon, clean_scene, xdir):
    _, box = rig()
    before = deformed_world(box)
    path = xdir / "posed.x"
    export(addon, path, export_skin=False, format="bin", float_size=64)
    model = mod(addon, "xfile_core").read_file(str(path))
    (m,) = [mm for mm in model.all_meshes()]
    assert m.skin_weights == [] and m.skin_header is None
    bpy.ops.wm.read_homefile(use_empty=True)
    mod(addon, "importer").import_file(bpy.context, str(path))
    bpy.context.view_layer.update()
    np.testing.assert_allclose(deformed_world(bpy.data.objects["Arm"]), before, atol=1e-5)


def test_object_parented_to_a_bone_keeps_its_world(addon, clean_scene, xdir):
    arm_ob, _ = rig()
    hand = cube_object("Hand", size=0.3)
    hand.parent = arm_ob
    hand.parent_type = "BONE"
    hand.parent_bone = "Fore"
    hand.location = (0.0, 0.5, 0.0)
    bpy.context.view_layer.update()
    want = np.array(hand.matrix_world)
    path = xdir / "hand.x"
    export(addon, path)
    frames = {f.name: p for f, p in mod(addon, "xfile_core").read_file(str(path)).all_frames()}
    assert frames["Hand"].name == "Fore"
    bpy.ops.wm.read_homefile(use_empty=True)
    mod(addon, "importer").import_file(bpy.context, str(path))
    bpy.context.view_layer.update()
    np.testing.assert_allclose(np.array(bpy.data.objects["Hand"].matrix_world), want, atol=1e-5)


def test_assimp_reads_the_bones(addon, clean_scene, xdir):
    needs.assimp()
    rig()
    path = xdir / "rig.x"
    export(addon, path, format="bzip")
    out = subprocess.run(["assimp", "info", str(path), "-r"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    line = next(li for li in out.stdout.splitlines() if li.startswith("Bones:"))
    assert int(line.split(":")[1]) == 2


def test_legacy_armature_parenting_is_skinned_too(addon, clean_scene, xdir):
    _, box = rig()
    box.modifiers.remove(box.modifiers["Armature"])
    box.parent_type = "ARMATURE"  # "armature deform" parenting: Blender deforms without a modifier
    bpy.context.view_layer.update()
    before = deformed_world(box)
    path = xdir / "legacy.x"
    export(addon, path, format="bin", float_size=64)
    (m,) = mod(addon, "xfile_core").read_file(str(path)).all_meshes()
    assert sorted(s.bone for s in m.skin_weights) == ["Fore", "Upper"]
    export(addon, xdir / "posed.x", format="bin", float_size=64, export_skin=False)
    bpy.ops.wm.read_homefile(use_empty=True)
    mod(addon, "importer").import_file(bpy.context, str(xdir / "posed.x"))
    bpy.context.view_layer.update()
    np.testing.assert_allclose(deformed_world(bpy.data.objects["Arm"]), before, atol=1e-5)


def test_vertex_weights_lists_every_weight_once(addon, clean_scene):
    box = cube_object("Weights", size=1.0)
    a = box.vertex_groups.new(name="A")
    b = box.vertex_groups.new(name="B")
    a.add([0, 1, 2], 0.5, "REPLACE")
    b.add([2, 5], 0.25, "REPLACE")
    b.add([7], 1.0, "REPLACE")
    v, g, w = mod(addon, "exporter.armature").vertex_weights(box, box.data)
    got = sorted(zip(v.tolist(), g.tolist(), w.tolist(), strict=True))
    assert got == [(0, 0, 0.5), (1, 0, 0.5), (2, 0, 0.5), (2, 1, 0.25), (5, 1, 0.25), (7, 1, 1.0)]
    assert v.dtype == np.int64 and g.dtype == np.int64 and w.dtype == np.float64
    bare = cube_object("Bare", size=1.0)
    assert [len(x) for x in mod(addon, "exporter.armature").vertex_weights(bare, bare.data)] == [0, 0, 0]


def test_strongest_weights_keeps_the_largest_per_vertex(addon):
    keep = mod(addon, "exporter.armature").strongest_weights(
        np.array([0, 0, 0, 1, 1, 2]), np.array([0.2, 0.5, 0.3, 0.6, 0.4, 1.0]), 2)
    assert keep.tolist() == [False, True, True, True, True, True]


def test_max_bone_weights_keeps_the_strongest_renormalized(addon, clean_scene, xdir):
    _, box = rig()
    # Three bones on the upper half: Fore 0.75, Upper 0.25, and a weak third group on a new bone.
    arm = bpy.data.armatures["Rig"]
    bpy.context.view_layer.objects.active = bpy.data.objects["Rig"]
    bpy.ops.object.mode_set(mode="EDIT")
    extra = arm.edit_bones.new("Extra")
    extra.head, extra.tail = (0, 0, 2), (0, 1, 2)
    extra.parent = arm.edit_bones["Upper"]
    bpy.ops.object.mode_set(mode="OBJECT")
    high = [v.index for v in box.data.vertices if v.co.z >= 2.0]
    box.vertex_groups.new(name="Extra").add(high, 0.1, "REPLACE")
    path = xdir / "limited.x"
    result = export(addon, path, max_bone_weights=2)
    assert f"mesh 'Arm': {len(high)} vertices have more than 2 bone weights; the 2 strongest are kept and " \
           "renormalized (Max Bone Weights)" in result.warnings
    (mesh,) = mod(addon, "xfile_core").read_file(str(path)).all_meshes()
    assert mesh.skin_header.max_weights_per_vertex == 2
    total = np.zeros(len(mesh.positions))
    for sw in mesh.skin_weights:
        np.add.at(total, sw.indices, sw.weights)
        assert sw.bone != "Extra" or len(sw.indices) == 0
    np.testing.assert_allclose(total, 1.0, atol=1e-6)
    # The upper half: Fore 0.75 and Upper 0.25 renormalized over themselves (they sum to 1 already).
    fore = next(sw for sw in mesh.skin_weights if sw.bone == "Fore")
    np.testing.assert_allclose(fore.weights, 0.75, atol=1e-6)
