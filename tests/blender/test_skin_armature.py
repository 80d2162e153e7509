# SPDX-License-Identifier: GPL-3.0-or-later
"""Armatures, vertex groups and the Armature modifier from hand-built scenes."""

from __future__ import annotations

import importlib

import bpy
import numpy as np
import pytest

from xfile_core import FaceList, Frame, Mesh, Scene, SkinHeader, SkinWeights

# Default axes: a file point (x, y, z) lands at Blender (x, z, y).
CONV = np.array([[1.0, 0, 0], [0, 0, 1], [0, 1, 0]])
C4 = np.eye(4)
C4[:3, :3] = CONV


def translation(x, y, z):
    m = np.eye(4)
    m[3, :3] = (x, y, z)
    return m


def rot_z(deg):
    a = np.radians(deg)
    m = np.eye(4)
    m[:2, :2] = [[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]]
    return m


def rig(pose_spine=None, mesh_frame=None, header=None, extra_weights=()):
    """Hips -> Spine -> FIRESPOT; a 4-vertex strip weighted to them; bind = the plain hierarchy."""
    hips = Frame("Hips", translation(0, 1, 0))
    spine = Frame("Spine", translation(0, 1, 0) if pose_spine is None else pose_spine)
    fire = Frame("FIRESPOT", translation(0, 0.5, 0.2))
    hips.children.append(spine)
    spine.children.append(fire)
    binds = {"Hips": translation(0, 1, 0), "Spine": translation(0, 2, 0),
             "FIRESPOT": translation(0, 2.5, 0.2)}
    mesh_world = np.eye(4) if mesh_frame is None else mesh_frame
    pos = np.array([[0, 0.5, 0], [0.5, 1.5, 0], [0, 2.2, 0], [0.5, 2.6, 0.1]], float)
    mesh = Mesh(name="Strip", positions=pos, faces=FaceList.triangles([[0, 1, 2], [0, 2, 3]]))
    weights = [("Hips", [0, 1], [1.0, 0.5]), ("Spine", [1, 2], [0.5, 1.0]), ("FIRESPOT", [3], [1.0]),
               *extra_weights]
    for bone, idx, w in weights:
        off = mesh_world @ np.linalg.inv(binds[bone]) if bone in binds else np.eye(4)
        mesh.skin_weights.append(SkinWeights(bone, np.array(idx, np.int64), np.array(w, float), off))
    mesh.skin_header = header or SkinHeader(2, 3, len(weights))
    body = Frame("Body", mesh_frame, meshes=[mesh])
    return Scene(frames=[body, hips]), mesh


def file_worlds(scene):
    out = {}

    def walk(f, pw):
        w = (np.eye(4) if f.matrix is None else f.matrix) @ pw
        out[f.name] = w
        for c in f.children:
            walk(c, w)

    for f in scene.frames:
        walk(f, np.eye(4))
    return out


def expected_skin(scene, mesh):
    worlds = file_worlds(scene)
    v = np.c_[mesh.positions, np.ones(len(mesh.positions))]
    out = np.zeros_like(v)
    for sw in mesh.skin_weights:
        if sw.bone in worlds:
            np.add.at(out, sw.indices, sw.weights[:, None] * (v[sw.indices] @ sw.offset @ worlds[sw.bone]))
    return out[:, :3] @ CONV.T


def evaluated_world(ob):
    dg = bpy.context.evaluated_depsgraph_get()
    oe = ob.evaluated_get(dg)
    me = oe.to_mesh()
    try:
        co = np.empty(3 * len(me.vertices))
        me.vertices.foreach_get("co", co)
        mw = np.array(oe.matrix_world)
    finally:
        oe.to_mesh_clear()
    return co.reshape(-1, 3) @ mw[:3, :3].T + mw[:3, 3]


def group_weights(ob, name):
    g = ob.vertex_groups[name].index
    out = {}
    for v in ob.data.vertices:
        for e in v.groups:
            if e.group == g:
                out[v.index] = round(e.weight, 6)
    return out


@pytest.fixture
def importer(addon):
    return importlib.import_module(addon.__name__ + ".importer")


def do_import(importer, scene, **opts):
    return importer.import_scene(bpy.context, scene, importer.ImportOptions(**opts))


