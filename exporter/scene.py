# SPDX-License-Identifier: GPL-3.0-or-later
"""Which objects are exported, and the model Scene they become.

Mirrors the importer's rule (``importer/hierarchy.py``): one object is one Frame named
after it, with its FrameTransformMatrix relative to the nearest exported ancestor, and a
mesh object holds its Mesh in its own frame (Frame{Mesh}), so import -> export -> import
gives the same objects. Empties (and cameras, lights that have exported children) are
frames without meshes; where each frame hangs, armatures included, is ``hierarchy.py``'s.

Objects that show the same mesh datablock with the same materials and nothing evaluated
on top (no modifiers, no shape keys, or ``apply_modifiers`` off) share ONE model Mesh; the
writer writes it once and references it by name in the other frames.

Winding: the exact inverse of the importer's (``importer/mesh.py`` ``mirrored_meshes``).
Direct3D culls by the winding on screen, after the world matrix, and Blender keeps a
mesh's front side under negative scale, so a mesh in a frame whose world matrix mirrors
(negative determinant) is written with its winding reversed once more than the axis
conversion alone asks for. The determinant is taken of the frame's world as written (the
product of the file matrices, what the importer reads back). Users of one datablock that
disagree on mirroring get one model Mesh each, so each faces the right way in Direct3D.

Global scale goes into the vertex data and the translations, never into a matrix's
rotation part, exactly as the importer applies it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import bpy
import numpy as np

from ..blender import compat
from ..common import axes
from ..common.write_policy import WritePolicy
from ..xfile_core.errors import XFileError
from ..xfile_core.model import Frame, MaterialList, Mesh, Scene
from . import armature, uv_mapping
from . import mesh as mesh_mod
from .custom_data import CustomData, export_encoding, unused_materials
from .hierarchy import GEOMETRY_TYPES, TRANSFORM_TYPES, FramePoser, FrameTree, is_bone, twin_corrections
from .materials import MaterialTable
from .names import NameTable, full_name, name_rule
from .options import ExportOptions
from .realize import Realizer
from .targets import imported_scale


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
    info: Callable[[str], None] = lambda line: None  # what the export chose (ExportResult.infos)
    conv_inv: np.ndarray = field(init=False)
    points: np.ndarray = field(init=False)
    flip: bool = field(init=False)
    frame_names: NameTable = field(init=False)
    mesh_names: NameTable = field(init=False)
    materials: MaterialTable = field(init=False)
    shared: dict[object, Mesh | None] = field(default_factory=dict)
    realizer: Realizer = field(default_factory=Realizer)
    # What the file cannot hold, per kind: (datablock name, count); one warning per kind.
    notes: dict[str, list[tuple[str, int]]] = field(default_factory=dict)
    copies: int = 0
    stats: ExportStats = field(default_factory=ExportStats)
    policy: WritePolicy = field(default_factory=WritePolicy)  # which files image copies may replace

    def __post_init__(self) -> None:
        conv = axes.conversion(self.options.axis_forward, self.options.axis_up)
        self.conv = conv
        self.conv_inv = np.linalg.inv(conv)
        self.scale = float(self.options.global_scale)
        self.points = self.conv_inv * self.scale
        self.flip = axes.flips_winding(conv)
        self.encoding = export_encoding(self.context, self.options.text_encoding)
        self.custom = CustomData(self.context, self.warn)
        self.name_rule = name_rule(self.options.target, self.options.format)
        self.frame_names = NameTable("object", self.warn, self.encoding, self.name_rule)
        self.mesh_names = NameTable("mesh", self.warn, self.encoding, self.name_rule)
        self.materials = MaterialTable(self.x_dir, self.options.path_mode == "COPY", self.warn,
                                       path_mode=self.options.path_mode,
                                       policy=self.policy)
        self.materials.names.encoding = self.encoding
        self.materials.names.rule = self.name_rule

    def note(self, kind: str, name: str, count: int = 1) -> None:
        """Remember one case of ``kind`` (see ``_NOTES``), told once by :meth:`flush_notes`."""
        self.notes.setdefault(kind, []).append((name, count))

    def flush_notes(self) -> None:
        """One warning per kind of loss (one info line per kind of choice), with counts and an example."""
        for kind, cases in self.notes.items():
            total = sum(c for _, c in cases)
            one = len(cases) == 1
            tell = self.info if kind in _INFO_KINDS else self.warn
            tell(_NOTES[kind].format(n=len(cases), total=total, s="" if one else "s",
                                     es="" if one else "es", it="it" if one else "them",
                                     its="its" if one else "their", hold="holds" if one else "hold",
                                     example=cases[0][0]))
        self.notes.clear()

    def file_matrix(self, local: np.ndarray) -> np.ndarray:
        """A Blender local matrix as a file FrameTransformMatrix (row-vector), scale in translation."""
        m = np.array(local, dtype=np.float64)
        m[:3, 3] *= self.scale
        return axes.matrix_from_blender(m, self.conv)


_NOTES = {
    "merged_slots": "{n} mesh{es} {hold} a material in several slots ({total} repeated, e.g. '{example}'): "
                    "each material is listed once per mesh (Assimp rejects a list naming one twice)",
    "shape_mix": "shape keys cannot be written (.x has no morph targets): the current shape-key mix "
                 "is written for {n} object{s}, e.g. '{example}'",
    "shape_basis": "shape keys cannot be written (.x has no morph targets): the basis shape is written "
                   "for {n} object{s} (skinned, or Apply Modifiers off), e.g. '{example}'",
    "clipped": "{total} vertex colours beyond 0..1 are clipped to 0..1 (VertexColors hold 0..1; "
               "other colour attributes keep them) in {n} mesh{es}, e.g. '{example}'",
    "loose": "{total} loose edges (in no face) are not written, .x meshes hold only faces: "
             "{n} mesh{es}, e.g. '{example}'",
    "grease_pencil": "{n} Grease Pencil object{s} not written (.x holds meshes, not strokes; convert "
                     "them to meshes to export them), e.g. '{example}'",
    "grease_pencil_frame": "{n} Grease Pencil object{s} written as an empty frame for the objects parented "
                           "to {it}, {its} strokes not (.x holds meshes; convert them to meshes to export "
                           "them), e.g. '{example}'",
}

# The kinds above that are the export's choice, not a loss: told as info lines.
_INFO_KINDS = {"merged_slots"}


def _warn_scale_change(build: SceneBuild) -> None:
    """Say when a scene imported from .x is written at another size than its file's: the
    Irrlicht / Luanti target writes at Scale 10 (for models made at one Blender unit a node),
    which makes a Luanti model imported as it is ten times its size."""
    imported = imported_scale(build.context.scene)
    if imported is None:
        return
    factor = build.scale * imported  # file -> Blender at import, Blender -> file now
    if abs(factor - 1.0) <= 1e-6:
        return
    line = (f"the scene was imported from .x at Scale {imported:g} and is exported at Scale "
            f"{build.scale:g}: what came from that file is written {factor:g} times its size")
    if build.options.target == "IRRLICHT":
        line += (" (this target's Scale 10 is for models made at 1 Blender unit a node; a Luanti "
                 "model imported at Scale 1 keeps its size exported at Scale 1)")
    build.warn(line)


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
    if options.use_active_collection:
        active = {o.as_pointer() for o in context.view_layer.active_layer_collection.collection.all_objects}
        obs = [o for o in obs if o.as_pointer() in active]
    if options.selection_only:
        obs = [o for o in obs if o.select_get()]
    if options.visible_only:
        obs = [o for o in obs if o.visible_get()]
    types = options.object_types
    return [o for o in obs if (o.type if o.type in OBJECT_TYPES else "OTHER") in types]


# The types Object Types names; every other type is "OTHER" (curves, surfaces, text, metaballs...).
OBJECT_TYPES = {"EMPTY", "CAMERA", "LIGHT", "ARMATURE", "MESH"}


def _exported_set(obs: list[bpy.types.Object]) -> list[bpy.types.Object]:
    keep = {o.as_pointer(): o for o in obs if o.type not in TRANSFORM_TYPES}
    chosen = {o.as_pointer() for o in obs}
    # A camera or light stays as a frame when something exported hangs below it. Each ancestor is
    # walked once: above one already walked, the rest of the chain was seen (deep chains are linear).
    walked: set[int] = set()
    for o in list(keep.values()):
        p = o.parent
        while p is not None and p.as_pointer() not in walked:
            ptr = p.as_pointer()
            walked.add(ptr)
            if ptr in chosen and ptr not in keep:
                keep[ptr] = p
            p = p.parent
    return list(keep.values())


def _has_evaluated_geometry(ob: bpy.types.Object) -> bool:
    """True when the evaluated mesh can differ from ``ob.data`` (modifiers, shape keys)."""
    if ob.type != "MESH" or ob.parent_type == "ARMATURE":  # armature-deform parenting deforms too
        return True
    if any(m.show_viewport for m in ob.modifiers):
        return True
    keys = ob.data.shape_keys
    return keys is not None and len(keys.key_blocks) > 1


def gather_frames(build: SceneBuild, objects: list[bpy.types.Object]) -> Scene:
    """The model Scene of ``objects`` (originals; their evaluated state is read)."""
    for ob in objects:
        if ob.mode == "EDIT":
            ob.update_from_editmode()  # the evaluated depsgraph and ob.data both need the edit
    dg = build.context.evaluated_depsgraph_get()
    kept = {o.as_pointer() for o in _exported_set(objects)}
    for ob in objects:
        if compat.is_grease_pencil(ob):  # strokes have no faces: say so, never drop them quietly
            build.note("grease_pencil_frame" if ob.as_pointer() in kept else "grease_pencil", ob.name)
    _warn_scale_change(build)
    build.realizer.prepare(build.context, dg, objects, build.options.apply_modifiers, build.warn)
    try:
        scene, tree, frames, corrections = _build_tree(build, objects, dg)
    finally:
        build.realizer.clear()
    build.flush_notes()
    baked = build.materials.baked
    if baked:
        n = len(baked)
        build.info(f"the Mapping node of {n} material{'s' if n > 1 else ''} ("
                   + ", ".join(f"'{b}'" for b in baked[:3]) + (", ..." if n > 3 else "")
                   + ") is baked into the written UVs")
    if build.options.export_materials:
        # The file's top-level materials no mesh used are written at the top level again.
        for mat in unused_materials(build.context):
            if mat.as_pointer() not in build.materials.materials:
                scene.materials.append(build.materials.get(mat))
    if build.options.export_animation:
        from . import animation

        animation.gather_animation(build, scene, tree, frames, corrections)
    build.custom.finish(scene)
    return scene


def _build_tree(build: SceneBuild, objects: list[bpy.types.Object], dg) -> tuple:
    """(model Scene, FrameTree, frames by node, twin corrections) of the current state."""
    tree = FrameTree(_exported_set(objects), build.options.export_skin, build.options.deform_bones_only)
    _reserve_names(build, tree)
    corrections = twin_corrections(tree, dg)
    poser = FramePoser(tree, dg, corrections)
    scene = Scene()
    frames: dict[object, Frame] = {}
    count = 0

    def bone_frame_name(arm_ob: bpy.types.Object, name: str) -> str:
        return build.frame_names.name_for(armature.bone_key(arm_ob, name), name)

    def add_mesh(frame: Frame, ob: bpy.types.Object, world: np.ndarray, parent_world: np.ndarray,
                 skinned: bool = True) -> None:
        if ob.type not in GEOMETRY_TYPES:
            return
        patch = build.custom.patch(ob) if ob.type == "MESH" else None
        if patch is not None:  # an unedited tessellated PatchMesh goes back as the patch
            frame.patch_meshes.append(patch)
            return
        arms = armature.skinning_armatures(ob, set(tree.obs)) if tree.skin and skinned else []
        skin = None
        if arms:
            skin = (world, [armature.Rig(a, a.evaluated_get(dg), lambda name, a=a: bone_frame_name(a, name),
                                         lambda name, a=a: poser.world(armature.bone_key(a, name)))
                            for a in arms])
        # parent_world is the parent frame's file-space world: the frame's own is Local · ParentWorld,
        # exactly what the importer computes from the written matrices.
        mirrored = bool(np.linalg.det((frame.matrix @ parent_world)[:3, :3]) < 0)
        mesh = gather_object_mesh(build, ob, ob.evaluated_get(dg), dg, skin, mirrored)
        if mesh is not None:
            frame.meshes.append(mesh)

    def make(key, parent_world: np.ndarray) -> Frame:
        nonlocal count
        local = poser.local(key)
        if isinstance(key, tuple) and not is_bone(key):  # an object shown by a collection instance
            _, ob = tree.instances[key]
            frame = Frame(name=build.frame_names.name_for(key, full_name(ob), quiet=True),
                          matrix=build.file_matrix(local))
            add_mesh(frame, ob, poser.world(key), parent_world, skinned=False)
        elif is_bone(key):
            arm_ob = tree.obs[key[1]]
            frame = Frame(name=bone_frame_name(arm_ob, key[2]), matrix=build.file_matrix(local))
            frame.extras = build.custom.objects(arm_ob.data.bones.get(key[2]), f"bone '{key[2]}'")
            twin = tree.merged.get(key)
            if twin is not None:
                add_mesh(frame, twin, poser.world(key), parent_world)
        else:
            ob = tree.obs[key]
            frame = Frame(name=build.frame_names.name_for(key, full_name(ob)),
                          matrix=build.file_matrix(local))
            frame.extras = build.custom.objects(ob, f"object '{ob.name}'")
            add_mesh(frame, ob, poser.world(key), parent_world)
        frames[key] = frame
        build.stats.frames += 1
        count += 1
        build.progress(count)
        return frame

    # Depth first in file order through a stack, not recursion: hierarchies nest thousands deep.
    stack = [(key, None, np.eye(4)) for _, key in reversed(tree.children.get(None, []))]
    while stack:
        key, parent, parent_world = stack.pop()
        frame = make(key, parent_world)
        (parent.children if parent is not None else scene.frames).append(frame)
        world = frame.matrix @ parent_world
        stack.extend((child, frame, world) for _, child in reversed(tree.children.get(key, [])))
    return scene, tree, frames, corrections


def _reserve_names(build: SceneBuild, tree: FrameTree) -> None:
    """Hold every valid name of the export's frames, meshes and materials before any is given,
    so that a name made safe never takes another datablock's (names.NameTable)."""
    for key in tree.parent:
        if is_bone(key):
            build.frame_names.reserve(key[2])
        elif not isinstance(key, tuple):
            build.frame_names.reserve(full_name(tree.obs[key]))
    obs = list(tree.obs.values()) + [ob for _, ob in tree.instances.values()]
    for ob in obs:
        if ob.type not in GEOMETRY_TYPES:
            continue
        if ob.data is not None:
            build.mesh_names.reserve(full_name(ob.data))
        if build.options.export_materials:
            for mat in _slot_materials(ob):
                if mat is not None:
                    build.materials.names.reserve(full_name(mat))
    if build.options.export_materials:
        for mat in unused_materials(build.context):
            build.materials.names.reserve(full_name(mat))


