# SPDX-License-Identifier: GPL-3.0-or-later
"""Armatures -> bone Frames, and skinned meshes -> SkinWeights + XSkinMeshHeader.

Mirrors ``importer/armature.py``:

- An armature object writes no frame of its own: its bones ARE the frames (the importer
  makes the armature from the bone frames and names it after the root bone). Root bones
  hang where the armature hangs; objects parented to the armature hang there too;
  objects parented to a bone hang below that bone's frame.
- A bone frame's world is the posed bone: ``ArmWorld · PoseBone.matrix`` (what Blender
  shows now). Exception: the object the importer split off a bone frame holding a mesh
  (same name, parented to the armature) is written back into that frame, which then takes
  the object's world.
- A mesh deformed by Armature modifiers (one or several rigs) is written in its bind shape
  (``ob.data``) with one SkinWeights per deforming bone of every rig: weights normalized
  per vertex as the modifier does, and
  ``matrixOffset = file(FrameWorld⁻¹ · Arm · Pose · Rest⁻¹ · Arm⁻¹ · Obj)``, so that
  ``Offset · FrameWorld`` (row vectors) reproduces the deformation Blender shows (with
  FrameWorld = Arm · Pose it is ``file(Rest⁻¹ · Arm⁻¹ · Obj)``, the inverse bind).

Vertex-group weights have no bulk accessor in bpy 4.2/5.0: they are not attributes,
``foreach_get`` cannot reach them, and bmesh's deform layer is per vertex too. So
:func:`vertex_weights` is one Python pass over the vertices, the floor without a bulk API.
Measured on the 1M-triangle rig (501,501 vertices x 4 weights), seconds on 5.0.1 / 4.2.23
(shared 2-core machine, best of 2): the ``v.groups`` double loop 1.03 / 0.71 (with
``enumerate`` and bound appends; 1.09 / 0.77 with ``v.index``); bmesh ``from_mesh`` then
``dict(v[deform_layer])`` per vertex 0.84 / 0.82 -- it loads all 1M faces too and doubles
the mesh in memory, for at most 0.2 s on 5.0 and nothing on 4.2, so it is not used.
Without faces (1M vertices x 4) bmesh won more: 1.07 vs 2.31 s on 5.0.1, 1.18 vs 1.72 s on 4.2.23.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import bpy
import numpy as np

from ..xfile_core.model import Mesh, SkinHeader, SkinWeights

BoneKey = tuple[str, int, str]  # ("bone", armature object pointer, bone name)


def bone_key(arm_ob: bpy.types.Object, name: str) -> BoneKey:
    """The node key of one bone frame."""
    return ("bone", arm_ob.as_pointer(), name)


def has_bones(ob: bpy.types.Object) -> bool:
    """True for an armature object with at least one bone (it is then written as its bones)."""
    return ob.type == "ARMATURE" and len(ob.data.bones) > 0


def bone_pose(arm_eval: bpy.types.Object, name: str) -> np.ndarray:
    """The posed bone in armature space (evaluated)."""
    return np.array(arm_eval.pose.bones[name].matrix, dtype=np.float64)


def skinning_armatures(ob: bpy.types.Object, exported: set[int]) -> list[bpy.types.Object]:
    """The exported armatures that deform ``ob``, in modifier order: the legacy "armature
    deform" parenting (which acts as a first Armature modifier), then every enabled Armature
    modifier. A mesh can be deformed by several rigs (a body rig and a prop rig)."""
    out: list[bpy.types.Object] = []
    p = ob.parent
    if ob.parent_type == "ARMATURE" and p is not None and p.as_pointer() in exported and has_bones(p):
        out.append(p)
    for m in ob.modifiers:
        if m.type == "ARMATURE" and m.show_viewport and m.object is not None \
                and m.object.as_pointer() in exported and has_bones(m.object) and m.object not in out:
            out.append(m.object)
    return out


def vertex_weights(ob: bpy.types.Object, me: bpy.types.Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertex, group index, weight) of every deform weight of ``me`` (see the module docstring)."""
    verts: list[int] = []
    groups: list[int] = []
    weights: list[float] = []
    add_v, add_g, add_w = verts.append, groups.append, weights.append
    if ob.vertex_groups:
        for i, v in enumerate(me.vertices):
            for g in v.groups:
                add_v(i)
                add_g(g.group)
                add_w(g.weight)
    return (np.array(verts, dtype=np.int64), np.array(groups, dtype=np.int64),
            np.array(weights, dtype=np.float64))


