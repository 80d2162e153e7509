# SPDX-License-Identifier: GPL-3.0-or-later
"""PNG files from numpy arrays, with zlib only (no bpy, no PIL): the asset library's contact sheets.

The writer makes 8-bit RGBA (or RGB) images, non-interlaced, every row with filter 0 (none):
what any PNG reader takes. ``decode_png`` reads back what ``encode_png`` writes (filter 0 only),
so that the sheets' pixels can be checked without Blender.
"""

from __future__ import annotations

import os
import struct
import zlib

import numpy as np

from ..xfile_core.atomic import write_atomically

SIGNATURE = b"\x89PNG\r\n\x1a\n"
_COLOR_TYPES = {3: 2, 4: 6}  # channels -> PNG colour type (RGB, RGBA)


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def encode_png(pixels: np.ndarray, level: int = 6) -> bytes:
    """The PNG bytes of an (H, W, 4) or (H, W, 3) uint8 array whose row 0 is the top row."""
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] not in _COLOR_TYPES:
        raise ValueError(f"expected an (H, W, 3|4) uint8 array, got {pixels.dtype} {pixels.shape}")
    h, w, c = pixels.shape
    if not (h and w):
        raise ValueError("a PNG needs at least one pixel")
    rows = np.zeros((h, 1 + w * c), np.uint8)  # a leading 0 per row: filter type None
    rows[:, 1:] = pixels.reshape(h, w * c)
    header = struct.pack(">IIBBBBB", w, h, 8, _COLOR_TYPES[c], 0, 0, 0)
    return (SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", zlib.compress(rows.tobytes(), level))
            + _chunk(b"IEND", b""))


def write_png(path: str | os.PathLike, pixels: np.ndarray) -> None:
    """Write ``pixels`` (see :func:`encode_png`) to ``path`` atomically: an old file is replaced whole."""
    write_atomically(path, [encode_png(pixels)])


def decode_png(data: bytes) -> np.ndarray:
    """An (H, W, C) uint8 array, row 0 at the top, from a PNG ``encode_png`` wrote (ValueError otherwise)."""
    if not data.startswith(SIGNATURE):
        raise ValueError("not a PNG file")
    pos, idat, header = len(SIGNATURE), [], None
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
        pos += 12 + length
    if header is None:
        raise ValueError("the PNG has no IHDR chunk")
    w, h, depth, color, _, _, interlace = header
    channels = {v: k for k, v in _COLOR_TYPES.items()}.get(color)
    if depth != 8 or channels is None or interlace:
        raise ValueError(f"only 8-bit RGB/RGBA non-interlaced PNGs are read (depth {depth}, type {color})")
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), np.uint8).reshape(h, 1 + w * channels)
    if raw[:, 0].any():
        raise ValueError("only rows with filter 0 (as encode_png writes them) are read")
    return raw[:, 1:].reshape(h, w, channels).copy()
