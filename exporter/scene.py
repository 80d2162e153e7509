"""Which objects are exported, and how they become Frames.

Mirrors the importer's rule (``importer/hierarchy.py``): one object is one Frame named
after it, with its FrameTransformMatrix relative to the nearest exported ancestor, and a
mesh object holds its Mesh in its own frame (Frame{Mesh}), so import -> export -> import
gives the same objects. Empties (and armatures, cameras, lights that have exported
children) are frames without meshes.

Objects that show the same mesh datablock with the same materials and nothing evaluated
on top (no modifiers, no shape keys, or ``apply_modifiers`` off) share ONE model Mesh; the
writer writes it once and references it by name in the other frames.

Global scale goes into the vertex data and the translations, never into a matrix's
rotation part, exactly as the importer applies it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import bpy
import numpy as np

from .. import axes
from ..xfile_core.errors import XFileError
from ..xfile_core.model import Frame, MaterialList, Mesh, Scene
from . import armature
from . import mesh as mesh_mod
from .materials import MaterialTable
from .names import NameTable
from .options import ExportOptions

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
# Kept only as transforms, and only when an exported object hangs below them.
TRANSFORM_TYPES = {"CAMERA", "LIGHT", "SPEAKER", "LIGHT_PROBE", "LATTICE", "GPENCIL", "GREASEPENCIL"}


@dataclass
class ExportStats:
    """What went into the file (the counts Assimp should read back)."""

    frames: int = 0
    meshes: int = 0
    vertices: int = 0
    faces: int = 0
    materials: int = 0


@dataclass
class SceneBuild:
    """The state of one export while the Blender scene is walked."""

    context: object
    options: ExportOptions
    x_dir: str
    warn: Callable[[str], None]
    progress: Callable[[int], None] = lambda i: None
    conv_inv: np.ndarray = field(init=False)
    points: np.ndarray = field(init=False)
    flip: bool = field(init=False)
    frame_names: NameTable = field(init=False)
    mesh_names: NameTable = field(init=False)
    materials: MaterialTable = field(init=False)
    shared: dict[object, Mesh | None] = field(default_factory=dict)
    copies: int = 0
    stats: ExportStats = field(default_factory=ExportStats)

    def __post_init__(self) -> None:
        conv = axes.conversion(self.options.axis_forward, self.options.axis_up)
        self.conv = conv
        self.conv_inv = np.linalg.inv(conv)
        self.scale = float(self.options.global_scale)
        self.points = self.conv_inv * self.scale
        self.flip = axes.flips_winding(conv)
        self.frame_names = NameTable("object", self.warn)
        self.mesh_names = NameTable("mesh", self.warn)
        self.materials = MaterialTable(self.x_dir, self.options.copy_images, self.warn)

    def file_matrix(self, local: np.ndarray) -> np.ndarray:
        """A Blender local matrix as a file FrameTransformMatrix (row-vector), scale in translation."""
        m = np.array(local, dtype=np.float64)
        m[:3, 3] *= self.scale
        return axes.matrix_from_blender(m, self.conv)


def chosen_objects(context, options: ExportOptions) -> list[bpy.types.Object]:
    """The objects the options pick, before the type rules (view layer order)."""
    # Objects linked since the last depsgraph update are not in view_layer.objects yet
    # (scripts and `blender -b` do this); updating only evaluates, it changes no data.
    context.view_layer.update()
    obs = list(context.view_layer.objects)
    if options.collection:
        col = bpy.data.collections.get(options.collection)
        if col is None:
            raise XFileError(f"there is no collection named '{options.collection}'")
        members = {o.as_pointer() for o in col.all_objects}
        obs = [o for o in obs if o.as_pointer() in members]
    if options.selection_only:
        obs = [o for o in obs if o.select_get()]
    if options.visible_only:
        obs = [o for o in obs if o.visible_get()]
    return obs


def _exported_set(obs: list[bpy.types.Object]) -> list[bpy.types.Object]:
    keep = {o.as_pointer(): o for o in obs if o.type not in TRANSFORM_TYPES}
    chosen = {o.as_pointer() for o in obs}
    # A camera or light stays as a frame when something exported hangs below it.
    for o in list(keep.values()):
        p = o.parent
        while p is not None:
            if p.as_pointer() in chosen and p.as_pointer() not in keep:
                keep[p.as_pointer()] = p
            p = p.parent
    return list(keep.values())


def _has_evaluated_geometry(ob: bpy.types.Object) -> bool:
    """True when the evaluated mesh can differ from ``ob.data`` (modifiers, shape keys)."""
    if ob.type != "MESH":
        return True
    if any(m.show_viewport for m in ob.modifiers):
        return True
    keys = ob.data.shape_keys
    return keys is not None and len(keys.key_blocks) > 1


def _world(ob_eval: bpy.types.Object) -> np.ndarray:
    return np.array(ob_eval.matrix_world, dtype=np.float64)


def _solve(parent_world: np.ndarray, world: np.ndarray) -> np.ndarray:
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
    return _solve(parent_world, world)


def is_bone(key: object) -> bool:
    """True for a bone node of the frame tree."""
    return isinstance(key, tuple) and key[0] == "bone"


def instance_key(empty: bpy.types.Object, ob: bpy.types.Object) -> tuple[str, int, int]:
    """The node of ``ob`` shown by the collection instance ``empty``."""
    return ("inst", empty.as_pointer(), ob.as_pointer())


class _Tree:
    """The frame tree to write: nodes are objects (pointer) and bones (``armature.bone_key``)."""

    def __init__(self, exported: list[bpy.types.Object], skin: bool) -> None:
        self.obs = {o.as_pointer(): o for o in exported}
        self.skin = skin
        self.children: dict[object, list[tuple[str, object]]] = {}
        self.merged: dict[object, bpy.types.Object] = {}  # bone key -> object written in that frame
        self.parent: dict[object, object] = {}  # node -> parent node (None: top level)
        self.instances: dict[object, tuple] = {}  # instance key -> (instancing empty, object)
        for o in exported:
            bone = self._bone_twin(o)
            if bone is not None:
                self.merged[bone] = o
        merged_obs = {o.as_pointer() for o in self.merged.values()}
        for o in exported:
            if o.as_pointer() in merged_obs:
                continue
            if self.transparent(o):
                for bone in o.data.bones:
                    parent = (armature.bone_key(o, bone.parent.name) if bone.parent
                              else self.frame_parent(o))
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
        name = ob.get("x_name", ob.name)
        if name not in p.data.bones:
            return None
        return armature.bone_key(p, name)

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
                return armature.bone_key(p, ob.parent_bone)
            return self.frame_parent(p)
        for bone, twin in self.merged.items():
            if twin is p:
                return bone
        return p.as_pointer()


class FramePoser:
    """World and local (Blender, column-vector) matrices of the tree's nodes in one evaluated state.

    A bone frame's world is ``ArmWorld · PoseBone.matrix · C`` with a constant correction
    ``C`` (identity, except for a bone whose frame takes a split-off object's world: see
    ``_Tree._bone_twin``), so that animation samples stay consistent with the skin offsets.
    """

    def __init__(self, tree: _Tree, dg, corrections: dict[object, np.ndarray] | None = None) -> None:
        self.tree = tree
        self.dg = dg
        self.corrections = corrections if corrections is not None else {}
        self._worlds: dict[object, np.ndarray] = {}

    def pose_world(self, key) -> np.ndarray:
        """A bone's posed world, without the correction."""
        arm_eval = self.tree.obs[key[1]].evaluated_get(self.dg)
        return _world(arm_eval) @ armature.bone_pose(arm_eval, key[2])

    def world(self, key) -> np.ndarray:
        """The world matrix written for a node's frame."""
        if key not in self._worlds:
            if is_bone(key):
                w = self.pose_world(key)
                c = self.corrections.get(key)
                self._worlds[key] = w if c is None else w @ c
            elif isinstance(key, tuple):  # an object shown by a collection instance
                empty, ob = self.tree.instances[key]
                offset = np.eye(4)
                offset[:3, 3] = -np.array(empty.instance_collection.instance_offset)
                self._worlds[key] = self.world(empty.as_pointer()) @ offset @ \
                    _world(ob.evaluated_get(self.dg))
            else:
                self._worlds[key] = _world(self.tree.obs[key].evaluated_get(self.dg))
        return self._worlds[key]

    def local(self, key) -> np.ndarray:
        """The node's frame matrix relative to its parent frame."""
        parent_key = self.tree.parent[key]
        parent_world = None if parent_key is None else self.world(parent_key)
        world = self.world(key)
        if isinstance(key, tuple):  # bones and instanced objects
            return world if parent_world is None else _solve(parent_world, world)
        ob = self.tree.obs[key]
        direct = parent_key is not None and not isinstance(parent_key, tuple) and \
            self.tree.obs[parent_key] is ob.parent
        return _local_matrix(ob, ob.evaluated_get(self.dg), world, parent_world, direct)


