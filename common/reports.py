# SPDX-License-Identifier: GPL-3.0-or-later
"""Report lines (warnings, infos) said once each, however often a pass raises them. No bpy."""

from __future__ import annotations

from collections.abc import Iterable


class Lines(list):
    """A list of lines in the order first said, each once; calling it adds a line."""

    def __init__(self, lines: Iterable[str] = ()) -> None:
        super().__init__()
        self._seen: set[str] = set()
        for line in lines:
            self(line)

    def __call__(self, line: str) -> None:
        if line not in self._seen:
            self._seen.add(line)
            self.append(line)
