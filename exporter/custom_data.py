# SPDX-License-Identifier: GPL-3.0-or-later
"""Write back what the importer kept on datablocks (``importer/custom_data.py``).

``x_data`` texts become the data objects of their Frame, Mesh, Material or the file's top
level again, with the templates they declare; the scene's ``x_templates`` keeps the
file's declarations in their order, its ``x_materials`` the top-level materials no mesh
used. ``x_raw_name`` gives an unchanged name its bytes back, and ``x_patch`` turns an
unedited tessellated patch back into its PatchMesh.
"""

from __future__ import annotations

from collections.abc import Callable

import bpy

from ..blender.fingerprints import mesh_fingerprint
from ..common import contract
from ..common.kept_text import read_text_form
from ..xfile_core import strings
from ..xfile_core.decode import decode_document
from ..xfile_core.errors import XFileError
from ..xfile_core.model import PatchMesh, Scene
from ..xfile_core.templates import Template, same_declaration
from ..xfile_core.tree import DataObject


def export_encoding(context, requested: str) -> str:
    """The encoding for new text: the one asked for, or (auto) the imported file's."""
    requested = strings.normalize(requested)
    if requested != "auto":
        return requested
    scene = getattr(context, "scene", None)
    kept = scene.get(contract.ENCODING) if scene is not None else None
    try:
        return strings.normalize(kept) if isinstance(kept, str) and kept else "utf-8"
    except XFileError:
        return "utf-8"


def unused_materials(context) -> list[bpy.types.Material]:
    """The imported files' top-level materials that no mesh used (``x_materials`` on the scene)."""
    scene = getattr(context, "scene", None)
    kept = scene.get(contract.MATERIALS) if scene is not None else None
    try:
        return [m for m in kept or () if isinstance(m, bpy.types.Material)]
    except TypeError:  # a user put something else there
        return []


def file_name(id_block, name: str) -> str:
    """``name`` with the bytes the file had for it, when the importer kept them and it is unchanged."""
    raw_hex = id_block.get(contract.RAW_NAME) if id_block is not None else None
    if not isinstance(raw_hex, str):
        return name
    try:
        raw = bytes.fromhex(raw_hex)
    except ValueError:
        return name
    for enc in ("utf-8", "shift-jis", "windows-1252"):
        try:
            text = strings.decode_bytes(raw, enc)
        except XFileError:
            continue
        if text == name:
            return strings.XString(name, raw, enc)
    return name


class CustomData:
    """Reads the kept objects of each datablock once, and gathers the templates they need."""

    def __init__(self, context, warn: Callable[[str], None]) -> None:
        self.warn = warn
        self.templates: dict[str, Template] = {}
        self.context = context
        scene = getattr(context, "scene", None)
        if scene is not None:
            self._parse(scene.get(contract.TEMPLATES), "the scene's x_templates")

    def _parse(self, text, label: str):
        try:
            doc = read_text_form(text, label)  # its strings: written in the export's encoding
        except XFileError as exc:
            self.warn(f"{label}: the custom property is not .x text ({exc}); not written")
            return None
        if doc is None:
            return None
        for t in doc.templates:
            known = self.templates.get(t.name.lower())
            if known is not None and not same_declaration(known, t):
                # Two imported files with one template name for different data: one file's
                # objects cannot be written with the other's declaration.
                self.warn(f"{label}: template '{t.name}' is declared differently in other custom data "
                          "of this scene; these objects are not written")
                return None
        for t in doc.templates:
            self.templates.setdefault(t.name.lower(), t)
        return doc

    def objects(self, holder, label: str) -> list[DataObject]:
        """The data objects kept in ``holder``'s ``x_data`` (an ID, a bone, or None)."""
        if holder is None:
            return []
        return self.objects_in(holder.get(contract.DATA), f"{contract.DATA} of {label}")

    def objects_in(self, text, label: str) -> list[DataObject]:
        """The data objects of one kept ``.x`` text (none when ``text`` is not a string)."""
        doc = self._parse(text, label)
        return list(doc.objects) if doc is not None else []

    def animation_objects(self, actions: list) -> tuple[list[DataObject], dict[str, list[DataObject]]]:
        """What the importer kept of an AnimationSet on its actions: the set's own custom
        objects, and each Animation's by the frame it animates."""
        own = next((a for a in actions if isinstance(a.get(contract.DATA), str)), None)
        set_objects = self.objects(own, f"action '{own.name}'") if own is not None else []
        per_target: dict[str, list[DataObject]] = {}
        for act in actions:
            kept = act.get(contract.ANIMATION_DATA)
            if not hasattr(kept, "items"):
                continue
            for target, text in kept.items():
                if target not in per_target:
                    per_target[target] = self.objects_in(
                        text, f"{contract.ANIMATION_DATA}[{target!r}] of action '{act.name}'")
        return set_objects, per_target

    def patch(self, ob: bpy.types.Object) -> PatchMesh | None:
        """The PatchMesh an object's mesh was tessellated from, while its vertices are unedited."""
        me = ob.data if ob.type == "MESH" else None
        text = me.get(contract.PATCH) if me is not None else None
        if not isinstance(text, str):
            return None
        if me.get(contract.PATCH_CHECK) != mesh_fingerprint(me):
            self.warn(f"mesh '{me.name}' was a PatchMesh and has been edited: written as a mesh")
            return None
        doc = self._parse(text, f"mesh '{me.name}' {contract.PATCH}")
        try:
            patches = decode_document(doc).patch_meshes if doc is not None else []
        except XFileError as exc:
            self.warn(f"mesh '{me.name}': {contract.PATCH} does not hold a readable PatchMesh ({exc}); "
                      "written as a mesh")
            return None
        return patches[0] if len(patches) == 1 else None

    def finish(self, scene: Scene) -> None:
        """Top-level objects and every gathered template declaration into the model."""
        bscene = getattr(self.context, "scene", None)
        top = self.objects(bscene, "the scene")
        leading = bscene.get(contract.DATA_LEADING, 0) if top else 0
        scene.leading_extras = min(leading, len(top)) if isinstance(leading, int) else 0
        scene.extras.extend(top)
        known = {t.name.lower() for t in scene.templates}
        scene.templates.extend(t for k, t in self.templates.items() if k not in known)
