# SPDX-License-Identifier: GPL-3.0-or-later
"""FPS Creator / GameGuru entity files (``.fpe``): the model as the game shows it.

An ``.fpe`` is text: ``;`` comments and ``key = value`` lines. What the game shows is the
entity, so ``import_fpe`` imports the model ``model = AI.X`` names (looked up beside the
``.fpe`` like a texture: case-insensitive, either slash, path tails) and then:

- ``textured = ai_3_D2.tga``: that image (found by the texture lookup, which also takes
  ``ai_3_D2.dds`` when the ``.tga`` is missing) becomes the base colour of every material of
  the model, as the engine skins it;
- ``anim0 = 190,209`` ...: each clip range becomes a muted NLA strip named after its entry
  (``anim0``) over the model's action, at the action's own frames (strips that overlap go to
  further tracks); key times are read as frame numbers, as FPS Creator writes them; a range
  past Blender's frame limit is clamped to it, with a warning;
- the objects go into a collection named after the entity (the ``.fpe`` file name), so two
  entities sharing one model stay apart;
- every other field (``effect``, ``scale``, ``desc``...) is kept on the imported root objects
  in the custom property ``x_fpe`` (a group of strings), and the file's bytes in
  ``x_fpe_source`` (with its path in ``x_fpe_path``), so the exporter can write the ``.fpe``
  back with every field (``exporter/fpe.py``; the text itself is ``fpe_file``).
"""

from __future__ import annotations

import dataclasses
import os

import bpy
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper

from ..blender import compat
from ..common import contract, texture_search
from ..common.timebase import MAX_FRAME, clip_range
from ..importer import textures
from ..importer.build import ImportBuild
from ..importer.options import ImportOptions
from ..xfile_core import XFileError
from ..xfile_core.model import Scene
from . import build_maps as material_maps
from . import maps as fpe_maps
from .entity import Entity, parse_entity


def read_entity(path: str) -> Entity:
    """Read and parse an ``.fpe`` file (OSError when it cannot be read)."""
    with open(path, "rb") as fh:
        return parse_entity(fh.read(), os.fspath(path))


def import_fpe(context, filepath: str, options: ImportOptions | None = None, progress=None):
    """Import the entity ``filepath``: its model, skin, clips and fields. Returns an ImportResult.

    XFileError when the entity names no model or its model is not found (or is a bad file).
    """
    from ..importer.run import import_file, remove_new, snapshot

    options = options or ImportOptions()
    filepath = os.path.abspath(os.fspath(filepath))
    ent = read_entity(filepath)
    model = ent.get("model")
    if not model:
        raise XFileError("the entity names no model (a line 'model = NAME.X' is expected)", source=filepath)
    found = find_model(filepath, model)
    # FPS Creator writes key times as frame numbers, and the clip ranges count those frames.
    options = dataclasses.replace(options, time_base="FRAMES")
    before = snapshot()
    result = import_file(context, found, options, progress=progress)
    build = ImportBuild(context=context, scene=Scene(), options=options, filepath=filepath)
    try:
        finder = _texture_finder(build, ent, os.path.dirname(found))
        cache = textures.TextureCache()
        materials = _materials(result.objects)
        skin = _apply_skin(build, ent, materials, finder, cache)
        maps = _apply_maps(build, ent, materials, finder, cache)
        textures.report_outside(build, finder, cache)
        clips = _add_clips(build, ent, result.objects)
        _collect(context, ent, result.objects)
        _keep_fields(ent, result.objects)
        build.info(f"entity '{ent.name}': model {os.path.basename(found)}"
                   + (f", skin {os.path.basename(skin)}" if skin else "")
                   + (f", maps: {', '.join(maps)}" if maps else "")
                   + (f", {clips} clip ranges as NLA strips" if clips else ""))
    except BaseException:
        remove_new(build, before)  # the entity comes in whole or not at all
        raise
    for w in build.warnings:
        if w not in result.warnings:
            result.warnings.append(w)
    result.infos.extend(i for i in build.infos if i not in result.infos)
    return result


