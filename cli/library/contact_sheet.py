# SPDX-License-Identifier: GPL-3.0-or-later
"""The asset library's contact sheets: the previews in a grid with their names (no bpy).

``OUT/index.png`` shows every asset of the library (at most ``MAX_TILES``); when the library
holds more than ``LARGE`` assets, each folder with assets also gets its own ``index.png`` of
the assets in it. Tiles shrink as a sheet grows (256, 128 or 64 pixels), so a sheet of a few
thousand assets stays a few thousand pixels across. Each tile is the preview over grey (its
alpha composited), the asset's name under it and, on tiles of 128 pixels and more, the path
of its ``.blend``; an asset without a preview gets an empty tile with its name.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from . import bitmap_font

SHEET_NAME = "index.png"
LARGE = 64  # assets in a library above which every folder gets its own sheet too
MAX_TILES = 2048  # on one sheet; the others are on the folders' sheets
PAD = 8
BACKGROUND = (40, 40, 44)
TILE_BACKGROUND = (70, 70, 74)
NAME_COLOR = (235, 235, 235)
PATH_COLOR = (150, 150, 160)


@dataclass(frozen=True)
class Tile:
    """One asset on a sheet: its name, the path shown under it, its preview (or None).

    ``pixels``: (H, W, 4) float RGBA in 0..1, straight alpha, rows bottom-up as Blender keeps
    previews."""

    name: str
    path: str
    pixels: np.ndarray | None = None


@dataclass(frozen=True)
class Layout:
    """Where the tiles of a sheet go."""

    count: int
    columns: int
    rows: int
    tile: int
    scale: int  # of the label font
    lines: int  # label lines: 1 (name) or 2 (name and path)

    @property
    def label(self) -> int:
        return self.lines * (bitmap_font.HEIGHT + 1) * self.scale + 4

    @property
    def cell(self) -> tuple[int, int]:
        """(width, height) of a tile with its label and the gap after it."""
        return self.tile + PAD, self.tile + self.label + PAD

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the sheet."""
        cw, ch = self.cell
        return self.columns * cw + PAD, self.rows * ch + PAD

    def origin(self, index: int) -> tuple[int, int]:
        """(x, y) of tile ``index``'s top left corner, row 0 at the top."""
        cw, ch = self.cell
        return PAD + (index % self.columns) * cw, PAD + (index // self.columns) * ch


def layout(count: int, preview_size: int = 256) -> Layout:
    """The grid for ``count`` tiles: about square, tiles of ``preview_size`` up to 64 of them,
    half that up to 256, a quarter beyond (never under 64 pixels, nor above the previews)."""
    n = max(1, min(count, MAX_TILES))
    if n <= 64:
        tile = preview_size
    elif n <= 256:
        tile = max(64, preview_size // 2)
    else:
        tile = max(64, preview_size // 4)
    tile = min(tile, preview_size)
    columns = math.ceil(math.sqrt(n))
    rows = math.ceil(n / columns)
    scale = 2 if tile >= 192 else 1
    lines = 2 if tile >= 128 else 1
    return Layout(n, columns, rows, tile, scale, lines)


def tile_image(pixels: np.ndarray | None, size: int) -> np.ndarray:
    """An (size, size, 3) uint8 tile, row 0 at the top: the preview over the tile background.

    Downscaled by averaging when the preview is a multiple of ``size``, else by nearest pixel."""
    out = np.empty((size, size, 3), np.float32)
    out[:] = TILE_BACKGROUND
    if pixels is None or pixels.ndim != 3 or pixels.shape[2] != 4 or not pixels.size:
        return out.astype(np.uint8)
    px = np.clip(np.asarray(pixels, np.float32)[::-1], 0.0, 1.0)  # top row first
    h, w = px.shape[:2]
    if h % size == 0 and w % size == 0:
        px = px.reshape(size, h // size, size, w // size, 4).mean(axis=(1, 3))
    else:
        px = px[np.arange(size) * h // size][:, np.arange(size) * w // size]
    alpha = px[..., 3:4]
    out = px[..., :3] * 255.0 * alpha + out * (1.0 - alpha)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def compose(tiles: list[Tile], preview_size: int = 256) -> np.ndarray:
    """The sheet of ``tiles`` (the first ``MAX_TILES``) as an (H, W, 4) uint8 array, row 0 at the top."""
    grid = layout(len(tiles), preview_size)
    width, height = grid.size
    sheet = np.empty((height, width, 4), np.uint8)
    sheet[..., :3] = BACKGROUND
    sheet[..., 3] = 255
    line = (bitmap_font.HEIGHT + 1) * grid.scale
    for i, t in enumerate(tiles[:grid.count]):
        x, y = grid.origin(i)
        sheet[y:y + grid.tile, x:x + grid.tile, :3] = tile_image(t.pixels, grid.tile)
        top = y + grid.tile + 3
        name = bitmap_font.fit(t.name, grid.tile, grid.scale)
        bitmap_font.draw(sheet, name, x, top, NAME_COLOR, grid.scale)
        if grid.lines > 1:
            path = bitmap_font.fit(t.path, grid.tile, grid.scale, keep_end=True)
            bitmap_font.draw(sheet, path, x, top + line, PATH_COLOR, grid.scale)
    return sheet


def sheets(blends: list[str]) -> dict[str, list[int]]:
    """Which sheet shows which assets: sheet path (relative to the library, ``/``-separated) ->
    indices into ``blends`` (the ``.blend`` files' relative paths, one asset each, in order)."""
    out = {SHEET_NAME: list(range(len(blends)))}
    if len(blends) > LARGE:
        folders: dict[str, list[int]] = defaultdict(list)
        for i, rel in enumerate(blends):
            folder = rel.rpartition("/")[0]
            if folder:
                folders[folder].append(i)
        for folder in sorted(folders):
            out[f"{folder}/{SHEET_NAME}"] = folders[folder]
    return out
