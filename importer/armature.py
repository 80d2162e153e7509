# SPDX-License-Identifier: GPL-3.0-or-later
"""Armatures, vertex groups and the Armature modifier for skinned meshes.

The math, in Blender's column-vector world space (``cv`` = ``ImportBuild.blender_matrix``,
batched in ``ImportBuild.blender_matrix``):

- The file skins ``v' = Σ w · v · Offset_b · BoneWorld_b`` (row vectors) and ignores the
  mesh frame's own matrix. Blender deforms ``Σ w · Arm · Pose_b · Rest_b⁻¹ · Arm⁻¹ · Obj · v``.
- The armature object sits at the world matrix of the frame above the root bone; each
  skinned mesh object is parented to it with ``matrix_parent_inverse = K`` (its mesh
  frame's world in armature space), so ``Obj = Arm · K`` exactly, shear included.
- The bind (raw rest) of a bone named by SkinWeights is ``K · cv(Offset)⁻¹``; other bones
  take theirs from the hierarchy (``raw_parent · cv(Local)``). Blender's rest must be
  orthonormal, so ``Rest_b`` is ``raw_b`` without scale (and, in CHILD mode, turned
  so the bone points at its single child).
- Then the pose that reproduces the file is ``Pose_b = cv(WorldRel_b) · raw_b⁻¹ · Rest_b``
  and, bone by bone, ``matrix_basis_b = Rest_b⁻¹ · raw_parent · cv(Local_b) · raw_b⁻¹ · Rest_b``:
  only the bone's own local matrix is needed, which is what the animation pass uses.

The Rest matrices used for the pose are read back from Blender after edit mode, so the
float32 head/tail/roll storage cannot drift the pose.
"""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING

import bpy
import numpy as np
from mathutils import Matrix

from ..common.anim_math import affine_inverse
from .build import ArmatureResult, ImportBuild
from .names import BONE_NAME_BYTES, cut
from .skeleton import SkeletonPlan, bone_rests, skin_header_warnings

if TYPE_CHECKING:
    from ..xfile_core.model import Frame, Mesh


# --- vertex groups ---------------------------------------------------------------------------