def find_model(fpe_path: str, model: str) -> str:
    """The `.x` file ``model`` names beside the entity (XFileError when there is none).

    GameGuru entities may name the ``.dbo`` it converted the model into; the ``.x`` of the
    same name beside it is the model then (this add-on cannot read ``.dbo``).
    """
    finder = texture_search.TextureFinder(os.path.dirname(fpe_path))
    stem, ext = os.path.splitext(model)
    names = [model] if ext.lower() == ".x" else [stem + ".x", model]
    for name in names:
        found = finder.find(name, texture_search.name_variants(name), substitute=False)
        if found is not None and found.path.lower().endswith(".x"):
            return found.path
    if ext.lower() == ".dbo":
        raise XFileError(f"the model '{model}' is a DarkBASIC object (.dbo), which cannot be imported, and "
                         f"there is no '{stem}.x' beside the entity", source=fpe_path)
    raise XFileError(f"the model '{model}' the entity names was not found (looked in "
                     f"{finder.where_looked(substitute=False)})", source=fpe_path)


def _roots(objects: list[bpy.types.Object]) -> list[bpy.types.Object]:
    ids = {ob.as_pointer() for ob in objects}
    return [ob for ob in objects if ob.parent is None or ob.parent.as_pointer() not in ids]


def _texture_finder(build: ImportBuild, ent: Entity, model_dir: str) -> texture_search.TextureFinder:
    """Textures an entity names are looked up beside it, then beside its model."""
    from ..importer.materials import split_folders

    here = os.path.dirname(ent.path)
    extra = (model_dir,) if os.path.normcase(model_dir) != os.path.normcase(here) else ()
    return texture_search.TextureFinder(here, extra + split_folders(build.options.texture_folders))


def _materials(objects: list[bpy.types.Object]) -> list[bpy.types.Material]:
    """The model's materials, each once, in the order of its objects' slots (the index an
    entity's per-material fields count by)."""
    out: list[bpy.types.Material] = []
    seen: set[int] = set()
    for ob in objects:
        for slot in getattr(ob, "material_slots", ()):
            mat = slot.material
            if mat is not None and mat.as_pointer() not in seen:
                seen.add(mat.as_pointer())
                if not mat.node_tree:
                    mat.use_nodes = True
                out.append(mat)
    return out


def _load(build: ImportBuild, finder: texture_search.TextureFinder, cache: textures.TextureCache,
          name: str) -> bpy.types.Image | None:
    """The image ``name`` finds (another extension standing in), or None: missing or no image."""
    if finder.find(name, texture_search.name_variants(name)) is None:
        return None
    image = textures.load_image(build, finder, cache, name, quiet=True)
    return None if cache.is_placeholder(image) else image


def _apply_skin(build: ImportBuild, ent: Entity, materials: list[bpy.types.Material],
                finder: texture_search.TextureFinder, cache: textures.TextureCache) -> str | None:
    """The ``textured`` image on the base colour of every material of the model; its file, or
    None when the entity names none or it is missing or no image (the model's textures stay)."""
    skin = ent.get("textured")
    if not skin:
        return None
    if finder.find(skin, texture_search.name_variants(skin)) is None:
        build.warn(f"entity '{ent.name}': its skin '{skin}' was not found (looked in "
                   f"{finder.where_looked()}); the model's own textures are kept")
        return None
    image = textures.load_image(build, finder, cache, skin)
    if cache.is_placeholder(image):  # found, but not an image: load_image said so
        return None
    for mat in materials:
        PrincipledBSDFWrapper(mat, is_readonly=False).base_color_texture.image = image
        mat[contract.FPE_TEXTURED] = skin
    return bpy.path.abspath(image.filepath)


# The inputs a map a field names drives, as kinds a guessed map must then leave alone: a
# packed surface map gives roughness (what gloss would) and metalness.
_FILLS = {fpe_maps.SURFACE: (fpe_maps.SURFACE, fpe_maps.GLOSS, fpe_maps.METALLIC)}


