# SPDX-License-Identifier: GPL-3.0-or-later
"""Names and strings: bytes in the file, text in the model.

The lexers hand names and strings over as Latin-1 text, which is the file's bytes one for
one. :func:`decode_document` turns them into text: UTF-8 where that is valid, else
Shift-JIS (cp932, the Japanese DirectX 9 tools), else Windows-1252, chosen once for the
whole file (a file whose strings fit no single one is decoded string by string in that
order), or as the caller asks. A decoded non-ASCII value is an :class:`XString` that keeps
the bytes it came from, so writing it unchanged gives the same bytes back
(:func:`encode_document`); any other text is written in the chosen encoding.
"""

from __future__ import annotations

import codecs
import copy
import re

import numpy as np

from .errors import XFileError

# Option values (the importer's and exporter's enum, the CLI's --encoding).
ENCODINGS = ("auto", "utf-8", "shift-jis", "windows-1252")
_CODECS = {"utf-8": "utf-8", "shift-jis": "cp932", "windows-1252": "cp1252"}
_ALIASES = {
    "auto": "auto",
    "utf8": "utf-8",
    "utf-8": "utf-8",
    "shift-jis": "shift-jis",
    "shift_jis": "shift-jis",
    "sjis": "shift-jis",
    "cp932": "shift-jis",
    "windows-1252": "windows-1252",
    "cp1252": "windows-1252",
}
_LABELS = {"utf-8": "UTF-8", "shift-jis": "Shift-JIS", "windows-1252": "Windows-1252"}

# A text-format name: ASCII identifier characters, and bytes of other scripts. In Shift-JIS
# text a character's second byte may be any of 0x40-0xFC, '{' and '\\' included (NAME_BYTES);
# in other text a byte 0x80-0xFF never pairs with the next one (SINGLE_BYTE_NAME_BYTES), and
# the '}' after the UTF-8 of 'い' (E3 81 84) closes its reference. Shared by the lexer and the
# writer so whatever one writes the other reads (``shift_jis_pairs`` chooses per file).
_PAIR = rb"[\x81-\x9f\xe0-\xfc][\x40-\x7e\x80-\xfc]"
NAME_BYTES = rb"(?:[A-Za-z0-9_]|" + _PAIR + rb"|[\x80-\xff])(?:[A-Za-z0-9_\-.]|" + _PAIR + rb"|[\x80-\xff])*"
SINGLE_BYTE_NAME_BYTES = rb"(?:[A-Za-z0-9_]|[\x80-\xff])(?:[A-Za-z0-9_\-.]|[\x80-\xff])*"
# The bytes a text number is made of: a word that starts with a digit is read as a number up
# to the first other byte, and as a name only when that byte can continue a name ('3dsBox',
# '02_-_Default', '3号機'; not '12', '1e5' or '1-2').
_NUMBER_RUN = re.compile(rb"[0-9.eE+\-]*")


def reads_as_name(raw: bytes) -> bool:
    """Whether the bytes of a text word that fits ``NAME_BYTES`` are read as a name, not a number."""
    if not raw[:1].isdigit():
        return True
    rest = raw[_NUMBER_RUN.match(raw).end():]
    return bool(rest) and (rest[0] >= 0x80 or rest[:1].isalpha() or rest[:1] == b"_")


def is_utf8(raw: bytes) -> bool:
    """Whether ``raw`` is valid UTF-8."""
    return _try(raw, "utf-8") is not None


def shift_jis_pairs(data: bytes, encoding: str) -> bool:
    """Whether names in ``data`` may hold Shift-JIS pairs (a second byte such as '}' or '{'):
    the first guess of the reader, which tries the other way when this one does not parse.

    Shift-JIS chosen: yes; Windows-1252 chosen: no (its 'é' before '}' ends the name). Auto
    and UTF-8 (whose names that are not UTF-8 are read as auto): yes when some run of
    non-ASCII bytes outside comments and strings is not UTF-8 (a Shift-JIS character with an
    ASCII second byte ends such a run early). Comments and strings do not count: a
    Windows-1252 '©' in a comment, or a path in a string, says nothing about the names, and
    no pair can hide a string's closing quote."""
    encoding = normalize(encoding)
    if encoding in ("shift-jis", "windows-1252"):
        return encoding == "shift-jis"
    if data.isascii():
        return False
    # What the line holds before each run, kept from run to run: one look back to the line
    # start per run would make a long line of such runs quadratic.
    line_start, seen, comment, quotes = 0, 0, False, 0
    for at, end in _high_runs(data):
        if is_utf8(data[at:end]):
            continue
        newline = data.rfind(b"\n", seen, at)
        if newline >= 0:
            line_start, seen, comment, quotes = newline + 1, newline + 1, False, 0
        if not comment:
            part = data[seen:at]
            comment = b"//" in data[max(line_start, seen - 1) : at] or b"#" in part
            quotes += part.count(b'"')
        seen = at
        if comment or quotes % 2:
            continue  # in a comment, or inside a string
        return True
    return False


