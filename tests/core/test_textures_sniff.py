# SPDX-License-Identifier: GPL-3.0-or-later
"""image_files: which first bytes are an image (no bpy), the rule Copy Images and texture lookup use."""

from __future__ import annotations

import struct

import pytest
from io_scene_x.common import image_files


def tga_header(cmap_type=0, image_type=2, width=4, height=4, depth=32, descriptor=8) -> bytes:
    return struct.pack("<BBBHHBHHHHBB", 0, cmap_type, image_type, 0, 0, 0, 0, 0, width, height, depth,
                       descriptor)


@pytest.mark.parametrize(("head", "fmt"), [
    (b"\x89PNG\r\n\x1a\n" + b"\0" * 8, "PNG"),
    (b"\xff\xd8\xff\xe0\x00\x10JFIF", "JPEG"),
    (b"BM" + struct.pack("<IHHII", 70, 0, 0, 54, 40), "BMP"),
    (b"DDS " + struct.pack("<I", 124) + b"\0" * 8, "DDS"),
    (b"II*\x00\x08\x00", "TIFF"),
    (b"\x76\x2f\x31\x01\x02", "OPEN_EXR"),
    (b"#?RADIANCE\n", "HDR"),
    (b"RIFF\x10\x00\x00\x00WEBPVP8 ", "WEBP"),
    (tga_header(), "TARGA"),
    (tga_header(cmap_type=0, image_type=10, depth=24, descriptor=0), "TARGA"),
])
def test_image_formats_are_recognised(head, fmt):
    assert image_files.image_format(head) == fmt


@pytest.mark.parametrize("head", [
    b"my bank pin is 1234\n",
    b"BMW service notes, 2019\n\n",  # starts like a BMP, is not one
    b"DDS notes: first draft\n",
    b"#!/bin/sh\nrm -rf ~\n",
    b"",
    b"\x00" * 64,
    tga_header(image_type=0),  # a TGA header with no image data
    tga_header(width=0),
    tga_header(depth=7),
    b"PK\x03\x04" + b"\0" * 40,  # a zip
    b"%PDF-1.4\n",
])
def test_other_bytes_are_not_images(head):
    assert image_files.image_format(head) is None


def test_file_format_and_extension(tmp_path):
    (tmp_path / "a.txt").write_bytes(b"hello")
    (tmp_path / "b.bin").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert image_files.file_image_format(str(tmp_path / "a.txt")) is None
    assert image_files.file_image_format(str(tmp_path / "b.bin")) == "PNG"
    assert image_files.file_image_format(str(tmp_path / "missing.png")) is None
    assert image_files.has_image_extension("x/Y.DDS") and not image_files.has_image_extension("notes.txt")
