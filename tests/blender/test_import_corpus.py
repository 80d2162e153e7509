# SPDX-License-Identifier: GPL-3.0-or-later
"""Every corpus file imports (or fails clearly), and agrees with what Assimp 5.2.5 reads.

Axis mapping used to compare with ``assimp-oracle.json``: Assimp converts DirectX's
left-handed data to right-handed by negating z, so assimp (x, y, z) = file (x, y, -z);
our default maps file (x, y, z) to Blender (x, z, y). Hence Blender = (ax, -az, ay), and a
bounding box [amin, amax] becomes min (ax_min, -az_max, ay_min), max (ax_max, -az_min, ay_max).

Legitimate differences, each handled below where it applies:
- Assimp splits a mesh per material: its mesh count is the number of distinct material
  indices the faces of each of our meshes use.
- Assimp keeps degenerate faces (raw mode, no post-processing); we drop them with a warning
  that says how many.
- Assimp counts every top-level Material even when no mesh uses it, and adds one default
  material when the file has none; we create only the materials meshes use.
- Assimp hangs top-level meshes on a ``$dummy`` root node and merges unnamed frames; we make
  an object per top-level mesh and per unnamed frame ("Frame"), and one child object per mesh
  when a frame holds several (importer/hierarchy.py). So Assimp's named nodes must all exist
  here (as objects or bones), and our object count follows the documented rule.
- ``assimp info`` composes node transforms child-first (local · parent in column vectors)
  for its bounding box; in the 6 corpus files where a parent frame scales or rotates and a
  child translates, its box equals the one built with that order from our objects' local
  matrices, not the true world box. Everywhere else the true world box must match.
"""

from __future__ import annotations

import importlib
import json
import re

import bpy
import numpy as np
import pytest
from mathutils import Matrix
from test_import_support import corner_normals, datablock_names, face_normals, importer

ORACLE_FILE = "assimp-oracle.json"


def oracle_entries():
    from pathlib import Path

    path = Path(__file__).resolve().parents[3] / "shared" / "corpus" / ORACLE_FILE
    return json.loads(path.read_text())["files"] if path.is_file() else []


ENTRIES = {e["path"]: e for e in oracle_entries()}
LOADED = sorted(p for p, e in ENTRIES.items() if e["results"]["raw"]["loaded"])
FAILING = {
    # MSZIP stream whose block inflates to fewer bytes than its header claims (fuzzer file).
    "assimp/test/models/X/OV_GetNextToken": r": byte 0x[0-9A-F]+: .*inflates",
    # A SkinWeights vertex index of 1000000 in a 24-vertex mesh: the codec rejects the file
    # with its line and column (Assimp 5.2.5 crashes on it).
    "assimp/test/models/X/malformed_skinweights_oob.x": r":218:\d+: SkinWeights: .*out of range",
}


def model_module(addon):
    return importlib.import_module(addon.__name__ + ".xfile_core")


@pytest.fixture
def imported(addon, clean_scene, corpus_dir, request):
    """Import one corpus file at rest; gives (result, model scene, oracle entry).

    Without animation: Assimp's box uses the frames' own matrices, while an imported action
    would put animated objects at their first key.
    """
    path = corpus_dir / request.param
    imp = importer(addon)
    scene = model_module(addon).read_file(str(path))
    result = imp.import_file(bpy.context, str(path), imp.ImportOptions(import_animation=False))
    return result, scene, ENTRIES[request.param]


@pytest.mark.parametrize("rel", LOADED)
def test_corpus_file_imports_with_default_options(addon, clean_scene, corpus_dir, rel):
    imp = importer(addon)
    result = imp.import_file(bpy.context, str(corpus_dir / rel), imp.ImportOptions())
    assert len(result.warnings) == len(set(result.warnings))  # each warning once
    linked = set(bpy.context.scene.collection.all_objects)
    assert all(ob in linked for ob in result.objects)
    assert len(result.objects) == len(bpy.data.objects)
    scene = model_module(addon).read_file(str(corpus_dir / rel))
    assert len([me for me in bpy.data.meshes if me.users]) == len(scene.all_meshes())


def test_the_oracle_covers_the_corpus(corpus_dir):
    assert len(ENTRIES) == 83
    assert set(FAILING) | set(LOADED) == set(ENTRIES)


