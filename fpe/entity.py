# SPDX-License-Identifier: GPL-3.0-or-later
"""The FPS Creator / GameGuru entity file (``.fpe``) as text: read, and write back (no bpy here).

An ``.fpe`` is ``;`` comments and ``key = value`` lines, in the Windows code page. Parsing
keeps every line and its line break, so ``render`` with no changes gives the file's bytes
back exactly, and with changes rewrites only the values that changed (keeping the key and
the spacing before the value) and appends keys the file did not have.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

CLIP_KEY = re.compile(r"anim\d+$", re.IGNORECASE)
CLIP_VALUE = re.compile(r"\s*(-?\d+)\s*,\s*(-?\d+)\s*$")
USED_KEYS = ("model", "textured")  # what the importer turns into Blender data (with the clips)
ENCODINGS = ("utf-8", "cp1252", "latin-1")  # latin-1 reads any bytes, so this always decodes
_BREAK = re.compile(r"(\r\n|\n|\r)")


@dataclass
class FpeField:
    """One ``key = value`` line: its line number (0-based), key as written, value stripped."""

    line: int
    key: str
    value: str


@dataclass
class Entity:
    """A parsed ``.fpe``: its lines and line breaks as read, and its fields in order."""

    path: str
    data: bytes
    encoding: str
    lines: list[str]
    breaks: list[str]
    fields: list[FpeField] = field(default_factory=list)

    @property
    def name(self) -> str:
        """The entity's name: its file name without ``.fpe``."""
        return os.path.splitext(os.path.basename(self.path))[0]

    def get(self, key: str) -> str | None:
        """The first value of ``key`` (any case), or None."""
        key = key.lower()
        return next((f.value for f in self.fields if f.key.lower() == key), None)

    def clips(self) -> list[tuple[str, int, int]]:
        """The clip ranges ``animN = start,end``, in file order."""
        out = []
        for f in self.fields:
            m = CLIP_VALUE.match(f.value) if CLIP_KEY.match(f.key) else None
            if m:
                out.append((f.key, int(m.group(1)), int(m.group(2))))
        return out

    def kept_fields(self) -> dict[str, str]:
        """The fields the importer does not turn into Blender data (first value of a repeated key)."""
        out: dict[str, str] = {}
        clip_keys = {k.lower() for k, _s, _e in self.clips()}
        for f in self.fields:
            low = f.key.lower()
            if low in USED_KEYS or low in clip_keys:
                continue
            out.setdefault(f.key, f.value)
        return out


def parse_entity(data: bytes, path: str = "") -> Entity:
    """Split ``.fpe`` bytes into lines and fields (text: UTF-8, else Windows-1252, else Latin-1)."""
    for enc in ENCODINGS:
        try:
            text = data.decode(enc)
            break
        except UnicodeDecodeError:
            continue
    parts = _BREAK.split(text)
    ent = Entity(path=path, data=data, encoding=enc, lines=parts[0::2], breaks=parts[1::2])
    for i, line in enumerate(ent.lines):
        body = line.strip()
        if not body or body.startswith(";") or "=" not in body:
            continue
        key, value = body.split("=", 1)
        if key.strip():
            ent.fields.append(FpeField(i, key.strip(), value.strip()))
    return ent


def render(ent: Entity, changes: dict[str, str] | None = None) -> bytes:
    """The entity's bytes with ``changes`` (key, any case -> new value) applied.

    A changed key rewrites its first line; a key the file lacks is appended as ``key = value``.
    """
    changes = {k.lower(): (k, v) for k, v in (changes or {}).items()}
    lines = list(ent.lines)
    done: set[str] = set()
    for f in ent.fields:
        low = f.key.lower()
        if low in done or low not in changes:
            continue
        done.add(low)
        new = changes[low][1]
        if new == f.value:
            continue
        line = lines[f.line]
        eq = line.index("=") + 1
        space = line[eq:len(line) - len(line[eq:].lstrip())]
        lines[f.line] = line[:eq] + space + new
    breaks = list(ent.breaks)
    newline = breaks[0] if breaks else "\r\n"
    for low, (key, value) in changes.items():
        if low not in done and ent.get(low) is None:
            if lines and lines[-1] == "":  # the file ended with a line break: add before the end
                lines.insert(len(lines) - 1, f"{key} = {value}")
            else:
                lines.append(f"{key} = {value}")
            breaks.append(newline)
    out = "".join(line + (breaks[i] if i < len(breaks) else "") for i, line in enumerate(lines))
    try:
        return out.encode(ent.encoding)
    except UnicodeEncodeError:
        return out.encode("utf-8")
