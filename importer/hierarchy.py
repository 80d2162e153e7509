# SPDX-License-Identifier: GPL-3.0-or-later
"""The hierarchy pass: frames become objects, parented as in the file.

The rule (the exporter reads it back the same way):

- A frame with exactly ONE mesh becomes ONE mesh object: the frame's object holds the
  mesh data itself, so a Frame{Mesh} exported again is a Frame{Mesh}, and the object
  list matches what modellers see in DirectX tools (one node per part).
- A frame with no mesh becomes an empty (unless ``empties_for_frames`` is off: then it
  is not created and its transform is folded into its children's, except when it holds
  custom data objects, which need a place to be kept and written back).
- A frame with several meshes becomes an empty with one child object per mesh, each
  with an identity local transform and named after its mesh (or the frame).
- A top-level mesh outside any frame becomes an object at the root with identity.
- Frames the skeleton pass turns into bones get no object. Objects whose nearest parent
  frame is a bone are listed in ``build.pending_bone_parents`` with their WORLD matrix in
  ``matrix_basis`` and no parent; the armature pass parents them and keeps that world.
- ``{Name}`` instancing: every object showing one model Mesh shares one mesh datablock.

Object names are the frame names, exact up to Blender's limit (63 bytes before 5.0, 255 after; then cut with a
warning and the full name kept in the custom property ``x_name``); unnamed frames are
called "Frame", unnamed top-level meshes "Mesh" (Blender adds .001 to repeats).
"""

from __future__ import annotations

import bpy
import numpy as np
from mathutils import Matrix

from ..common import contract
from ..xfile_core.model import Frame, Mesh
from . import names
from .build import ImportBuild


def _new_object(build: ImportBuild, name: str, data) -> bpy.types.Object:
    short = names.fit(name, build.warn)
    ob = build.track(bpy.data.objects.new(short, data))
    if short != name:
        ob[contract.NAME] = name
    build.collection.objects.link(ob)
    build.objects.append(ob)
    return ob


def _set_local(build: ImportBuild, ob: bpy.types.Object, blender_matrix: np.ndarray) -> None:
    ob.matrix_basis = Matrix(blender_matrix.tolist())
    # An object transform is location, rotation and scale: a sheared frame matrix cannot be
    # held exactly, so say so rather than silently moving vertices.
    got = np.array(ob.matrix_basis, dtype=np.float64)
    tol = 1e-5 * max(1.0, float(np.abs(blender_matrix).max()))
    # np.allclose's test written out: the same answer for finite matrices (the finite pass
    # has replaced the others), at a tenth of its cost per object.
    if not (np.abs(got - blender_matrix) <= tol + 1e-4 * np.abs(blender_matrix)).all():
        build.warn(f"frame '{ob.name}' has a sheared or non-affine matrix, which a Blender object "
                   "cannot hold; its nearest location/rotation/scale is used")


def build_hierarchy(build: ImportBuild, bone_ids: set[int]) -> None:
    """Create the objects of every frame and top-level mesh (see the module docstring)."""
    for top in build.scene.frames:
        _visit(build, top, bone_ids)
    for mesh in build.scene.meshes:
        ob = _mesh_object(build, mesh, mesh.name or "Mesh")
        build.mesh_objects.append((mesh, ob, None))
    patches = len(build.scene.patch_meshes) + sum(len(f.patch_meshes) for f, _ in build.scene.all_frames())
    if patches:
        build.warn(f"{patches} PatchMesh objects are not imported (Blender has no such surfaces)")


def _mesh_object(build: ImportBuild, mesh: Mesh, name: str) -> bpy.types.Object:
    return _new_object(build, name, build.mesh_data[id(mesh)])


def _visit(build: ImportBuild, top: Frame, bone_ids: set[int]) -> None:
    """Create the objects of ``top`` and its descendants, depth first in file order.

    Each work item carries its ``anchor``: the nearest ancestor frame that has an object (or
    is a bone, when ``anchor_is_bone``), None at the root. A stack, not recursion: files nest
    frames thousands deep.
    """
    stack: list[tuple[Frame, Frame | None, bool]] = [(top, None, False)]
    while stack:
        frame, anchor, anchor_is_bone = stack.pop()
        child_anchor, child_is_bone = _frame_objects(build, frame, anchor, anchor_is_bone, bone_ids)
        stack.extend((child, child_anchor, child_is_bone) for child in reversed(frame.children))


def _frame_objects(build: ImportBuild, frame: Frame, anchor: Frame | None, anchor_is_bone: bool,
                   bone_ids: set[int]) -> tuple[Frame | None, bool]:
    """Create ``frame``'s object(s); returns the anchor its children hang on."""
    is_bone = id(frame) in bone_ids
    world = build.file_world_matrix(frame)
    name = frame.name or "Frame"

    if is_bone:
        # No object for the frame; its meshes hang on the bone.
        for mesh in frame.meshes:
            ob = _mesh_object(build, mesh, mesh.name or name)
            _set_local(build, ob, build.blender_matrix(world))
            build.mesh_objects.append((mesh, ob, frame))
            build.pending_bone_parents.append((ob, frame))
        return frame, True

    if not frame.meshes and not frame.extras and not build.options.empties_for_frames:
        return anchor, anchor_is_bone

    data = build.mesh_data[id(frame.meshes[0])] if len(frame.meshes) == 1 else None
    ob = _new_object(build, name, data)
    build.frame_objects[id(frame)] = ob
    if anchor is None:
        _set_local(build, ob, build.blender_matrix(world))
    elif anchor_is_bone:
        _set_local(build, ob, build.blender_matrix(world))
        build.pending_bone_parents.append((ob, anchor))
    else:
        ob.parent = build.frame_objects[id(anchor)]
        if build.frame_parent.get(id(frame)) is anchor:
            relative = np.eye(4) if frame.matrix is None else np.asarray(frame.matrix, dtype=np.float64)
        else:  # frames in between were folded away
            relative = world @ _inverse(build, build.file_world_matrix(anchor), anchor)
        _set_local(build, ob, build.blender_matrix(relative))
    if len(frame.meshes) == 1:
        build.mesh_objects.append((frame.meshes[0], ob, frame))
    else:
        for mesh in frame.meshes:
            child = _mesh_object(build, mesh, mesh.name or name)
            child.parent = ob
            build.mesh_objects.append((mesh, child, frame))
    return frame, False


def _inverse(build: ImportBuild, matrix: np.ndarray, frame: Frame) -> np.ndarray:
    """The inverse of a world matrix; a singular one (a zero scale) gets the pseudo-inverse and a warning."""
    try:
        return np.linalg.inv(matrix)
    except np.linalg.LinAlgError:
        build.warn(f"frame '{frame.name or 'Frame'}' has a singular matrix (zero scale); "
                   "the frames below it are placed as well as that allows")
        return np.linalg.pinv(matrix)