@pytest.mark.parametrize("rel", sorted(FAILING))
def test_corrupt_files_fail_clearly_and_leave_nothing(addon, clean_scene, corpus_dir, rel):
    imp = importer(addon)
    before = datablock_names()
    with pytest.raises(imp.XFileError) as info:
        imp.import_file(bpy.context, str(corpus_dir / rel), imp.ImportOptions())
    message = str(info.value)
    assert message.startswith(str(corpus_dir / rel))
    assert re.search(FAILING[rel], message), message
    assert datablock_names() == before


def _used_materials(me: bpy.types.Mesh) -> int:
    if not len(me.polygons):
        return 0
    idx = np.empty(len(me.polygons), dtype=np.int32)
    me.polygons.foreach_get("material_index", idx)
    return len(np.unique(idx))


def _dropped(warnings: list[str]) -> int:
    return sum(int(m.group(1)) for w in warnings if (m := re.search(r": (\d+) degenerate faces dropped", w)))


def _mesh_points(ob: bpy.types.Object) -> np.ndarray:
    """Vertices some face uses (Assimp only keeps those), in the object's space."""
    me = ob.data
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    cv = np.empty(len(me.loops), dtype=np.int32)
    me.loops.foreach_get("vertex_index", cv)
    return co.reshape(-1, 3)[np.unique(cv)].astype(np.float64)


def _local(ob: bpy.types.Object) -> Matrix:
    return ob.matrix_parent_inverse @ ob.matrix_basis


def _child_first(ob: bpy.types.Object) -> np.ndarray:
    """The world matrix composed in assimp_cmd's order: local · parent local · ... · root local."""
    m = Matrix.Identity(4)
    o = ob
    while o is not None:
        if o.parent is not None and o.parent_type != "OBJECT":
            return np.array(ob.matrix_world)  # bone-parented: no such chain in Assimp's nodes
        m = m @ _local(o)
        o = o.parent
    return np.array(m)


def _box(objects, matrix_of) -> tuple[np.ndarray, np.ndarray] | None:
    pts = []
    for ob in objects:
        if ob.type == "MESH" and len(ob.data.polygons):
            m = matrix_of(ob)
            pts.append(_mesh_points(ob) @ m[:3, :3].T + m[:3, 3])
    if not pts:
        return None
    p = np.concatenate(pts)
    return p.min(axis=0), p.max(axis=0)


def _close(box, lo, hi) -> bool:
    scale = max(float(np.abs(hi - lo).max()), 1e-6)
    return bool(np.abs(box[0] - lo).max() <= 1e-4 * scale and np.abs(box[1] - hi).max() <= 1e-4 * scale)


@pytest.mark.parametrize("imported", LOADED, indirect=True)
def test_corpus_file_agrees_with_assimp(imported):
    result, scene, entry = imported
    counts = entry["results"]["raw"]["counts"]
    meshes = [me for me in bpy.data.meshes if me.users]
    # Meshes: Assimp splits per material; one datablock per distinct model mesh here.
    assert len(meshes) == len(scene.all_meshes())
    split = sum(max(_used_materials(me), 1) for me in meshes if len(me.polygons))
    dropped = _dropped(result.warnings)
    if not dropped:
        assert split == counts["meshes"]
    else:  # a dropped face may have been the only one with its material
        file_split = sum(len(np.unique(m.material_list.per_face(len(m.faces)))) if m.material_list else 1
                         for m in scene.all_meshes() if len(m.faces))
        assert split <= file_split == counts["meshes"]
    # Faces: n-gons stay n-gons on both sides; only our dropped degenerate faces differ.
    assert sum(len(me.polygons) for me in meshes) + dropped == counts["faces"]
    # Materials: unused top-level ones count on both sides (ours keep a fake user); Assimp adds
    # one default when there are none.
    used = {id(m) for mesh in scene.all_meshes() if mesh.material_list for m in mesh.material_list.materials}
    unused_top = sum(1 for m in scene.materials if id(m) not in used)
    n_mats = len(bpy.data.materials)
    assert sum(m.use_fake_user for m in bpy.data.materials) == unused_top
    assert n_mats == counts["materials"] or (n_mats == 0 and counts["materials"] == 1)
    # Objects: every named Assimp node is an object or a bone here ...
    ours = {ob.name for ob in result.objects} | {b.name for a in bpy.data.armatures for b in a.bones}
    named = {n["name"] for n in entry["results"]["raw"]["node_tree"]
             if n["name"] and not n["name"].startswith("$dummy")}
    assert named <= ours
    # ... and the object count follows the hierarchy rule.
    frames = [f for f, _ in scene.all_frames()]
    n_bones = sum(len(a.bones) for a in bpy.data.armatures)
    n_plain = sum(1 for ob in result.objects if ob.type != "ARMATURE")
    multi = sum(len(f.meshes) for f in frames if len(f.meshes) > 1)
    bone_meshes = sum(len(f.meshes) for f in frames if f.name in {b.name for a in bpy.data.armatures
                                                                   for b in a.bones} and len(f.meshes) == 1)
    assert n_plain + n_bones == len(frames) + len(scene.meshes) + multi + bone_meshes
    # World bounding box, mapped from Assimp's axes to ours.
    if counts["faces"]:
        amin, amax = np.array(counts["min_point"]), np.array(counts["max_point"])
        lo = np.array([amin[0], -amax[2], amin[1]])
        hi = np.array([amax[0], -amin[2], amax[1]])
        true_box = _box(result.objects, lambda ob: np.array(ob.matrix_world))
        if not _close(true_box, lo, hi):
            child_first = _box(result.objects, _child_first)
            assert not _close(child_first, *true_box), "the boxes differ for another reason"
            assert _close(child_first, lo, hi)


