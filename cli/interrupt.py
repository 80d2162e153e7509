# SPDX-License-Identifier: GPL-3.0-or-later
"""Ctrl-C during x_convert: the batch stops at once, says how far it got, and exits 130.

Blender's operators catch every exception their Python code raises, a KeyboardInterrupt
included, print its traceback and fail with a RuntimeError, and some handlers (Cycles'
``version_update``) swallow it: so the SIGINT handler installed for the run also remembers
that it came (:func:`interrupted`), and the conversion raises KeyboardInterrupt again after
such a call (:func:`check`). No bpy.
"""

from __future__ import annotations

import signal
import threading

EXIT_CODE = 130  # 128 + SIGINT, what a shell reports for a command stopped by Ctrl-C

_state = {"interrupted": False, "deferring": False, "pending": False}


def interrupted() -> bool:
    """Whether a Ctrl-C came during this run."""
    return _state["interrupted"]


def check() -> None:
    """Raise KeyboardInterrupt when a Ctrl-C came (and something swallowed it since)."""
    if _state["interrupted"]:
        raise KeyboardInterrupt


def _handler(signum, frame) -> None:
    _state["interrupted"] = True
    if _state["deferring"]:
        _state["pending"] = True
        return
    raise KeyboardInterrupt


class deferred:
    """Hold a Ctrl-C that comes inside the block until the block ends, then raise it.

    For steps that must happen whole or not at all: a finished file counted but its line not
    printed would make ``interrupted after N`` disagree with the lines shown."""

    def __enter__(self):
        self.outer = _state["deferring"]
        _state["deferring"] = True
        return self

    def __exit__(self, *exc) -> None:
        _state["deferring"] = self.outer
        if not self.outer and _state["pending"]:
            _state["pending"] = False
            raise KeyboardInterrupt


class Handling:
    """Install the SIGINT handler for one run (main thread only) and put the previous one back."""

    def __enter__(self):
        _state.update(interrupted=False, deferring=False, pending=False)
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGINT, _handler)
        return self

    def __exit__(self, *exc) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