def _high_runs(data: bytes) -> list[tuple[int, int]]:
    """(start, end) of each run of bytes >= 0x80: one numpy pass, where a regular expression
    scanning a mostly ASCII file costs ~10 ms a megabyte."""
    at = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) >= 0x80)
    if not len(at):
        return []
    cut = np.flatnonzero(np.diff(at) != 1) + 1
    starts = at[np.concatenate([[0], cut])]
    ends = at[np.concatenate([cut - 1, [len(at) - 1]])] + 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def _latin1_fallback(exc: UnicodeDecodeError):
    """Bytes Windows-1252 leaves undefined (0x81, 0x8D, 0x8F, 0x90, 0x9D) read as Latin-1."""
    return exc.object[exc.start : exc.end].decode("latin-1"), exc.end


codecs.register_error("xfile_latin1", _latin1_fallback)


class XString(str):
    """Decoded text that remembers the bytes it was read from (``raw``) and their ``encoding``."""

    raw: bytes
    encoding: str

    def __new__(cls, text: str, raw: bytes, encoding: str) -> XString:
        obj = super().__new__(cls, text)
        obj.raw = raw
        obj.encoding = encoding
        return obj

    def __reduce__(self):
        return (XString, (str(self), self.raw, self.encoding))


def normalize(encoding: str | None) -> str:
    """``encoding`` as one of :data:`ENCODINGS` (accepts cp932, sjis, utf8, cp1252...)."""
    key = (encoding or "auto").strip().lower()
    if key not in _ALIASES:
        raise XFileError(f"unknown text encoding {encoding!r}: expected one of {', '.join(ENCODINGS)}")
    return _ALIASES[key]


def label(encoding: str) -> str:
    """How an encoding reads in a message ("Shift-JIS")."""
    return _LABELS.get(normalize(encoding), "auto")


def _try(raw: bytes, encoding: str) -> str | None:
    try:
        return raw.decode(_CODECS[encoding])
    except UnicodeDecodeError:
        return None


def decode_bytes(raw: bytes, encoding: str = "auto") -> str:
    """One name or string's bytes as text; ASCII stays a plain ``str``, the rest an XString."""
    if raw.isascii():
        return raw.decode("ascii")
    encoding = normalize(encoding)
    order = ("utf-8", "shift-jis") if encoding == "auto" else (encoding,)
    for enc in order:
        text = _try(raw, enc)
        if text is not None:
            return XString(text, raw, enc)
    if encoding in ("auto", "windows-1252"):
        return XString(raw.decode("cp1252", "xfile_latin1"), raw, "windows-1252")
    raise XFileError(f"{raw[:40]!r} is not valid {label(encoding)}")


def detect(raws: list[bytes]) -> str:
    """The first of UTF-8, Shift-JIS that decodes every one of ``raws``, else Windows-1252."""
    for enc in ("utf-8", "shift-jis"):
        if all(_try(r, enc) is not None for r in raws):
            return enc
    return "windows-1252"


def raw_bytes(text: str, encoding: str = "auto") -> bytes:
    """The bytes ``text`` stands for in a file: what it was read from (an XString), else
    ``text`` encoded in ``encoding`` (auto: UTF-8). For code that must try the file's own
    bytes, such as texture lookup trying other decodings of a file name."""
    raw = getattr(text, "raw", None)
    if isinstance(raw, bytes):
        return raw
    encoding = normalize(encoding)
    codec = _CODECS.get(encoding, "utf-8")
    try:
        return text.encode(codec)
    except UnicodeEncodeError as exc:
        bad = exc.object[exc.start : exc.end]
        raise XFileError(f"{text!r}: {bad!r} cannot be written in {label(encoding)}") from None


def decodings(text: str) -> list[str]:
    """Every distinct reading of ``text``'s bytes (UTF-8, Shift-JIS, Windows-1252), ``text`` first."""
    raw = raw_bytes(text)
    out = [str(text)]
    for enc in ("utf-8", "shift-jis", "windows-1252"):
        other = _try(raw, enc) if enc != "windows-1252" else raw.decode("cp1252", "xfile_latin1")
        if other is not None and other not in out:
            out.append(other)
    return out