def _runs(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sort order of ``weights`` (stable) and where each run of equal values starts in it.

    Few distinct values (the usual case) are ranked by ``np.unique`` and their ranks sorted as
    uint16, which numpy radix-sorts: 2-3x faster than a stable sort of the floats, same order.
    """
    if len(weights) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    values, ranks = np.unique(weights, return_inverse=True)
    order = np.argsort(ranks.reshape(-1).astype(np.uint16) if len(values) <= 1 << 16 else weights,
                       kind="stable")
    ws = weights[order]
    starts = np.flatnonzero(np.r_[True, ws[1:] != ws[:-1]]) if len(ws) else np.zeros(0, np.int64)
    return order, starts


def fill_vertex_group(vg: bpy.types.VertexGroup, indices: np.ndarray, weights: np.ndarray,
                      runs: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """Add ``weights`` at ``indices`` with one ``VertexGroup.add`` per distinct weight value."""
    if len(indices) == 0:
        return
    w32 = np.asarray(weights, dtype=np.float32)
    order, starts = runs if runs is not None else _runs(w32)
    bounds = np.r_[starts, len(order)].tolist()
    values = w32[order[starts]].tolist()
    idx_sorted = np.asarray(indices, dtype=np.int64)[order].tolist()
    for k, w in enumerate(values):
        vg.add(idx_sorted[bounds[k]:bounds[k + 1]], w, "REPLACE")


def _valid_weights(build: ImportBuild, mesh: Mesh, label: str) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Each SkinWeights' (bone, vertex indices, weights), out-of-range indices dropped with a warning."""
    n = len(mesh.positions)
    out = []
    for sw in mesh.skin_weights:
        idx = np.asarray(sw.indices, dtype=np.int64).ravel()
        w = np.asarray(sw.weights, dtype=np.float64).ravel()
        if len(idx) != len(w):
            build.warn(f"{label}: SkinWeights '{sw.bone}' has {len(idx)} indices but {len(w)} weights; "
                       "the extra entries are ignored")
            m = min(len(idx), len(w))
            idx, w = idx[:m], w[:m]
        ok = (idx >= 0) & (idx < n)
        if not ok.all():
            build.warn(f"{label}: SkinWeights '{sw.bone}' uses {int((~ok).sum())} vertex indices outside "
                       f"0..{n - 1}; those weights are dropped")
            idx, w = idx[ok], w[ok]
        out.append((sw.bone, idx, w))
    return out


# Measured on 500k vertices x 4 weights (bpy 5.0.1 / 4.2.23): one VertexGroup.add costs about
# 1.6 us, the bmesh deform layer about 0.25 us per weight plus the mesh round trip. So few
# distinct weights go through add(), many (arbitrary floats) through bmesh.
_ADD_COST, _BMESH_WEIGHT_COST, _BMESH_ELEMENT_COST = 1.6e-6, 0.25e-6, 0.3e-6


def fill_with_bmesh(me: bpy.types.Mesh, groups: list[tuple[int, np.ndarray, np.ndarray]]) -> None:
    """Write (group index, vertex indices, weights) through bmesh's deform layer, sorted by vertex."""
    import bmesh

    vid = np.concatenate([g[1] for g in groups]).astype(np.int64)
    gid = np.concatenate([np.full(len(g[1]), g[0], dtype=np.int64) for g in groups])
    wv = np.concatenate([g[2] for g in groups]).astype(np.float32)
    order = np.argsort(vid, kind="stable")
    bm = bmesh.new()
    try:
        bm.from_mesh(me)
        layer = bm.verts.layers.deform.verify()
        bm.verts.ensure_lookup_table()
        verts = bm.verts
        prev, dvert = -1, None
        # The one per-weight Python loop of the importer, taken only when it is the faster way.
        for i, g, w in zip(vid[order].tolist(), gid[order].tolist(), wv[order].tolist(), strict=True):
            if i != prev:
                dvert, prev = verts[i][layer], i
            dvert[g] = w
        bm.to_mesh(me)
    finally:
        bm.free()


def _add_vertex_groups(build: ImportBuild, ob: bpy.types.Object, mesh: Mesh,
                       names: dict[str, str], label: str) -> None:
    """One vertex group per SkinWeights, named like its bone, filled with the file's weights."""
    vmap = build.vertex_maps.get(id(mesh))
    groups: list[tuple[int, np.ndarray, np.ndarray]] = []
    for bone, idx, w in _valid_weights(build, mesh, label):
        name = names.get(bone, bone)
        vg = ob.vertex_groups.get(name) or ob.vertex_groups.new(name=name)
        target = idx if vmap is None else np.asarray(vmap, dtype=np.int64)[idx]
        groups.append((vg.index, target, np.asarray(w, dtype=np.float32)))
    total = sum(len(g[1]) for g in groups)
    if total == 0:
        return
    runs = [_runs(g[2]) for g in groups]
    distinct = sum(len(r[1]) for r in runs)
    me = ob.data
    bmesh_cost = total * _BMESH_WEIGHT_COST + (len(me.vertices) + len(me.loops)) * _BMESH_ELEMENT_COST
    if distinct * _ADD_COST > bmesh_cost:
        fill_with_bmesh(me, groups)
        return
    for (index, target, w), r in zip(groups, runs, strict=True):
        fill_vertex_group(ob.vertex_groups[index], target, w, r)


# --- the armature ----------------------------------------------------------------------------


def _mesh_frames(build: ImportBuild, plan: SkeletonPlan) -> list[tuple[Mesh, bpy.types.Object, Frame | None]]:
    wanted = {id(m) for m in plan.meshes}
    return [(m, ob, fr) for (m, ob, fr) in build.mesh_objects if id(m) in wanted]


def _raw_rests(build: ImportBuild, plan: SkeletonPlan, arm_world: np.ndarray,
               mesh_k: dict[int, np.ndarray]) -> list[np.ndarray]:
    """The bind matrix of every bone in armature space (may carry scale).

    The first mesh naming a bone defines its bind. A later mesh sharing bones is placed where
    those binds put it (``K = bind · cv(Offset)``), which is where the file's skinning puts it
    whatever its frame says; offsets that disagree between bones cannot all hold: warned.
    """
    cv = build.blender_matrix
    offsets: dict[str, np.ndarray] = {}
    for mesh in plan.meshes:
        k = mesh_k.get(id(mesh))
        if k is None:
            continue
        offs = {sw.bone: cv(np.asarray(sw.offset, dtype=np.float64)) for sw in mesh.skin_weights}
        shared = [offsets[b] @ offs[b] for b in offs if b in offsets]
        if shared:
            k = shared[0]
            mesh_k[id(mesh)] = k
            scale = max(1.0, float(np.abs(k).max()))
            if any(np.abs(other - k).max() > 1e-5 * scale for other in shared[1:]):
                build.warn(f"mesh '{mesh.name}': its SkinWeights offsets disagree with another mesh's "
                           "bind pose for shared bones; some of its vertices may deform differently")
        for bone, off in offs.items():
            if bone not in offsets:
                offsets[bone] = k @ affine_inverse(off)
    raws: list[np.ndarray] = []
    for frame, par in zip(plan.bones, plan.parents, strict=True):
        if frame.name in offsets:
            raws.append(offsets[frame.name])
            continue
        local = cv(np.eye(4) if frame.matrix is None else frame.matrix)
        if par >= 0:
            raws.append(raws[par] @ local)
        else:
            raws.append(affine_inverse(arm_world) @ cv(build.file_world_matrix(frame)))
    return raws


def _warn_missing(build: ImportBuild, name: str) -> None:
    build.warn(f"SkinWeights refer to bone '{name}', but no frame has that name; its weights are kept "
               "in a vertex group that deforms nothing")


def _unique_names(plan: SkeletonPlan) -> list[str]:
    return [cut(f.name or "Bone", BONE_NAME_BYTES) for f in plan.bones]


class _EditModeGuard:
    """Enter edit mode on one armature and restore the user's mode, active object and selection."""

    def __init__(self, context, arm_ob: bpy.types.Object) -> None:
        self.context = context
        self.arm_ob = arm_ob

    def __enter__(self):
        vl = self.context.view_layer
        self.prev_active = vl.objects.active
        self.prev_mode = self.context.mode
        if self.context.mode != "OBJECT" and self.prev_active is not None:
            bpy.ops.object.mode_set(mode="OBJECT")
        # Only this armature may enter edit mode, so deselect the others for the moment.
        self.prev_selected = [ob for ob in vl.objects if ob.select_get()]
        for ob in self.prev_selected:
            ob.select_set(False)
        vl.objects.active = self.arm_ob
        self.arm_ob.select_set(True)
        bpy.ops.object.mode_set(mode="EDIT")
        return self

    def __exit__(self, *exc) -> None:
        vl = self.context.view_layer
        if self.context.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        self.arm_ob.select_set(False)
        for ob in self.prev_selected:
            if ob.name in vl.objects:
                ob.select_set(True)
        vl.objects.active = self.prev_active
        edit_modes = {"EDIT_MESH": "EDIT", "EDIT_ARMATURE": "EDIT", "POSE": "POSE", "SCULPT": "SCULPT",
                      "PAINT_WEIGHT": "WEIGHT_PAINT", "PAINT_VERTEX": "VERTEX_PAINT",
                      "PAINT_TEXTURE": "TEXTURE_PAINT"}
        mode = edit_modes.get(self.prev_mode)
        if mode and self.prev_active is not None:
            # The user's object may not take that mode back; then it stays in object mode.
            with contextlib.suppress(RuntimeError):
                bpy.ops.object.mode_set(mode=mode)


def _build_one(build: ImportBuild, plan: SkeletonPlan) -> ArmatureResult:
    opts = build.options
    cv = build.blender_matrix
    arm_world = cv(build.file_world_matrix(plan.root_parent))
    inv_arm = affine_inverse(arm_world)
    entries = _mesh_frames(build, plan)
    mesh_k: dict[int, np.ndarray] = {}
    for mesh, _ob, frame in entries:
        mesh_k.setdefault(id(mesh), inv_arm @ cv(build.file_world_matrix(frame)))
    for mesh in plan.meshes:  # a mesh without an object (should not happen): at its file place
        mesh_k.setdefault(id(mesh), inv_arm.copy())

    raws = _raw_rests(build, plan, arm_world, mesh_k)
    rests, lengths = bone_rests(raws, plan.parents, opts.bone_axes != "FILE")

    arm = build.track(bpy.data.armatures.new(plan.name))
    arm_ob = build.track(bpy.data.objects.new(plan.name, arm))
    build.collection.objects.link(arm_ob)
    build.objects.append(arm_ob)
    parent_ob = build.frame_objects.get(id(plan.root_parent)) if plan.root_parent is not None else None
    if parent_ob is not None:
        arm_ob.parent = parent_ob
        # The parent object's world is the parent frame's world (the hierarchy pass makes it so),
        # so the armature follows that frame, animated or not.
        arm_ob.matrix_parent_inverse = Matrix.Identity(4)
        arm_ob.matrix_basis = Matrix.Identity(4)
    else:
        arm_ob.matrix_basis = Matrix(arm_world.tolist())

    names_wanted = _unique_names(plan)
    with _EditModeGuard(build.context, arm_ob):
        ebs = []
        for i, name in enumerate(names_wanted):
            eb = arm.edit_bones.new(name)
            eb.head = (0.0, 0.0, 0.0)
            eb.tail = (0.0, lengths[i], 0.0)
            eb.matrix = Matrix(rests[i].tolist())
            eb.use_connect = False  # connected bones ignore location keys
            if plan.parents[i] >= 0:
                eb.parent = ebs[plan.parents[i]]
            ebs.append(eb)
        actual_names = [eb.name for eb in ebs]

    result = ArmatureResult(object=arm_ob)
    names_by_bone: dict[str, str] = {}
    for i, frame in enumerate(plan.bones):
        name = actual_names[i]
        result.bone_names[id(frame)] = name
        if frame.name is not None:
            names_by_bone.setdefault(frame.name, name)
        if frame.name is None:
            build.warn(f"an unnamed frame between bones became bone '{name}'")
        elif name != frame.name:
            build.warn(f"bone '{frame.name}' is named '{name}' in Blender (names must be unique and short)")

    # Pose factors from the rests Blender really stores, all bones at once.
    stored = np.array([np.array(arm.bones[n].matrix_local) for n in actual_names])
    raw = np.array(raws)
    parents = np.array(plan.parents)
    raw_parent = np.where((parents >= 0)[:, None, None], raw[np.maximum(parents, 0)], np.eye(4))
    lefts = affine_inverse(stored) @ raw_parent
    rights = affine_inverse(raw) @ stored
    locals_ = cv(np.array([np.eye(4) if f.matrix is None else f.matrix for f in plan.bones]))
    bases = lefts @ locals_ @ rights
    for i, frame in enumerate(plan.bones):
        result.basis_factors[id(frame)] = (lefts[i], rights[i])
        arm_ob.pose.bones[actual_names[i]].matrix_basis = Matrix(bases[i].tolist())

    # Meshes: parent to the armature (K keeps them in place), vertex groups, modifier.
    for name in plan.missing:
        _warn_missing(build, name)
    seen: set[int] = set()
    for mesh, ob, _frame in entries:
        label = f"mesh '{mesh.name or ob.name}'"
        for msg in skin_header_warnings(mesh, len(mesh.positions), label):
            build.warn(msg)
        result.skinned_objects.append(ob)
        ob.parent = arm_ob
        ob.parent_type = "OBJECT"
        ob.matrix_parent_inverse = Matrix(mesh_k[id(mesh)].tolist())
        ob.matrix_basis = Matrix.Identity(4)
        if id(ob.data) in seen:
            build.warn(f"{label} is instanced in several frames; only its first copy is skinned")
            continue
        seen.add(id(ob.data))
        _add_vertex_groups(build, ob, mesh, names_by_bone, label)
        mod = ob.modifiers.new("Armature", "ARMATURE")
        mod.object = arm_ob
    return result


def _parent_to_bones(build: ImportBuild, results: list[ArmatureResult]) -> None:
    """Objects whose parent frame became a bone follow that bone, keeping their world matrix."""
    owner: dict[int, ArmatureResult] = {fid: r for r in results for fid in r.bone_names}
    # Skinned meshes whose frame hangs below a bone already follow the armature (D3DX ignores a
    # skinned mesh's frame), so they are not parented to that bone as well.
    skinned = {id(ob) for r in results for ob in r.skinned_objects}
    pending = [(ob, fr) for ob, fr in build.pending_bone_parents
               if id(fr) in owner and id(ob) not in skinned]
    if not pending:
        return
    build.context.view_layer.update()
    worlds = np.array([ob.matrix_world for ob, _ in pending])
    names = [owner[id(frame)].bone_names[id(frame)] for _, frame in pending]
    # A BONE parent is the pose matrix moved to the tail; the file's parent frame is
    # cv(WorldRel) = Pose · right⁻¹, so the parent inverse undoes both. At the file's pose the
    # bone frame's world is cv(file world): the basis is the rest. All inverses in one call.
    tails = np.tile(np.eye(4), (len(pending), 1, 1))
    tails[:, 1, 3] = [owner[id(frame)].object.data.bones[name].length
                      for (_, frame), name in zip(pending, names, strict=True)]
    rights = np.array([owner[id(frame)].basis_factors[id(frame)][1] for _, frame in pending])
    frame_worlds = build.blender_matrix(np.array([build.file_world_matrix(frame) for _, frame in pending]))
    inverses = affine_inverse(np.concatenate([tails, rights, frame_worlds]))
    k = len(pending)
    parent_inverses = inverses[:k] @ inverses[k:2 * k]
    bases = inverses[2 * k:] @ worlds
    for i, ((ob, frame), name) in enumerate(zip(pending, names, strict=True)):
        ob.parent = owner[id(frame)].object
        ob.parent_type = "BONE"
        ob.parent_bone = name
        ob.matrix_parent_inverse = Matrix(parent_inverses[i].tolist())
        ob.matrix_basis = Matrix(bases[i].tolist())


def build_armatures(build: ImportBuild, plans: list[SkeletonPlan]) -> list[ArmatureResult]:
    """Create one armature per skeleton plan, weight and parent its meshes; store results on build."""
    results = build.armatures
    if not build.options.import_skin:
        return results
    for plan in plans:
        if not plan.bones:
            for name in plan.missing:
                _warn_missing(build, name)
            for mesh, ob, _frame in _mesh_frames(build, plan):
                _add_vertex_groups(build, ob, mesh, {}, f"mesh '{mesh.name or ob.name}'")
            continue
        results.append(_build_one(build, plan))
    _parent_to_bones(build, results)
    return results
