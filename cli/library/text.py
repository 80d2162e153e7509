# SPDX-License-Identifier: GPL-3.0-or-later
"""What an asset says about its model: tags and description text (no bpy).

The Blender side fills an :class:`AssetSummary` from the imported collection; the text comes
from here, so the same model gives the same words on every Blender version and machine.

Tags: ``animated`` or ``static``, ``skinned`` (an armature), ``textured`` (an image file that
loaded), the model file's encoding (``txt``, ``bin``, ``tzip``, ``bzip``) and ``entity`` for an
FPS Creator / GameGuru entity. The description: the source path (relative to the folder
given), the file's encoding, triangles, meshes and materials, bones, the animation sets with
their lengths, and for an entity its clips and fields.
"""

from __future__ import annotations

from dataclasses import dataclass, field

MAX_SETS = 12  # animation sets named in a description; more are counted
MAX_FIELD = 80  # characters of an entity field's value in a description


@dataclass(frozen=True)
class AnimationSetInfo:
    """One animation set: its name and length (in Blender frames and seconds)."""

    name: str
    frames: float
    seconds: float


@dataclass
class AssetSummary:
    """What the asset holds, as the description and tags tell it."""

    source: str  # the input's path, relative to the folder it was found in, '/'-separated
    encoding: str = ""  # of the .x file: txt, bin, tzip or bzip ("" when unknown)
    float_bits: int = 0
    meshes: int = 0
    triangles: int = 0
    materials: int = 0
    images: int = 0  # image files that loaded
    bones: int = 0
    animation_sets: list[AnimationSetInfo] = field(default_factory=list)
    entity: dict[str, str] | None = None  # an entity's fields (the ones not made into Blender data)
    entity_model: str = ""  # the model file an entity names
    clips: int = 0  # an entity's clip ranges


def tags(s: AssetSummary) -> list[str]:
    """The asset's tags, in a fixed order."""
    out = ["animated" if s.animation_sets else "static"]
    if s.bones:
        out.append("skinned")
    if s.images:
        out.append("textured")
    if s.encoding:
        out.append(s.encoding)
    if s.entity is not None:
        out.append("entity")
    return out


def _count(n: int, one: str, many: str | None = None) -> str:
    return f"{n:,} {one if n == 1 else (many or one + 's')}"


def _length(info: AnimationSetInfo) -> str:
    frames = f"{info.frames:g}"
    return f"{info.name or '(unnamed)'} ({frames} frame{'' if frames == '1' else 's'}, {info.seconds:.2f} s)"


def description(s: AssetSummary) -> str:
    """One paragraph: source, geometry, skeleton, animation and, for an entity, its fields."""
    kind = ", ".join(x for x in (s.encoding, f"{s.float_bits}-bit floats" if s.float_bits else "") if x)
    if s.entity is not None:
        src = f"Source: {s.source}, an FPS Creator / GameGuru entity over {s.entity_model or 'its model'}"
    else:
        src = f"Source: {s.source}"
    parts = [src + (f" (DirectX .x, {kind})" if kind else " (DirectX .x)") + "."]
    geometry = f"{_count(s.triangles, 'triangle')} in {_count(s.meshes, 'mesh', 'meshes')}, " \
               f"{_count(s.materials, 'material')}"
    if s.images:
        geometry += f", {_count(s.images, 'texture')}"
    parts.append(geometry + ".")
    if s.bones:
        parts.append(_count(s.bones, "bone") + ".")
    if s.animation_sets:
        shown = ", ".join(_length(a) for a in s.animation_sets[:MAX_SETS])
        more = len(s.animation_sets) - MAX_SETS
        label = "Animation set" if len(s.animation_sets) == 1 else "Animation sets"
        parts.append(f"{label}: {shown}" + (f" and {more} more" if more > 0 else "") + ".")
    else:
        parts.append("No animation.")
    if s.entity is not None:
        if s.clips:
            parts.append(_count(s.clips, "clip range") + " as muted NLA strips.")
        fields = [f"{k} = {_cut(v)}" for k, v in s.entity.items() if v.strip()]
        if fields:
            parts.append("Entity: " + "; ".join(fields) + ".")
    return " ".join(parts)


def _cut(value: str) -> str:
    value = " ".join(value.split())
    return value if len(value) <= MAX_FIELD else value[:MAX_FIELD - 3] + "..."
