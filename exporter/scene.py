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

from collections.abc import Callable
from dataclasses import dataclass, field

import bpy
import numpy as np

from .. import axes
from ..xfile_core.errors import XFileError
from ..xfile_core.model import Frame, MaterialList, Mesh, Scene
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


def _exported_parent(ob: bpy.types.Object, keep: set[int]) -> bpy.types.Object | None:
    p = ob.parent
    while p is not None and p.as_pointer() not in keep:
        p = p.parent
    return p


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


def _local_matrix(ob, ob_eval, world: np.ndarray, parent_world: np.ndarray | None,
                  exported_parent) -> np.ndarray:
    """The object's matrix relative to its exported parent frame."""
    if parent_world is None:
        return world
    if exported_parent is ob.parent and ob.parent_type == "OBJECT" and not ob.constraints:
        # Exactly how Blender composes it (world = parent @ parent_inverse @ basis), with no
        # inversion: a parent with a zero scale axis (files have them) cannot be inverted.
        return np.array(ob_eval.matrix_parent_inverse, dtype=np.float64) @ \
            np.array(ob_eval.matrix_basis, dtype=np.float64)
    try:
        return np.linalg.solve(parent_world, world)
    except np.linalg.LinAlgError:  # a zero-scaled ancestor: the closest there is
        return np.linalg.pinv(parent_world) @ world


def build_frames(build: SceneBuild, objects: list[bpy.types.Object]) -> Scene:
    """The model Scene of ``objects`` (originals; their evaluated state is read)."""
    for ob in objects:
        if ob.mode == "EDIT":
            ob.update_from_editmode()  # the evaluated depsgraph and ob.data both need the edit
    dg = build.context.evaluated_depsgraph_get()
    exported = _exported_set(objects)
    keep = {o.as_pointer() for o in exported}
    parent_of = {o.as_pointer(): _exported_parent(o, keep) for o in exported}
    children: dict[int | None, list[bpy.types.Object]] = {}
    for o in exported:
        p = parent_of[o.as_pointer()]
        children.setdefault(None if p is None else p.as_pointer(), []).append(o)
    for lst in children.values():
        lst.sort(key=lambda o: o.name)

    scene = Scene()
    worlds: dict[int, np.ndarray] = {}
    count = 0

    def make(ob: bpy.types.Object, parent_world: np.ndarray | None) -> Frame:
        nonlocal count
        ob_eval = ob.evaluated_get(dg)
        world = _world(ob_eval)
        worlds[ob.as_pointer()] = world
        local = _local_matrix(ob, ob_eval, world, parent_world, parent_of[ob.as_pointer()])
        frame = Frame(name=build.frame_names.name_for(ob.as_pointer(), ob.get("x_name", ob.name)),
                      matrix=build.file_matrix(local))
        build.stats.frames += 1
        if ob.type in GEOMETRY_TYPES:
            mesh = object_mesh(build, ob, ob_eval, dg)
            if mesh is not None:
                frame.meshes.append(mesh)
        count += 1
        build.progress(count)
        for child in children.get(ob.as_pointer(), []):
            frame.children.append(make(child, world))
        return frame

    for ob in children.get(None, []):
        scene.frames.append(make(ob, None))
    return scene


def _slot_materials(ob: bpy.types.Object) -> tuple:
    return tuple(slot.material for slot in ob.material_slots)


def object_mesh(build: SceneBuild, ob: bpy.types.Object, ob_eval: bpy.types.Object, dg) -> Mesh | None:
    """The model Mesh an object shows (shared between objects where it can be), or None."""
    opts = build.options
    slots = _slot_materials(ob) if opts.export_materials else ()
    # In edit mode ob.data's RNA shows BMesh wrappers (empty UV data, no "position"
    # attribute), so such an object always goes through to_mesh, which gives a real mesh.
    editing = ob.mode == "EDIT"
    evaluated = (opts.apply_modifiers and _has_evaluated_geometry(ob)) or editing
    if evaluated:
        key: object = ("object", ob.as_pointer())
    elif ob.type == "MESH":
        key = ("data", ob.data.as_pointer(), tuple(m.as_pointer() if m else 0 for m in slots))
    else:
        key = ("object", ob.as_pointer())
    if key in build.shared:
        return build.shared[key]
    name_src = ob.data.name if ob.data is not None else ob.name
    if ob.type == "MESH" and not evaluated:
        me = ob.data
        mesh = _convert(build, me, key, name_src, slots, ob.name)
    else:
        source = ob_eval if opts.apply_modifiers else ob
        me = source.to_mesh(preserve_all_data_layers=True, depsgraph=dg)
        try:
            mesh = _convert(build, me, key, name_src, slots, ob.name)
        finally:
            source.to_mesh_clear()
    build.shared[key] = mesh
    return mesh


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