def test_rig_becomes_armature_with_exact_names_groups_and_modifier(importer, clean_scene):
    scene, mesh = rig()
    result = do_import(importer, scene)
    arm = next(ob for ob in bpy.data.objects if ob.type == "ARMATURE")
    assert [b.name for b in arm.data.bones] == ["Hips", "Spine", "FIRESPOT"]
    assert arm.data.bones["Spine"].parent.name == "Hips"
    ob = bpy.data.objects["Body"]
    assert ob.parent == arm
    mods = [m for m in ob.modifiers if m.type == "ARMATURE"]
    assert len(mods) == 1 and mods[0].object == arm
    assert group_weights(ob, "Hips") == {0: 1.0, 1: 0.5}
    assert group_weights(ob, "Spine") == {1: 0.5, 2: 1.0}
    assert group_weights(ob, "FIRESPOT") == {3: 1.0}
    # Heads at the bind positions (file (x, y, z) -> Blender (x, z, y)).
    heads = {b.name: np.array(arm.matrix_world @ b.head_local) for b in arm.data.bones}
    np.testing.assert_allclose(heads["Spine"], [0, 0, 2], atol=1e-6)
    np.testing.assert_allclose(heads["FIRESPOT"], [0, 0.2, 2.5], atol=1e-6)
    np.testing.assert_allclose(evaluated_world(ob), expected_skin(scene, mesh), atol=1e-5)
    assert not [w for w in result.warnings if "XSkinMeshHeader" in w]
    assert bpy.context.mode == "OBJECT"


@pytest.mark.parametrize("axes", ["CHILD", "FILE"])
def test_pose_differs_from_bind_and_both_bone_axes_deform_exactly(importer, clean_scene, axes):
    # Spine posed 30 degrees about z, and the mesh frame moved: the file's pose must show.
    scene, mesh = rig(pose_spine=rot_z(30) @ translation(0, 1, 0),
                      mesh_frame=translation(0.25, 0, -0.5))
    do_import(importer, scene, bone_axes=axes)
    arm = next(ob for ob in bpy.data.objects if ob.type == "ARMATURE")
    ob = bpy.data.objects["Body"]
    got = evaluated_world(ob)
    np.testing.assert_allclose(got, expected_skin(scene, mesh), atol=1e-5)
    hips, spine = arm.data.bones["Hips"], arm.data.bones["Spine"]
    if axes == "CHILD":
        # Hips has one child: its tail sits on Spine's head.
        np.testing.assert_allclose(np.array(hips.tail_local), np.array(spine.head_local), atol=1e-5)
    else:
        # FILE keeps the frame's axes: the bind matrix is conjugated by the axis conversion,
        # so an identity bind stays the identity and the bone lies along Blender Y (file z),
        # not towards its child (Blender z).
        np.testing.assert_allclose(np.array(hips.matrix_local)[:3, :3], np.eye(3), atol=1e-6)
    # The pose shows the file's Spine rotation: the posed head of FIRESPOT is where the file says.
    want = C4 @ file_worlds(scene)["FIRESPOT"].T @ np.linalg.inv(C4)
    head = np.array(arm.matrix_world) @ np.array(arm.pose.bones["FIRESPOT"].matrix)[:, 3]
    np.testing.assert_allclose(head[:3], want[:3, 3], atol=1e-5)


def test_missing_bone_warns_and_keeps_its_group(importer, clean_scene):
    scene, mesh = rig(extra_weights=[("Ghost", [2, 3], [0.25, 0.75])])
    mesh.skin_header = SkinHeader(2, 4, 4)
    result = do_import(importer, scene)
    ob = bpy.data.objects["Body"]
    assert group_weights(ob, "Ghost") == {2: 0.25, 3: 0.75}
    assert any("'Ghost'" in w and "no frame" in w for w in result.warnings)
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    assert "Ghost" not in arm.data.bones


