# SPDX-License-Identifier: GPL-3.0-or-later
"""What the motion tests measure: world points of the evaluated meshes at (sub)frames, before an
export and after it is imported again, compared order-free against the model's size.

"Size" is the diagonal of the bounding box of every point over every probed frame, and the
error of one mesh at one frame the largest nearest-point distance both ways (vertex order and
the importer's split corners do not matter).
"""

from __future__ import annotations

import math

import bmesh
import bpy
import numpy as np
from test_export_common import link, world_points


def cube(name: str, size: float = 1.0, loc=(0.0, 0.0, 0.0)) -> bpy.types.Object:
    """A linked cube object of edge ``size`` centred at ``loc`` (in its own space)."""
    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=size)
    bmesh.ops.translate(bm, verts=bm.verts, vec=loc)
    bm.to_mesh(me)
    bm.free()
    return link(bpy.data.objects.new(name, me))


def weighted_cube(name: str, arm: bpy.types.Object, bone: str, size: float, loc) -> bpy.types.Object:
    """A cube skinned wholly to ``bone`` of ``arm`` (an Armature modifier)."""
    ob = cube(name, size, loc)
    ob.vertex_groups.new(name=bone).add(list(range(len(ob.data.vertices))), 1.0, "REPLACE")
    ob.modifiers.new("Armature", "ARMATURE").object = arm
    return ob


def armature(name: str, bones: list[tuple]) -> bpy.types.Object:
    """A linked armature: ``bones`` = (name, head, tail, parent or None, connected)."""
    arm = link(bpy.data.objects.new(name, bpy.data.armatures.new(name)))
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    for bname, head, tail, parent, connect in bones:
        eb = arm.data.edit_bones.new(bname)
        eb.head, eb.tail = head, tail
        if parent is not None:
            eb.parent = arm.data.edit_bones[parent]
            eb.use_connect = connect
    bpy.ops.object.mode_set(mode="OBJECT")
    return arm


def at_frame(f: float) -> None:
    whole = math.floor(f)
    bpy.context.scene.frame_set(int(whole), subframe=float(f - whole))


def sample(names, frames) -> dict:
    """{frame: {object name: (n, 3) world points}} of the named mesh objects."""
    out = {}
    for f in frames:
        at_frame(f)
        out[f] = {n: world_points(bpy.data.objects[n]) for n in names}
    return out


def distance(a: np.ndarray, b: np.ndarray) -> float:
    """The largest nearest-point distance between two point sets, both ways."""
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def size_of(samples: dict) -> float:
    pts = np.vstack([p for by_name in samples.values() for p in by_name.values()])
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def worst(want: dict, got: dict) -> tuple[float, object, str]:
    """(relative error, frame, name) of the worst mesh and frame: error / size of ``want``."""
    size = size_of(want)
    rows = [(distance(want[f][n], got[f][n]) / size, f, n) for f in want for n in want[f]]
    return max(rows, key=lambda r: r[0])


def reimport(addon, path, **options):
    """An empty scene, then the file imported into it with ImportOptions(**options)."""
    import importlib

    bpy.ops.wm.read_homefile(use_empty=True)
    importer = importlib.import_module(f"{addon.__name__}.importer")
    result = importer.import_file(bpy.context, str(path), importer.ImportOptions(**options))
    bpy.context.view_layer.update()
    return result


def keys(owner, path: str, frames_values, index: int = -1, interpolation: str = "LINEAR") -> None:
    """Keys of ``owner.path`` (one component with ``index``) at each (frame, value), with
    ``interpolation`` (bpy's keyframe_insert makes Bezier keys whatever the preference says)."""
    for frame, value in frames_values:
        if index < 0:
            setattr(owner, path, value)
        else:
            getattr(owner, path)[index] = value
        owner.keyframe_insert(path, index=index, frame=frame)
    full = owner.path_from_id(path)
    for fc in action_fcurves(owner.id_data):
        if fc.data_path == full and (index < 0 or fc.array_index == index):
            for kp in fc.keyframe_points:
                kp.interpolation = interpolation
            fc.update()


