"""MSZIP, the compression of `tzip`/`bzip` files (FORMAT.md §4).

After the 16-byte header: a DWORD with the decompressed size *including* the
header, then blocks of ``WORD uncompressed, WORD compressed, 'CK', deflate``.
Each block is a raw deflate stream that may refer back into the previous
block's output, so it is inflated with that output as preset dictionary.
"""

from __future__ import annotations

import struct
import zlib

from .errors import XFileError

BLOCK_SIZE = 32768
_MAX_WINDOW = 32768


def decompress(data: bytes, start: int = 16, source: str = "") -> bytes:
    """Inflate the MSZIP payload that begins at ``start`` (just after the header)."""
    if len(data) < start + 4:
        raise XFileError("compressed file truncated before its size field", source=source, offset=start)
    (total,) = struct.unpack_from("<I", data, start)
    expected = total - 16
    if expected < 0:
        raise XFileError(
            f"compressed size field {total} is smaller than the header", source=source, offset=start
        )
    pos = start + 4
    out = bytearray()
    previous = b""
    while pos < len(data):
        if len(data) - pos < 6:
            raise XFileError("compressed block header truncated", source=source, offset=pos)
        raw_size, comp_size = struct.unpack_from("<HH", data, pos)
        if data[pos + 4 : pos + 6] != b"CK":
            raise XFileError(
                f"expected 'CK' block signature, found {data[pos + 4 : pos + 6]!r}",
                source=source,
                offset=pos + 4,
            )
        body_start, body_end = pos + 6, pos + 4 + comp_size
        if comp_size < 2 or body_end > len(data):
            raise XFileError(
                f"compressed block of {comp_size} bytes runs past the end of the file",
                source=source,
                offset=pos + 2,
            )
        if raw_size == 0 and comp_size == 2:
            raise XFileError("empty compressed block", source=source, offset=pos)
        try:
            inflater = zlib.decompressobj(-15, zdict=previous) if previous else zlib.decompressobj(-15)
            block = inflater.decompress(data[body_start:body_end], BLOCK_SIZE + 1)
            if not inflater.eof:
                raise XFileError(
                    "compressed block does not end its deflate stream", source=source, offset=body_start
                )
        except zlib.error as exc:
            raise XFileError(f"broken compressed block: {exc}", source=source, offset=body_start) from None
        if len(block) != raw_size:
            raise XFileError(
                f"compressed block inflates to {len(block)} bytes, its header says {raw_size}",
                source=source,
                offset=pos,
            )
        out += block
        if len(out) > expected:
            raise XFileError(
                f"compressed data is larger than the declared {expected} bytes", source=source, offset=pos
            )
        previous = block[-_MAX_WINDOW:]
        pos = body_end
    if len(out) != expected:
        raise XFileError(
            f"compressed data inflates to {len(out)} bytes, the file declares {expected}",
            source=source,
            offset=start,
        )
    return bytes(out)


def compress(payload: bytes, level: int = 1) -> bytes:
    """MSZIP-encode ``payload``: the size field and 32 KiB blocks chained by dictionary.

    Level 1 deflates five times faster than 6 for files a quarter larger; `.x` files are
    written far more often than their size matters.
    """
    parts = [struct.pack("<I", len(payload) + 16)]
    previous = b""
    for begin in range(0, len(payload), BLOCK_SIZE):
        block = payload[begin : begin + BLOCK_SIZE]
        if previous:
            deflater = zlib.compressobj(level, zlib.DEFLATED, -15, zdict=previous)
        else:
            deflater = zlib.compressobj(level, zlib.DEFLATED, -15)
        body = deflater.compress(block) + deflater.flush(zlib.Z_FINISH)
        parts.append(struct.pack("<HH", len(block), len(body) + 2) + b"CK" + body)
        previous = block
    return b"".join(parts)