def test_empty_skin_weights_are_valid(importer, clean_scene):
    scene, mesh = rig()
    mesh.skin_weights.append(SkinWeights("Spine2", np.zeros(0, np.int64), np.zeros(0), np.eye(4)))
    spine = scene.frames[1].children[0]
    spine.children.append(Frame("Spine2", translation(0, 0.3, 0)))
    mesh.skin_header = SkinHeader(2, 3, 4)
    result = do_import(importer, scene)
    ob = bpy.data.objects["Body"]
    assert group_weights(ob, "Spine2") == {}
    assert "Spine2" in next(o for o in bpy.data.objects if o.type == "ARMATURE").data.bones
    assert not [w for w in result.warnings if "XSkinMeshHeader" in w]


def test_skin_header_mismatch_is_a_warning(importer, clean_scene):
    scene, _ = rig(header=SkinHeader(1, 1, 5))
    result = do_import(importer, scene)
    text = " | ".join(result.warnings)
    assert "XSkinMeshHeader says 5 bones, the mesh has 3 SkinWeights" in text
    assert "allows 1 weights per vertex, a vertex has 2" in text
    assert "allows 1 bones per face, a face has 3" in text


def test_out_of_range_indices_are_dropped_with_a_warning(importer, clean_scene):
    scene, mesh = rig()
    mesh.skin_weights[0] = SkinWeights("Hips", np.array([0, 1, 99], np.int64), np.array([1.0, 0.5, 0.3]),
                                       mesh.skin_weights[0].offset)
    result = do_import(importer, scene)
    assert group_weights(bpy.data.objects["Body"], "Hips") == {0: 1.0, 1: 0.5}
    assert any("'Hips' uses 1 vertex indices outside 0..3" in w for w in result.warnings)


def test_malformed_corpus_file_fails_cleanly(importer, clean_scene, corpus_dir):
    kinds = ("objects", "meshes", "armatures", "actions", "materials")
    before = {k: len(getattr(bpy.data, k)) for k in kinds}
    path = corpus_dir / "assimp/test/models/X/malformed_skinweights_oob.x"
    # The extension's own copy of the codec raises its own XFileError class.
    ext_error = importlib.import_module(importer.__name__.rsplit(".", 1)[0] + ".xfile_core").XFileError
    with pytest.raises(ext_error) as info:
        importer.import_file(bpy.context, str(path))
    assert "malformed_skinweights_oob.x:" in str(info.value)
    assert {k: len(getattr(bpy.data, k)) for k in before} == before


def test_failed_import_removes_the_armature(importer, clean_scene, monkeypatch):
    animation = importlib.import_module(importer.__name__ + ".animation")
    scene, _ = rig()
    from xfile_core import Animation, AnimationKey, AnimationSet

    scene.animation_sets.append(AnimationSet("Go", [Animation(None, "Spine", [
        AnimationKey(2, np.array([0, 10]), np.array([[0, 1, 0], [0, 2, 0]], float))])]))

    def boom(build):
        raise RuntimeError("boom")

    monkeypatch.setattr(animation, "build_actions", boom)
    with pytest.raises(RuntimeError):
        do_import(importer, scene)
    assert len(bpy.data.armatures) == 0 and len(bpy.data.objects) == 0 and len(bpy.data.meshes) == 0


def test_armature_results_are_the_declared_build_field(importer, clean_scene, monkeypatch):
    import dataclasses

    animation = importlib.import_module(importer.__name__ + ".animation")
    build_mod = importlib.import_module(importer.__name__ + ".build")
    declared = {f.name: f for f in dataclasses.fields(build_mod.ImportBuild)}
    assert declared["armatures"].default_factory() == []
    seen = []
    real = animation.build_actions

    def spy(build):  # the real pass runs; this only notes what the armature pass left on build
        seen.append(([(r.object.name, r.object.type, sorted(r.bone_names.values()),
                       [ob.name for ob in r.skinned_objects]) for r in build.armatures],
                     build.options.import_skin))
        return real(build)

    monkeypatch.setattr(animation, "build_actions", spy)
    for skin in (True, False):
        bpy.ops.wm.read_homefile(use_empty=True)
        scene, _ = rig()
        from xfile_core import Animation, AnimationKey, AnimationSet

        scene.animation_sets.append(AnimationSet("Go", [Animation(None, "Spine", [
            AnimationKey(2, np.array([0, 10]), np.array([[0, 1, 0], [0, 2, 0]], float))])]))
        do_import(importer, scene, import_skin=skin)
    (with_skin, on), (without, off) = seen
    assert on and not off
    assert without == []  # the pass did not run: the field keeps its default
    ((_name, kind, bones, skinned),) = with_skin
    assert kind == "ARMATURE" and bones == ["FIRESPOT", "Hips", "Spine"] and skinned == ["Body"]


