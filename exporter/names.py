# SPDX-License-Identifier: GPL-3.0-or-later
"""`.x` identifiers: make Blender names safe and unique; the changed names are reported in one line.

What the readers accept in a name was measured with the readers of ``../shared/tools/clients``
and Assimp (docs/round-trip.md#names): every one reads any byte in a binary name; in text, Wine's
d3dxof (D3DX) reads only ``A-Z a-z 0-9 _ -``, Irrlicht and Assimp anything but spaces, and
this add-on's own reader letters, digits, ``_``, ``-`` and ``.`` (``-`` and ``.`` not first)
and the bytes of other scripts. A name keeps what the readers of the export's target read in
its encoding and what our reader reads back (binary names stay text names too, so that the
file converts to text): :class:`NameRule`.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Callable
from dataclasses import dataclass

from ..common import contract
from ..xfile_core.errors import XFileError
from ..xfile_core.strings import XString, label, raw_bytes, reads_as_name
from .custom_data import file_name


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

_WORD = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_")
# Targets read by Wine's d3dxof or a loader like it (Dark Basic Pro's ConvX, XNA's importer,
# MikuMikuDance): no '.' in a text name.
D3DXOF_TARGETS = frozenset({"D3DX", "GAMEGURU", "XNA", "MMD"})
WHO_NO_DOT = "D3DX (Wine's d3dxof) reads in no text name"
WHO_NO_PUNCTUATION = "D3DX, Panda3D and io_scene_x's own reader read in no name"
WHO_NO_PARENS = "D3DX and io_scene_x's own reader read in no name"


@dataclass(frozen=True)
class NameRule:
    """The ASCII punctuation names keep beyond letters, digits and ``_`` (never first), and
    why a '.' is changed where it is not kept."""

    punctuation: frozenset = frozenset("-.")
    no_dot: str = ""  # the reason a '.' is changed ("" while it is kept)


WIDE = NameRule()  # Irrlicht, Assimp, every binary file: what our own reader reads
D3DXOF_TEXT = NameRule(frozenset("-"), WHO_NO_DOT)


def name_rule(target: str, fmt: str) -> NameRule:
    """The rule for an export to ``target`` (exporter/targets.py) in encoding ``fmt``."""
    return D3DXOF_TEXT if target in D3DXOF_TARGETS and fmt in ("txt", "tzip") else WIDE


def _kept_char(c: str, rule: NameRule, encoding: str) -> bool:
    if c in _WORD or c in rule.punctuation:
        return True
    if c.isascii():
        return False
    # Other scripts are bytes to every reader that reads them: kept where the encoding holds them,
    # but not spaces and control characters (U+3000, U+00A0 end a name for a reader that splits at them).
    return unicodedata.category(c)[0] not in "ZC" and _encodable(c, encoding)


def why_changed(name: str, rule: NameRule = WIDE, encoding: str = "utf-8") -> str | None:
    """Why ``name`` cannot be written as it is under ``rule`` (None: it can)."""
    if not name:
        return "is empty"
    if name.upper() in RESERVED:
        return "is a reserved word of the .x format"
    for c in name:
        if _kept_char(c, rule, encoding):
            continue
        if c == ".":
            return f"has '.', which {rule.no_dot}"
        if c.isspace():
            return "has a space, which ends a name in .x text"
        if c in "()":
            return f"has '{c}', which {WHO_NO_PARENS}"
        if c.isascii():
            return f"has {c!r}, which {WHO_NO_PUNCTUATION}"
        if unicodedata.category(c)[0] in "ZC":
            return f"has {c!r} (U+{ord(c):04X}), a space or control character"
        return f"has {c!r}, which cannot be written in {label(encoding)}"
    if name[0] in "-.":
        return f"starts with '{name[0]}', which io_scene_x's own reader does not read"
    if not reads_as_name(name.encode("utf-8")):
        return "would be read as a number"
    return None


def make_safe(name: str, encoding: str = "utf-8", rule: NameRule = WIDE) -> str:
    """``name`` with every character ``rule`` does not keep (or ``encoding`` cannot hold)
    replaced by ``_``, a ``_`` before a leading '-' or '.' or a name read as a number, and not
    a reserved word."""
    safe = "".join(c if _kept_char(c, rule, encoding) else "_" for c in name)
    if not safe or safe[0] in "-." or not reads_as_name(safe.encode("utf-8")):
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
    kept = id_block.get(contract.NAME)
    if not isinstance(kept, str) or not kept:
        return file_name(id_block, name)
    # Blender may also have numbered the cut name (".001") to keep it unique.
    stem = unnumbered(name)
    return file_name(id_block, kept if stem and kept.startswith(stem) else name)


class NameTable:
    """Gives each Blender name of one kind (frames, meshes, materials) a unique valid identifier.

    Names valid as they are keep them; a changed or repeated name takes the first of ``base``,
    ``base_1``, ``base_2``... that nobody uses and nobody holds validly (:meth:`reserve`, called
    for every name of the kind before the walk), so that ``Box.001`` made safe never takes the
    name of the real ``Box_001`` whatever the walk order, and only invalid names are reported."""

    def __init__(self, kind: str, warn: Callable[[str], None], encoding: str = "utf-8",
                 rule: NameRule = WIDE) -> None:
        self.kind = kind
        self.warn = warn
        self.encoding = encoding  # the export's text encoding: names it cannot hold are made safe
        self.rule = rule  # what the export's target reads in its encoding
        self._used: set[str] = set()
        self._reserved: set[str] = set()
        self._given: dict[object, str] = {}

    def _why(self, name: str) -> str | None:
        # A name with the file's own bytes (XString) reads back as it did; no reserved word does.
        if isinstance(name, XString) and name.upper() not in RESERVED:
            return None
        return why_changed(name, self.rule, self.encoding)

    def reserve(self, name: str) -> None:
        """Hold ``name`` for its owner when it is valid as it is: no rename takes it."""
        if self._why(name) is None:
            self._reserved.add(str(name))

    def name_for(self, key: object, name: str, quiet: bool = False) -> str:
        """The identifier for ``key`` (first call decides; later calls return the same).

        ``quiet``: no warning (for frames the user never named, e.g. instanced copies)."""
        if key in self._given:
            return self._given[key]
        why = self._why(name)
        if why is None and name not in self._used:
            out = name
        else:
            base = name if why is None else make_safe(name, self.encoding, self.rule)
            out, n = base, 1
            while out in self._used or out in self._reserved:
                out = f"{base}_{n}"
                n += 1
        self._used.add(out)
        self._given[key] = out
        if out != name and not quiet:
            why = why or "is already used"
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
    kind, name, out, why = renames[0]
    return (f"{len(renames)} names changed to valid, unique .x identifiers ({per_kind}), "
            f"e.g. {kind} '{name}' written as '{out}' (it {why})")