# -- whole documents -------------------------------------------------------------------------------
def _strings_of(value, out: list) -> None:
    if isinstance(value, str):
        if not value.isascii():
            out.append(value)
    elif isinstance(value, dict):
        for v in value.values():
            _strings_of(v, out)
    elif isinstance(value, list):
        for v in value:
            if isinstance(v, (str, dict)):
                _strings_of(v, out)


def _walk(objects: list):
    """Every DataObject and Reference below ``objects``, parents first."""
    stack = list(reversed(objects))
    while stack:
        item = stack.pop()
        yield item
        children = getattr(item, "children", None)
        if children:
            stack.extend(reversed(children))


def _map_value(value, fn):
    if isinstance(value, str):
        return fn(value) if not value.isascii() else value
    if isinstance(value, dict):
        return {k: _map_value(v, fn) for k, v in value.items()}
    if isinstance(value, list) and value and isinstance(value[0], (str, dict)):
        return [_map_value(v, fn) for v in value]
    return value


def _has_text(item) -> bool:
    name = item.name
    if name is not None and not name.isascii():
        return True
    found: list = []
    _strings_of(getattr(item, "members", None) or {}, found)
    return bool(found)


def decode_document(doc, encoding: str = "auto") -> str:
    """Decode every name and string of ``doc`` (Latin-1 as lexed) in place; returns the
    encoding used (for auto, the one the file's strings fit, "" when all are ASCII)."""
    encoding = normalize(encoding)
    items = [it for it in _walk(doc.objects) if _has_text(it)]
    if not items:
        doc.encoding = ""
        return ""
    latin: list[str] = []
    for it in items:
        if it.name is not None and not it.name.isascii():
            latin.append(it.name)
        _strings_of(getattr(it, "members", None) or {}, latin)
    raws = [s.encode("latin-1") for s in latin]
    chosen = detect(raws) if encoding == "auto" else encoding
    # A file that fits no single encoding is read string by string (auto order).
    per_string = "auto" if encoding == "auto" and chosen == "windows-1252" else chosen

    invalid: list[bytes] = []

    def fn(text: str) -> str:
        raw = text.encode("latin-1")
        try:
            return decode_bytes(raw, per_string)
        except XFileError:  # not valid in the encoding asked for: read as auto would
            invalid.append(raw)
            return decode_bytes(raw, "auto")

    for it in items:
        if it.name is not None and not it.name.isascii():
            it.name = fn(it.name)
        members = getattr(it, "members", None)
        if members:
            it.members = {k: _map_value(v, fn) for k, v in members.items()}
    if invalid:
        doc.warnings.append(
            f"{len(invalid)} names or strings are not valid {label(chosen)} (for example "
            f"{invalid[0][:40]!r}); they are read as {label(decode_bytes(invalid[0], 'auto').encoding)}"
        )
    doc.encoding = chosen
    return chosen


def encode_document(doc, encoding: str = "auto", keep_raw: bool = True):
    """A copy of ``doc`` whose names and strings are Latin-1 text of the bytes to write:
    an XString's own bytes (unless not ``keep_raw``), other text encoded in ``encoding``
    (auto: the encoding the document was read with, else UTF-8). ``doc`` itself is returned
    when all is ASCII or it is such a copy already."""
    if getattr(doc, "_encoded", False) or not any(_has_text(it) for it in _walk(doc.objects)):
        return doc
    encoding = normalize(encoding)
    if encoding == "auto":
        encoding = getattr(doc, "encoding", "") or "utf-8"

    def fn(text: str) -> str:
        return raw_bytes(text if keep_raw else str(text), encoding).decode("latin-1")

    new = copy.copy(doc)
    new._encoded = True
    new.objects = [copy.copy(o) for o in doc.objects]
    stack = list(new.objects)
    while stack:
        item = stack.pop()
        if item.name is not None and not item.name.isascii():
            item.name = fn(item.name)
        members = getattr(item, "members", None)
        if members:
            item.members = {k: _map_value(v, fn) for k, v in members.items()}
        children = getattr(item, "children", None)
        if children:
            item.children = [copy.copy(c) for c in children]
            stack.extend(item.children)
    return new


def plain(doc) -> None:
    """Forget the bytes behind ``doc``'s decoded text (in place): it is written as new text."""
    def fn(text: str) -> str:
        return str(text)

    for item in _walk(doc.objects):
        if isinstance(item.name, XString):
            item.name = str(item.name)
        members = getattr(item, "members", None)
        if members:
            item.members = {k: _map_value(v, fn) for k, v in members.items()}