def test_object_under_a_bone_keeps_its_place_and_follows_the_bone(importer, clean_scene):
    scene, _ = rig(pose_spine=rot_z(20) @ translation(0, 1, 0))
    gun = Mesh(name="Gun", positions=np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], float),
               faces=FaceList.triangles([[0, 1, 2]]))
    spine = scene.frames[1].children[0]
    spine.children.append(Frame("Holster", translation(0.3, 0.1, 0), meshes=[gun]))
    do_import(importer, scene)
    holster = bpy.data.objects["Holster"]
    assert holster.parent_type == "BONE" and holster.parent_bone == "Spine"
    want = C4 @ file_worlds(scene)["Holster"].T @ np.linalg.inv(C4)
    np.testing.assert_allclose(np.array(holster.matrix_world), want, atol=1e-5)


def test_import_from_edit_mode_restores_the_users_mode(importer, clean_scene):
    me = bpy.data.meshes.new("Mine")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    mine = bpy.data.objects.new("Mine", me)
    bpy.context.scene.collection.objects.link(mine)
    bpy.context.view_layer.objects.active = mine
    bpy.ops.object.mode_set(mode="EDIT")
    scene, _ = rig()
    importer.import_scene(bpy.context, scene, importer.ImportOptions())
    assert mine.mode == "EDIT"
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    assert arm.mode == "OBJECT" and len(arm.data.bones) == 3
    bpy.context.view_layer.objects.active = mine
    bpy.ops.object.mode_set(mode="OBJECT")


def test_weight_paths_agree_and_bmesh_keeps_normals_and_uvs(addon, clean_scene):
    armature = importlib.import_module(addon.__name__ + ".importer.armature")
    compat = importlib.import_module(addon.__name__ + ".blender.compat")
    rng = np.random.default_rng(3)
    n = 400
    obs = []
    for tag in ("add", "bmesh"):
        me = bpy.data.meshes.new(tag)
        # A 20 x 20 vertex grid of well-shaped triangles, as real meshes have.
        gx, gy = np.meshgrid(np.arange(20.0), np.arange(20.0))
        grid = np.c_[gx.ravel(), gy.ravel(), 0.1 * np.sin(gx.ravel())].astype(np.float32)
        me.vertices.add(n)
        me.vertices.foreach_set("co", grid.ravel())
        a = (np.arange(19)[None, :] + 20 * np.arange(19)[:, None]).ravel()
        tris = np.r_[np.c_[a, a + 1, a + 21], np.c_[a, a + 21, a + 20]].astype(np.int32)
        me.loops.add(tris.size)
        me.polygons.add(len(tris))
        me.loops.foreach_set("vertex_index", tris.ravel())
        me.polygons.foreach_set("loop_start", np.arange(0, tris.size, 3, dtype=np.int32))
        me.update(calc_edges=True)
        uv = rng.random((tris.size, 2)).astype(np.float32)
        me.uv_layers.new(name="UVMap").data.foreach_set("uv", uv.ravel())
        normals = np.tile([0.0, 0.6, 0.8], (tris.size, 1)).astype(np.float32)
        compat.set_custom_normals(me, normals)
        ob = bpy.data.objects.new(tag, me)
        bpy.context.scene.collection.objects.link(ob)
        obs.append((ob, uv, normals))
    idx = [rng.choice(n, 150, replace=False) for _ in range(3)]
    ws = [rng.random(150).astype(np.float32) for _ in range(3)]
    ob_a, ob_b = obs[0][0], obs[1][0]
    for k in range(3):
        armature.fill_vertex_group(ob_a.vertex_groups.new(name=f"G{k}"), idx[k], ws[k])
        ob_b.vertex_groups.new(name=f"G{k}")
    armature.fill_with_bmesh(ob_b.data, [(k, idx[k], ws[k]) for k in range(3)])
    for k in range(3):
        assert group_weights(ob_a, f"G{k}") == group_weights(ob_b, f"G{k}")
        want = {int(i): round(float(w), 6) for i, w in zip(idx[k], ws[k], strict=True)}
        assert group_weights(ob_b, f"G{k}") == want
    me = ob_b.data
    uv = np.empty(2 * len(me.loops), np.float32)
    me.uv_layers["UVMap"].data.foreach_get("uv", uv)
    np.testing.assert_allclose(uv.reshape(-1, 2), obs[1][1], atol=1e-6)
    got, ref = (np.empty(3 * len(me.loops), np.float32) for _ in range(2))
    me.corner_normals.foreach_get("vector", got)
    ob_a.data.corner_normals.foreach_get("vector", ref)
    # 4.2 stores custom normals in a lossy per-fan encoding, which the round trip re-encodes;
    # 5.0 keeps the attribute as it is.
    np.testing.assert_allclose(got, ref, atol=1e-4)
    np.testing.assert_allclose(got.reshape(-1, 3), obs[1][2], atol=1e-2)


