# SPDX-License-Identifier: GPL-3.0-or-later
"""Whether a path is a file worth reading, asked before anything opens it or Blender works.

A named pipe or a device passed as a model (``x_convert /dev/zero``, a FIFO with a `.x`
name in a folder) would block or never end a read: only ``stat`` is asked, and the answer
says what it is. A `.x` input must begin with the 16-byte header, and no input may be
empty: checked on 16 bytes before Blender reads its home file for the conversion, so that
10,000 empty files fail in moments. No bpy here.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..xfile_core.errors import XFileError
from ..xfile_core.header import HEADER_SIZE, parse_header

_KINDS = ((stat.S_ISFIFO, "a named pipe"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"), (stat.S_ISDIR, "a folder"))


def not_regular(path: str | os.PathLike) -> str:
    """Why ``path`` is no file to read, 'not a regular file (a named pipe)'; '' for a regular
    file and for a path that does not exist (the caller says 'no such file')."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return ""
    if stat.S_ISREG(mode):
        return ""
    kind = next((name for test, name in _KINDS if test(mode)), "")
    return "not a regular file" + (f" ({kind})" if kind else "")


def check_start(path: str | os.PathLike, is_x: bool) -> None:
    """XFileError for a regular file that cannot convert: a `.x` (``is_x``) without its header,
    or an empty file."""
    with open(path, "rb") as fh:
        head = fh.read(HEADER_SIZE)
    if is_x:
        parse_header(head, source=str(path))
    elif not head:
        raise XFileError("the file is empty", source=str(Path(path)))
