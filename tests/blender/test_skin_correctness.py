# SPDX-License-Identifier: GPL-3.0-or-later
"""The correctness test that cannot be fooled.

For every skinned or animated corpus file, a numpy reference written here, straight from
the codec's model and independent of the importer, gives each frame's world matrix and each
skinned vertex (v' = Σ w · v · Offset · BoneWorld, row vectors) at several key times. The
imported scene is evaluated through the depsgraph at the same times (pose bones, frame
objects, and the meshes with their Armature modifier applied) and must agree within 1e-4 of
the model's size after the axis mapping. Bone and channel counts are checked against Assimp.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import bpy
import numpy as np
import pytest

import xfile_core

CORPUS = Path(__file__).resolve().parents[3] / "shared" / "corpus"
TOL = 1e-4  # relative to the model's size



def model_size(model) -> float:
    """The largest mesh's bounding-box diagonal in file units (the scale tolerances refer to)."""
    size = 0.0
    for mesh in model.all_meshes():
        p = np.asarray(mesh.positions, float)
        if len(p):
            size = max(size, float(np.linalg.norm(p.max(0) - p.min(0))))
    return max(size, 1e-6)

def _discover() -> list[str]:
    out = []
    for p in sorted(CORPUS.rglob("*")):
        if not p.is_file() or p.suffix.lower() in (".md", ".txt", ".json") or p.name.startswith("LICENSE"):
            continue
        try:
            sc = xfile_core.read_file(p)
        except xfile_core.XFileError:
            continue
        skinned = any(m.skin_weights for m in sc.all_meshes())
        animated = any(a.keys for s in sc.animation_sets for a in s.animations)
        if skinned or animated:
            out.append(p.relative_to(CORPUS).as_posix())
    return out


FILES = _discover() if CORPUS.is_dir() else []
# The named files of the issue, with bones kept on the file's axes instead of pointing at children.
FILE_AXES = [f for f in FILES if any(k in f for k in ("tiny.x", "Testwuson", "anim_test", "BCN_", "bat.x"))]


# --- the reference: numpy only, from the model -------------------------------------------


def ham(q):
    """Hamilton column-vector matrix of (w, x, y, z); used as the file's row-vector rotation."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def ref_slerp(a, b, f):
    a = np.asarray(a, float) / np.linalg.norm(a)
    b = np.asarray(b, float) / np.linalg.norm(b)
    if np.dot(a, b) < 0:
        b = -b
    d = min(1.0, float(np.dot(a, b)))
    th = np.arccos(d)
    if th < 1e-9:
        return a
    return (np.sin((1 - f) * th) * a + np.sin(f * th) * b) / np.sin(th)


def ref_sample(times, values, t, rot=False):
    """Value of a key track at time t: exact at keys, linear (slerp) between, held outside."""
    times = np.asarray(times, float)
    values = np.asarray(values, float)
    order = np.argsort(times, kind="stable")
    times, values = times[order], values[order]
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    k = int(np.searchsorted(times, t, side="right") - 1)
    f = (t - times[k]) / (times[k + 1] - times[k])
    if rot:
        return ref_slerp(values[k], values[k + 1], f)
    return values[k] * (1 - f) + values[k + 1] * f


def ref_quat(r):
    """(w, x, y, z) whose Hamilton matrix is r (eigenvector method, independent of the importer)."""
    k = np.array([
        [r[0, 0] - r[1, 1] - r[2, 2], r[1, 0] + r[0, 1], r[2, 0] + r[0, 2], r[2, 1] - r[1, 2]],
        [r[1, 0] + r[0, 1], r[1, 1] - r[0, 0] - r[2, 2], r[2, 1] + r[1, 2], r[0, 2] - r[2, 0]],
        [r[2, 0] + r[0, 2], r[2, 1] + r[1, 2], r[2, 2] - r[0, 0] - r[1, 1], r[1, 0] - r[0, 1]],
        [r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1], r[0, 0] + r[1, 1] + r[2, 2]],
    ]) / 3.0
    vals, vecs = np.linalg.eigh(k)
    x, y, z, w = vecs[:, np.argmax(vals)]
    return np.array([w, x, y, z])


def ref_split(m):
    """Scale, rotation (3x3) and translation with M = S · R · T (row vectors)."""
    a = m[:3, :3]
    s = np.linalg.norm(a, axis=1)
    r = a / s[:, None]
    if np.linalg.det(r) < 0:
        s, r = -s, -r
    return s, r, m[3, :3]


def ref_local(frame, anims, t):
    """The frame's local matrix at tick t under one AnimationSet."""
    rest = np.eye(4) if frame.matrix is None else np.asarray(frame.matrix, float)
    anim = anims.get(frame.name) if frame.name is not None else None
    if anim is None:
        return rest
    kinds = {}
    for key in anim.keys:
        kinds.setdefault(4 if key.key_type == 3 else key.key_type, []).append(key)
    s, r, tr = ref_split(rest)
    if 4 in kinds:
        # D3DX keeps matrix keys as scale/rotation/position keys: interpolate those.
        key = kinds[4][0]
        mats = np.asarray(key.values, float).reshape(len(key.times), 4, 4)
        parts = [ref_split(m) for m in mats]
        s = ref_sample(key.times, np.array([p[0] for p in parts]), t)
        r = ham(ref_sample(key.times, np.array([ref_quat(p[1]) for p in parts]), t, rot=True))
        tr = ref_sample(key.times, np.array([p[2] for p in parts]), t)
        kinds = {}
    if 1 in kinds:
        s = ref_sample(kinds[1][0].times, np.asarray(kinds[1][0].values)[:, :3], t)
    if 0 in kinds:
        r = ham(ref_sample(kinds[0][0].times, np.asarray(kinds[0][0].values)[:, :4], t, rot=True))
    if 2 in kinds:
        tr = ref_sample(kinds[2][0].times, np.asarray(kinds[2][0].values)[:, :3], t)
    m = np.eye(4)
    m[:3, :3] = np.diag(s) @ r
    m[3, :3] = tr
    return m