def test_global_scale_scales_the_skin_and_bones(importer, clean_scene):
    scene, mesh = rig(pose_spine=rot_z(15) @ translation(0, 1, 0), mesh_frame=translation(0, 0, 0.3))
    do_import(importer, scene, global_scale=0.5)
    got = evaluated_world(bpy.data.objects["Body"])
    np.testing.assert_allclose(got, 0.5 * expected_skin(scene, mesh), atol=1e-5)
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    np.testing.assert_allclose(np.array(arm.matrix_world @ arm.data.bones["Spine"].head_local), [0, 0, 1],
                               atol=1e-6)


def test_two_separate_characters_give_two_armatures(importer, clean_scene):
    first, _ = rig()
    second, mesh2 = rig()
    for frame, _ in second.all_frames():
        frame.name = "B_" + frame.name
    for sw in mesh2.skin_weights:
        sw.bone = "B_" + sw.bone
    scene = Scene(frames=first.frames + second.frames)
    do_import(importer, scene)
    arms = sorted((o for o in bpy.data.objects if o.type == "ARMATURE"), key=lambda o: o.name)
    assert [sorted(b.name for b in a.data.bones) for a in arms] == [
        ["B_FIRESPOT", "B_Hips", "B_Spine"], ["FIRESPOT", "Hips", "Spine"]]
    np.testing.assert_allclose(evaluated_world(bpy.data.objects["B_Body"]), expected_skin(scene, mesh2),
                               atol=1e-5)


def test_two_meshes_sharing_bones_deform_as_the_file_says(importer, clean_scene):
    # The second mesh's offsets ignore its own frame (as some exporters write them): the skin
    # goes where Offset · BoneWorld puts it, not where the frame would.
    scene, mesh = rig(pose_spine=rot_z(25) @ translation(0, 1, 0))
    copies = [SkinWeights(sw.bone, sw.indices, sw.weights, sw.offset) for sw in mesh.skin_weights]
    second = Mesh(name="Cape", positions=mesh.positions + 0.1, faces=mesh.faces, skin_weights=copies)
    scene.frames.append(Frame("CapeFrame", translation(3, 0, 0), meshes=[second]))
    result = do_import(importer, scene)
    assert not [w for w in result.warnings if "disagree" in w]
    for name, m in (("Body", mesh), ("CapeFrame", second)):
        got = evaluated_world(bpy.data.objects[name])
        np.testing.assert_allclose(got, expected_skin(scene, m), atol=1e-5)
    assert len([o for o in bpy.data.objects if o.type == "ARMATURE"]) == 1


def test_anim_test_keeps_the_weights_of_its_two_missing_bones(importer, clean_scene, corpus_dir):
    result = importer.import_file(bpy.context, str(corpus_dir / "assimp/test/models/X/anim_test.x"))
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    assert sorted(b.name for b in arm.data.bones) == ["joint1", "joint2"]
    skin = next(o for o in bpy.data.objects if o.type == "MESH")
    assert sorted(g.name for g in skin.vertex_groups) == ["joint1", "joint2", "joint3", "joint4"]
    for name in ("joint3", "joint4"):
        assert any(f"bone '{name}', but no frame has that name" in w for w in result.warnings)