def _agreement(me: bpy.types.Mesh) -> tuple[int, int]:
    """(faces whose winding agrees with their file normals, faces where both are defined)."""
    sizes = np.empty(len(me.polygons), dtype=np.int32)
    me.polygons.foreach_get("loop_total", sizes)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    mean = np.add.reduceat(corner_normals(me), starts, axis=0)
    geo = face_normals(me)
    # In the object's own space, also for objects under a mirroring frame: Blender keeps the
    # mesh-space front side under negative scale (importer/mesh.py mirrored_meshes).
    dots = np.einsum("ij,ij->i", geo, mean) / np.maximum(np.linalg.norm(mean, axis=1), 1e-30)
    area = np.empty(len(me.polygons), dtype=np.float32)
    me.polygons.foreach_get("area", area)
    # Zero-area faces (3ds Max cone tips) have no winding to agree with.
    defined = (np.abs(dots) > 1e-3) & (area > 1e-9 * max(float(area.max()), 1e-30))
    return int((dots[defined] > 0).sum()), int(defined.sum())


# Files whose own normals contradict their winding, checked by hand:
BAD_FILE_NORMALS = {
    # Generated test cube: the sides at x=+1, x=-1, z=+1, z=-1 carry the opposite side's
    # normal (vertices 8-11 lie at x=+1 with normal (-1, 0, 0)); only top and bottom agree.
    "assimp/test/models/X/test_cube_text.x": "4 of 6 sides have the opposite side's normal",
    "assimp/test/models/X/test_cube_binary.x": "4 of 6 sides have the opposite side's normal",
    "assimp/test/models/X/test_cube_compressed.x": "4 of 6 sides have the opposite side's normal",
    # A skybox is seen from inside: its faces wind towards the centre, its normals point out.
    "directx-sdk-legacy-samples/Media/Lobby/lobby_skybox.x": "inside-out skybox",
    # Wings, stabilizers and tail are double-sided sheets whose two sides share vertices and
    # one normal each, so half of those faces disagree (172 of 198 agree overall).
    "blitz3d/_release/Games/wing_ring/media/plane.x": "double-sided sheets share one normal",
    # The exporter's normals are unrelated to the faces (median |cos| near 0 on most parts).
    "blitz3d/_release/samples/mak/anim/makbot/mak_running.x": "normals not in the mesh's space",
}


@pytest.mark.parametrize("imported", LOADED, indirect=True)
def test_geometric_normals_agree_with_the_file_normals(imported):
    result, scene, entry = imported
    with_normals = {id(m) for m in scene.all_meshes() if m.normals is not None and len(m.normals.vectors)}
    agree = total = 0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for ob in result.objects:
        if ob.type != "MESH" or not ob.data.has_custom_normals or not len(ob.data.polygons):
            continue
        # As shown: skinned meshes deformed by their armature in the bind pose.
        evaluated = ob.evaluated_get(depsgraph)
        try:
            a, n = _agreement(evaluated.to_mesh())
        finally:
            evaluated.to_mesh_clear()
        agree, total = agree + a, total + n
    if not with_normals:
        assert total == 0
        return
    if total == 0:
        # Every file normal is Blender's own, set as flat faces / sharp edges
        # (importer/normals.py): they agree with the winding by construction.
        assert entry["path"] not in BAD_FILE_NORMALS
        return
    if entry["path"] in BAD_FILE_NORMALS:
        assert agree / total < 0.9, "the file's normals are fine now: drop it from BAD_FILE_NORMALS"
    else:
        assert agree / total > 0.9, f"only {agree}/{total} faces face the way their normals do"
