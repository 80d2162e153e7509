# SPDX-License-Identifier: GPL-3.0-or-later
"""Import `.x` scenes into Blender: ``import_file(context, filepath, options) -> ImportResult``.

The passes run in this order on one :class:`~.build.ImportBuild`:
skeleton planning, meshes, hierarchy, materials, armatures, animation, custom data.
Any exception removes every datablock the import created, then propagates unchanged,
so a failed import leaves ``bpy.data`` as it was.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import bpy

from ..xfile_core import read_file
from ..xfile_core.model import Scene
from . import custom_data, finite, hierarchy, materials, mesh
from .build import ImportBuild
from .options import ImportOptions

# Every kind of datablock an import (this one or the skeleton/animation passes) can create.
_ID_COLLECTIONS = ("objects", "meshes", "materials", "images", "textures", "node_groups",
                   "armatures", "actions", "cameras", "lights", "collections", "curves")


@dataclass
class ImportResult:
    """What an import made: the new objects, and each distinct warning once."""

    objects: list[bpy.types.Object] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    infos: list[str] = field(default_factory=list)  # what the import chose (time base...), one line each


def import_file(context, filepath: str, options: ImportOptions | None = None,
                progress: Callable[[float], None] | None = None) -> ImportResult:
    """Read ``filepath`` and build its scene in Blender; raises XFileError for a bad file.

    ``progress`` (the operator passes one that drives the window manager's bar) gets the
    fraction done, from 0 to 1.
    """
    options = options or ImportOptions()
    scene = read_file(filepath, options.text_encoding)
    return import_scene(context, scene, options or ImportOptions(), filepath=os.fspath(filepath),
                        progress=progress)


def import_scene(context, scene: Scene, options: ImportOptions | None = None,
                 filepath: str = "", progress: Callable[[float], None] | None = None) -> ImportResult:
    """Build an already read model in Blender (textures are looked up beside ``filepath``)."""
    options = options or ImportOptions()
    before = snapshot()
    frame_range = _frame_range(context)
    build = ImportBuild(context=context, scene=scene, options=options, filepath=filepath)
    if options.new_collection:
        build.collection = _new_collection(context, filepath)
    for w in scene.warnings:
        build.warn(w)
    repaired = finite.replace_non_finite(scene)
    if repaired:
        build.warn(repaired)
    if not (scene.frames or scene.meshes or scene.animation_sets or scene.patch_meshes):
        # A header (and templates) alone is a valid file, but importing nothing must not pass unnoticed.
        build.warn(f"{os.path.basename(filepath) or 'the file'}: the file has no frames, meshes or "
                   "animation; nothing was imported")
    patch_sources, undo = custom_data.add_patch_meshes(scene, options.patch_tessellation, build.warn)
    n_meshes = len(scene.all_meshes())
    steps = n_meshes + 3

    def report(done: int) -> None:
        if progress is not None:
            progress(min(done / steps, 1.0))

    try:
        plans: list = []
        bone_ids: set[int] = set()
        if options.import_skin:
            from . import skeleton

            plans = skeleton.plan_skeletons(scene)
            bone_ids = skeleton.bone_frame_ids(plans)
        mesh.build_meshes(build, progress=report)
        hierarchy.build_hierarchy(build, bone_ids)
        report(n_meshes + 1)
        materials.build_materials(build)
        report(n_meshes + 2)
        if plans:
            from . import armature

            armature.build_armatures(build, plans)
        if options.import_animation and scene.animation_sets:
            from . import animation

            animation.build_actions(build)
        custom_data.store(build, patch_sources)
        _select(context, build.objects)
        view_layer = getattr(context, "view_layer", None)
        if view_layer is not None:
            view_layer.update()  # world matrices are valid when the caller gets the result
    except BaseException:
        remove_new(build, before)
        _restore_frame_range(context, frame_range)
        raise
    finally:
        custom_data.restore(undo)
    report(steps)
    return ImportResult(objects=list(build.objects), warnings=list(build.warnings), infos=list(build.infos))


def _new_collection(context, filepath: str):
    """A collection named after the file (Blender adds .001 where the name is taken), in the active one."""
    name = os.path.splitext(os.path.basename(filepath))[0] or "DirectX"
    col = bpy.data.collections.new(name)
    context.view_layer.active_layer_collection.collection.children.link(col)
    return col


def _frame_range(context) -> tuple[int, int] | None:
    scene = getattr(context, "scene", None)
    return (scene.frame_start, scene.frame_end) if scene is not None else None


def _restore_frame_range(context, frame_range: tuple[int, int] | None) -> None:
    """The animation pass sets the scene's frame range; a failed import puts it back."""
    if frame_range is not None:
        context.scene.frame_start, context.scene.frame_end = frame_range


def snapshot() -> dict[str, set[int]]:
    """The datablocks there are now, to tell later which ones an import created."""
    return {name: {idb.as_pointer() for idb in getattr(bpy.data, name)} for name in _ID_COLLECTIONS}


def remove_new(build: ImportBuild, before: dict[str, set[int]]) -> None:
    """Remove what this import created: what it tracked and anything else new since it began."""
    doomed: dict[int, bpy.types.ID] = {}
    for idb in build.created:
        with contextlib.suppress(ReferenceError):  # already removed by the pass that made it
            doomed[idb.as_pointer()] = idb
    for name, old in before.items():
        for idb in getattr(bpy.data, name):
            if idb.as_pointer() not in old:
                doomed[idb.as_pointer()] = idb
    if doomed:
        bpy.data.batch_remove(list(doomed.values()))


def _select(context, objects: list[bpy.types.Object]) -> None:
    """Select what was imported (as Blender's importers do) and make the first root active."""
    view_layer = getattr(context, "view_layer", None)
    if view_layer is None or not objects:
        return
    for ob in view_layer.objects:
        if ob.select_get(view_layer=view_layer):
            ob.select_set(False, view_layer=view_layer)
    for ob in objects:
        if ob.name in view_layer.objects:
            ob.select_set(True, view_layer=view_layer)
    roots = [ob for ob in objects if ob.parent is None and ob.name in view_layer.objects]
    if roots:
        view_layer.objects.active = roots[0]
