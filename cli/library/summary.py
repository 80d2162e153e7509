# SPDX-License-Identifier: GPL-3.0-or-later
"""What an imported collection holds, for the asset's tags and description (``text``).

Animation sets are the actions the objects play or hold in NLA tracks, one per set however
many actions Blender split it into (4.2 makes one action per animated ID, each with the set's
``x_set_index``); their lengths are the actions' frame ranges at the scene's frame rate.
"""

from __future__ import annotations

from pathlib import Path

import bpy
import numpy as np

from ...common import contract
from ...xfile_core.errors import XFileError
from ...xfile_core.header import HEADER_SIZE, parse_header
from .text import AnimationSetInfo, AssetSummary


def _actions(objects: list[bpy.types.Object]) -> list[bpy.types.Action]:
    out: dict[int, bpy.types.Action] = {}
    for ob in objects:
        ad = ob.animation_data
        if ad is None:
            continue
        for action in [ad.action, *(s.action for t in ad.nla_tracks for s in t.strips)]:
            if action is not None:
                out.setdefault(action.as_pointer(), action)
    return list(out.values())


def animation_sets(objects: list[bpy.types.Object], fps: float) -> list[AnimationSetInfo]:
    """One entry per animation set the objects carry, in the file's order."""
    sets: dict[object, tuple[int, str, float, float]] = {}
    for action in _actions(objects):
        index = action.get(contract.SET_INDEX)
        key = index if index is not None else action.name
        start, end = action.frame_range
        name = action.get(contract.SET)
        name = str(name) if name is not None else action.name
        old = sets.get(key)
        if old is not None:
            start, end = min(start, old[2]), max(end, old[3])
        sets[key] = (index if index is not None else 1 << 30, name, start, end)
    ordered = sorted(sets.values(), key=lambda s: (s[0], s[1]))
    return [AnimationSetInfo(name, round(end - start, 3), round((end - start) / fps, 3))
            for _, name, start, end in ordered]


def _triangles(me: bpy.types.Mesh) -> int:
    n = len(me.polygons)
    if not n:
        return 0
    sizes = np.empty(n, np.int32)
    me.polygons.foreach_get("loop_total", sizes)
    return int((sizes - 2).clip(min=0).sum())


def _loaded_images(materials: list[bpy.types.Material]) -> int:
    """Image files the materials show that loaded (a placeholder for a missing file has no size)."""
    seen = set()
    for mat in materials:
        if mat.node_tree is None:
            continue
        for node in mat.node_tree.nodes:
            img = getattr(node, "image", None) if node.type == "TEX_IMAGE" else None
            if img is not None and img.source == "FILE" and img.size[0] > 0:
                seen.add(img.as_pointer())
    return len(seen)


def file_encoding(path: Path) -> tuple[str, int]:
    """(encoding, float bits) from a ``.x`` header; ("", 0) when it cannot be read."""
    try:
        with open(path, "rb") as fh:
            header = parse_header(fh.read(HEADER_SIZE), str(path))
    except (OSError, XFileError):
        return "", 0
    return header.format, header.float_size


def summarize(collection: bpy.types.Collection, source: str, model: Path, entity=None) -> AssetSummary:
    """The summary of an imported ``collection``: ``source`` its path as the description gives it,
    ``model`` the ``.x`` file, ``entity`` the parsed ``.fpe`` (fpe.entity.Entity) when there is one."""
    objects = list(collection.all_objects)
    meshes = {ob.data.as_pointer(): ob.data for ob in objects if ob.type == "MESH"}.values()
    armatures = {ob.data.as_pointer(): ob.data for ob in objects if ob.type == "ARMATURE"}.values()
    materials = list({m.as_pointer(): m for me in meshes for m in me.materials if m is not None}.values())
    scene = bpy.context.scene
    fps = scene.render.fps / (scene.render.fps_base or 1.0)
    encoding, bits = file_encoding(model)
    summary = AssetSummary(source=source, encoding=encoding, float_bits=bits, meshes=len(meshes),
                           triangles=sum(_triangles(me) for me in meshes), materials=len(materials),
                           images=_loaded_images(materials), bones=sum(len(a.bones) for a in armatures),
                           animation_sets=animation_sets(objects, fps))
    if entity is not None:
        summary.entity = entity.kept_fields()
        summary.entity_model = model.name
        summary.clips = len(entity.clips()) if summary.animation_sets else 0  # strips need an action
    return summary