def action_fcurves(ob: bpy.types.Object) -> list:
    """The F-curves of the action assigned to ``ob`` (its slot's, where actions have slots)."""
    ad = ob.animation_data
    if ad is None or ad.action is None:
        return []
    if "slots" not in bpy.types.Action.bl_rna.properties:
        return list(ad.action.fcurves)
    out = []
    for layer in ad.action.layers:
        for strip in layer.strips:
            bag = strip.channelbag(ad.action_slot)
            if bag is not None:
                out.extend(bag.fcurves)
    return out


# --- a reference player: the file's own matrices, multiplied ------------------------------------


def _key_at(key, t: float, rotation: bool = False) -> np.ndarray:
    times = np.asarray(key.times, dtype=np.float64)
    values = np.asarray(key.values, dtype=np.float64)
    i = int(np.searchsorted(times, t, side="right")) - 1
    if i < 0:
        return values[0]
    if i >= len(times) - 1:
        return values[-1]
    f = (t - times[i]) / (times[i + 1] - times[i])
    a, b = values[i], values[i + 1]
    if not rotation:
        return a * (1 - f) + b * f
    if a @ b < 0:
        b = -b
    theta = math.acos(min(1.0, float(a @ b)))
    if theta < 1e-9:
        return a
    return (math.sin((1 - f) * theta) * a + math.sin(f * theta) * b) / math.sin(theta)


def file_points(addon, path, frame: float, set_index: int = 0) -> dict:
    """{mesh frame name: Blender world points} of a .x file at Blender ``frame``, played as the
    format says: the frames' local matrices multiplied down the tree, matrix keys lerped,
    scale/position keys lerped and rotation keys slerped (D3DX), skins by their SkinWeights.
    It tells "the file is right" from "a reader loses it"."""
    import importlib

    xf = importlib.import_module(f"{addon.__name__}.xfile_core")
    am = importlib.import_module(f"{addon.__name__}.common.anim_math")
    axes = importlib.import_module(f"{addon.__name__}.common.axes")
    model = xf.read_file(str(path))
    render = bpy.context.scene.render
    t = frame * (model.ticks_per_second or 4800) / (render.fps / render.fps_base)
    aset = model.animation_sets[set_index] if model.animation_sets else None
    anims = {a.target: a for a in aset.animations} if aset else {}

    def local(fr) -> np.ndarray:
        rest = np.eye(4) if fr.matrix is None else np.asarray(fr.matrix, dtype=np.float64)
        anim = anims.get(fr.name)
        if anim is None:
            return rest
        by = {k.key_type: k for k in anim.keys}
        if 4 in by or 3 in by:
            return _key_at(by.get(4) or by.get(3), t).reshape(4, 4)
        s, q, p = (x[0] for x in am.decompose_rows(rest[None]))
        s = _key_at(by[1], t) if 1 in by else s
        q = _key_at(by[0], t, rotation=True) if 0 in by else q
        p = _key_at(by[2], t) if 2 in by else p
        return am.compose_rows(s[None], q[None], p[None])[0]

    worlds, stack = {}, [(fr, np.eye(4)) for fr in model.frames]
    while stack:
        fr, parent = stack.pop()
        worlds[fr.name] = local(fr) @ parent
        stack += [(c, worlds[fr.name]) for c in fr.children]
    conv = axes.conversion("-Z", "Y")
    out = {}
    for fr, _ in model.all_frames():
        for m in fr.meshes:
            pos = np.c_[np.asarray(m.positions, dtype=np.float64), np.ones(len(m.positions))]
            if m.skin_weights:
                pts = np.zeros_like(pos)
                for sw in m.skin_weights:
                    pts[sw.indices] += sw.weights[:, None] * (pos[sw.indices] @ np.asarray(sw.offset)
                                                              @ worlds[sw.bone])
            else:
                pts = pos @ worlds[fr.name]
            out[fr.name] = pts[:, :3] @ conv.T
    return out