@dataclass
class Rig:
    """One armature deforming a skinned mesh: ``frame_name(bone)`` and ``frame_world(bone)``
    are the name and world matrix written for that bone's frame."""

    arm_ob: bpy.types.Object
    arm_eval: bpy.types.Object
    frame_name: Callable[[str], str]
    frame_world: Callable[[str], np.ndarray]


def strongest_weights(v: np.ndarray, w: np.ndarray, limit: int) -> np.ndarray:
    """Mask of the entries (vertex ``v``, weight ``w``) that are among their vertex's ``limit``
    strongest; ties keep the earlier entry."""
    order = np.lexsort((np.arange(len(v)), -w, v))
    sv = v[order]
    starts = np.flatnonzero(np.r_[True, sv[1:] != sv[:-1]])
    rank = np.arange(len(sv)) - np.repeat(starts, np.diff(np.r_[starts, len(sv)]))
    keep = np.zeros(len(v), dtype=bool)
    keep[order[rank < limit]] = True
    return keep


def gather_skin(mesh: Mesh, ob: bpy.types.Object, me: bpy.types.Mesh, rigs: list[Rig],
             obj_world: np.ndarray, file_matrix: Callable[[np.ndarray], np.ndarray],
             warn: Callable[[str], None], max_weights: int = 0) -> None:
    """Give ``mesh`` (already built from ``me``) its SkinWeights and XSkinMeshHeader: one per
    deforming bone of every armature in ``rigs``.

    Each Armature modifier deforms a vertex by the vertex groups named after its bones,
    weights normalized over those bones; a vertex deformed by one armature is exact. A vertex
    that several armatures deform is moved by one after the other in Blender, which no
    linear blend gives: such vertices are counted in one warning and blended.

    ``max_weights`` > 0 keeps each vertex's strongest deform weights only (engines that skin
    on the GPU take 4), renormalized; the vertices that lost weights are counted in one warning.
    """
    n_orig = len(me.vertices)
    v, g, w = vertex_weights(ob, me)
    if max_weights > 0:
        w = _limit_weights(ob, me, rigs, v, g, w, max_weights, warn)
    per_rig = []  # (rig, {group index: bone name}, deform weight selection)
    for rig in rigs:
        bones = rig.arm_ob.data.bones
        group_bone = {vg.index: vg.name for vg in ob.vertex_groups
                      if vg.name in bones and bones[vg.name].use_deform}
        if group_bone:
            sel = np.isin(g, np.fromiter(group_bone, dtype=np.int64)) & (w > 0)
            per_rig.append((rig, group_bone, sel))
    if not per_rig:
        return
    origin = (np.asarray(mesh.duplication_indices.indices, dtype=np.int64) if mesh.duplication_indices
              else np.arange(len(mesh.positions), dtype=np.int64))
    rigs_of_vertex = np.zeros(n_orig, dtype=np.int64)
    for _, _, sel in per_rig:
        rigs_of_vertex += np.bincount(v[sel], minlength=n_orig) > 0
    any_sel = np.logical_or.reduce([sel for _, _, sel in per_rig])
    total = np.bincount(v[any_sel], weights=w[any_sel], minlength=n_orig)
    unweighted = int(np.count_nonzero(total[np.unique(origin)] <= 0))
    if unweighted:
        warn(f"mesh '{me.name}': {unweighted} vertices have no bone weights; D3DX leaves them at the origin")
    shared = int(np.count_nonzero(rigs_of_vertex > 1))
    if shared:
        names = ", ".join(f"'{r.arm_ob.name}'" for r, _, _ in per_rig)
        warn(f"mesh '{me.name}': {shared} vertices are deformed by several armatures ({names}), which "
             "Blender applies one after another; the file blends their weights instead")

    dense = np.zeros(n_orig, dtype=np.float64)
    per_vertex = np.zeros(len(mesh.positions), dtype=np.int64)
    face_of_corner = np.repeat(np.arange(len(mesh.faces), dtype=np.int64), mesh.faces.sizes)
    per_face = np.zeros(len(mesh.faces), dtype=np.int64)
    for rig, group_bone, sel in per_rig:
        bones = rig.arm_ob.data.bones
        rv, rg, rw = v[sel], g[sel], w[sel]
        # The Armature modifier normalizes over its own bones; a vertex several rigs share is
        # normalized over all of them (the blend).
        rig_total = np.bincount(rv, weights=rw, minlength=n_orig)
        norm = np.where(rigs_of_vertex[rv] > 1, total[rv], rig_total[rv])
        rw = rw / np.where(norm > 0, norm, 1.0)
        arm_world = np.array(rig.arm_eval.matrix_world, dtype=np.float64)
        to_arm = np.linalg.solve(arm_world, obj_world)
        order = sorted(group_bone.items(), key=lambda item, b=bones: b.find(item[1]))
        for gi, bone_name in order:
            bsel = rg == gi
            dense[:] = 0.0
            dense[rv[bsel]] = rw[bsel]
            file_w = dense[origin]
            idx = np.flatnonzero(file_w > 0)
            rest = np.array(bones[bone_name].matrix_local, dtype=np.float64)
            # Blender shows W_bone⁻¹-relative: skinned = FrameWorld · Offset · v must equal
            # Arm · Pose · Rest⁻¹ · Arm⁻¹ · Obj · v, whatever world the bone's frame was given.
            deform = arm_world @ bone_pose(rig.arm_eval, bone_name) @ np.linalg.solve(rest, to_arm)
            offset = file_matrix(np.linalg.solve(rig.frame_world(bone_name), deform))
            mesh.skin_weights.append(SkinWeights(rig.frame_name(bone_name), idx, file_w[idx], offset))
            per_vertex[idx] += 1
            used = np.zeros(len(mesh.positions), dtype=bool)
            used[idx] = True
            per_face += np.bincount(face_of_corner[used[mesh.faces.indices]], minlength=len(mesh.faces)) > 0
    mesh.skin_header = SkinHeader(int(per_vertex.max(initial=0)), int(per_face.max(initial=0)),
                                  len(mesh.skin_weights))


def _limit_weights(ob: bpy.types.Object, me: bpy.types.Mesh, rigs: list[Rig], v: np.ndarray,
                   g: np.ndarray, w: np.ndarray, limit: int, warn: Callable[[str], None]) -> np.ndarray:
    """``w`` with every deform weight beyond a vertex's ``limit`` strongest set to 0."""
    deform_groups = [vg.index for vg in ob.vertex_groups
                     if any(vg.name in r.arm_ob.data.bones and r.arm_ob.data.bones[vg.name].use_deform
                            for r in rigs)]
    deform = np.isin(g, np.asarray(deform_groups, dtype=np.int64)) & (w > 0)
    idx = np.flatnonzero(deform)
    keep = strongest_weights(v[idx], w[idx], limit)
    if keep.all():
        return w
    w = w.copy()
    w[idx[~keep]] = 0.0
    lost = len(np.unique(v[idx[~keep]]))
    warn(f"mesh '{me.name}': {lost} vertices have more than {limit} bone weights; "
         f"the {limit} strongest are kept and renormalized (Max Bone Weights)")
    return w
