# SPDX-License-Identifier: GPL-3.0-or-later
"""Every engine that reads .x loads what we export: D3DX (Wine), Irrlicht, Panda3D and Assimp.

Eight scenes (a skinned, animated rig built here, a static mesh with three materials and two UV
maps, vertex colours, a hierarchy, n-gons, the corpus's tiny.x imported, and two two-bone rigs
that do not inherit fully) are exported with
the default options in txt, bin and bzip, then each reader loads the whole folder in one call
and must find what our own reader finds in every file it reads (D3DX: all; Irrlicht: txt and
bin; Panda3D: txt; Assimp: all). The clients come from ../shared/tools/clients/setup.sh.
Imported files that keep an unused material and a set on a skinned mesh's frame come back
with both for every reader; the names each target keeps are read by that target's readers.
"""

from __future__ import annotations

from pathlib import Path

import bpy
import interop_clients as clients
import numpy as np
import pytest
from mathutils import Euler, Matrix
from test_anim_motion import two_bones
from test_export_common import cone_object, cube_object, export, link, mesh_object, mod, principled, set_uvs
from test_export_common import set_point_colors as point_colors

import xfile_core

ENCODINGS = ("txt", "bin", "bzip")
READS = {"d3dx": ENCODINGS, "irr": ("txt", "bin"), "panda": ("txt",), "assimp": ENCODINGS}
TINY = Path(__file__).resolve().parents[3] / "shared" / "corpus" / "directx-sdk-legacy-samples" / "Media" / \
    "Tiny" / "tiny.x"
ANIMATED = ("rig", "tiny", "hinge")  # the scenes whose Irrlicht vertices are compared with Blender's
# A bone that inherits no scale under a non-uniformly scaled parent: its local matrix is sheared,
# written as matrix keys, which Irrlicht splits into rotation, position and scale and so loses
# the shear (the export says so in an info line). Compared too, the loss asserted by name.
SHEARED = ("shear",)
TOL = 2e-6  # of the model's size (issue: Irrlicht's skinning equals Blender's deformed mesh)
# Matrix keys (AnimationKey type 4, kept from files such as tiny.x) are split by Irrlicht into a
# quaternion, position and scale in float32 (quaternion(matrix4x3), getScale): on tiny.x that
# costs up to 4.0e-6 of the size at its key times, in txt, bin and 64-bit alike (1.7e-6 when the
# same motion was written as rotation, scale and position keys). Named here, not hidden.
MATRIX_KEY_TOL = 5e-6
EXPECT_MATRIX_KEYS = {"rig": False, "tiny": True, "hinge": False}


# --- scenes ---------------------------------------------------------------------------------------
def _stretch_box(name: str, z0: float, z1: float, width: float = 1.0) -> bpy.types.Object:
    ob = cube_object(name, size=1.0)
    co = np.empty(len(ob.data.vertices) * 3, np.float32)
    ob.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, :2] *= width
    co[:, 2] = z0 + (co[:, 2] + 0.5) * (z1 - z0)
    ob.data.vertices.foreach_set("co", co.ravel())
    ob.data.update()
    return ob


