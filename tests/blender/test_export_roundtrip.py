# SPDX-License-Identifier: GPL-3.0-or-later
"""import(export(scene)) gives the scene back: hierarchy, world matrices, corners, materials.

Each test builds a scene, records what Blender shows (world-space corners with their
normals, UVs and colours, evaluated through modifiers; world matrices; parents;
material values), exports, empties the file, imports what was written and compares.
Text writes 6 decimals, so text tolerances are 1e-5; binary 64-bit ones are tighter.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from test_export_common import (
    cone_object,
    cube_object,
    export,
    face_sizes,
    link,
    material_values,
    mod,
    principled,
    rot,
    set_point_colors,
    set_uvs,
    smooth,
    world_corners,
)


def make_image(path, rgba=(1.0, 0.0, 0.0, 1.0)) -> bpy.types.Image:
    img = bpy.data.images.new(path.stem, 4, 4)
    img.pixels.foreach_set(np.tile(np.asarray(rgba, np.float32), 16))
    img.filepath_raw = str(path)
    img.file_format = "PNG"
    img.save()
    return img


def rich_scene(xdir):
    """n-gons, two materials (one textured), two UV maps, colours, a modifier, parents, instances."""
    tex = xdir / "textures"
    tex.mkdir()
    cone = cone_object("Cone", segments=7)
    smooth(cone.data, [True] * 7 + [False, False])  # smooth sides, flat n-gon caps
    set_uvs(cone.data, "UVMap", seed=1)
    set_uvs(cone.data, "Detail", seed=2)
    set_point_colors(cone.data)
    cone.data.materials.append(principled("Red", (0.9, 0.1, 0.1, 1.0), roughness=0.3, specular=0.5,
                                          image=make_image(tex / "red.png")))
    cone.data.materials.append(principled("Glass", (0.2, 0.4, 0.8, 0.5), roughness=0.8, specular=0.25,
                                          tint=(1.0, 0.5, 0.25), emission=(0.1, 0.2, 0.3)))
    cone.data.polygons.foreach_set("material_index", np.array([0] * 7 + [1, 1], np.int32))
    cone.data.update()
    cone.location = (1.0, 2.0, 3.0)
    cone.rotation_euler = rot(10, 20, 30)

    box = cube_object("Box")
    box.parent = cone
    box.location = (3.0, 0.0, 0.0)
    box.rotation_euler = rot(0, 45, 0)
    box.scale = (1.0, 2.0, 0.5)
    box.modifiers.new("Subdivision", "SUBSURF").levels = 1
    box.data.materials.append(bpy.data.materials["Glass"])

    pivot = link(bpy.data.objects.new("Pivot", None))
    pivot.location = (-4.0, 0.0, 1.0)
    pivot.rotation_euler = rot(0, 0, 90)
    inst1 = cube_object("Inst1", size=1.0, data_name="Shared")
    inst1.location = (0.0, -3.0, 0.0)
    inst2 = link(bpy.data.objects.new("Inst2", inst1.data))
    inst2.parent = pivot
    inst2.location = (0.0, 0.0, 2.0)
    bpy.context.view_layer.update()


def snapshot(evaluated: bool = True) -> dict:
    """What the user sees, per object name."""
    dg = bpy.context.evaluated_depsgraph_get() if evaluated else None
    out = {}
    for ob in bpy.data.objects:
        entry = {
            "type": ob.type,
            "parent": ob.parent.name if ob.parent else None,
            "world": np.array(ob.matrix_world),
        }
        if ob.type == "MESH":
            entry["corners"] = world_corners(ob, depsgraph=dg)
            me = ob.evaluated_get(dg).data if dg else ob.data
            entry["faces"] = face_sizes(me)
            entry["materials"] = [material_values(s.material) for s in ob.material_slots]
            entry["data"] = ob.data.name
        out[ob.name] = entry
    return out


def reimport(addon, path, **kw):
    bpy.ops.wm.read_homefile(use_empty=True)
    importer = mod(addon, "importer")
    opts = mod(addon, "importer.options").ImportOptions(**kw)
    result = importer.import_file(bpy.context, str(path), opts)
    bpy.context.view_layer.update()
    return result


def assert_same(before: dict, after: dict, atol: float, normal_atol: float = 1e-4) -> None:
    assert sorted(before) == sorted(after)
    for name, b in before.items():
        a = after[name]
        assert a["type"] == ("EMPTY" if b["type"] == "EMPTY" else b["type"]), name
        assert a["parent"] == b["parent"], name
        np.testing.assert_allclose(a["world"], b["world"], atol=atol, err_msg=name)
        if b["type"] != "MESH":
            continue
        assert a["faces"] == b["faces"], name
        ca, cb = a["corners"], b["corners"]
        assert ca.shape == cb.shape, name
        np.testing.assert_allclose(ca[:, :3], cb[:, :3], atol=atol, err_msg=f"{name} positions")
        np.testing.assert_allclose(ca[:, 3:6], cb[:, 3:6], atol=max(atol, normal_atol),
                                   err_msg=f"{name} normals")
        np.testing.assert_allclose(ca[:, 6:], cb[:, 6:], atol=atol, err_msg=f"{name} uv/colors")
        assert len(a["materials"]) == len(b["materials"]), name
        for ma, mb in zip(a["materials"], b["materials"], strict=True):
            for key in ("base", "alpha", "tint", "emission", "image"):
                if key == "image" and mb[key] is None:
                    assert ma[key] is None
                    continue
                if isinstance(mb[key], str):
                    assert ma[key] == mb[key], (name, key)
                else:
                    np.testing.assert_allclose(ma[key], mb[key], atol=2e-4, err_msg=f"{name} {key}")
            np.testing.assert_allclose(ma["roughness"], mb["roughness"], atol=2e-3, err_msg=f"{name} rough")
            np.testing.assert_allclose(ma["specular"], mb["specular"], atol=2e-3, err_msg=f"{name} spec")


@pytest.mark.parametrize(("fmt", "float_size", "atol"), [("txt", 32, 2e-5), ("bin", 64, 1e-6),
                                                         ("bzip", 32, 1e-5)])
def test_round_trip_rich_scene(addon, clean_scene, xdir, fmt, float_size, atol):
    rich_scene(xdir)
    before = snapshot()
    path = xdir / f"rich.{fmt}.x"
    result = export(addon, path, format=fmt, float_size=float_size, instance_meshes=True)
    # The only warning: a shared mesh is written once and referenced, which Assimp cannot read.
    assert [w for w in result.warnings if "turn off Instance Meshes" not in w] == []
    assert len(result.warnings) == 1
    assert (result.frames, result.meshes, result.materials) == (5, 3, 2)  # Shared written once
    # relative to the .x file, forward slashes (see exporter/materials.py)
    scene = mod(addon, "xfile_core").read_file(str(path))
    assert sorted(m.texture_filename or "" for m in {id(m): m for mesh in scene.all_meshes()
                  for m in (mesh.material_list.materials if mesh.material_list else [])}.values()) == \
        ["", "textures/red.png"]
    imported = reimport(addon, path)
    assert imported.warnings == []
    after = snapshot()
    assert_same(before, after, atol)
    # the instanced mesh is one datablock again
    assert after["Inst1"]["data"] == after["Inst2"]["data"]
    assert bpy.data.objects["Inst1"].data == bpy.data.objects["Inst2"].data


def test_round_trip_without_modifiers_exports_the_base_mesh(addon, clean_scene, xdir):
    rich_scene(xdir)
    before = snapshot(evaluated=False)
    path = xdir / "base.x"
    export(addon, path, apply_modifiers=False, format="bin", float_size=64)
    reimport(addon, path)
    after = snapshot()
    assert after["Box"]["faces"] == [4] * 6
    assert_same(before, after, 1e-6)


def test_round_trip_triangulated(addon, clean_scene, xdir):
    rich_scene(xdir)
    before = snapshot()
    path = xdir / "tri.x"
    export(addon, path, triangulate=True, format="bin", float_size=64)
    reimport(addon, path)
    after = snapshot()
    assert set(after["Cone"]["faces"]) == {3}
    assert len(after["Cone"]["faces"]) == 7 * 2 + 2 * 5
    # same surface: every corner row (position, normal, uv, colour) of the triangles exists before
    # (normals compared with a tolerance: 4.2 stores custom normals compressed)
    def by_key(rows):
        return {tuple(np.round(np.hstack([r[:3], r[6:]]), 4)): r[3:6] for r in rows}

    for name in ("Cone", "Box", "Inst1"):
        rows_b, rows_a = by_key(before[name]["corners"]), by_key(after[name]["corners"])
        assert rows_a.keys() == rows_b.keys(), name
        for k, n in rows_a.items():
            np.testing.assert_allclose(n, rows_b[k], atol=1e-3, err_msg=name)


def test_round_trip_with_axes_and_scale(addon, clean_scene, xdir):
    rich_scene(xdir)
    before = snapshot()
    path = xdir / "axes.x"
    export(addon, path, axis_forward="Y", axis_up="Z", global_scale=2.0, format="bin", float_size=64)
    reimport(addon, path, axis_forward="Y", axis_up="Z", global_scale=0.5)
    assert_same(before, snapshot(), 1e-5)


def test_round_trip_copy_images(addon, clean_scene, xdir):
    rich_scene(xdir)
    out = xdir / "out"
    out.mkdir()
    path = out / "copied.x"
    export(addon, path, path_mode="COPY")
    assert (out / "red.png").read_bytes() == (xdir / "textures" / "red.png").read_bytes()
    assert b'"red.png";' in path.read_bytes()
    reimport(addon, path)
    red = bpy.data.materials["Red"]
    assert material_values(red)["image"] == str(out / "red.png")


def test_round_trip_custom_normals(addon, clean_scene, xdir):
    ob = cube_object("Bent")
    me = ob.data
    rng = np.random.default_rng(7)
    n = rng.normal(size=(len(me.loops), 3)) + np.array([0.0, 0.0, 3.0])  # tilted, different per corner
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    mod(addon, "blender.compat").set_custom_normals(me, n.astype(np.float32))
    me.update()
    stored = np.empty(len(me.loops) * 3, np.float32)
    me.corner_normals.foreach_get("vector", stored)
    stored = stored.reshape(-1, 3)
    assert np.abs(stored - n).max() < 2e-2  # 4.2 stores custom normals compressed (~1e-2)
    before = snapshot()
    path = xdir / "normals.x"
    export(addon, path, format="bin", float_size=64)
    (m,) = mod(addon, "xfile_core").read_file(str(path)).all_meshes()
    assert len(m.positions) == 24  # every corner has its own normal, so each is its own vertex
    reimport(addon, path)
    after = snapshot()
    # 5.0 stores custom normals as floats; 4.2 re-compresses them on import
    assert_same(before, after, 1e-6, normal_atol=1e-5 if bpy.app.version >= (5, 0, 0) else 2e-3)
