# SPDX-License-Identifier: GPL-3.0-or-later
"""Keep on the Blender datablocks what the import does not turn into Blender data.

- ``x_data`` (a string custom property, shown under Custom Properties): the data objects a
  Frame, Mesh or Material holds that the importer has no Blender counterpart for
  (KeyValuePair, ObjectMatrixComment, FS10Material, AnimLinkName, ...), as a small text
  ``.x`` file with the declarations of the templates they use. It sits on the frame's object
  (or its bone, for frames that became bones), the mesh, the material, and the scene for
  top-level objects. The exporter writes those objects back at the same place.
- ``x_templates`` on the scene: the file's own template declarations, in file order;
  ``x_materials`` the top-level Materials no mesh uses (the materials themselves, in file order).
- ``x_raw_name``: the bytes (hex) of a name that was not ASCII, so an unchanged name is
  written back exactly; ``x_encoding`` on the scene: how the file's text was decoded.
- ``x_patch`` on a mesh tessellated from a PatchMesh: the patch itself, and ``x_patch_check``
  a fingerprint of the tessellated vertices, so an unedited patch is written back as one.
"""

from __future__ import annotations

import bpy

from ..blender import fingerprints
from ..common import contract, kept_text
from ..common.contract import target_key
from ..xfile_core.encode import Encoder
from ..xfile_core.errors import XFileError
from ..xfile_core.model import Mesh, PatchMesh, Scene
from ..xfile_core.templates import Template, same_declaration
from ..xfile_core.tree import DataObject, Document
from .build import ImportBuild


def _raw_name(idb, name) -> None:
    raw = getattr(name, "raw", None)
    if isinstance(raw, bytes):
        idb[contract.RAW_NAME] = raw.hex()


def _keep(build: ImportBuild, holder, key: str, objects: list[DataObject], templates: list[Template],
          label: str, **kw) -> bool:
    """``holder[key]`` = the text form of ``objects``; True when kept. A warning (not a failed
    import) when the text encoding cannot hold them (a string with '"', a NaN read from a
    binary file) or the objects do not fit their declarations."""
    try:
        holder[key] = kept_text.text_form(objects, templates, **kw)
    except (XFileError, ValueError, TypeError) as exc:
        build.warn(f"{label}: its custom data cannot be kept as text ({exc}); it is not kept")
        return False
    return True


def keep_set_data(build: ImportBuild, act: bpy.types.Action, objects: list[DataObject],
                  set_name: str) -> None:
    """The AnimationSet's own custom objects, on the action made from it."""
    if objects:
        _keep(build, act, contract.DATA, objects, list(build.scene.templates), f"AnimationSet '{set_name}'")


def keep_animation_data(build: ImportBuild, act: bpy.types.Action, by_target: dict[str, list[DataObject]],
                        set_name: str) -> None:
    """Each Animation's custom objects, on the action, by the name of the frame it animates
    (an action can hold several IDs' slots, so the entries of later tracks are added)."""
    if not by_target:
        return
    earlier = act.get(contract.ANIMATION_DATA)
    kept = dict(earlier.items()) if hasattr(earlier, "items") else {}
    templates = list(build.scene.templates)
    for target, objects in by_target.items():
        _keep(build, kept, target_key(target), objects, templates,
              f"AnimationSet '{set_name}', animation of '{target}'")
    if kept:
        act[contract.ANIMATION_DATA] = kept


def store(build: ImportBuild, patch_sources: dict[int, PatchMesh]) -> None:
    """Put the custom objects, raw names and patches of ``build.scene`` on its datablocks."""
    scene: Scene = build.scene
    templates = list(scene.templates)
    bones = {}
    for res in build.armatures:
        for frame_id, bone_name in res.bone_names.items():
            bone = res.object.data.bones.get(bone_name)
            if bone is not None:
                bones[frame_id] = bone
    lost = 0
    for frame, _ in scene.all_frames():
        holder = build.frame_objects.get(id(frame)) or bones.get(id(frame))
        if holder is None:
            lost += len(frame.extras)
            continue
        if frame.extras:
            _keep(build, holder, contract.DATA, frame.extras, templates, f"frame {frame.name!r}")
        if isinstance(holder, bpy.types.Object):
            _raw_name(holder, frame.name)
    for mesh in scene.all_meshes():
        me = build.mesh_data.get(id(mesh))
        if me is None:
            continue
        _raw_name(me, mesh.name)
        if mesh.extras:
            _keep(build, me, contract.DATA, mesh.extras, templates, f"mesh {mesh.name!r}")
        patch = patch_sources.get(id(mesh))
        if patch is not None:
            _keep(build, me, contract.PATCH, [Encoder(Scene()).patch_mesh(patch)], templates,
                  f"patch {patch.name!r}")
            me[contract.PATCH_CHECK] = fingerprints.mesh_fingerprint(me)
    if lost:  # the hierarchy pass keeps every frame with custom objects: a bug if this happens
        build.warn(f"{lost} custom data objects sit in frames that got no object; they are not kept")
    materials = _materials(scene)
    for mat_id, bmat in build.materials.items():
        mat = materials.get(mat_id)
        if mat is None:
            continue
        _raw_name(bmat, mat.name)
        if mat.extras:
            _keep(build, bmat, contract.DATA, mat.extras, templates, f"material {mat.name!r}")
    bscene = getattr(build.context, "scene", None)
    if bscene is not None:
        _store_top_level(build, bscene, scene, templates)


