# SPDX-License-Identifier: GPL-3.0-or-later
"""Is this file an image? The first bytes of the image formats Blender reads (no bpy here).

The importer turns a texture reference into an image, and the exporter's Copy Images copies
a file, only when these bytes say image: a model downloaded from the internet must not make
Blender pick up, or an export carry, a file that is not its texture (a text file named by an
absolute path, ``..`` or the tail of a Windows path).

TGA has no magic number; its 18-byte header is checked for values a TGA can hold.
"""

from __future__ import annotations

import os
import struct

# Extensions of the formats Blender reads (and MMD's sphere maps, which are BMP files).
IMAGE_EXTENSIONS = frozenset((
    ".png", ".jpg", ".jpeg", ".bmp", ".tga", ".dds", ".tif", ".tiff", ".exr", ".hdr", ".webp",
    ".jp2", ".j2c", ".dpx", ".cin", ".sgi", ".rgb", ".rgba", ".bw", ".psd", ".sph", ".spa"))

# What FPS Creator and GameGuru substitute when a model's texture is missing, in this order.
ALTERNATE_EXTENSIONS = (".dds", ".tga", ".png", ".jpg", ".bmp")

HEAD_BYTES = 64  # enough for every check below

_MAGIC = (
    (b"\x89PNG\r\n\x1a\n", "PNG"),
    (b"\xff\xd8\xff", "JPEG"),
    (b"II*\x00", "TIFF"),
    (b"MM\x00*", "TIFF"),
    (b"\x76\x2f\x31\x01", "OPEN_EXR"),
    (b"#?RADIANCE", "HDR"),
    (b"#?RGBE", "HDR"),
    (b"\x00\x00\x00\x0cjP  \r\n\x87\n", "JPEG2000"),
    (b"\xff\x4f\xff\x51", "JPEG2000"),
    (b"SDPX", "DPX"),
    (b"XPDS", "DPX"),
    (b"\x80\x2a\x5f\xd7", "CINEON"),
    (b"8BPS", "PSD"),
)
_BMP_INFO_SIZES = (12, 16, 40, 52, 56, 64, 108, 124)


def image_format(head: bytes) -> str | None:
    """The image format the first bytes of a file belong to (``"PNG"``, ``"TARGA"``...), or None."""
    for magic, name in _MAGIC:
        if head.startswith(magic):
            return name
    if head[:2] == b"BM" and len(head) >= 18 and struct.unpack_from("<I", head, 14)[0] in _BMP_INFO_SIZES:
        return "BMP"
    if head[:4] == b"DDS " and len(head) >= 8 and struct.unpack_from("<I", head, 4)[0] == 124:
        return "DDS"
    if head[:4] == b"RIFF" and head[8:12] == b"WEBP":
        return "WEBP"
    if head[:2] == b"\x01\xda" and len(head) >= 4 and head[2] in (0, 1) and head[3] in (1, 2):
        return "IRIS"
    if _is_tga(head):
        return "TARGA"
    return None


def _is_tga(head: bytes) -> bool:
    """A TGA header: colour-map type 0/1 matching the image type, a real size and pixel depth."""
    if len(head) < 18:
        return False
    cmap_type, image_type = head[1], head[2]
    width, height = struct.unpack_from("<HH", head, 12)
    depth, descriptor = head[16], head[17]
    if cmap_type == 0:
        ok_type = image_type in (2, 3, 10, 11)
    elif cmap_type == 1:
        ok_type = image_type in (1, 9) and head[7] in (15, 16, 24, 32)
    else:
        return False
    return ok_type and width > 0 and height > 0 and depth in (8, 15, 16, 24, 32) and descriptor & 0xC0 == 0


def file_image_format(path: str) -> str | None:
    """``image_format`` of a file's first bytes; None for a file that cannot be read."""
    try:
        with open(path, "rb") as fh:
            return image_format(fh.read(HEAD_BYTES))
    except OSError:
        return None


def has_image_extension(path: str) -> bool:
    """True when the file name ends in the extension of an image format Blender reads."""
    return os.path.splitext(path)[1].lower() in IMAGE_EXTENSIONS