def ref_worlds(scene, anims, t):
    """name -> world matrix (row vectors) of every named frame; first frame of a name wins."""
    worlds: dict[int, np.ndarray] = {}
    named: dict[str, np.ndarray] = {}
    for frame, parent in scene.all_frames():
        local = ref_local(frame, anims, t)
        w = local if parent is None else local @ worlds[id(parent)]
        worlds[id(frame)] = w
        if frame.name is not None:
            named.setdefault(frame.name, w)
    return named


def ref_skin(mesh, worlds):
    """Skinned positions (n, 3) and a mask of the vertices the file defines."""
    n = len(mesh.positions)
    v = np.c_[np.asarray(mesh.positions, float), np.ones(n)]
    out = np.zeros((n, 4))
    total = np.zeros(n)
    undefined = np.zeros(n, bool)
    for sw in mesh.skin_weights:
        idx = np.asarray(sw.indices, np.int64)
        w = np.asarray(sw.weights, float)
        if sw.bone not in worlds:
            undefined[idx] = True  # a bone the hierarchy lacks: the file does not say where it goes
            continue
        m = np.asarray(sw.offset, float) @ worlds[sw.bone]
        np.add.at(out, idx, w[:, None] * (v[idx] @ m))
        np.add.at(total, idx, w)
    ok = (total > 1e-6) & ~undefined
    return out[:, :3], ok


def conversion_matrix():
    # The default axes: a file point (x, y, z) lands at Blender (x, z, y) (axes.py docstring).
    return np.array([[1.0, 0, 0], [0, 0, 1], [0, 1, 0]])


# --- Blender side ----------------------------------------------------------------------------


def _animated_ids():
    return [ob for ob in bpy.data.objects if ob.animation_data is not None]


def _play_set(set_index, set_names):
    """Make AnimationSet ``set_index`` the one that plays on every animated object."""
    want = set_names[set_index]
    for ob in _animated_ids():
        ad = ob.animation_data
        candidates = []
        for tr in ad.nla_tracks:
            for st in tr.strips:
                candidates.append((st.action, getattr(st, "action_slot", None)))
        if ad.action is not None:
            candidates.append((ad.action, getattr(ad, "action_slot", None)))
        for tr in ad.nla_tracks:
            tr.mute = True
        hit = [c for c in candidates if c[0] is not None and c[0].name.split("|")[0] == want]
        ad.action = hit[0][0] if hit else None
        if hit and hit[0][1] is not None:
            ad.action_slot = hit[0][1]


def _eval_world_vertices(ob):
    dg = bpy.context.evaluated_depsgraph_get()
    oe = ob.evaluated_get(dg)
    me = oe.to_mesh()
    try:
        co = np.empty(3 * len(me.vertices), np.float64)
        me.vertices.foreach_get("co", co)
        mw = np.array(oe.matrix_world)
    finally:
        oe.to_mesh_clear()
    co = co.reshape(-1, 3)
    return co @ mw[:3, :3].T + mw[:3, 3]


