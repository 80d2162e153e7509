# SPDX-License-Identifier: GPL-3.0-or-later
"""Typed import options: the operator turns its properties into one of these."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ImportOptions:
    # Axis conversion: applied after mirroring the file's left-handed z (importer/axes.py).
    # The defaults map a file point (x, y, z) to Blender (x, z, y).
    axis_forward: str = "-Z"
    axis_up: str = "Y"
    global_scale: float = 1.0
    use_file_normals: bool = True
    merge_duplicates: bool = False  # weld vertices through VertexDuplicationIndices
    empties_for_frames: bool = True  # frames without meshes become empties
    # Folders to look for textures in besides the model's (';'-separated); see importer/textures.py.
    texture_folders: str = ""
    # Skeletons and animation
    import_skin: bool = True
    bone_axes: str = "CHILD"  # "CHILD": tails point at a single child; "FILE": keep the file's bone axes
    import_animation: bool = True
    # Time base of key times: "AUTO" (AnimTicksPerSecond, else frame numbers when
    # keys step by 1, else 4800 ticks/s), "TICKS" (``ticks_per_second``) or "FRAMES".
    time_base: str = "AUTO"
    ticks_per_second: float = 0.0  # with "TICKS"; > 0 with "AUTO" also means "TICKS" (older callers)
    set_frame_rate: bool = True  # keys on a regular grid set the scene's fps so they land on whole frames
    # Names and strings: "auto" (UTF-8, else Shift-JIS, else Windows-1252) or one of
    # "utf-8", "shift-jis", "windows-1252" (xfile_core.strings).
    text_encoding: str = "auto"
    patch_tessellation: int = 8  # segments along each edge of a PatchMesh patch
    new_collection: bool = False  # import into a new collection named after the file
