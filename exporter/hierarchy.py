# SPDX-License-Identifier: GPL-3.0-or-later
"""The frame tree: which node every frame is, where it hangs, and its matrices.

Nodes are objects (their pointer), bones (``armature.bone_key``) and objects shown by a
collection instance (:func:`instance_key`). :class:`FrameTree` decides the parents:
- an object hangs below its nearest exported ancestor;
- an armature with bones writes no frame of its own (the importer makes the armature from
  the bone frames): its root bones and its OBJECT-parented children hang where it hangs,
  BONE-parented objects below that bone;
- a mesh object the importer split off a bone frame (same name, parented to the armature)
  goes back into that bone's frame;
- a collection instance's objects hang below the instancing empty.
:class:`FramePoser` gives world and local matrices for one evaluated state, so the static
frames and the animation samples are computed the same way.
"""

from __future__ import annotations

import bpy
import numpy as np

from ..common import contract
from . import armature

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
# Kept only as transforms, and only when an exported object hangs below them.
TRANSFORM_TYPES = {"CAMERA", "LIGHT", "SPEAKER", "LIGHT_PROBE", "LATTICE", "GPENCIL", "GREASEPENCIL"}


def world_matrix(ob_eval: bpy.types.Object) -> np.ndarray:
    """An (evaluated) object's world matrix as float64."""
    return np.array(ob_eval.matrix_world, dtype=np.float64)


def solve(parent_world: np.ndarray, world: np.ndarray) -> np.ndarray:
    """inv(parent_world) @ world, the closest there is when the parent is singular."""
    try:
        return np.linalg.solve(parent_world, world)
    except np.linalg.LinAlgError:  # a zero-scaled ancestor
        return np.linalg.pinv(parent_world) @ world


def _local_matrix(ob, ob_eval, world: np.ndarray, parent_world: np.ndarray | None,
                  direct_parent: bool) -> np.ndarray:
    """The object's matrix relative to its parent frame (``direct_parent``: its own parent)."""
    if parent_world is None:
        return world
    if direct_parent and ob.parent_type == "OBJECT" and not ob.constraints:
        # Exactly how Blender composes it (world = parent @ parent_inverse @ basis), with no
        # inversion: a parent with a zero scale axis (files have them) cannot be inverted.
        return np.array(ob_eval.matrix_parent_inverse, dtype=np.float64) @ \
            np.array(ob_eval.matrix_basis, dtype=np.float64)
    return solve(parent_world, world)


def is_bone(key: object) -> bool:
    """True for a bone node of the frame tree."""
    return isinstance(key, tuple) and key[0] == "bone"


def instance_key(empty: bpy.types.Object, ob: bpy.types.Object) -> tuple[str, int, int]:
    """The node of ``ob`` shown by the collection instance ``empty``."""
    return ("inst", empty.as_pointer(), ob.as_pointer())