def _slot_materials(ob: bpy.types.Object) -> tuple:
    return tuple(slot.material for slot in ob.material_slots)


def gather_object_mesh(build: SceneBuild, ob: bpy.types.Object, ob_eval: bpy.types.Object, dg,
                skin: tuple | None = None, mirrored: bool = False) -> Mesh | None:
    """The model Mesh an object shows (shared between objects where it can be), or None.

    ``skin`` = (object world, [armature.Rig of every deforming armature]): the mesh is
    written in its bind shape with SkinWeights instead of deformed.
    ``mirrored``: its frame's world matrix mirrors, so the winding is reversed once more.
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
        key: object = ("object", ob.as_pointer(), mirrored)
    else:
        key = ("data", ob.data.as_pointer(), tuple(m.as_pointer() if m else 0 for m in slots), mirrored)
    if key in build.shared:
        shared = build.shared[key]
        if shared is None or opts.instance_meshes:
            if shared is not None:
                # D3DX and our importer read {Name} references; Assimp cannot
                # (docs/format.md#mesh-references-in-frames).
                build.warn("meshes shown by several objects are written once and referenced; "
                           "Assimp-based tools cannot read that: turn off Instance Meshes for them")
            return shared
        return _copy(build, shared, key)
    keys = ob.data.shape_keys if ob.type == "MESH" else None
    if keys is not None and len(keys.key_blocks) > 1:
        build.note("shape_mix" if evaluated and skin is None else "shape_basis", ob.name)
    # x_name: the full name of a datablock whose name Blender cut at 63 bytes on import.
    name_src = full_name(ob.data) if ob.data is not None else ob.name
    if ob.type == "MESH" and not evaluated:
        me = ob.data
        mesh = _convert(build, me, key, name_src, slots, ob.name, mirrored)
        if mesh is not None and skin is not None:
            _skin(build, mesh, ob, me, skin)
    else:
        # The bind shape of a skinned mesh in edit mode: the original object, no modifiers.
        # Curves, text and metaballs only have geometry once evaluated, so they always are.
        source = ob_eval if (opts.apply_modifiers or ob.type != "MESH") and skin is None else ob
        realized = build.realizer.source(ob) if source is ob_eval else None
        if realized is not None:  # Geometry Nodes instances, made real (realize.py)
            source = realized.evaluated_get(dg)
        me = source.to_mesh(preserve_all_data_layers=True, depsgraph=dg)
        if realized is not None and opts.export_materials and len(me.materials):
            slots = tuple(me.materials)  # the instances' materials, merged by Realize Instances
        try:
            mesh = _convert(build, me, key, name_src, slots, ob.name, mirrored)
            if mesh is not None and skin is not None:
                _skin(build, mesh, ob, me, skin)
        finally:
            source.to_mesh_clear()
    if mesh is not None and ob.type == "MESH":
        mesh.extras = build.custom.objects(ob.data, f"mesh '{ob.data.name}'")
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
    world, rigs = skin
    armature.gather_skin(mesh, ob, me, rigs, world, build.file_matrix, build.warn,
                      build.options.max_bone_weights)


def _convert(build: SceneBuild, me: bpy.types.Mesh, key: object, name: str, slots: tuple,
             ob_name: str, mirrored: bool = False) -> Mesh | None:
    opts = build.options
    if me is None or len(me.polygons) == 0:
        build.warn(f"object '{ob_name}': its mesh has no faces; written as a frame without a mesh")
        return None
    arrays = mesh_mod.read_arrays(me, opts.triangulate, opts.export_normals, opts.export_uvs,
                                  opts.export_colors)
    if slots and arrays.uv_layers:
        _bake_uv_mappings(build, me, arrays, slots)
    if arrays.repaired_normals:
        build.warn(f"mesh '{me.name}': Blender gave {arrays.repaired_normals} normals that are not "
                   "finite numbers; the faces' normals are written for them")
    loose = mesh_mod.loose_edge_count(me)
    if loose:
        build.note("loose", ob_name, loose)
    if arrays.colors is not None:
        outside = int(np.count_nonzero(((arrays.colors < 0.0) | (arrays.colors > 1.0)).any(axis=1)))
        if outside:
            build.note("clipped", ob_name, outside)
    # The datablock's other mirroring gets its own mesh: renamed quietly, like copies.
    twin = isinstance(key, tuple) and (*key[:-1], not mirrored) in build.shared
    mesh = mesh_mod.gather_mesh(arrays, build.mesh_names.name_for(key, name, quiet=twin), build.points,
                               build.flip != mirrored)
    if slots:
        mats = [build.materials.get(m) for m in slots]
        for bmat, mat in zip(slots, mats, strict=True):
            if bmat is not None and not mat.extras:
                mat.extras = build.custom.objects(bmat, f"material '{bmat.name}'")
        per_face = mesh_mod.face_materials(arrays, len(mats))
        mats, per_face, repeated = _distinct_materials(mats, per_face)
        if repeated:
            build.note("merged_slots", ob_name, repeated)
        mesh.material_list = MaterialList(len(mats), per_face, mats)
    build.stats.meshes += 1
    build.stats.vertices += len(mesh.positions)
    build.stats.faces += len(mesh.faces)
    return mesh


def _distinct_materials(mats: list, per_face: np.ndarray) -> tuple[list, np.ndarray, int]:
    """Each material once in a mesh's list, the faces of a repeated slot on its first entry; and
    how many slots were repeats. Two slots holding one material draw alike in every reader, and
    Assimp fails its validation on a list that names one material twice (inline or referenced)."""
    entry: dict[int, int] = {}
    distinct: list = []
    remap = np.empty(len(mats), dtype=per_face.dtype)
    for i, mat in enumerate(mats):
        j = entry.setdefault(id(mat), len(distinct))
        if j == len(distinct):
            distinct.append(mat)
        remap[i] = j
    repeated = len(mats) - len(distinct)
    return (distinct, remap[per_face], repeated) if repeated else (mats, per_face, 0)


def _bake_uv_mappings(build: SceneBuild, me: bpy.types.Mesh, arrays, slots: tuple) -> None:
    """The slots' Mapping nodes (uv_mapping.py) baked into the UV map written as
    MeshTextureCoords, for the corners of each slot's faces."""
    transforms = {k: t for k, t in ((k, build.materials.uv_transform(m)) for k, m in enumerate(slots))
                  if t is not None}
    main = mesh_mod.main_uv_set([name for name, _ in arrays.uv_layers])
    if not transforms or main is None:
        return
    sizes = np.empty(len(me.polygons), dtype=np.int32)
    me.polygons.foreach_get("loop_total", sizes)
    per_face = (np.zeros(len(sizes), dtype=np.int64) if arrays.material_index is None
                else np.clip(arrays.material_index.astype(np.int64), 0, len(slots) - 1))
    name, uv = arrays.uv_layers[main]
    baked, leaves = uv_mapping.bake(uv, dict(arrays.uv_layers), np.repeat(per_face, sizes), transforms)
    arrays.uv_layers[main] = (name, baked)
    if leaves:
        build.warn(f"mesh '{me.name}': the baked Mapping takes UVs outside 0..1 on an image set to Clip or "
                   "Extend; engines repeat the texture there (Direct3D's default wrap)")