def _kept_document(build: ImportBuild, holder, key: str) -> Document | None:
    """What an earlier import left in ``holder[key]``, read back (None when there is none)."""
    try:
        return kept_text.read_text_form(holder.get(key), key)
    except XFileError as exc:
        build.warn(f"the scene's {key} is not .x text ({exc}); replaced by this file's")
        return None


def _store_top_level(build: ImportBuild, bscene, scene: Scene, templates: list[Template]) -> None:
    """The file's top-level custom objects and template declarations on the Blender scene,
    after those an earlier import into the same scene left there (the export writes the
    scene, so both files' objects belong in it): leading objects with the leading ones,
    the others after them."""
    kept_templates = _kept_document(build, bscene, contract.TEMPLATES)
    clash = _clash(kept_templates.templates if kept_templates is not None else [], templates)
    if scene.extras:
        earlier = _kept_document(build, bscene, contract.DATA)
        clash = clash or (earlier is not None and _clash(earlier.templates, templates))
        if clash:
            build.warn(f"the file's top-level custom data is not kept: it declares template '{clash}' "
                       "differently from a file imported into this scene before")
        else:
            objects, lead = list(scene.extras), scene.leading_extras
            decls = list(templates)
            if earlier is not None:
                before = max(0, min(int(bscene.get(contract.DATA_LEADING, 0) or 0), len(earlier.objects)))
                objects = (earlier.objects[:before] + objects[:lead] + earlier.objects[before:]
                           + objects[lead:])
                lead += before
                decls = list(earlier.templates) + _new_templates(decls, earlier.templates)
            if _keep(build, bscene, contract.DATA, objects, decls, "the file's top level"):
                bscene[contract.DATA_LEADING] = lead
    if any(t.name.lower() not in kept_text.STANDARD_NAMES for t in templates):
        # The earlier declarations first: on a clash they stay (the data kept with them needs them).
        earlier_decls = list(kept_templates.templates) if kept_templates is not None else []
        decls = earlier_decls + _new_templates(templates, earlier_decls)
        _keep(build, bscene, contract.TEMPLATES, [], decls, "the file's templates", declare_all=True)
    if not bscene.get(contract.IMPORT_SCALE):
        bscene[contract.IMPORT_SCALE] = float(build.options.global_scale)  # export compares its own
    if scene.encoding and not bscene.get(contract.ENCODING):
        bscene[contract.ENCODING] = scene.encoding  # the first file's: new names are written in it
    if build.unused_materials:
        earlier = [m for m in (bscene.get(contract.MATERIALS) or []) if isinstance(m, bpy.types.Material)]
        bscene[contract.MATERIALS] = earlier + [m for m in build.unused_materials if m not in earlier]


def _clash(earlier: list[Template], templates: list[Template]) -> str:
    """The name of a custom template ``templates`` declares otherwise than ``earlier``, or ''."""
    before = {t.name.lower(): t for t in earlier if t.name.lower() not in kept_text.STANDARD_NAMES}
    for t in templates:
        old = before.get(t.name.lower())
        if old is not None and not same_declaration(old, t):
            return t.name
    return ""


def _new_templates(candidates: list[Template], known: list[Template]) -> list[Template]:
    """``candidates`` whose names are not in ``known`` nor earlier in ``candidates``."""
    seen = {t.name.lower() for t in known}
    out = []
    for t in candidates:
        if t.name.lower() not in seen:
            seen.add(t.name.lower())
            out.append(t)
    return out


def _materials(scene: Scene) -> dict:
    out = {id(m): m for m in scene.materials}
    for mesh in scene.all_meshes():
        if mesh.material_list is not None:
            for m in mesh.material_list.materials:
                out.setdefault(id(m), m)
    return out


def add_patch_meshes(scene: Scene, level: int, warn) -> tuple[dict[int, PatchMesh], list]:
    """Tessellate every PatchMesh into a Mesh where it sits (frames, top level).

    Returns {id(mesh): patch} and an undo list for :func:`restore`: the model is the caller's."""
    from .patches import tessellate

    sources: dict[int, PatchMesh] = {}
    undo: list = []
    owners = [(f, f.meshes) for f, _ in scene.all_frames()] + [(scene, scene.meshes)]
    for owner, meshes in owners:
        if not owner.patch_meshes:
            continue
        undo.append((owner, list(meshes), list(owner.patch_meshes)))
        for patch in owner.patch_meshes:
            mesh: Mesh | None = tessellate(patch, level, warn)
            if mesh is not None:
                meshes.append(mesh)
                sources[id(mesh)] = patch
        owner.patch_meshes = []
    return sources, undo


def restore(undo: list) -> None:
    """Put the model's meshes and patch meshes back as they were before :func:`add_patch_meshes`."""
    for owner, meshes, patches in undo:
        target = owner.meshes
        target[:] = meshes
        owner.patch_meshes = patches
