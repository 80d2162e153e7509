# SPDX-License-Identifier: GPL-3.0-or-later
"""`.x` identifiers: make Blender names safe and unique; the changed names are reported in one line."""

from __future__ import annotations

import re
from collections.abc import Callable

from ..xfile_core.errors import XFileError
from ..xfile_core.strings import XString, raw_bytes
from .custom_data import file_name

# FORMAT.md §2.1: writers stick to [A-Za-z_][A-Za-z0-9_]* (Wine and Assimp accept more,
# but D3DX-era loaders do not). Letters and digits of other scripts are kept too (Japanese
# tools write Shift-JIS names), when the file's text encoding can hold them.
_VALID = re.compile(r"[^\W\d]\w*\Z")
_BAD_CHAR = re.compile(r"[^\w]")


def _encodable(text: str, encoding: str) -> bool:
    try:
        raw_bytes(text, encoding)
    except XFileError:
        return False
    return True


# Words the text lexer (xfile_core/text_lexer.py) reads as keywords, in any case, so never
# as a name: `Frame Array {` fails with "expected '{' after Frame, found 'array'". D3DX's
# lexer is case-insensitive for them too. A name that is one of them gets a "_" appended.
RESERVED = frozenset({
    "TEMPLATE", "ARRAY", "WORD", "DWORD", "FLOAT", "DOUBLE", "CHAR", "UCHAR", "SWORD", "SDWORD",
    "VOID", "STRING", "UNICODE", "CSTRING", "BYTE", "ULONGLONG", "LPSTR",
})


def make_safe(name: str, encoding: str = "utf-8") -> str:
    """``name`` with every character that is no letter, digit or ``_`` (or that ``encoding``
    cannot hold) replaced by ``_``, no leading digit, and not a reserved word."""
    safe = _BAD_CHAR.sub("_", name)
    if not safe.isascii():
        safe = "".join(c if c.isascii() or _encodable(c, encoding) else "_" for c in safe)
    if not safe or safe[0].isdigit():
        safe = "_" + safe
    if safe.upper() in RESERVED:
        safe += "_"
    return safe


_NUMBERED = re.compile(r"\.\d{3,}\Z")


def unnumbered(name: str) -> str:
    """``name`` without the ``.001`` Blender adds to keep names unique."""
    return _NUMBERED.sub("", name)


def full_name(id_block) -> str:
    """The name to write for a datablock: the importer's ``x_name`` (the whole name from the
    file, which Blender cut at 63 bytes) while the datablock still has the cut name, else its
    name (the user renamed it since)."""
    name = id_block.name
    kept = id_block.get("x_name")
    if not isinstance(kept, str) or not kept:
        return file_name(id_block, name)
    # Blender may also have numbered the cut name (".001") to keep it unique.
    stem = unnumbered(name)
    return file_name(id_block, kept if stem and kept.startswith(stem) else name)


class NameTable:
    """Gives each Blender name of one kind (frames, meshes, materials) a unique valid identifier."""

    def __init__(self, kind: str, warn: Callable[[str], None], encoding: str = "utf-8") -> None:
        self.kind = kind
        self.warn = warn
        self.encoding = encoding  # the export's text encoding: names it cannot hold are made safe
        self._used: set[str] = set()
        self._given: dict[object, str] = {}

    def name_for(self, key: object, name: str, quiet: bool = False) -> str:
        """The identifier for ``key`` (first call decides; later calls return the same).

        ``quiet``: no warning (for frames the user never named, e.g. instanced copies)."""
        if key in self._given:
            return self._given[key]
        # A name with the file's own bytes (XString) reads back as it did; no reserved word does.
        keep = name.upper() not in RESERVED and (isinstance(name, XString) or (
            _VALID.match(name) is not None and (name.isascii() or _encodable(name, self.encoding))))
        base = name if keep else make_safe(name, self.encoding)
        out = base
        n = 1
        while out in self._used:
            out = f"{base}_{n}"
            n += 1
        self._used.add(out)
        self._given[key] = out
        if out != name and not quiet:
            why = ("is a reserved word of the .x format" if name.upper() in RESERVED
                   else "is not a valid .x identifier" if base != name else "is already used")
            # A collector that sums renames up (exporter._Warnings) gets them one by one.
            renamed = getattr(self.warn, "renamed", None)
            if renamed is not None:
                renamed(self.kind, name, out, why)
            else:
                self.warn(rename_message(self.kind, name, out, why))
        return out


def rename_message(kind: str, name: str, out: str, why: str) -> str:
    """The warning for one changed name."""
    return f"{kind} name '{name}' {why}; written as '{out}'"


def _plural(kind: str) -> str:
    return kind + ("es" if kind.endswith(("sh", "s", "x")) else "s")


def renames_summary(renames: list[tuple[str, str, str, str]]) -> str:
    """One line for many changed names: the count per kind and the first as an example."""
    if len(renames) == 1:
        return rename_message(*renames[0])
    kinds: dict[str, int] = {}
    for kind, *_ in renames:
        kinds[kind] = kinds.get(kind, 0) + 1
    per_kind = ", ".join(f"{n} {_plural(kind) if n > 1 else kind}" for kind, n in kinds.items())
    kind, name, out, _ = renames[0]
    return (f"{len(renames)} names changed to valid, unique .x identifiers ({per_kind}), "
            f"e.g. {kind} '{name}' written as '{out}'")