class FrameTree:
    """The frame tree to write: nodes are objects (pointer) and bones (``armature.bone_key``)."""

    def __init__(self, exported: list[bpy.types.Object], skin: bool, deform_only: bool = False) -> None:
        self.obs = {o.as_pointer(): o for o in exported}
        self.skin = skin
        # Only Deform Bones: armature pointer -> bone name -> the nearest kept bone (itself or an
        # ancestor) or None; a bone is kept when it deforms or a bone below it does.
        self.kept: dict[int, dict[str, str | None]] = {}
        if deform_only:
            for o in exported:
                if armature.has_bones(o):
                    self.kept[o.as_pointer()] = _kept_bones(o.data.bones)
        self.children: dict[object, list[tuple[str, object]]] = {}
        self.merged: dict[object, bpy.types.Object] = {}  # bone key -> object written in that frame
        self.parent: dict[object, object] = {}  # node -> parent node (None: top level)
        self.instances: dict[object, tuple] = {}  # instance key -> (instancing empty, object)
        for o in exported:
            bone = self._bone_twin(o)
            if bone is not None:
                self.merged[bone] = o
        self.twin_of = {o.as_pointer(): bone for bone, o in self.merged.items()}  # object -> bone
        merged_obs = set(self.twin_of)
        for o in exported:
            if o.as_pointer() in merged_obs:
                continue
            if self.transparent(o):
                kept = self.kept.get(o.as_pointer())
                for bone in o.data.bones:
                    if kept is not None and kept[bone.name] != bone.name:
                        continue
                    up = bone.parent.name if bone.parent else None
                    if kept is not None and up is not None:
                        up = kept[up]
                    parent = armature.bone_key(o, up) if up else self.frame_parent(o)
                    self._add(parent, bone.name, armature.bone_key(o, bone.name))
            else:
                self._add(self.frame_parent(o), o.name, o.as_pointer())
                if o.type == "EMPTY" and o.instance_type == "COLLECTION" and o.instance_collection:
                    self._add_instances(o)
        for lst in self.children.values():
            lst.sort(key=lambda item: item[0])

    def _add_instances(self, empty: bpy.types.Object) -> None:
        """A collection instance: the collection's objects become child frames of the empty.

        Their meshes are the same model Meshes as everywhere else (written once, referenced).
        Nested instances and armatures inside an instance are written as plain frames.
        """
        members = [o for o in empty.instance_collection.all_objects if o.type not in TRANSFORM_TYPES]
        inside = {o.as_pointer() for o in members}
        for o in members:
            key = instance_key(empty, o)
            self.instances[key] = (empty, o)
            p = o.parent
            while p is not None and p.as_pointer() not in inside:
                p = p.parent
            self._add(empty.as_pointer() if p is None else instance_key(empty, p), o.name, key)

    def _add(self, parent: object, name: str, key: object) -> None:
        self.parent[key] = parent
        self.children.setdefault(parent, []).append((name, key))

    def _bone_twin(self, ob: bpy.types.Object) -> object:
        """The bone whose frame held this object's mesh in the file, or None.

        The importer splits a bone frame that holds a mesh (test_cube_*.x, pistol.x) into a
        bone and an object of the same name, parented to the armature, at the frame's place;
        writing the mesh back into the bone's frame, with the object's world as the frame's,
        gives the file's structure again.
        """
        p = ob.parent
        if ob.type not in GEOMETRY_TYPES or p is None or p.as_pointer() not in self.obs \
                or not self.transparent(p):
            return None
        name = ob.get(contract.NAME, ob.name)
        if name not in p.data.bones or self.bone_frame(p, name) != name:
            return None
        return armature.bone_key(p, name)

    def bone_frame(self, arm_ob: bpy.types.Object, name: str) -> str | None:
        """The bone whose frame stands for bone ``name`` (itself, or with Only Deform Bones the
        nearest kept ancestor); None when no bone above it is kept."""
        kept = self.kept.get(arm_ob.as_pointer())
        return name if kept is None else kept.get(name)

    def transparent(self, ob: bpy.types.Object) -> bool:
        """An armature with bones is written as its bone frames, with no frame of its own."""
        return armature.has_bones(ob)

    def frame_parent(self, ob: bpy.types.Object) -> object:
        """The node an object's frame hangs below (None: the top level)."""
        p = ob.parent
        while p is not None and p.as_pointer() not in self.obs:
            p = p.parent
        if p is None:
            return None
        if self.transparent(p):
            if ob.parent is p and ob.parent_type == "BONE" and ob.parent_bone in p.data.bones:
                bone = self.bone_frame(p, ob.parent_bone)
                if bone is not None:
                    return armature.bone_key(p, bone)
            return self.frame_parent(p)
        return self.twin_of.get(p.as_pointer(), p.as_pointer())

    def movers(self, key) -> list[tuple[bpy.types.Object, str | None]]:
        """What moves an object node's frame but is not written between it and its frame
        parent: (object, None) for each Blender parent left out (Object Types, Selected Only),
        and (armature, bone name) for each bone it hangs on that is left out (Only Deform Bones:
        from its parent bone up to the bone whose frame stands for it). Bones have none: a kept
        bone's ancestors are kept."""
        if isinstance(key, tuple):
            return []
        out: list[tuple[bpy.types.Object, str | None]] = []
        ob = self.obs[key]
        while ob.parent is not None:
            p = ob.parent
            exported = p.as_pointer() in self.obs
            stop = None  # the written bone frame the object hangs below, if any
            if ob.parent_type == "BONE" and armature.has_bones(p) and ob.parent_bone in p.data.bones:
                stop = self.bone_frame(p, ob.parent_bone) if exported and self.transparent(p) else None
                bone = p.data.bones[ob.parent_bone]
                while bone is not None and bone.name != stop:
                    out.append((p, bone.name))
                    bone = bone.parent
            if exported and (stop is not None or not self.transparent(p)):
                break
            # A parent left out, or an armature written only as bones that the object does
            # not hang below: the parent object's own motion is not in any written frame.
            out.append((p, None))
            ob = p
        return out


