# SPDX-License-Identifier: GPL-3.0-or-later
"""Atomic file writing: a temporary file in the target's folder, checked, synced, then renamed.

An existing file is only ever replaced by a complete one: the bytes go to a temporary file
beside it, whose size is checked against what was written (and, for callers that pass one,
a read-back check of what is on disk), which is flushed to the disk with ``fsync`` and then
renamed over the target in one step; the folder is synced too, so that the rename survives a
crash. A full disk or a file size limit fails the write and leaves the old file as it was.

Temporary names are short (``TEMP_PREFIX``, the process id, 8 random characters), never built
from the target's name: a target name of 255 bytes, the most a file system allows, works too.
The process id lets whoever ran a process that was killed remove its leftovers.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterable

from .errors import XFileError

TEMP_PREFIX = ".xtmp"


def temp_prefix(pid: int | None = None) -> str:
    """The start of every temporary name process ``pid`` (default: this one) makes."""
    return f"{TEMP_PREFIX}{os.getpid() if pid is None else pid}-"


def file_mode(path: str) -> int:
    """Keep an existing file's permissions; new files get the usual umask-based mode, not mkstemp's 0600."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def fsync_path(path: str) -> None:
    """Flush a written file (or a folder's entries) to the disk."""
    flags = (os.O_RDONLY | getattr(os, "O_DIRECTORY", 0)) if os.path.isdir(path) else os.O_RDONLY
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_folder(folder: str) -> None:
    """Sync a folder after a rename in it, where the system allows that (not on Windows)."""
    with contextlib.suppress(OSError):
        fsync_path(folder)


def write_atomically(path: str | os.PathLike, chunks: Iterable[bytes],
                     verify: Callable[[str], None] | None = None) -> None:
    """Write ``chunks`` to ``path`` through a temporary file in the same folder and a rename.

    ``verify(temp_path)`` may read the written file back and raise XFileError; the target is
    then left as it was. Every failure is an XFileError naming ``path``.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise XFileError(f"cannot write the file: the folder {folder} does not exist", source=path)
    fd, tmp = -1, ""
    try:
        fd, tmp = tempfile.mkstemp(prefix=temp_prefix(), suffix=".tmp", dir=folder)
        expected = 0
        with os.fdopen(fd, "wb") as f:
            fd = -1
            for chunk in chunks:
                f.write(chunk)
                expected += len(chunk)
            f.flush()
            os.fsync(f.fileno())
            size = os.fstat(f.fileno()).st_size
        if size != expected:
            raise XFileError(f"cannot write the file: {size} of {expected} bytes reached the disk",
                             source=path)
        if verify is not None:
            try:
                verify(tmp)
            except XFileError as exc:
                raise XFileError(f"the written file reads back wrong: {exc.reason}", source=path) from None
        os.chmod(tmp, file_mode(path))
        os.replace(tmp, path)
        tmp = ""
        fsync_folder(folder)
    except OSError as exc:
        raise XFileError(f"cannot write the file: {exc.strerror or exc}", source=path) from None
    finally:
        if fd >= 0:
            os.close(fd)
        if tmp and os.path.exists(tmp):
            os.unlink(tmp)
