# SPDX-License-Identifier: GPL-3.0-or-later
"""An exclusive lock on a file, held across processes (no bpy): shards and workers writing
into one asset library take turns at its shared files.

``fcntl.flock`` where there is one (Linux, macOS), ``msvcrt.locking`` on Windows. The lock
goes with the process: one that dies holding it frees it.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator

try:
    import fcntl
except ImportError:  # Windows
    fcntl = None
    import msvcrt


@contextlib.contextmanager
def locked(path: str | os.PathLike) -> Iterator[None]:
    """Hold the lock on ``path`` (created if missing) for the ``with`` block; waits for it."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_EX)
        else:
            while True:  # LK_LOCK itself gives up after 10 s
                try:
                    msvcrt.locking(fd, msvcrt.LK_LOCK, 1)
                    break
                except OSError:
                    time.sleep(0.1)
        try:
            yield
        finally:
            if fcntl is not None:
                fcntl.flock(fd, fcntl.LOCK_UN)
            else:
                os.lseek(fd, 0, os.SEEK_SET)
                msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
    finally:
        os.close(fd)