def _kept_bones(bones) -> dict[str, str | None]:
    """Bone name -> the nearest bone at or above it that deforms or has a deforming bone below."""
    keep: set[str] = set()
    for bone in bones:
        if bone.use_deform:
            b = bone
            while b is not None and b.name not in keep:
                keep.add(b.name)
                b = b.parent
    out: dict[str, str | None] = {}
    for bone in bones:
        b = bone
        while b is not None and b.name not in keep:
            b = b.parent
        out[bone.name] = b.name if b is not None else None
    return out


class FramePoser:
    """World and local (Blender, column-vector) matrices of the tree's nodes in one evaluated state.

    A bone frame's world is ``ArmWorld · PoseBone.matrix · C`` with a constant correction
    ``C`` (identity, except for a bone whose frame takes a split-off object's world: see
    ``FrameTree._bone_twin``), so that animation samples stay consistent with the skin offsets.
    """

    def __init__(self, tree: FrameTree, dg, corrections: dict[object, np.ndarray] | None = None) -> None:
        self.tree = tree
        self.dg = dg
        self.corrections = corrections if corrections is not None else {}
        self._worlds: dict[object, np.ndarray] = {}

    def poseworld_matrix(self, key) -> np.ndarray:
        """A bone's posed world, without the correction."""
        arm_eval = self.tree.obs[key[1]].evaluated_get(self.dg)
        return world_matrix(arm_eval) @ armature.bone_pose(arm_eval, key[2])

    def world(self, key) -> np.ndarray:
        """The world matrix written for a node's frame."""
        if key not in self._worlds:
            if is_bone(key):
                w = self.poseworld_matrix(key)
                c = self.corrections.get(key)
                self._worlds[key] = w if c is None else w @ c
            elif isinstance(key, tuple):  # an object shown by a collection instance
                empty, ob = self.tree.instances[key]
                offset = np.eye(4)
                offset[:3, 3] = -np.array(empty.instance_collection.instance_offset)
                self._worlds[key] = self.world(empty.as_pointer()) @ offset @ \
                    world_matrix(ob.evaluated_get(self.dg))
            else:
                self._worlds[key] = world_matrix(self.tree.obs[key].evaluated_get(self.dg))
        return self._worlds[key]

    def local(self, key) -> np.ndarray:
        """The node's frame matrix relative to its parent frame."""
        parent_key = self.tree.parent[key]
        parent_world = None if parent_key is None else self.world(parent_key)
        world = self.world(key)
        if isinstance(key, tuple):  # bones and instanced objects
            return world if parent_world is None else solve(parent_world, world)
        ob = self.tree.obs[key]
        direct = parent_key is not None and not isinstance(parent_key, tuple) and \
            self.tree.obs[parent_key] is ob.parent
        return _local_matrix(ob, ob.evaluated_get(self.dg), world, parent_world, direct)


def twin_corrections(tree: FrameTree, dg) -> dict[object, np.ndarray]:
    """``C`` per bone whose frame holds a split-off object: its world is the object's now."""
    poser = FramePoser(tree, dg)
    return {key: solve(poser.poseworld_matrix(key), world_matrix(ob.evaluated_get(dg)))
            for key, ob in tree.merged.items()}


def _constraint_targets(ob: bpy.types.Object) -> list[bpy.types.Object]:
    """The objects the constraints of ``ob`` and, for an armature, of its pose bones look at."""
    cons = list(ob.constraints)
    if ob.type == "ARMATURE" and ob.pose is not None:
        for pb in ob.pose.bones:
            cons.extend(pb.constraints)
    out = []
    for c in cons:
        if c.mute or getattr(c, "enabled", True) is False:
            continue
        for attr in ("target", "pole_target"):
            t = getattr(c, attr, None)
            if isinstance(t, bpy.types.Object):
                out.append(t)
        for t in getattr(c, "targets", ()):  # Armature constraint
            if isinstance(getattr(t, "target", None), bpy.types.Object):
                out.append(t.target)
    return out


def constraint_drivers(ob: bpy.types.Object, is_animated) -> list[bpy.types.Object]:
    """The animated objects that move ``ob`` through constraints: targets of its (or its pose
    bones') constraints that ``is_animated``, or that hang below or are constrained to such
    objects in turn. An IK chain aimed at an animated empty has no keys of its own, yet moves
    at every frame: its bones must be sampled like animated ones."""
    found: dict[int, bpy.types.Object] = {}
    seen = {ob.as_pointer()}
    todo = _constraint_targets(ob)
    while todo:
        t = todo.pop()
        if t.as_pointer() in seen:
            continue
        seen.add(t.as_pointer())
        if is_animated(t):
            found[t.as_pointer()] = t
        todo.extend(_constraint_targets(t))
        if t.parent is not None:
            todo.append(t.parent)
    return list(found.values())
