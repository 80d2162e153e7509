# SPDX-License-Identifier: GPL-3.0-or-later
"""Typed export options: the operator turns its properties into one of these."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ExportOptions:
    # The consumer the file is for (exporter/targets.py): it sets the other options, and the
    # names it keeps (exporter/names.py).
    target: str = "D3DX"
    # The inverse of the importer's conversion with the same strings: Blender (x, y, z) -> file (x, z, y).
    axis_forward: str = "-Z"
    axis_up: str = "Y"
    global_scale: float = 1.0
    selection_only: bool = False
    visible_only: bool = False
    collection: str = ""  # export only this collection (by name) when set
    apply_modifiers: bool = True
    write_fpe: bool = False  # write an imported FPS Creator entity's .fpe beside the file (exporter/fpe.py)
    triangulate: bool = False
    export_normals: bool = True
    export_uvs: bool = True
    export_colors: bool = True
    export_materials: bool = True
    # Texture paths: "AUTO", "ABSOLUTE", "RELATIVE", "MATCH", "STRIP" or "COPY" (bpy_extras' path_reference).
    path_mode: str = "AUTO"
    use_active_collection: bool = False  # only the active collection (and its children)
    # Object types to export: EMPTY, CAMERA, LIGHT, ARMATURE, MESH, OTHER (curves, text, metaballs...)
    object_types: frozenset = frozenset({"EMPTY", "CAMERA", "LIGHT", "ARMATURE", "MESH", "OTHER"})
    deform_bones_only: bool = False  # bones that deform (and their ancestors) only
    export_skin: bool = True
    max_bone_weights: int = 0  # > 0: each vertex keeps its strongest N bone weights (GPU skinning)
    export_animation: bool = True
    # Which actions become AnimationSets (exporter/action_sets.py): "ACTIONS" (what plays now, the
    # actions in NLA tracks, and every other action of an exported object, such as those kept by a
    # fake user: what a character file needs), "NLA" (what plays now and the NLA tracks' actions)
    # or "ACTIVE" (what plays now).
    animation_sets: str = "ACTIONS"
    # Write every whole frame instead of the keys that exist (rigs moved by constraints, IK, drivers).
    sample_every_frame: bool = False
    # Key times: "AUTO" (an imported action's own time base, else 4800 ticks per second) or
    # "FRAMES" (frame numbers, with AnimTicksPerSecond = the scene's fps: Irrlicht plays key
    # times as frames, D3DX reads the rate).
    time_base: str = "AUTO"
    # Sets on one timeline: the AnimationSets one after another in frame numbers (each starts one
    # frame after the previous one ends), their ranges in the report and in NAME.clips.json.
    # Irrlicht and Luanti read every set onto one timeline and play clips by frame range.
    one_timeline: bool = False
    # Objects sharing a mesh: write it once and reference it ({Name}, as the format's docs show),
    # or write a copy per frame (the default). Every independent reader tried fails or loses
    # objects on the references: Assimp (5.2.5 rejects the file or drops the next sibling frame),
    # Wine's D3DX hierarchy loader and Irrlicht; it stays for tools known to read them
    # (docs/format.md#mesh-references-in-frames).
    instance_meshes: bool = False
    format: str = "txt"  # "txt", "bin", "tzip" or "bzip"
    float_size: int = 32  # 32 or 64
    # Names and strings new to the file: "auto" (as the imported file was, else UTF-8),
    # "utf-8", "shift-jis" or "windows-1252". Names read from a file keep their bytes.
    text_encoding: str = "auto"