def rig_scene() -> None:
    """Three bones up z; a body of three boxes, the bottom and top ones rigid on one bone, the
    middle one blended; a hat parented to the top bone; two materials; keys on frames 1-24."""
    arm = bpy.data.armatures.new("Rig")
    rig = link(bpy.data.objects.new("Rig", arm))
    rig.location = (0.5, -1.0, 0.0)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    parent = None
    for i, name in enumerate(("Hips", "Chest", "Head")):
        bone = arm.edit_bones.new(name)
        bone.head, bone.tail = (0, 0, 2.0 * i), (0, 0, 2.0 * i + 2.0)
        bone.parent = parent
        parent = bone
    bpy.ops.object.mode_set(mode="OBJECT")

    parts = [_stretch_box(f"Part{i}", 2.0 * i + 0.1, 2.0 * i + 1.9, 1.0 - 0.2 * i) for i in range(3)]
    for ob in parts:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = parts[0]
    bpy.ops.object.join()
    body = parts[0]
    body.name = "Body"
    body.data.materials.append(principled("Skin", (0.8, 0.6, 0.5, 1.0)))
    body.data.materials.append(principled("Cloth", (0.1, 0.2, 0.7, 1.0)))
    mats = (np.arange(len(body.data.polygons)) >= 6).astype(np.int32)
    body.data.polygons.foreach_set("material_index", mats)
    co = np.empty(len(body.data.vertices) * 3, np.float32)
    body.data.vertices.foreach_get("co", co)
    z = co.reshape(-1, 3)[:, 2]
    low, mid, high = (np.flatnonzero((z > a) & (z < b)).tolist() for a, b in ((0, 2), (2, 4), (4, 6)))
    groups = {n: body.vertex_groups.new(name=n) for n in ("Hips", "Chest", "Head")}
    groups["Hips"].add(low, 1.0, "REPLACE")
    groups["Head"].add(high, 1.0, "REPLACE")
    groups["Chest"].add(mid, 0.7, "REPLACE")
    groups["Hips"].add(mid, 0.3, "REPLACE")
    body.parent = rig
    body.modifiers.new("Armature", "ARMATURE").object = rig

    hat = _stretch_box("Hat", 6.2, 6.8, 0.5)
    hat.parent, hat.parent_type, hat.parent_bone = rig, "BONE", "Head"
    bpy.context.view_layer.update()
    hat.matrix_world = Matrix.Translation((0.5, -1.0, 0.0))  # on the head, rigidly on its bone

    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 24
    for frame, angles, lift in ((1, (0, 0, 0), 0.0), (12, (35, -20, 25), 0.5), (24, (-15, 30, -40), 0.2)):
        for k, pb in enumerate(rig.pose.bones):
            pb.rotation_mode = "QUATERNION"
            pb.rotation_quaternion = Euler([np.radians(a * (1 + 0.3 * k)) for a in angles]).to_quaternion()
            pb.keyframe_insert("rotation_quaternion", frame=frame)
        rig.pose.bones["Hips"].location = (0.0, lift, 0.0)
        rig.pose.bones["Hips"].keyframe_insert("location", frame=frame)
    scene.frame_set(1)


def materials_scene() -> None:
    """A 4x4 grid with three materials and two UV maps."""
    import bmesh

    me = bpy.data.meshes.new("Tiles")
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=4, y_segments=4, size=2.0)
    bm.to_mesh(me)
    bm.free()
    ob = link(bpy.data.objects.new("Tiles", me))
    for i, rgba in enumerate(((1, 0, 0, 1), (0, 1, 0, 1), (0, 0, 1, 1))):
        me.materials.append(principled(f"Tile{i}", rgba))
    me.polygons.foreach_set("material_index", (np.arange(len(me.polygons)) % 3).astype(np.int32))
    set_uvs(me, "UVMap", seed=3)
    set_uvs(me, "Detail", seed=4)
    ob.rotation_euler = (0.3, 0.0, 0.2)


def colours_scene() -> None:
    ob = cube_object("Painted", size=1.5)
    point_colors(ob.data, seed=5)
    ob.location = (0.0, 0.0, 2.0)


def hierarchy_scene() -> None:
    root = link(bpy.data.objects.new("Root", None))
    root.location = (1.0, 2.0, 0.0)
    body = cube_object("Trunk", size=1.0)
    body.parent = root
    body.location, body.rotation_euler = (0.0, 0.0, 1.0), (0.0, 0.0, 0.5)
    head = cone_object("Top", segments=5)
    head.parent = body
    head.location, head.scale = (0.0, 0.0, 1.5), (0.5, 0.5, 0.5)
    arm = link(bpy.data.objects.new("ArmPivot", None))
    arm.parent = body
    arm.location = (1.0, 0.0, 0.0)
    hand = cube_object("Hand", size=0.3)
    hand.parent = arm


def ngons_scene() -> None:
    cone_object("Cone", segments=7)  # a 7-gon and a 7-gon cap with quads and triangles between
    verts = [(np.cos(a), np.sin(a), 3.0) for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)]
    verts += [(3 + np.cos(a), np.sin(a), 3.0) for a in np.linspace(0, 2 * np.pi, 5, endpoint=False)]
    mesh_object("Plates", verts, [list(range(6)), list(range(6, 11))])


def tiny_scene(addon) -> None:
    mod(addon, "importer").import_file(bpy.context, str(TINY))


def hinge_scene() -> None:
    """Two bones, the lower one not inheriting rotation while the upper one turns (Bezier)."""
    two_bones("FULL", inherit_rotation=False)


