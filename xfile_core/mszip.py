# SPDX-License-Identifier: GPL-3.0-or-later
"""MSZIP, the compression of `tzip`/`bzip` files (docs/format.md#mszip).

After the 16-byte header: a DWORD with the decompressed size *including* the
header, then blocks of ``WORD uncompressed, WORD compressed, 'CK', deflate``.
Each block is a raw deflate stream that may refer back into the previous
block's output, so it is inflated with that output as preset dictionary.
"""

from __future__ import annotations

import os
import struct
import zlib
from concurrent.futures import ThreadPoolExecutor

from .errors import XFileError

BLOCK_SIZE = 32768
_MAX_WINDOW = 32768
_WRITE_DICT = 4096  # how much of the previous block the writer offers as dictionary
# The largest inflated payload read unless the caller asks for more (1 GiB: a text file of about
# 8 million triangles); the size field is a DWORD, so a file may declare up to 4 GiB.
MAX_INFLATED = 1 << 30


def decompress(data: bytes, start: int = 16, source: str = "", max_size: int | None = None) -> bytearray:
    """Inflate the MSZIP payload that begins at ``start`` (just after the header).

    The output is one buffer of the declared size, allocated only after the size is checked
    against ``max_size`` (default ``MAX_INFLATED``) and against what the blocks could hold,
    so a lying size field costs nothing and a real one is held once, not in blocks and again
    joined.
    """
    if len(data) < start + 4:
        raise XFileError("compressed file truncated before its size field", source=source, offset=start)
    (total,) = struct.unpack_from("<I", data, start)
    expected = total - 16
    if expected < 0:
        raise XFileError(
            f"compressed size field {total} is smaller than the header", source=source, offset=start
        )
    limit = MAX_INFLATED if max_size is None else max_size
    if expected > limit:
        raise XFileError(
            f"compressed data declares {expected} bytes, more than the {limit} this reader inflates "
            "(raise the limit to read larger files)",
            source=source,
            offset=start,
        )
    # Each block holds a WORD's worth of output at most, and takes 8 bytes at least.
    most = (len(data) - start - 4) // 8 * 0xFFFF
    if expected > most:
        raise XFileError(
            f"compressed data declares {expected} bytes, more than its blocks can hold ({most})",
            source=source,
            offset=start,
        )
    try:
        out = bytearray(expected)
    except MemoryError:
        raise XFileError(
            f"not enough memory to inflate the {expected} bytes the file declares",
            source=source,
            offset=start,
        ) from None
    pos = start + 4
    size = 0
    previous: bytes | memoryview = b""
    view = memoryview(data)
    target = memoryview(out)
    while pos < len(data):
        if len(data) - pos < 6:
            raise XFileError("compressed block header truncated", source=source, offset=pos)
        raw_size, comp_size = struct.unpack_from("<HH", data, pos)
        if data[pos + 4 : pos + 6] != b"CK":
            raise XFileError(
                f"expected 'CK' block signature, found {bytes(data[pos + 4 : pos + 6])!r}",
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
        if size + raw_size > expected:
            raise XFileError(
                f"compressed data is larger than the declared {expected} bytes", source=source, offset=pos
            )
        try:
            inflater = zlib.decompressobj(-15, zdict=previous) if len(previous) else zlib.decompressobj(-15)
            block = inflater.decompress(view[body_start:body_end], max(raw_size, BLOCK_SIZE) + 1)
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
        target[size : size + raw_size] = block
        previous = target[max(size, size + raw_size - _MAX_WINDOW) : size + raw_size]
        size += raw_size
        pos = body_end
    if size != expected:
        raise XFileError(
            f"compressed data inflates to {size} bytes, the file declares {expected}",
            source=source,
            offset=start,
        )
    return out


def compress(payload: bytes, level: int = 1) -> bytes:
    """MSZIP-encode ``payload``: the size field and 32 KiB blocks chained by dictionary.

    Level 1 deflates five times faster than 6 for files a quarter larger; `.x` files are
    written far more often than their size matters. A block's dictionary is the previous
    block's *input*, so blocks compress independently: zlib releases the GIL, and threads
    use every core. Only the last 4 KiB of it are given: loading a dictionary costs about
    as much as deflating it, and the full 32 KiB made writing 40% slower for files 0.5%
    smaller. (Readers inflate with the whole previous block; any distance into it is valid.)
    """
    starts = range(0, len(payload), BLOCK_SIZE)
    view = memoryview(payload)

    def block(begin: int) -> bytes:
        data = view[begin : begin + BLOCK_SIZE]
        if begin:
            deflater = zlib.compressobj(level, zlib.DEFLATED, -15, zdict=view[begin - _WRITE_DICT : begin])
        else:
            deflater = zlib.compressobj(level, zlib.DEFLATED, -15)
        body = deflater.compress(data) + deflater.flush(zlib.Z_FINISH)
        return struct.pack("<HH", len(data), len(body) + 2) + b"CK" + body

    workers = min(len(starts) // 16, os.cpu_count() or 1)
    if workers > 1:
        with ThreadPoolExecutor(workers) as pool:
            blocks = list(pool.map(block, starts, chunksize=32))
    else:
        blocks = [block(b) for b in starts]
    return struct.pack("<I", len(payload) + 16) + b"".join(blocks)