def twin_corrections(tree: _Tree, dg) -> dict[object, np.ndarray]:
    """``C`` per bone whose frame holds a split-off object: its world is the object's now."""
    poser = FramePoser(tree, dg)
    return {key: _solve(poser.pose_world(key), _world(ob.evaluated_get(dg)))
            for key, ob in tree.merged.items()}


def build_frames(build: SceneBuild, objects: list[bpy.types.Object]) -> Scene:
    """The model Scene of ``objects`` (originals; their evaluated state is read)."""
    for ob in objects:
        if ob.mode == "EDIT":
            ob.update_from_editmode()  # the evaluated depsgraph and ob.data both need the edit
    dg = build.context.evaluated_depsgraph_get()
    tree = _Tree(_exported_set(objects), build.options.export_skin)
    corrections = twin_corrections(tree, dg)
    poser = FramePoser(tree, dg, corrections)
    scene = Scene()
    frames: dict[object, Frame] = {}
    count = 0

    def bone_frame_name(arm_ob: bpy.types.Object, name: str) -> str:
        return build.frame_names.name_for(armature.bone_key(arm_ob, name), name)

    def add_mesh(frame: Frame, ob: bpy.types.Object, world: np.ndarray, skinned: bool = True) -> None:
        if ob.type not in GEOMETRY_TYPES:
            return
        arm_ob = armature.skinning_armature(ob, set(tree.obs)) if tree.skin and skinned else None
        skin = None
        if arm_ob is not None:
            skin = (arm_ob, arm_ob.evaluated_get(dg), world, lambda name, a=arm_ob: bone_frame_name(a, name),
                    lambda name, a=arm_ob: poser.world(armature.bone_key(a, name)))
        mesh = object_mesh(build, ob, ob.evaluated_get(dg), dg, skin)
        if mesh is not None:
            frame.meshes.append(mesh)

    def make(key) -> Frame:
        nonlocal count
        local = poser.local(key)
        if isinstance(key, tuple) and not is_bone(key):  # an object shown by a collection instance
            _, ob = tree.instances[key]
            frame = Frame(name=build.frame_names.name_for(key, ob.get("x_name", ob.name), quiet=True),
                          matrix=build.file_matrix(local))
            add_mesh(frame, ob, poser.world(key), skinned=False)
        elif is_bone(key):
            arm_ob = tree.obs[key[1]]
            frame = Frame(name=bone_frame_name(arm_ob, key[2]), matrix=build.file_matrix(local))
            twin = tree.merged.get(key)
            if twin is not None:
                add_mesh(frame, twin, poser.world(key))
        else:
            ob = tree.obs[key]
            frame = Frame(name=build.frame_names.name_for(key, ob.get("x_name", ob.name)),
                          matrix=build.file_matrix(local))
            add_mesh(frame, ob, poser.world(key))
        frames[key] = frame
        build.stats.frames += 1
        count += 1
        build.progress(count)
        for _, child in tree.children.get(key, []):
            frame.children.append(make(child))
        return frame

    for _, key in tree.children.get(None, []):
        scene.frames.append(make(key))
    if build.options.export_animation:
        from . import animation

        animation.add_animation(build, scene, tree, frames, corrections)
    return scene