def shear_scene() -> None:
    """Two bones, the lower one inheriting no scale while the upper one scales to (2, 0.5, 1)."""
    two_bones("NONE")


def shared_materials_scene() -> None:
    """Two meshes with the same two materials (and one using them the other way round): Irrlicht
    finds a referenced material only at the top level of the file."""
    mats = [principled("Paint", (0.8, 0.1, 0.1, 1)), principled("Chrome", (0.6, 0.6, 0.7, 1))]
    for i, order in enumerate(((0, 1), (1, 0))):
        ob = cube_object(f"Part{i}", size=2.0 + i)  # unlike meshes: Assimp would merge instances
        ob.location = (3.0 * i, 0.0, 0.0)
        for k in order:
            ob.data.materials.append(mats[k])
        ob.data.polygons.foreach_set("material_index", np.array([0, 0, 0, 1, 1, 1], np.int32))


SCENES = {"rig": rig_scene, "materials": materials_scene, "colours": colours_scene,
          "hierarchy": hierarchy_scene, "ngons": ngons_scene, "tiny": tiny_scene,
          "hinge": hinge_scene, "shear": shear_scene, "shared_materials": shared_materials_scene}


# --- Blender's deformed vertices, in the file's coordinates ----------------------------------------
def key_times(path: Path) -> dict[int, float]:
    """Four key times of the file (first, two inside, last), tick -> Blender frame.

    Irrlicht's frames are the file's ticks (it ignores AnimTicksPerSecond); Blender's frame
    for a tick is tick / ticks-per-second * fps, tick 0 being frame 0 (importer/timebase.py)."""
    scene = xfile_core.read_file(path)
    times = np.unique(np.concatenate([k.times for s in scene.animation_sets
                                      for a in s.animations for k in a.keys]))
    render = bpy.context.scene.render
    fps = render.fps / render.fps_base
    ticks = sorted({int(times[i]) for i in (0, len(times) // 3, 2 * len(times) // 3, len(times) - 1)})
    tps = scene.ticks_per_second or 4800  # no AnimTicksPerSecond: 4800, as D3DX reads it
    return {t: t * fps / tps for t in ticks}


def blender_points(addon, frames: dict[int, float]) -> dict[int, np.ndarray]:
    """Every mesh object's evaluated (deformed) vertices at each frame, in file coordinates,
    by the tick ``frames`` maps to that frame."""
    axes = mod(addon, "common.axes")
    to_file = np.linalg.inv(axes.conversion("-Z", "Y"))
    scene = bpy.context.scene
    out = {}
    for tick, frame in frames.items():
        whole = int(np.floor(frame))
        scene.frame_set(whole, subframe=frame - whole)
        dg = bpy.context.evaluated_depsgraph_get()
        pts = []
        for ob in scene.objects:
            if ob.type != "MESH":
                continue
            ev = ob.evaluated_get(dg)
            me = ev.to_mesh()
            co = np.empty(len(me.vertices) * 3, np.float32)
            me.vertices.foreach_get("co", co)
            ev.to_mesh_clear()
            mw = np.array(ev.matrix_world)
            world = co.reshape(-1, 3).astype(np.float64) @ mw[:3, :3].T + mw[:3, 3]
            pts.append(world @ to_file.T)
        out[tick] = np.concatenate(pts)
    scene.frame_set(scene.frame_start)
    return out


# --- the exports, once for the module ----------------------------------------------------------------
@pytest.fixture(scope="module")
def exports(addon, tmp_path_factory):
    """{scene: {encoding: path}}, the folder of them, and Blender's points of the animated scenes."""
    folder = tmp_path_factory.mktemp("interop") / "files"
    folder.mkdir()
    paths: dict[str, dict[str, Path]] = {}
    points: dict[str, tuple[dict[int, np.ndarray], float]] = {}
    for name, build in SCENES.items():
        bpy.ops.wm.read_homefile(use_empty=True)
        build(addon) if name == "tiny" else build()
        bpy.context.view_layer.update()
        paths[name] = {}
        for fmt in ENCODINGS:
            path = folder / f"{name}.{fmt}.x"
            export(addon, path, format=fmt)
            paths[name][fmt] = path
        if name in ANIMATED + SHEARED:
            pts = blender_points(addon, key_times(paths[name]["txt"]))
            first = next(iter(pts.values()))
            points[name] = (pts, float(np.linalg.norm(first.max(axis=0) - first.min(axis=0))))
    files = [(fmt, path) for by_fmt in paths.values() for fmt, path in by_fmt.items()]
    return {"folder": folder, "paths": paths, "points": points, "files": files}


@pytest.fixture(scope="module")
def target_exports(addon, tmp_path_factory):
    """The rig and the materials scene exported with the options of every export target."""
    targets = mod(addon, "exporter.targets")
    folder = tmp_path_factory.mktemp("targets") / "files"
    folder.mkdir()
    files = []
    for name in ("rig", "materials"):
        bpy.ops.wm.read_homefile(use_empty=True)
        SCENES[name]()
        bpy.context.view_layer.update()
        for target in targets.TARGETS:
            options = targets.options_for(target.key)
            path = folder / f"{name}.{target.key}.x"
            mod(addon, "exporter").export_file(bpy.context, str(path), options)
            files.append((options.format, path))
    return {"folder": folder, "files": files}


def _read_by(files, reader: str):
    return [(fmt, path) for fmt, path in files if fmt in READS[reader]]


def d3dx_problems(folder: Path, files, results: dict | None = None) -> list[str]:
    results = clients.d3dx(folder) if results is None else results
    problems = []
    for _fmt, path in _read_by(files, "d3dx"):
        want = clients.file_counts(path)
        rec = results.get(path.name)
        if rec is None:
            problems.append(f"{path.name}: no D3DX result")
            continue
        # What Wine alone rejects (clients README) is named, never skipped: we write none of it.
        limits = clients.wine_limits(path)
        if limits:
            problems.append(f"{path.name}: holds what Wine's d3dxof rejects: {limits}")
        failed = [s for s in ("dxfile", "xfile", "meshxof", "mesh", "hier") if not rec.get(s, {}).get("ok")]
        if failed:
            problems.append(f"{path.name}: stages {failed} fail: "
                            f"{ {s: rec.get(s, {}).get('hr_name') or rec.get(s) for s in failed} }")
            continue
        hier = rec["hier"]
        got = (hier["frames"], hier["mesh_containers"], hier["total_faces"],
               [c["materials"] for c in hier["containers"]],
               [set(c.get("bone_names", [])) for c in hier["containers"] if c.get("skin")])
        expect = (want.d3dx_frames, want.meshes, want.triangles, want.materials, want.bones)
        if got != expect:
            problems.append(f"{path.name}: D3DX hierarchy {got} != file {expect}")
        if rec["meshxof"]["faces"] != want.triangles or rec["mesh"]["faces"] != want.triangles:
            problems.append(f"{path.name}: D3DX mesh faces {rec['meshxof']['faces']}/{rec['mesh']['faces']}"
                            f" != {want.triangles}")
    return problems


def irrlicht_problems(folder: Path, files,
                      results: dict | None = None) -> tuple[list[str], list[str], list[str]]:
    """(problems, files Irrlicht's binary DeclData bug hit, binary files with a DeclData)."""
    results = clients.irrlicht(folder) if results is None else results
    problems, limited, decl_bin = [], [], []
    for fmt, path in _read_by(files, "irr"):
        want = clients.file_counts(path)
        rec = results.get(path.name)
        if fmt == "bin" and want.decl_data:
            decl_bin.append(path.name)
            if rec and rec.get("ok") and rec.get("loader_warnings") == clients.IRR_BINARY_DECLDATA:
                limited.append(path.name)  # Irrlicht's own bug (see IRR_BINARY_DECLDATA); counts still hold
                rec = dict(rec, clean=True)
        if rec is None or not rec.get("clean"):
            why = rec and (rec.get("error"), rec.get("loader_warnings"))
            problems.append(f"{path.name}: not clean: {why}")
            continue
        got = (rec["triangles"], rec["buffer_count"], rec.get("joints_with_weights", 0))
        expect = (want.triangles, want.buffers, want.weighted_bones)
        if got != expect:
            problems.append(f"{path.name}: Irrlicht (triangles, buffers, weighted joints) {got} != {expect}")
    return problems, limited, decl_bin


def panda_problems(folder: Path, files, results: dict | None = None) -> list[str]:
    results = clients.panda(folder) if results is None else results
    problems = []
    for _fmt, path in _read_by(files, "panda"):
        want = clients.file_counts(path)
        rec = results.get(path.name)
        if rec is None or not rec.get("clean"):
            why = rec and (rec.get("error"), rec.get("loader_warnings"))
            problems.append(f"{path.name}: not clean: {why}")
            continue
        # Panda's egg stage drops triangles with two coincident positions (the clients' README).
        if rec["triangles"] != want.triangles - want.degenerate:
            problems.append(f"{path.name}: Panda triangles {rec['triangles']} != "
                            f"{want.triangles} - {want.degenerate} degenerate")
    return problems


def assimp_problems(files) -> list[str]:
    problems = []
    for _fmt, path in _read_by(files, "assimp"):
        want = clients.file_counts(path)
        info = clients.assimp(path)
        if info["returncode"] != "0":
            problems.append(f"{path.name}: assimp failed: {info['error']}")
        elif int(info.get("Meshes", -1)) != want.buffers or int(info.get("Faces", -1)) != want.triangles:
            problems.append(f"{path.name}: assimp meshes/faces {info.get('Meshes')}/{info.get('Faces')} != "
                            f"{want.buffers}/{want.triangles}")
    return problems


def test_wine_limits_are_named(tmp_path):
    """The check that names what Wine alone rejects finds each kind (no client needed)."""
    path = tmp_path / "limits.x"
    path.write_bytes(b"xof 0303txt 0032\nMesh m { 4; 0;0;0;, 1.5e-1;0;0;, 0;1;0;, 1;1;0;;\n"
                     b"2; 3;0,1,2;, 3;1,3,2;;\n"
                     b" MeshMaterialList { 1; 1; 0;; Material { 1;1;1;1;; 0; 0;0;0;; 0;0;0;; } }\n"
                     b" SkinWeights { \"b\"; 1; 0; 1.0; 1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1;; } }\n")
    assert clients.wine_limits(path) == ["numbers with an exponent", "undeclared templates ['skinweights']",
                                         "a MeshMaterialList of 1 indexes for 2 faces"]


def test_d3dx_accepts_every_stage_with_equal_counts(exports):
    clients.require_clients()
    assert d3dx_problems(exports["folder"], exports["files"]) == []


def test_irrlicht_loads_clean_with_equal_counts(exports):
    clients.require_clients()
    problems, limited, decl_bin = irrlicht_problems(exports["folder"], exports["files"])
    assert problems == []
    # The one known Irrlicht limitation is met exactly where it applies, and nowhere else.
    assert limited == decl_bin == ["materials.bin.x"]


def test_panda_loads_every_text_file_clean(exports):
    clients.require_clients()
    assert panda_problems(exports["folder"], exports["files"]) == []


def test_assimp_reads_every_file(exports):
    clients.require_clients()
    assert assimp_problems(exports["files"]) == []


@pytest.fixture(scope="module")
def kept_exports(addon, tmp_path_factory):
    """Files whose import keeps what no object shows (test_export_kept.py), exported again in
    txt, bin and bzip: Pillar.X's unused top-level material, mobs_zombie.x's second set."""
    from test_export_kept import MOB, TOP_MATERIALS
    from test_import_support import import_x, write_x

    folder = tmp_path_factory.mktemp("kept") / "files"
    folder.mkdir()
    files = []
    for name, body in (("pillar", TOP_MATERIALS), ("mob", MOB)):
        bpy.ops.wm.read_homefile(use_empty=True)
        import_x(addon, write_x(folder.parent, body, f"{name}.src"))
        for fmt in ENCODINGS:
            path = folder / f"{name}.{fmt}.x"
            export(addon, path, format=fmt)
            files.append((fmt, path))
    return {"folder": folder, "files": files}


def test_readers_see_every_material_and_set_that_was_kept(kept_exports):
    clients.require_clients()
    folder, files = kept_exports["folder"], kept_exports["files"]
    d3dx, irrlicht, panda = clients.d3dx(folder), clients.irrlicht(folder), clients.panda(folder)
    irr, limited, _ = irrlicht_problems(folder, files, irrlicht)
    assert limited == []
    assert (d3dx_problems(folder, files, d3dx) + irr + panda_problems(folder, files, panda)
            + assimp_problems(files)) == []
    for fmt, path in files:
        model = xfile_core.read_file(path)
        lists = [mesh.material_list for mesh in model.all_meshes() if mesh.material_list]
        materials = len({id(m) for ml in lists for m in ml.materials} | {id(m) for m in model.materials})
        sets = [s.name for s in model.animation_sets]
        assert (materials, sets) == ((2, []) if path.name.startswith("pillar") else
                                     (0, ["ArmatureAction", "Default_Action"])), path.name
        # D3DX reads every object; Assimp lists the material the mesh uses, and every set.
        templates = d3dx[path.name]["dxfile"]["templates"]
        assert (templates.get("Material", 0), templates.get("AnimationSet", 0)) == (materials, len(sets))
        names = clients.assimp_names(path)
        assert names["animations"] == sets
        if path.name.startswith("pillar"):
            assert names["materials"] == ["_02_-_Default"]  # 3ds Max's name, as the file had it
        if fmt in READS["irr"] and sets:
            # Irrlicht plays every set on one timeline: 40 frames come from Default_Action alone.
            assert irrlicht[path.name]["frame_count"] == 40
        if fmt in READS["panda"]:
            assert len(panda[path.name]["anim_bundles"]) == len(sets)


# Names the readers of each target read (exporter/names.py); Wine's d3dxof reads no '.' in text.
D3DXOF = ("D3DX", "GAMEGURU", "XNA", "MMD")


@pytest.fixture(scope="module")
def names_exports(addon, tmp_path_factory):
    """A scene with 3ds Max's, Blender's and Mixamo's names exported for every target (text),
    and in binary for D3DX."""
    from test_export_targets import names_scene

    targets = mod(addon, "exporter.targets")
    folder = tmp_path_factory.mktemp("names") / "files"
    folder.mkdir()
    bpy.ops.wm.read_homefile(use_empty=True)
    names_scene()
    files = {}
    for key, fmt in [(t.key, "txt") for t in targets.TARGETS] + [("D3DX", "bin")]:
        path = folder / f"names.{key}.{fmt}.x"
        mod(addon, "exporter").export_file(bpy.context, str(path), targets.options_for(key, format=fmt))
        files[(key, fmt)] = path
    return {"folder": folder, "files": files}


def test_names_each_target_keeps_are_read_by_its_readers(names_exports):
    clients.require_clients()
    folder, by_target = names_exports["folder"], names_exports["files"]
    d3dx, irrlicht, panda = clients.d3dx(folder), clients.irrlicht(folder), clients.panda(folder)
    for (key, fmt), path in by_target.items():
        frames = sorted(f.name for f, _ in xfile_core.read_file(path).all_frames())
        assert ("Box.001" in frames) is (key not in D3DXOF or fmt == "bin"), path.name
        assert sorted(clients.assimp_names(path)["nodes"]) == frames
        assert sorted(irrlicht[path.name]["joint_names"]) == frames and irrlicht[path.name]["clean"]
        if fmt == "txt":
            assert panda[path.name]["clean"], path.name  # Panda3D reads '.' after the first character
        rec = d3dx[path.name]
        if "Box.001" in frames and fmt == "txt":
            # Why the D3DX-family targets change '.': Wine's d3dxof rejects the file.
            assert rec["dxfile"]["hr_name"] == "DXFILEERR_PARSEERROR", path.name
        else:
            assert rec["hier"]["ok"] and sorted(rec["hier"]["frame_names"]) == frames, path.name


def test_every_target_is_loaded_by_every_reader_of_its_encoding(target_exports):
    clients.require_clients()
    folder, files = target_exports["folder"], target_exports["files"]
    assert len(files) == 12 and {fmt for fmt, _ in files} == {"txt"}  # every target writes text
    irr, limited, _ = irrlicht_problems(folder, files)
    assert limited == []
    assert d3dx_problems(folder, files) + irr + panda_problems(folder, files) + assimp_problems(files) == []


@pytest.mark.parametrize("name", ANIMATED)
def test_irrlicht_skinning_equals_blenders_deformed_mesh(exports, name):
    """At the file's key times, Irrlicht's skinned vertices are Blender's deformed mesh."""
    clients.require_clients()
    want, size = exports["points"][name]
    path = exports["paths"][name]["txt"]
    got = clients.irr_frames(path, sorted(want))
    assert sorted(got) == sorted(want)
    kinds = {k.key_type for s in xfile_core.read_file(path).animation_sets for a in s.animations
             for k in a.keys}
    assert (4 in kinds) is EXPECT_MATRIX_KEYS[name]
    tol = MATRIX_KEY_TOL if 4 in kinds else TOL
    moved = max(np.abs(want[f] - want[min(want)]).max() for f in want)
    assert moved > 0.05 * size  # the pose really changes between the key times
    for f in sorted(want):
        worst = max(nearest_distance(got[f], want[f]), nearest_distance(want[f], got[f]))
        assert worst <= tol * size, f"{name} tick {f}: {worst:.3g} > {tol * size:.3g}"


def test_irrlicht_splits_sheared_matrix_keys_as_the_export_says(exports):
    """The sheared bone's Animation is matrix keys (the file plays right as the format says:
    test_anim_motion.py); Irrlicht splits them into rotation, position and scale, so its
    vertices leave Blender's once the parent scales. The info line names that loss."""
    clients.require_clients()
    want, size = exports["points"]["shear"]
    path = exports["paths"]["shear"]["txt"]
    kinds = {a.target: {k.key_type for k in a.keys} for s in xfile_core.read_file(path).animation_sets
             for a in s.animations}
    assert kinds["Lower"] == {4} and 4 not in kinds["Upper"]
    got = clients.irr_frames(path, sorted(want))
    first, last = min(want), max(want)
    off = {f: max(nearest_distance(got[f], want[f]), nearest_distance(want[f], got[f]))
           for f in (first, last)}
    assert off[first] <= MATRIX_KEY_TOL * size  # no shear yet: the split is exact
    assert off[last] > 0.05 * size  # the shear lost


def nearest_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance from a point of ``a`` to its nearest point of ``b``."""
    # |a - b|^2 = |a|^2 + |b|^2 - 2 a.b, one matrix product per block; centred first so the
    # cancellation stays far below the tolerance.
    centre = b.mean(axis=0)
    a, b = a - centre, b - centre
    bb = (b * b).sum(axis=1)
    worst = 0.0
    for i in range(0, len(a), 2048):
        block = a[i:i + 2048]
        d = (block * block).sum(axis=1)[:, None] + bb[None, :] - 2.0 * block @ b.T
        worst = max(worst, float(np.sqrt(max(d.min(axis=1).max(), 0.0))))
    return worst


@pytest.fixture(scope="module")
def custom_exports(addon, tmp_path_factory):
    """Files with the file's own templates and custom objects in frames, meshes, materials,
    the top level and animations, imported and exported again in every encoding."""
    from test_realworld import ANIMATED_CUSTOM, FSX

    # AnimationSet admits only Animation children (a restricted template): D3DX rejects a
    # custom object there, in the file as in its export, so this one keeps them in the Animation.
    animated = ANIMATED_CUSTOM.replace(b' SetNote { "loops"; }\n', b"")
    # Wine's d3dxof reads integer data only into WORD and DWORD members (parse_object_members_list:
    # "Token not supported" for CHAR, UCHAR, SWORD, SDWORD), where Microsoft's reads all of them;
    # FSX's PartData is a BYTE array. D3DX gets the same file with a DWORD array.
    words = FSX.replace(b"array BYTE XMLData", b"array DWORD XMLData")
    folder = tmp_path_factory.mktemp("custom") / "files"
    folder.mkdir()
    files = []
    for name, data in (("fsx", FSX), ("fsxwords", words), ("animcustom", animated)):
        src = folder.parent / f"{name}.src.x"
        src.write_bytes(data)
        bpy.ops.wm.read_homefile(use_empty=True)
        options = mod(addon, "importer.options").ImportOptions()
        mod(addon, "importer").import_file(bpy.context, str(src), options)
        for fmt in ENCODINGS:
            path = folder / f"{name}.{fmt}.x"
            export(addon, path, format=fmt)
            files.append((fmt, path))
    return {"folder": folder, "files": files}


def test_every_reader_loads_files_with_custom_templates_and_objects(custom_exports):
    folder, files = custom_exports["folder"], custom_exports["files"]
    wine_reads = [(fmt, path) for fmt, path in files if not path.name.startswith("fsx.")]
    assert d3dx_problems(folder, wine_reads) == []
    problems, limited, _ = irrlicht_problems(folder, files)
    assert problems == [] and limited == []
    assert panda_problems(folder, files) == []
    assert assimp_problems(files) == []