def _apply_maps(build: ImportBuild, ent: Entity, materials: list[bpy.types.Material],
                finder: texture_search.TextureFinder, cache: textures.TextureCache) -> list[str]:
    """The other maps of the entity (:mod:`..fpe_maps`) on its materials; one "kind file"
    entry for each map found. A map a field names and that is missing is a warning; a map
    only a naming rule suggests is looked for quietly, as the engines do, and never takes
    the place of one a field gave that material."""
    skin = ent.get("textured")
    refs = fpe_maps.named_maps(ent) + fpe_maps.derived_maps(skin or "", ent.get("effect"))
    filled: set[tuple[str, int]] = set()  # (kind, material index) a field gave
    found: list[str] = []
    for ref in refs:
        if ref.kind == fpe_maps.BASE_COLOR and skin:
            continue  # GameGuru reads per-material base colours only when 'textured' is blank
        if ref.material is None:
            targets = [(i, m) for i, m in enumerate(materials) if (ref.kind, i) not in filled]
        else:
            targets = [(ref.material, materials[ref.material])] if ref.material < len(materials) else []
        if not targets:
            if not ref.derived:
                what = ("the model has no materials" if ref.material is None else
                        f"it is for material index {ref.material} (from 0), and the model has "
                        f"{len(materials)} material{'s' if len(materials) != 1 else ''}")
                build.warn(f"entity '{ent.name}': {ref.source} not used: {what}")
            continue
        image = next((img for img in (_load(build, finder, cache, n) for n in ref.names) if img), None)
        if image is None:
            if not ref.derived:
                build.warn(f"entity '{ent.name}': {ref.source} = '{ref.names[0]}' was not found (looked in "
                           f"{finder.where_looked()}); not used")
            continue
        wired = 0
        for index, mat in targets:
            if material_maps.wire(mat, ref.kind, image) is None:
                build.warn(f"entity '{ent.name}': material '{mat.name}' has no Principled BSDF linked to "
                           f"its Material Output; its {fpe_maps.LABELS[ref.kind]} map is not added")
                continue
            wired += 1
            if not ref.derived:
                filled.update((kind, index) for kind in _FILLS.get(ref.kind, (ref.kind,)))
        if wired:
            what = f"{fpe_maps.LABELS[ref.kind]} {os.path.basename(bpy.path.abspath(image.filepath))}"
            found.append(what + (f" ({ref.source})" if ref.derived else ""))
    return found


def _add_clips(build: ImportBuild, ent: Entity, objects: list[bpy.types.Object]) -> int:
    """Each clip range as a muted NLA strip named after its entry over each animated object's
    action; the number of clip ranges brought in."""
    clips = ent.clips()
    if not clips:
        return 0
    animated = [ob for ob in objects if ob.animation_data and ob.animation_data.action is not None]
    if not animated:
        build.warn(f"entity '{ent.name}': {len(clips)} clip ranges, but its model has no animation")
        return 0
    # A strip needs some length, and its frames must be ones Blender holds.
    held = [(key, *clip_range(start, end)) for key, start, end in clips]
    for (key, start, end), (_, first, last) in zip(clips, held, strict=True):
        if (first, last) != (start, max(end, start + 1)):
            build.warn(f"entity '{ent.name}': clip {key} = {start},{end} runs past Blender's frame limit "
                       f"({MAX_FRAME}); its strip plays {first}-{last} (the entity keeps its range)")
    # Strips in one track may not overlap, and strips.new needs room for the whole action after
    # the start: fill tracks in start order and shorten each strip before the next.
    order = sorted(range(len(held)), key=lambda i: (held[i][1], held[i][2], i))
    for ob in animated:
        ad = ob.animation_data
        action, slot = ad.action, getattr(ad, "action_slot", None)
        tracks: list[tuple[bpy.types.NlaTrack, float]] = []
        for i in order:
            key, start, end = held[i]
            track = next((t for t, last in tracks if last < start), None)
            if track is None:
                track = ad.nla_tracks.new()
                track.name = f"{ent.name} clips" + (f" {len(tracks) + 1}" if tracks else "")
                tracks.append((track, float("-inf")))
            strip = compat.new_nla_strip(track, key, start, action)
            if slot is not None and compat.HAS_SLOTTED_ACTIONS and hasattr(strip, "action_slot"):
                strip.action_slot = slot
            # The start may not pass the end: past the action's end, the end moves first.
            if start > strip.action_frame_end:
                strip.action_frame_end = end
                strip.action_frame_start = start
            else:
                strip.action_frame_start = start
                strip.action_frame_end = end
            strip.mute = True
            tracks = [(t, strip.frame_end if t == track else last) for t, last in tracks]
        ad.action = action  # adding strips leaves the action playing, as imported
        if slot is not None and compat.HAS_SLOTTED_ACTIONS:
            ad.action_slot = slot
    return len(clips)


def _collect(context, ent: Entity, objects: list[bpy.types.Object]) -> None:
    """Move the imported objects into a new collection named after the entity."""
    if not objects:
        return
    parent = context.view_layer.active_layer_collection.collection
    col = bpy.data.collections.new(ent.name)
    parent.children.link(col)
    for ob in objects:
        for old in list(ob.users_collection):
            old.objects.unlink(ob)
        col.objects.link(ob)


def _keep_fields(ent: Entity, objects: list[bpy.types.Object]) -> None:
    for ob in _roots(objects):
        ob[contract.FPE] = ent.kept_fields()
        ob[contract.FPE_SOURCE] = ent.data
        ob[contract.FPE_PATH] = ent.path
