# SPDX-License-Identifier: GPL-3.0-or-later
"""The asset library's contact sheets from its ``.blend`` files (``contact_sheet`` lays them out).

The sheets cover the whole library, every shard's and every earlier run's assets, so each
asset's preview is read back from its ``.blend``: the collection assets are linked (a few
tens of milliseconds a file) and the library is dropped again. Temporary files a running
shard is still writing (hidden names) are left out.
"""

from __future__ import annotations

from pathlib import Path

import bpy

from ...blender.preview import preview_pixels
from ...common.png import write_png
from ..inputs import walk
from . import contact_sheet


def library_blends(library: Path) -> list[Path]:
    """The library's ``.blend`` files, by their path in it; none in or named like a hidden file."""
    found = []
    for p in walk(library, (".blend",)):
        rel = p.relative_to(library)
        if not any(part.startswith(".") for part in rel.parts):
            found.append(p)
    return sorted(found, key=lambda p: p.relative_to(library).as_posix())


def read_previews(blend: Path) -> list[tuple[str, object]]:
    """(name, preview pixels or None) of each collection asset in ``blend``."""
    with bpy.data.libraries.load(str(blend), link=True, assets_only=True) as (src, dst):
        dst.collections = list(src.collections)
    out = [(c.name, preview_pixels(c)) for c in dst.collections if c is not None]
    for lib in list(bpy.data.libraries):  # only this file's: the sheets start from an empty file
        bpy.data.libraries.remove(lib)
    return out


def write_sheets(library: Path, preview_size: int) -> tuple[list[Path], int]:
    """Write the library's sheets (``contact_sheet.sheets``); (the sheets written, assets shown)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    tiles: list[contact_sheet.Tile] = []
    owners: list[str] = []  # per tile: its .blend's path in the library
    for blend in library_blends(library):
        rel = blend.relative_to(library).as_posix()
        try:
            previews = read_previews(blend)
        except (OSError, RuntimeError) as e:  # a .blend someone else put there, or a damaged one
            previews = [(f"{blend.name}: {e}", None)]
        for name, pixels in previews:
            tiles.append(contact_sheet.Tile(name, rel, pixels))
            owners.append(rel)
    written = []
    for sheet, indices in contact_sheet.sheets(owners).items():
        path = library / sheet
        write_png(path, contact_sheet.compose([tiles[i] for i in indices], preview_size))
        written.append(path)
    bpy.ops.wm.read_homefile(use_empty=True)
    return written, len(tiles)
