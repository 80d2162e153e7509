# SPDX-License-Identifier: GPL-3.0-or-later
"""common.texture_search: how a texture name is read and where its file is found (no bpy)."""

from __future__ import annotations

from io_scene_x.common import texture_search


def test_name_variants_decode_the_bytes_each_way():
    as_latin1 = "bill_\x82R.jpg"  # what a one-byte-per-character codec gives for Shift-JIS bytes
    assert texture_search.name_variants(as_latin1) == ["bill_３.jpg", "bill_‚R.jpg", as_latin1]
    assert texture_search.name_variants("bill_３.jpg") == ["bill_３.jpg"]  # already decoded, no bytes left
    # UTF-8 bytes: valid UTF-8 first; not valid Shift-JIS; Windows-1252 reads anything; then the string.
    assert texture_search.name_variants("x", raw=b"\xe3\x83\x93.png") == ["ビ.png", "ãƒ“.png", "x"]
    assert texture_search.name_variants("plain.bmp") == ["plain.bmp"]


def test_finder_takes_a_relative_path_below_a_folder_above_the_model(tmp_path):
    tex = tmp_path / "data" / "TEXTURE" / "Bill.JPG"
    tex.parent.mkdir(parents=True)
    tex.write_bytes(b"\xff\xd8\xff\xe0")
    model_dir = tmp_path / "data" / "MODEL"
    model_dir.mkdir()
    finder = texture_search.TextureFinder(str(model_dir))
    found = finder.find("data\\TEXTURE\\bill.jpg")
    assert found is not None and found.path == str(tex) and not found.substitute
    assert finder.find("C:\\game\\data\\TEXTURE\\BILL.jpg").path == str(tex)  # by the path's tails
    other = finder.find("data/TEXTURE/bill.png")  # another image extension stands in
    assert other is not None and other.path == str(tex) and other.substitute
    assert finder.find("nothing.png") is None


def test_a_name_is_searched_once_per_finder(tmp_path):
    # Materials share textures (ROOM.X: 130 materials, 10 files): the second search of a name is
    # answered from the first, found or not.
    model_dir = tmp_path / "model"
    model_dir.mkdir()
    (model_dir / "wall.bmp").write_bytes(b"BM")
    finder = texture_search.TextureFinder(str(model_dir))
    first = finder.find("WALL.BMP")
    missing = finder.find("gone.bmp")
    (model_dir / "wall.bmp").unlink()
    (model_dir / "gone.bmp").write_bytes(b"BM")
    assert first is not None and first.path == str(model_dir / "wall.bmp")
    assert finder.find("WALL.BMP") == first and finder.find("gone.bmp") is missing is None
    fresh = texture_search.TextureFinder(str(model_dir))
    assert fresh.find("WALL.BMP") is None and fresh.find("gone.bmp") is not None
