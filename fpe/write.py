# SPDX-License-Identifier: GPL-3.0-or-later
"""Write an imported FPS Creator entity (``.fpe``) back beside the exported model (an option).

The importer kept the entity's bytes on its root objects (``x_fpe_source``, see
``importer/fpe.py``). Each entity among the exported objects is written as
``<entity name>.fpe`` beside the `.x` file with every line it had; only these values change:

- ``model``: the exported file's name;
- ``textured``: the file name of the skin image now on the entity's materials, when the
  user gave it another image (a ``.dds`` found for the named ``.tga`` keeps the name);
- ``animN``: the range of the NLA strip of that name, when the user moved it;
- any field of the ``x_fpe`` custom property the user changed or added.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import bpy
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper

from ..common import contract
from ..common.timebase import clip_range
from .entity import Entity, parse_entity, render


def entity_roots(objects: list[bpy.types.Object]) -> list[bpy.types.Object]:
    """The objects carrying an imported entity, once per entity file, in the given order."""
    out, seen = [], set()
    for ob in objects:
        data = ob.get(contract.FPE_SOURCE)
        if not isinstance(data, bytes):
            continue
        key = (ob.get(contract.FPE_PATH, ""), data)
        if key not in seen:
            seen.add(key)
            out.append(ob)
    return out


def _descendants(ob: bpy.types.Object) -> list[bpy.types.Object]:
    return [ob, *ob.children_recursive]


def entity_changes(ent: Entity, root: bpy.types.Object, model_name: str) -> dict[str, str]:
    """What the scene changed in the entity: key -> the value to write."""
    changes = {"model": model_name}
    skin = ent.get("textured")
    for ob in _descendants(root):
        for slot in getattr(ob, "material_slots", ()):
            mat = slot.material
            if mat is None or not mat.get(contract.FPE_TEXTURED) or not mat.node_tree:
                continue
            tex = PrincipledBSDFWrapper(mat, is_readonly=True).base_color_texture
            image = tex.image if tex is not None and tex.node_image is not None else None
            raw = image.filepath_raw or image.filepath if image is not None else ""
            if raw and skin:
                new = os.path.basename(bpy.path.abspath(raw).replace("\\", "/"))
                if _stem(new) != _stem(skin):
                    changes["textured"] = new
            break
        if "textured" in changes:
            break
    strips = {}
    for ob in _descendants(root):
        ad = ob.animation_data
        for track in ad.nla_tracks if ad is not None else ():
            for s in track.strips:
                strips.setdefault(s.name.lower(), s)
    for key, start, end in ent.clips():
        s = strips.get(key.lower())
        if s is None:
            continue
        now = (round(s.action_frame_start), round(s.action_frame_end))
        if now != clip_range(start, end):  # the range the importer gave the strip: unchanged
            changes[key] = f"{now[0]},{now[1]}"
    kept = root.get(contract.FPE)
    if hasattr(kept, "to_dict"):
        for key, value in kept.to_dict().items():
            if ent.get(key) != str(value):
                changes[key] = str(value)
    return changes


def _stem(name: str) -> str:
    return os.path.splitext(name.replace("\\", "/").rsplit("/", 1)[-1])[0].lower()


def write_entities(objects: list[bpy.types.Object], x_path: str, warn: Callable[[str], None]) -> list[str]:
    """Write the ``.fpe`` of every entity among ``objects`` beside ``x_path``; the paths written."""
    from ..xfile_core.errors import XFileError
    from ..xfile_core.writer import write_atomically

    roots = entity_roots(objects)
    if not roots:
        warn("no exported object came from an FPS Creator entity (.fpe); no .fpe written")
        return []
    folder, model_name = os.path.dirname(x_path), os.path.basename(x_path)
    written = []
    for root in roots:
        source = bytes(root[contract.FPE_SOURCE])
        ent = parse_entity(source, str(root.get(contract.FPE_PATH, "")) or root.name)
        target = os.path.join(folder, (ent.name or root.name) + ".fpe")
        if target in written:
            warn(f"two exported entities are named '{ent.name}'; only the first .fpe is written")
            continue
        try:
            write_atomically(target, [render(ent, entity_changes(ent, root, model_name))])
        except (OSError, XFileError) as exc:
            warn(f"could not write the entity '{target}': {exc}")
            continue
        written.append(target)
    return written
