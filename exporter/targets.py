# SPDX-License-Identifier: GPL-3.0-or-later
"""Export targets: one choice that sets the other export options to what a consumer reads.

A target only sets options; the user still sees and can change each of them afterwards. Every
target sets every option in :data:`CONTROLLED`, so switching targets never keeps a value the
previous one chose. The table of docs/targets.md gives each fact and its source.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..common.contract import IMPORT_SCALE
from .options import ExportOptions


@dataclass(frozen=True)
class Target:
    key: str
    label: str
    description: str
    overrides: dict[str, object] = field(default_factory=dict)


TARGETS: tuple[Target, ...] = (
    Target("D3DX", "DirectX 9 / D3DX",
           "D3DX9's loaders (D3DXLoadMeshHierarchyFromX) and the tools built on them: every encoding; "
           "mesh references off because Wine's hierarchy loader fails on them"),
    # Every engine below fan-triangulates n-gons (a concave one comes out wrong): they get
    # triangles. GPU skinning in them takes 4 weights a vertex.
    Target("IRRLICHT", "Irrlicht / Luanti",
           "Irrlicht 1.8's CXMeshFileLoader and Luanti's fork: uncompressed text (Irrlicht reads no "
           "MSZIP and misreads a binary DeclData), triangles, key times as frame numbers (both ignore "
           "AnimTicksPerSecond), 4 weights a vertex (Luanti keeps the 4 strongest); scale 10, Luanti's "
           "10 units a node for entities (a scene imported from .x keeps its file's size); animation "
           "sets one after another on one timeline, their frame ranges in NAME.clips.json",
           {"format": "txt", "global_scale": 10.0, "path_mode": "COPY", "time_base": "FRAMES",
            "triangulate": True, "max_bone_weights": 4, "one_timeline": True}),
    Target("GAMEGURU", "GameGuru / FPS Creator",
           "Dark Basic Pro's loader (d3dxof with the basic templates only, so skin templates are "
           "declared, as we always do): triangles, key times as frame numbers (it reads no "
           "AnimTicksPerSecond), 4 weights a vertex, textures copied beside the model",
           {"path_mode": "COPY", "time_base": "FRAMES", "triangulate": True, "max_bone_weights": 4}),
    Target("XNA", "XNA / MonoGame",
           "XNA's X importer and MonoGame's (Assimp): triangles, AnimTicksPerSecond written (MonoGame "
           "divides by it), 4 weights a vertex (SkinnedEffect), textures copied beside the model for the "
           "content pipeline",
           {"path_mode": "COPY", "triangulate": True, "max_bone_weights": 4}),
    Target("MMD", "MikuMikuDance Accessory",
           "An MMD accessory (.x): a static text file of triangles without bones or animation, names in "
           "Shift-JIS as Japanese tools write them, textures beside it",
           {"export_skin": False, "export_animation": False, "path_mode": "COPY", "triangulate": True,
            "text_encoding": "shift-jis"}),
    Target("ASSIMP", "Assimp-Based Tools",
           "Tools that read .x through Assimp (Godot's, MonoGame's and many converters): every encoding, "
           "polygons kept, any number of weights, never mesh references (Assimp drops or rejects them)",
           {"instance_meshes": False}),
)

DEFAULT_TARGET = "D3DX"
BY_KEY = {t.key: t for t in TARGETS}
# The options targets set (every target gives each of them a value).
CONTROLLED: tuple[str, ...] = ("format", "float_size", "global_scale", "triangulate", "path_mode",
                               "export_skin", "max_bone_weights", "export_animation", "instance_meshes",
                               "time_base", "text_encoding", "one_timeline")


def imported_scale(scene) -> float | None:
    """The Scale the scene's first ``.x`` file was imported at (any mapping with ``get``: a
    Blender scene), or None when it came from no ``.x`` file."""
    value = scene.get(IMPORT_SCALE) if scene is not None else None
    return float(value) if isinstance(value, (int, float)) and value > 0 else None


def target_values(key: str, file_scale: float | None = None) -> dict[str, object]:
    """The value of every controlled option for target ``key`` (the defaults unless it overrides).

    ``file_scale``: the Scale the scene's first ``.x`` file was imported at, when it came from
    one (:func:`imported_scale`). Every target then writes that file back at its own size: a
    target's scale (the Irrlicht / Luanti target's 10) is for models made in Blender at one unit
    a node, and would make an imported Luanti model ten times its size."""
    if key not in BY_KEY:
        raise ValueError(f"unknown export target {key!r}: expected one of {', '.join(BY_KEY)}")
    defaults = ExportOptions()
    values = {name: getattr(defaults, name) for name in CONTROLLED}
    values.update(BY_KEY[key].overrides)
    if file_scale is not None and file_scale > 0:
        values["global_scale"] = 1.0 / float(file_scale)
    return values


def options_for(key: str, file_scale: float | None = None, **changes) -> ExportOptions:
    """ExportOptions of target ``key``, with ``changes`` (the user's own choices) on top;
    ``file_scale`` as :func:`target_values` takes it."""
    values = target_values(key, file_scale)
    return dataclasses.replace(ExportOptions(), target=key, **{**values, **changes})