def _slot_materials(ob: bpy.types.Object) -> tuple:
    return tuple(slot.material for slot in ob.material_slots)


def object_mesh(build: SceneBuild, ob: bpy.types.Object, ob_eval: bpy.types.Object, dg,
                skin: tuple | None = None) -> Mesh | None:
    """The model Mesh an object shows (shared between objects where it can be), or None.

    ``skin`` = (armature, evaluated armature, object world, bone frame namer, bone frame
    world): the mesh is written in its bind shape with SkinWeights instead of deformed.
    """
    opts = build.options
    slots = _slot_materials(ob) if opts.export_materials else ()
    # In edit mode ob.data's RNA shows BMesh wrappers (empty UV data, no "position"
    # attribute), so such an object always goes through to_mesh, which gives a real mesh.
    editing = ob.mode == "EDIT"
    evaluated = (opts.apply_modifiers and _has_evaluated_geometry(ob)) or editing
    if skin is not None:
        others = [m.name for m in ob.modifiers if m.show_viewport and m.type != "ARMATURE"]
        if others and opts.apply_modifiers:
            build.warn(f"object '{ob.name}': skinned meshes are written in their bind shape; "
                       f"modifiers {', '.join(others)} are not applied")
        evaluated = editing
    if evaluated or skin is not None or ob.type != "MESH":
        key: object = ("object", ob.as_pointer())
    else:
        key = ("data", ob.data.as_pointer(), tuple(m.as_pointer() if m else 0 for m in slots))
    if key in build.shared:
        shared = build.shared[key]
        if shared is None or opts.instance_meshes:
            return shared
        return _copy(build, shared, key)
    name_src = ob.data.name if ob.data is not None else ob.name
    if ob.type == "MESH" and not evaluated:
        me = ob.data
        mesh = _convert(build, me, key, name_src, slots, ob.name)
        if mesh is not None and skin is not None:
            _skin(build, mesh, ob, me, skin)
    else:
        # The bind shape of a skinned mesh in edit mode: the original object, no modifiers.
        source = ob_eval if opts.apply_modifiers and skin is None else ob
        me = source.to_mesh(preserve_all_data_layers=True, depsgraph=dg)
        try:
            mesh = _convert(build, me, key, name_src, slots, ob.name)
            if mesh is not None and skin is not None:
                _skin(build, mesh, ob, me, skin)
        finally:
            source.to_mesh_clear()
    build.shared[key] = mesh
    return mesh


