# SPDX-License-Identifier: GPL-3.0-or-later
"""Which texture maps an FPS Creator / GameGuru entity gives its model (no bpy here).

Two sources, as the engines read them (from their published sources: FPS Creator Classic's
``_common_makeeffecttextureset``, GameGuru Classic's ``entity_loadtexturesandeffect``,
GameGuru MAX's ``entity_loaddata``):

- **Fields that name a map.** ``texturealtd`` (an alternate diffuse a script swaps in), and
  GameGuru's per-material ``basecolormapN``, ``normalmapN``, ``surfacemapN`` (occlusion,
  roughness, metalness in R, G, B), ``emissivemapN``, ``occlusionmapN`` and
  ``displacementmapN``, N counted from 0 over the model's materials in the order they
  first appear (GameGuru MAX counts its meshes: the same for the usual one material a
  mesh, not checked against the engine for models whose meshes share materials).
- **Maps found from the skin's name**, which the engines load only when the entity names an
  ``effect``: FPS Creator takes ``X_D2.tga`` to mean ``X_N``, ``X_S`` and ``X_I`` beside it
  (which of them, by the effect: ``bumpent.fx`` normal only, ``bumpbone.fx`` normal and
  specular, ``illuminationent.fx`` illumination only, others all three), trying the shared
  ``aiko_N`` for a per-skin ``aiko_1_D2``; GameGuru takes ``X_d`` to mean ``X_n`` (or
  ``X_normal``), ``X_s``, ``X_i`` and ``X_o`` (or ``X_ao``), and the PBR ``X_color`` (or
  ``X_albedo``) to mean ``X_normal``, ``X_metalness``, ``X_gloss``, ``X_illumination`` (or
  ``X_emissive``) and ``X_ao``.

Each name keeps the skin's extension; the texture lookup takes the same name with another
image extension when that one is missing (the engines try ``.dds`` first).
"""

from __future__ import annotations

import ntpath
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # no import at run time: the codec tests load this file on its own
    from .entity import Entity

# What a map is for; the importer wires each kind into the material.
BASE_COLOR = "base_color"
ALT_BASE_COLOR = "alt_base_color"
NORMAL = "normal"
SPECULAR = "specular"
EMISSION = "emission"
OCCLUSION = "occlusion"
METALLIC = "metallic"
GLOSS = "gloss"
SURFACE = "surface"  # R occlusion, G roughness, B metalness (GameGuru MAX)
DISPLACEMENT = "displacement"

LABELS = {BASE_COLOR: "base colour", ALT_BASE_COLOR: "alternate base colour", NORMAL: "normal",
          SPECULAR: "specular", EMISSION: "illumination", OCCLUSION: "occlusion",
          METALLIC: "metalness", GLOSS: "gloss", SURFACE: "surface", DISPLACEMENT: "displacement"}

_FIELD_KINDS = {"basecolormap": BASE_COLOR, "normalmap": NORMAL, "surfacemap": SURFACE,
                "emissivemap": EMISSION, "occlusionmap": OCCLUSION, "displacementmap": DISPLACEMENT}
_PER_MATERIAL = re.compile("(" + "|".join(_FIELD_KINDS) + r")(\d+)$", re.IGNORECASE)
# FPS Creator: the maps each stock effect loads besides the diffuse (any other effect: all three).
_FPSC_EFFECT_MAPS = {"bumpent.fx": (NORMAL,), "bumpbone.fx": (NORMAL, SPECULAR),
                     "illuminationent.fx": (EMISSION,)}
_FPSC_ALL = (EMISSION, NORMAL, SPECULAR)
_FPSC_LETTER = {NORMAL: "N", SPECULAR: "S", EMISSION: "I"}
_GG_DNS = ((NORMAL, ("n", "normal")), (SPECULAR, ("s",)), (EMISSION, ("i",)), (OCCLUSION, ("o", "ao")))
_GG_PBR = ((NORMAL, ("normal",)), (METALLIC, ("metalness",)), (SPECULAR, ("specular",)),
           (GLOSS, ("gloss",)), (EMISSION, ("illumination", "emissive")), (OCCLUSION, ("ao",)))

_GG_RULES = (("_d", _GG_DNS, "GameGuru naming"), ("_color", _GG_PBR, "GameGuru PBR naming"),
             ("_albedo", _GG_PBR, "GameGuru PBR naming"))


@dataclass(frozen=True)
class MapRef:
    """One map of the entity: its kind, the material index it is for (None: every material),
    the names to try in order, where it comes from (a field, or a naming rule) and whether
    it is only a naming rule's guess (``derived``: the engine uses a blank map without it)."""

    kind: str
    material: int | None
    names: tuple[str, ...]
    source: str
    derived: bool = False


def named_maps(ent: Entity) -> list[MapRef]:
    """The maps the entity's fields name, in file order (a repeated key: its first value)."""
    out: list[MapRef] = []
    seen: set[str] = set()
    for f in ent.fields:
        low = f.key.lower()
        if low in seen:
            continue
        seen.add(low)
        if not f.value:  # a blank field names nothing (the engine's default stays)
            continue
        if low == "texturealtd":
            out.append(MapRef(ALT_BASE_COLOR, None, (f.value,), f.key))
            continue
        m = _PER_MATERIAL.match(low)
        if m:
            out.append(MapRef(_FIELD_KINDS[m.group(1)], int(m.group(2)), (f.value,), f.key))
    return out


def derived_maps(skin: str, effect: str | None) -> list[MapRef]:
    """The maps an engine looks for beside the skin ``skin`` (``textured``) when the entity
    names ``effect``; none without an effect, or for a name that follows no convention."""
    if not skin or not effect or not effect.strip():
        return []
    folder, leaf = ntpath.split(skin.replace("/", "\\"))
    stem, ext = ntpath.splitext(leaf)
    low = stem.lower()

    def names(base: str, suffixes) -> tuple[str, ...]:
        return tuple(ntpath.join(folder, base + s + ext) if folder else base + s + ext for s in suffixes)

    if low.endswith("d2"):  # FPS Creator: X_D2 -> X_N, X_S, X_I
        base = stem[:-2]
        shared = re.sub(r"_\d+_$", "_", base)  # aiko_1_ -> aiko_: the maps all skins share
        bases = (base, shared) if shared != base else (base,)
        wanted = _FPSC_EFFECT_MAPS.get(ntpath.basename(effect.strip()).lower(), _FPSC_ALL)
        return [MapRef(k, None, tuple(n for b in bases for n in names(b, (_FPSC_LETTER[k],))),
                       "FPS Creator naming", True) for k in wanted]
    for suffix, table, rule in _GG_RULES:
        if low.endswith(suffix):
            base = stem[:len(stem) - len(suffix) + 1]  # keeps the underscore
            return [MapRef(k, None, names(base, sfx), rule, True) for k, sfx in table]
    return []