def _key_ticks(aset):
    ticks = sorted({int(t) for a in aset.animations for k in a.keys for t in np.asarray(k.times).ravel()})
    if len(ticks) <= 4:
        return ticks
    pick = [0, len(ticks) // 3, (2 * len(ticks)) // 3, len(ticks) - 1]
    return [ticks[i] for i in pick]


def _blender_channels():
    """Animated (ID, bone or object) pairs over all actions: what Assimp calls channels."""
    seen = set()
    for act in bpy.data.actions:
        bags = []
        if hasattr(act, "layers") and act.layers:
            for layer in act.layers:
                for strip in layer.strips:
                    bags += [(bag.slot_handle, bag.fcurves) for bag in strip.channelbags]
        else:
            bags = [(0, act.fcurves)]
        for handle, fcurves in bags:
            for fc in fcurves:
                owner = fc.data_path.split('"]')[0] if fc.data_path.startswith("pose.bones") else ""
                seen.add((act.name, handle, owner))
    return len(seen)


def _dense(model, rate):
    for s in model.animation_sets:
        t = np.unique(np.concatenate([np.asarray(k.times, float).ravel() for a in s.animations
                                      for k in a.keys] or [np.zeros(0)]))
        if len(t) > 1 and np.diff(t).min() * rate < 0.1:
            return True
    return False


def _oracle(rel):
    data = json.loads((CORPUS / "assimp-oracle.json").read_text())
    for entry in data["files"]:
        if entry["path"] == rel:
            return entry
    return None


CASES = [(f, "CHILD") for f in FILES] + [(f, "FILE") for f in FILE_AXES]


@pytest.mark.parametrize(("rel", "bone_axes"), CASES)
def test_imported_scene_moves_as_the_model_says(addon, clean_scene, corpus_dir, rel, bone_axes):
    importer = importlib.import_module(addon.__name__ + ".importer")
    path = corpus_dir / rel
    model = xfile_core.read_file(path)
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    tps = model.ticks_per_second or 4800
    options = importer.ImportOptions(bone_axes=bone_axes)
    if _dense(model, fps / tps):
        # Keys 1-5 ticks apart at 4800 ticks/s (Blitz3D, Dark Basic): the times are frames.
        tps = fps
        options = importer.ImportOptions(bone_axes=bone_axes, ticks_per_second=fps)
    result = importer.import_file(bpy.context, str(path), options)
    # The import may set the scene's frame rate so that the keys land on whole frames.
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    conv = conversion_matrix()
    c4 = np.eye(4)
    c4[:3, :3] = conv

    skinned = [m for m in model.all_meshes() if m.skin_weights]
    size = model_size(model)
    tol = TOL * size

    # Counts against Assimp (its raw import; post-processing splits meshes per material):
    # bones are counted per mesh, channels are the animated frames of every set.
    oracle = _oracle(rel)
    raw = ((oracle or {}).get("results", {}).get("raw") or {}).get("counts") if oracle else None
    arms = [ob for ob in bpy.data.objects if ob.type == "ARMATURE"]
    if skinned:
        assert arms, "a skinned file gives an armature"
        groups = sum(len(ob.vertex_groups) for ob in bpy.data.objects if ob.type == "MESH")
        assert groups == sum(len(m.skin_weights) for m in skinned)
        if raw:
            assert groups == raw["bones"]
        names = {sw.bone for m in skinned for sw in m.skin_weights}
        bone_names = {b.name for a in arms for b in a.data.bones}
        frame_names = {f.name for f, _ in model.all_frames()}
        assert names & frame_names <= bone_names
    if raw and model.animation_sets:
        # A skinned mesh's own frame keys are skipped on purpose (with a warning): the skin
        # follows its bones only, as in D3DX.
        skipped = sum(1 for w in result.warnings if "holds a skinned mesh" in w)
        assert _blender_channels() + skipped == raw["animation_channels"]

    sets = [s for s in model.animation_sets if any(a.keys for a in s.animations)]
    set_names = [s.name or "Action" for s in sets]
    cases = [(None, 0)] if not sets else [(i, t) for i in range(len(sets)) for t in _key_ticks(sets[i])]

    frame_objects = {ob.name: ob for ob in bpy.data.objects if ob.type != "ARMATURE"}
    skinned_names = set()
    for ob in bpy.data.objects:
        if any(md.type == "ARMATURE" for md in ob.modifiers):
            skinned_names.add(ob.name)
    worst = 0.0
    for set_index, tick in cases:
        anims = {}
        if set_index is not None:
            _play_set(set_index, set_names)
            anims = {a.target: a for a in sets[set_index].animations}
        frame = tick * fps / tps
        bpy.context.scene.frame_set(int(np.floor(frame)), subframe=float(frame - np.floor(frame)))
        worlds = ref_worlds(model, anims, tick)

        # Every bone's head sits where the file puts its frame, and every deform matrix matches.
        for arm in arms:
            aw = np.array(arm.matrix_world)
            for pb in arm.pose.bones:
                if pb.name not in worlds:
                    continue
                want = c4 @ worlds[pb.name].T @ np.linalg.inv(c4)
                head = aw @ np.array(pb.matrix)[:, 3]
                err = float(np.abs(head[:3] - want[:3, 3]).max())
                worst = max(worst, err / size)
                assert err < tol, f"{rel} set {set_index} tick {tick}: bone {pb.name} head off by {err}"

        # Frames that stayed objects are where the file puts them.
        for name, w in worlds.items():
            ob = frame_objects.get(name)
            if ob is None or name in skinned_names:
                continue
            want = c4 @ w.T @ np.linalg.inv(c4)
            got = np.array(ob.matrix_world)
            err = float(np.abs(got[:3, 3] - want[:3, 3]).max())
            rot_err = float(np.abs(got[:3, :3] - want[:3, :3]).max()) / max(1.0, np.abs(want[:3, :3]).max())
            worst = max(worst, err / size)
            assert err < tol and rot_err < 1e-4, f"{rel} tick {tick}: object {name} off by {err}, {rot_err}"

        # Skinned vertices.
        skin_obs = [ob for ob in bpy.data.objects if ob.name in skinned_names]
        assert len(skin_obs) == len(skinned)
        for mesh in skinned:
            ob = next(o for o in skin_obs if len(o.data.vertices) == len(mesh.positions)
                      and {g.name for g in o.vertex_groups} == {sw.bone for sw in mesh.skin_weights})
            ref, ok = ref_skin(mesh, worlds)
            ref_bl = ref @ conv.T
            got = _eval_world_vertices(ob)
            err = np.abs(got[ok] - ref_bl[ok]).max() if ok.any() else 0.0
            worst = max(worst, float(err) / size)
            assert err < tol, f"{rel} set {set_index} tick {tick}: skinned vertex off by {err} (size {size})"
    print(f"{rel}: worst error {worst:.2e} of the model size over {len(cases)} times; "
          f"{len(result.warnings)} warnings")


def test_welded_vertices_keep_their_weights(addon, clean_scene, corpus_dir):
    """merge_duplicates welds tiny.x's seams: every welded vertex still skins like its file vertices."""
    importer = importlib.import_module(addon.__name__ + ".importer")
    path = corpus_dir / "directx-sdk-legacy-samples/Media/Tiny/tiny.x"
    model = xfile_core.read_file(path)
    importer.import_file(bpy.context, str(path), importer.ImportOptions(merge_duplicates=True))
    (mesh,) = [m for m in model.all_meshes() if m.skin_weights]
    ob = next(o for o in bpy.data.objects if any(md.type == "ARMATURE" for md in o.modifiers))
    assert len(ob.data.vertices) < len(mesh.positions)  # something was welded
    # Map each file vertex to the Blender vertex at its rest place (object space, converted).
    rest = np.empty(3 * len(ob.data.vertices))
    ob.data.vertices.foreach_get("co", rest)
    rest = rest.reshape(-1, 3)
    conv = conversion_matrix()
    key = {tuple(np.round(p, 3)): i for i, p in enumerate(rest)}
    file_rest = np.asarray(mesh.positions, float) @ conv.T
    target = np.array([key.get(tuple(np.round(p, 3)), -1) for p in file_rest])
    assert (target >= 0).mean() > 0.99
    worlds = ref_worlds(model, {a.target: a for a in model.animation_sets[0].animations}, 0)
    ref, ok = ref_skin(mesh, worlds)
    bpy.context.scene.frame_set(0)
    got = _eval_world_vertices(ob)
    use = ok & (target >= 0)
    size = float(np.linalg.norm(file_rest.max(0) - file_rest.min(0)))
    err = np.abs(got[target[use]] - (ref @ conv.T)[use]).max()
    assert err < TOL * size