def _copy(build: SceneBuild, mesh: Mesh, key: object) -> Mesh:
    """Another model Mesh with the same (read-only) arrays: the writer writes it inline again."""
    build.copies += 1
    name = build.mesh_names.name_for(("copy", key, build.copies), mesh.name or "Mesh", quiet=True)
    build.stats.meshes += 1
    build.stats.vertices += len(mesh.positions)
    build.stats.faces += len(mesh.faces)
    return dataclasses.replace(mesh, name=name)


def _skin(build: SceneBuild, mesh: Mesh, ob, me, skin: tuple) -> None:
    arm_ob, arm_eval, world, namer, bone_world = skin
    armature.add_skin(mesh, ob, me, arm_ob, arm_eval, world, namer, bone_world, build.file_matrix,
                      build.warn)


def _convert(build: SceneBuild, me: bpy.types.Mesh, key: object, name: str, slots: tuple,
             ob_name: str) -> Mesh | None:
    opts = build.options
    if me is None or len(me.polygons) == 0:
        build.warn(f"object '{ob_name}': its mesh has no faces; written as a frame without a mesh")
        return None
    arrays = mesh_mod.read_arrays(me, opts.triangulate, opts.export_normals, opts.export_uvs,
                                  opts.export_colors)
    mesh = mesh_mod.build_mesh(arrays, build.mesh_names.name_for(key, name), build.points, build.flip)
    if slots:
        mats = [build.materials.get(m) for m in slots]
        per_face = mesh_mod.face_materials(arrays, len(mats))
        mesh.material_list = MaterialList(len(mats), per_face, mats)
    build.stats.meshes += 1
    build.stats.vertices += len(mesh.positions)
    build.stats.faces += len(mesh.faces)
    return mesh

