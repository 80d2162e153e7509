# SPDX-License-Identifier: GPL-3.0-or-later
"""The contact sheet without Blender: the PNG writer, the bitmap font, the grid and its tiles."""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from io_scene_x.cli.library import bitmap_font, contact_sheet
from io_scene_x.common import png


def test_png_round_trip_and_structure(tmp_path):
    rng = np.random.default_rng(1)
    rgba = rng.integers(0, 256, (7, 5, 4), dtype=np.uint8)
    data = png.encode_png(rgba)
    assert data.startswith(png.SIGNATURE) and data.endswith(b"IEND\xaeB`\x82")
    assert data[12:16] == b"IHDR" and int.from_bytes(data[16:20], "big") == 5
    assert int.from_bytes(data[20:24], "big") == 7 and data[24:26] == b"\x08\x06"
    assert np.array_equal(png.decode_png(data), rgba)
    rgb = rgba[..., :3].copy()
    assert np.array_equal(png.decode_png(png.encode_png(rgb)), rgb)
    png.write_png(tmp_path / "a.png", rgba)
    assert (tmp_path / "a.png").read_bytes() == data
    # Every chunk's CRC is right (a reader rejects the file otherwise).
    pos = 8
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], "big")
        assert zlib.crc32(data[pos + 4:pos + 8 + n]) == int.from_bytes(data[pos + 8 + n:pos + 12 + n], "big")
        pos += 12 + n
    for bad in (np.zeros((2, 2, 4), np.float32), np.zeros((2, 2), np.uint8), np.zeros((0, 2, 4), np.uint8)):
        with pytest.raises(ValueError):
            png.encode_png(bad)


def test_the_font_draws_each_glyph_as_designed():
    o, x = False, True
    assert bitmap_font.glyph("a").tolist() == bitmap_font.glyph("A").tolist() == [
        [o, x, o], [x, o, x], [x, x, x], [x, o, x], [x, o, x]]
    assert np.array_equal(bitmap_font.glyph("€"), bitmap_font.glyph("?"))
    assert not bitmap_font.glyph(" ").any()
    # No two characters look alike.
    masks = {ch: m.tobytes() for ch, m in bitmap_font.GLYPHS.items()}
    assert len(set(masks.values())) == len(masks)
    canvas = np.zeros((12, 40, 4), np.uint8)
    bitmap_font.draw(canvas, "HI", 1, 1, (200, 10, 20), scale=2)
    lit = canvas[..., 3] == 255
    assert lit[1:11, 1:7].sum() == 2 * 2 * bitmap_font.glyph("H").sum()
    assert lit[1:11, 9:15].sum() == 4 * bitmap_font.glyph("I").sum()
    assert tuple(canvas[1, 1, :3]) == (200, 10, 20) and not lit[:, 15:].any()
    bitmap_font.draw(canvas, "WWWWWWWWWWWW", 30, 8, (1, 1, 1))  # off the canvas: cut, no error


def test_fit_cuts_long_names_to_the_width():
    assert bitmap_font.fit("TIGER", 256, 2) == "TIGER"
    cut = bitmap_font.fit("A" * 80, 128, 1)
    assert cut.endswith("..") and bitmap_font.text_width(cut, 1) <= 128
    assert bitmap_font.text_width(bitmap_font.fit("A" * 80, 128, 1)[:-2] + "AAA", 1) > 128
    assert bitmap_font.text_width("AB", 3) == (2 * 4 - 1) * 3
    path = bitmap_font.fit("a/very/long/path/to/the/model.blend", 64, 1)
    tail = bitmap_font.fit("a/very/long/path/to/the/model.blend", 64, 1, keep_end=True)
    assert (path, tail) == ("a/very/long/pa..", "..he/model.blend")  # 16 characters: 63 pixels


def test_layout_grows_square_and_shrinks_tiles():
    one = contact_sheet.layout(1)
    assert (one.columns, one.rows, one.tile, one.lines) == (1, 1, 256, 2)
    assert one.size == (256 + 2 * contact_sheet.PAD, 256 + one.label + 2 * contact_sheet.PAD)
    five = contact_sheet.layout(5)
    assert (five.columns, five.rows) == (3, 2)
    assert five.origin(4) == (contact_sheet.PAD + five.cell[0], contact_sheet.PAD + five.cell[1])
    assert contact_sheet.layout(100).tile == 128 and contact_sheet.layout(300).tile == 64
    assert contact_sheet.layout(300).lines == 1
    big = contact_sheet.layout(10_000)
    assert big.count == contact_sheet.MAX_TILES and big.size[0] < 4000 and big.size[1] < 4500
    assert contact_sheet.layout(3, preview_size=48).tile == 48


def test_tiles_composite_the_preview_over_grey_top_row_first():
    px = np.zeros((4, 4, 4), np.float32)
    px[0, :] = (1.0, 0.0, 0.0, 1.0)  # Blender's bottom row: opaque red
    px[3, 0] = (0.0, 0.0, 1.0, 0.5)  # top left: half transparent blue
    tile = contact_sheet.tile_image(px, 4)
    grey = np.array(contact_sheet.TILE_BACKGROUND)
    assert tuple(tile[3, 2]) == (255, 0, 0)  # PNG's bottom row
    assert tuple(tile[1, 1]) == tuple(grey)  # transparent: the tile background
    assert tuple(tile[0, 0]) == tuple(np.floor(grey * 0.5 + np.array([0, 0, 255]) * 0.5 + 0.5).astype(int))
    small = contact_sheet.tile_image(np.ones((8, 8, 4), np.float32), 2)  # averaged down
    assert small.shape == (2, 2, 3) and (small == 255).all()
    assert (contact_sheet.tile_image(None, 3) == grey).all()


def test_compose_draws_each_tile_and_its_name():
    red = np.zeros((16, 16, 4), np.float32)
    red[4:12, 4:12] = (1, 0, 0, 1)
    tiles = [contact_sheet.Tile("RED", "a/red.blend", red), contact_sheet.Tile("NONE", "b.blend", None),
             contact_sheet.Tile("RED2", "a/red2.blend", red)]
    sheet = contact_sheet.compose(tiles, preview_size=16)
    grid = contact_sheet.layout(3, 16)
    assert sheet.shape == (grid.size[1], grid.size[0], 4) and (sheet[..., 3] == 255).all()
    for i, t in enumerate(tiles):
        x, y = grid.origin(i)
        cell = sheet[y:y + 16, x:x + 16, :3]
        assert ((cell == (255, 0, 0)).all(axis=2).sum() == 64) == (t.pixels is not None)
        label = sheet[y + 16:y + grid.cell[1] - contact_sheet.PAD, x:x + 16, :3]
        assert (label == contact_sheet.NAME_COLOR).all(axis=2).any()  # the name is drawn


def test_folder_sheets_only_for_large_libraries():
    small = [f"a/{i}.blend" for i in range(3)]
    assert contact_sheet.sheets(small) == {"index.png": [0, 1, 2]}
    large = [f"{'ab'[i % 2]}/{i}.blend" for i in range(contact_sheet.LARGE)] + ["top.blend"]
    out = contact_sheet.sheets(large)
    assert out["index.png"] == list(range(len(large)))
    assert out["a/index.png"] == list(range(0, contact_sheet.LARGE, 2))
    assert out["b/index.png"] == list(range(1, contact_sheet.LARGE, 2))
    assert sorted(out) == ["a/index.png", "b/index.png", "index.png"]
