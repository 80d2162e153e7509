# SPDX-License-Identifier: GPL-3.0-or-later
"""The generic tree to bytes, in every encoding, and atomic file writing.

Text follows the canonical separator grammar (docs/format.md#text-separators): every value ends
with ';', array elements are separated by ',', and a struct's own ';' stacks
on its last member's. Bulk arrays are formatted with one ``%`` operation over a
format string built per element shape, never value by value in Python.
Binary merges consecutive numbers into integer and float lists (docs/format.md#binary-number-lists).
"""

from __future__ import annotations

import itertools
import os
import re
import struct

import numpy as np

from .atomic import write_atomically
from .errors import XFileError
from .header import FLOAT_SIZES, FORMATS, HEADER_SIZE, VERSIONS, Header, parse_header
from .model import Scene
from .mszip import compress
from .standard_templates import standard_registry
from .strings import NAME_BYTES, SINGLE_BYTE_NAME_BYTES, encode_document, is_utf8, reads_as_name
from .templates import (
    FLOAT_TYPES,
    INT_TYPES,
    STRING_TYPES,
    Member,
    Template,
    TemplateRegistry,
)
from .text_format import format_table
from .tree import DataObject, Document, Reference, Rows

__all__ = ["FORMATS", "write_atomically", "write_bytes", "write_file", "write_tree", "write_tree_bytes"]

# Names as the lexer reads them (bytes of other scripts included); one that starts with a
# digit must not read as a number (strings.reads_as_name).
_NAME_OK = re.compile(NAME_BYTES.decode("latin-1") + r"\Z")
_SINGLE_NAME_OK = re.compile(SINGLE_BYTE_NAME_BYTES.decode("latin-1") + r"\Z")
_MAX_INDENT = 16
# Below this many values, % formatting is fast enough and keeps fields unpadded.
_VECTORIZE_FROM = 512
# Line-based readers (Panda3D's lexer, many hand-written ones) choke on long lines: a flat
# number list is wrapped at about _LINE characters, and a list inside one record (an n-gon's
# indexes, a key's values) after _PER_RECORD_LINE numbers, so a 4x4 matrix key stays one line.
_LINE = 120
_PER_RECORD_LINE = 16


def _check_options(fmt: str, float_size: int) -> None:
    if fmt not in FORMATS:
        raise XFileError(f"unknown format {fmt!r}: expected one of {', '.join(FORMATS)}")
    if float_size not in FLOAT_SIZES:
        raise XFileError(f"unknown float size {float_size!r}: expected 32 or 64")


def _check_name(name: str, what: str) -> None:
    """A name (its bytes as Latin-1 text) must read back as one token whichever way a reader
    splits names: bytes no reader pairs, or Shift-JIS pairs in bytes that are not UTF-8 (so
    the reader pairs them: ``strings.shift_jis_pairs``). Names are always followed by a space."""
    raw = name.encode("latin-1")
    if reads_as_name(raw) and (_SINGLE_NAME_OK.match(name) or (_NAME_OK.match(name) and not is_utf8(raw))):
        return
    raise XFileError(f"{what} name {name!r} is not a valid .x identifier")


def _check_finite(values: np.ndarray, what: str) -> None:
    if values.dtype.kind == "f" and len(values) and not np.isfinite(values).all():
        raise XFileError(f"{what} holds a NaN or infinite value, which .x readers cannot read")


class _Layouts:
    """Per-template leaf kinds ('i' integer, 'f' float) for an element with a given variable count."""

    def __init__(self) -> None:
        self._cache: dict[tuple[int, int, str], tuple[str, str]] = {}

    def element(self, template: Template, count: int, float_fmt: str) -> tuple[str, str]:
        """(text format of one element, kinds string) for ``template`` with ``count`` variable values."""
        key = (id(template), count, float_fmt)
        if key not in self._cache:
            self._cache[key] = self._build(template, count, float_fmt)
        return self._cache[key]

    def _build(self, template: Template, count: int, float_fmt: str) -> tuple[str, str]:
        fmt, kinds = [], []
        for member in template.members:
            if member.ref is not None:
                sub_fmt, sub_kinds = self._build(member.ref, count, float_fmt)
                n = _fixed_count(member, count)
                per_line = max(1, _PER_RECORD_LINE // max(1, len(sub_kinds)))
                fmt.append(_wrapped([sub_fmt] * n, per_line) + ";" if member.dims else sub_fmt + ";")
                kinds.append(sub_kinds * n)
            else:
                leaf = "%d" if member.type in INT_TYPES else float_fmt
                kind = "i" if member.type in INT_TYPES else "f"
                n = _fixed_count(member, count)
                fmt.append(_wrapped([leaf] * n, _PER_RECORD_LINE) + ";")
                kinds.append(kind * n)
        return "".join(fmt), "".join(kinds)


def _wrapped(items: list[str], per_line: int) -> str:
    """``items`` joined by ',', with a line break after every ``per_line`` of them."""
    if len(items) <= per_line:
        return ",".join(items)
    return ",\n".join(",".join(items[i : i + per_line]) for i in range(0, len(items), per_line))


def _numbers_per_line(arr: np.ndarray, leaf: str) -> int:
    """How many numbers of ``arr`` (formatted as ``leaf``) fit a line of about _LINE characters."""
    top = float(np.abs(arr).max()) if len(arr) else 0.0
    width = len(str(int(top))) + 1  # digits and a '-'
    if leaf != "%d":
        width += 1 + int(leaf[2:-1])  # '.' and the decimals of '%.Nf'
    return max(1, _LINE // (width + 1))


def _fixed_count(member: Member, count: int) -> int:
    if not member.dims:
        return 1
    n = 1
    for dim in member.dims:
        n *= count if isinstance(dim, str) else dim
    return n


def _variable_counts(rows: Rows, template: Template, layouts: _Layouts) -> np.ndarray:
    """The variable-array size of every element (0 for fixed-size structs)."""
    _, fixed = layouts.element(template, 0, "%f")
    if rows.known_width is not None:
        return np.full(len(rows), rows.known_width - len(fixed), dtype=np.int64)
    return np.diff(rows.starts) - len(fixed)


def _used_templates(doc: Document, registry: TemplateRegistry) -> list[Template]:
    names: dict[str, None] = {}
    stack = list(doc.objects)
    while stack:
        obj = stack.pop()
        if isinstance(obj, DataObject):
            names.setdefault(obj.template.lower())
            stack.extend(obj.children)
    ordered: list[Template] = []
    seen: set[str] = set()
    wanted = [t for t in doc.templates] + [registry.get(n) for n in sorted(names)]
    for template in wanted:
        if template is None:
            continue
        for dep in registry.dependencies(template):
            if dep.name.lower() not in seen:
                seen.add(dep.name.lower())
                ordered.append(dep)
    return ordered


# -- text ----------------------------------------------------------------------------------------
# BYTE is in the format's reserved words, but Wine's d3dxof does not know it and rejects the
# whole file; UCHAR is the same one-byte type everywhere (and the binary encoding's only one).
_TEXT_TYPES = {"BYTE": "UCHAR"}


class _TextWriter:
    def __init__(self, registry: TemplateRegistry, float_size: int) -> None:
        self.registry = registry
        self.float_fmt = "%.6f" if float_size == 32 else "%.12f"
        self.layouts = _Layouts()
        self.out: list[str | bytes] = []

    def template(self, t: Template) -> None:
        lines = [f"template {t.name} {{"]
        if t.guid:
            lines.append(f" <{t.guid}>")
        for m in t.members:
            dims = "".join(f"[{d}]" for d in m.dims)
            kind = _TEXT_TYPES.get(m.type.upper(), m.type)
            lines.append(f" {'array ' if m.dims else ''}{kind} {m.name}{dims};")
        if t.restriction == "open":
            lines.append(" [...]")
        elif t.restriction:
            lines.append(" [" + ", ".join(f"{n} <{g}>" if g else n for n, g in t.restriction) + "]")
        lines.append("}\n")
        self.out.append("\n".join(lines) + "\n")

    def objects(self, objects: list[DataObject]) -> None:
        stack: list[tuple[object, int]] = [(o, 0) for o in reversed(objects)]
        while stack:
            item, depth = stack.pop()
            pad = " " * min(depth, _MAX_INDENT)
            if item == "}":
                self.out.append(pad + "}\n")
                continue
            if isinstance(item, Reference):
                self.out.append(
                    pad
                    + "{ "
                    + " ".join(x for x in (item.name, f"<{item.guid}>" if item.guid else None) if x)
                    + " }\n"
                )
                continue
            obj: DataObject = item
            template = self.registry.get(obj.template)
            if template is None:
                raise XFileError(f"no template {obj.template!r} is known for writing")
            _check_name(obj.template, "template")
            head = obj.template
            if obj.name:
                _check_name(obj.name, f"{obj.template}")
                head += " " + obj.name
            self.out.append(f"{pad}{head} {{" + (f" <{obj.guid}>" if obj.guid else "") + "\n")
            self.members(template, obj.members, pad + " ", obj)
            stack.append(("}", depth))
            stack.extend((c, depth + 1) for c in reversed(obj.children))

    def members(self, template: Template, values: dict, pad: str, obj: DataObject) -> None:
        vals = list(values.values())
        for member, value in zip(template.members, vals, strict=False):
            text = self.value(member, value, f"{obj.template}.{member.name}")
            if isinstance(text, bytes):
                self.out.extend((pad, text, "\n"))  # no copy of the bulk bytes
            elif text:
                self.out.append(pad + text + "\n")

    def value(self, member: Member, value, what: str) -> str | bytes:
        """The member's text with its terminator; bulk arrays come as bytes, straight from numpy."""
        kind = member.type
        if not member.dims:
            if kind in INT_TYPES:
                return f"{int(value)};"
            if kind in FLOAT_TYPES:
                _check_finite(np.asarray([value], dtype=np.float64), what)
                return self.float_fmt % value + ";"
            if kind in STRING_TYPES:
                return self.string(value, what) + ";"
            if kind == "VOID":
                return ""
            return _cat([self.struct(member.ref, value, what), ";"])
        if kind in INT_TYPES or kind in FLOAT_TYPES:
            arr = np.asarray(value).ravel()
            if kind in FLOAT_TYPES:
                arr = arr.astype(np.float64)
                _check_finite(arr, what)
                leaf = self.float_fmt
            else:
                arr = arr.astype(np.int64)
                leaf = "%d"
            if len(arr) == 0:
                return ""  # nothing to terminate; Assimp rejects a lone ';' here
            return self.number_list(arr, leaf)
        if not len(value):
            return ""
        if kind in STRING_TYPES:
            strings = [self.string(s, what) for s in value]
            line = ",".join(strings)
            return (line if len(line) <= _LINE else ",\n".join(strings)) + ";"
        if isinstance(value, Rows):
            return self.rows(member.ref, value, what)
        return _cat([_cat([self.struct(member.ref, v, what) for v in value], ",\n"), ";"])

    @staticmethod
    def number_list(arr: np.ndarray, leaf: str) -> str | bytes:
        """A flat number array and its ';', wrapped into lines of about _LINE characters."""
        n = len(arr)
        if n >= _VECTORIZE_FROM:
            # One column: every value padded to the same width and followed by ',', so the
            # text is a byte matrix whose rows can be cut into lines with one copy.
            fields = format_table(arr.reshape(-1, 1), leaf, ",", ",")
            if fields is not None:
                stride = len(fields) // n
                per_line = max(1, _LINE // stride)
                full = n // per_line
                cut = full * per_line * stride
                out = np.empty(full * (per_line * stride + 1) + (len(fields) - cut), dtype=np.uint8)
                raw = np.frombuffer(fields, dtype=np.uint8)
                lines = out[: len(out) - (len(fields) - cut)].reshape(full, per_line * stride + 1)
                lines[:, :-1] = raw[:cut].reshape(full, per_line * stride)
                lines[:, -1] = 10  # '\n'
                out[len(out) - (len(fields) - cut) :] = raw[cut:]
                if len(fields) == cut:
                    out[-2:] = (59, 32)  # the last ",\n" becomes "; "
                else:
                    out[-1] = 59  # ';'
                return out.tobytes()
        return _wrapped([leaf] * n, _numbers_per_line(arr, leaf)) % tuple(arr.tolist()) + ";"

    def struct(self, template: Template, value: dict, what: str) -> str | bytes:
        return _cat([self.value(m, v, what) for m, v in zip(template.members, value.values(), strict=False)])

    def rows(self, template: Template, rows: Rows, what: str) -> str | bytes:
        """The elements of ``rows`` and the array's closing ';'."""
        n = len(rows)
        if n == 0:
            return ""
        flat = np.asarray(rows.flat)
        _check_finite(flat, what)
        counts = _variable_counts(rows, template, self.layouts)
        first = int(counts[0])
        if np.all(counts == first):
            element = self.layouts.element(template, first, self.float_fmt)[0]
            if n >= _VECTORIZE_FROM:
                fast = format_table(flat.reshape(n, -1), element, ",\n", ";")
                if fast is not None:
                    return fast
            fmt = (element + ",\n") * (n - 1) + element
        else:
            cache: dict[int, str] = {}
            for c in np.unique(counts).tolist():
                cache[c] = self.layouts.element(template, c, self.float_fmt)[0]
            fmt = ",\n".join([cache[c] for c in counts.tolist()])
        return fmt % tuple(flat.tolist()) + ";"

    @staticmethod
    def string(value: str, what: str) -> str:
        if '"' in value:
            raise XFileError(f"{what}: a string with '\"' cannot be written in a .x file: {value!r}")
        return f'"{value}"'


def _latin1(text: str) -> bytes:
    try:
        return text.encode("latin-1")
    except UnicodeEncodeError as exc:
        raise XFileError(f"text cannot be encoded as Latin-1: {exc.object[exc.start : exc.end]!r}") from None


def _cat(pieces: list, sep: str = "") -> str | bytes:
    """Join text pieces; the result is bytes as soon as one piece is (a bulk array)."""
    if any(isinstance(p, bytes) for p in pieces):
        return _latin1(sep).join(p if isinstance(p, bytes) else _latin1(p) for p in pieces)
    return sep.join(pieces)


def _text_chunks(doc: Document, registry: TemplateRegistry, float_size: int) -> list[bytes]:
    """The text payload as byte chunks: runs of small text joined, bulk arrays as they are."""
    writer = _TextWriter(registry, float_size)
    for template in _used_templates(doc, registry):
        writer.template(template)
    writer.objects(doc.objects)
    chunks: list[bytes] = []
    run: list[str] = []
    for piece in writer.out:
        if isinstance(piece, bytes):
            if run:
                chunks.append(_latin1("".join(run)))
                run = []
            chunks.append(piece)
        else:
            run.append(piece)
    if run:
        chunks.append(_latin1("".join(run)))
    return chunks


# -- binary --------------------------------------------------------------------------------------
_TYPE_CODES = {
    "WORD": 40,
    "DWORD": 41,
    "FLOAT": 42,
    "DOUBLE": 43,
    "CHAR": 44,
    "UCHAR": 45,
    "SWORD": 46,
    "SDWORD": 47,
    "VOID": 48,
    "STRING": 49,
    "LPSTR": 49,
    "UNICODE": 50,
    "CSTRING": 51,
    "BYTE": 45,
    "ULONGLONG": 41,
}


def _guid_bytes(guid: str) -> bytes:
    h = guid.replace("-", "")
    if len(h) != 32:
        raise XFileError(f"malformed GUID {guid!r}")
    return struct.pack("<IHH", int(h[:8], 16), int(h[8:12], 16), int(h[12:16], 16)) + bytes.fromhex(h[16:])


def _raw(values: np.ndarray) -> memoryview:
    """An array's bytes without the copy ``tobytes`` makes (the chunks are joined or written once)."""
    return memoryview(np.ascontiguousarray(values).reshape(-1).view(np.uint8))


class _BinaryWriter:
    def __init__(self, registry: TemplateRegistry, float_size: int) -> None:
        self.registry = registry
        self.float_dtype = np.dtype("<f4") if float_size == 32 else np.dtype("<f8")
        self.layouts = _Layouts()
        self.out: list[bytes] = []
        self.pending: list[tuple[str, np.ndarray]] = []  # numbers not yet written, as ('i'|'f', values)

    def word(self, code: int) -> None:
        self.out.append(struct.pack("<H", code))

    def name(self, text: str) -> None:
        raw = text.encode("latin-1")
        self.out.append(struct.pack("<HI", 1, len(raw)) + raw)

    def guid(self, guid: str) -> None:
        self.out.append(struct.pack("<H", 5) + _guid_bytes(guid))

    def string(self, text: str) -> None:
        self.flush()
        raw = text.encode("latin-1")
        self.out.append(struct.pack("<HI", 2, len(raw)) + raw + struct.pack("<H", 20))

    def numbers(self, kind: str, values: np.ndarray) -> None:
        if len(values):
            self.pending.append((kind, values))

    def flush(self) -> None:
        merged: list[tuple[str, list[np.ndarray]]] = []
        for kind, values in self.pending:
            if merged and merged[-1][0] == kind:
                merged[-1][1].append(values)
            else:
                merged.append((kind, [values]))
        for kind, parts in merged:
            # Integers cast to uint32 wrap negatives to two's complement, as SDWORD expects.
            code, dtype = (6, np.dtype("<u4")) if kind == "i" else (7, self.float_dtype)
            self.out.append(struct.pack("<HI", code, sum(len(p) for p in parts)))
            self.out.extend(_raw(np.asarray(p).astype(dtype, copy=False)) for p in parts)
        self.pending = []

    def template(self, t: Template) -> None:
        self.word(31)
        self.name(t.name)
        self.word(10)
        if t.guid:
            self.guid(t.guid)
        for m in t.members:
            if m.dims:
                self.word(52)
            if m.type in _TYPE_CODES:
                self.word(_TYPE_CODES[m.type])
            else:
                self.name(m.type)
            self.name(m.name)
            for dim in m.dims:
                self.word(14)
                if isinstance(dim, str):
                    self.name(dim)
                else:
                    self.out.append(struct.pack("<HI", 3, dim))
                self.word(15)
            self.word(20)
        if t.restriction == "open":
            self.word(14)
            for _ in range(3):
                self.word(18)
            self.word(15)
        elif t.restriction:
            self.word(14)
            for i, (child, guid) in enumerate(t.restriction):
                if i:
                    self.word(19)
                self.name(child)
                if guid:
                    self.guid(guid)
            self.word(15)
        self.word(11)

    def objects(self, objects: list[DataObject]) -> None:
        stack: list[object] = list(reversed(objects))
        while stack:
            item = stack.pop()
            if item == "}":
                self.flush()
                self.word(11)
                continue
            if isinstance(item, Reference):
                self.flush()
                self.word(10)
                if item.name:
                    self.name(item.name)
                if item.guid:
                    self.guid(item.guid)
                self.word(11)
                continue
            obj: DataObject = item
            template = self.registry.get(obj.template)
            if template is None:
                raise XFileError(f"no template {obj.template!r} is known for writing")
            self.name(obj.template)
            if obj.name:
                self.name(obj.name)
            self.word(10)
            if obj.guid:
                self.guid(obj.guid)
            self.members(template, obj.members, obj.template)
            self.flush()
            stack.append("}")
            stack.extend(reversed(obj.children))

    def members(self, template: Template, values: dict, what: str) -> None:
        for member, value in zip(template.members, values.values(), strict=False):
            self.value(member, value, f"{what}.{member.name}")

    def value(self, member: Member, value, what: str) -> None:
        kind = member.type
        if kind in INT_TYPES:
            self.numbers("i", np.atleast_1d(np.asarray(value)).ravel())
        elif kind in FLOAT_TYPES:
            arr = np.atleast_1d(np.asarray(value, dtype=np.float64)).ravel()
            _check_finite(arr, what)
            self.numbers("f", arr)
        elif kind in STRING_TYPES:
            for text in value if member.dims else [value]:
                self.string(text)
        elif kind == "VOID":
            return
        elif isinstance(value, Rows):
            self.rows(member.ref, value, what)
        elif member.dims:
            for element in value:
                self.members(member.ref, element, what)
        else:
            self.members(member.ref, value, what)

    def rows(self, template: Template, rows: Rows, what: str) -> None:
        n = len(rows)
        if n == 0:
            return
        flat = np.asarray(rows.flat)
        _check_finite(flat, what)
        width = rows.width
        if width:  # one element's kinds say it all: no string of n * width kinds
            count = width - len(self.layouts.element(template, 0, "%f")[1])
            one = np.frombuffer(self.layouts.element(template, count, "%f")[1].encode(), np.uint8) == ord("f")
            if not one.any() or one.all():
                self.numbers("f" if one.all() else "i", flat)
            else:
                self._interleaved(flat.reshape(n, width), one)
            return
        counts = _variable_counts(rows, template, self.layouts)
        if np.all(counts == counts[0]):
            kinds = self.layouts.element(template, int(counts[0]), "%f")[1] * n
        else:
            kinds = "".join(self.layouts.element(template, c, "%f")[1] for c in counts.tolist())
        mask = np.frombuffer(kinds.encode(), dtype=np.uint8) == ord("f")
        if not mask.any() or mask.all():
            self.numbers("f" if mask.all() else "i", flat)
            return
        cuts = np.flatnonzero(np.diff(mask.astype(np.int8))) + 1
        bounds = [0, *cuts.tolist(), len(flat)]
        for a, b in itertools.pairwise(bounds):
            self.numbers("f" if mask[a] else "i", flat[a:b])

    def _interleaved(self, table: np.ndarray, is_float: np.ndarray) -> None:
        """Rows that mix integers and floats (TimedFloatKeys: time, n, values...) as alternating
        integer and float lists, built for all rows at once through one structured array."""
        self.flush()
        cuts = [0, *(np.flatnonzero(np.diff(is_float.astype(np.int8))) + 1).tolist(), len(is_float)]
        runs = [(a, b, bool(is_float[a])) for a, b in itertools.pairwise(cuts)]
        fields = []
        for i, (a, b, floating) in enumerate(runs):
            dtype = self.float_dtype if floating else np.dtype("<u4")
            fields += [(f"c{i}", "<u2"), (f"n{i}", "<u4"), (f"v{i}", dtype, (b - a,))]
        out = np.empty(len(table), dtype=np.dtype(fields))
        for i, (a, b, floating) in enumerate(runs):
            out[f"c{i}"] = 7 if floating else 6
            out[f"n{i}"] = b - a
            out[f"v{i}"] = table[:, a:b]
        self.out.append(_raw(out))


def _binary_chunks(doc: Document, registry: TemplateRegistry, float_size: int) -> list[bytes]:
    writer = _BinaryWriter(registry, float_size)
    for template in _used_templates(doc, registry):
        writer.template(template)
    writer.objects(doc.objects)
    writer.flush()
    return writer.out


# -- entry points ----------------------------------------------------------------------------------
def _encode_chunks(doc: Document, format: str, float_size: int, encoding: str = "auto") -> list[bytes]:
    """The file as a list of byte strings (joined only by whoever needs one buffer).

    Names and strings are written as the bytes they were read from, new text in ``encoding``."""
    _check_options(format, float_size)
    doc = encode_document(doc, encoding)
    registry = doc.registry or standard_registry()
    version = doc.header.version if doc.header.version in VERSIONS else "0303"
    header = Header(version=version, format=format, float_size=float_size)
    if header.is_binary:
        chunks = _binary_chunks(doc, registry, float_size)
    else:
        chunks = [b"\n", *_text_chunks(doc, registry, float_size)]
    if header.is_compressed:
        chunks = [compress(b"".join(chunks))]
    return [header.to_bytes(), *chunks]


def write_tree_bytes(
    doc: Document, format: str = "txt", float_size: int = 32, encoding: str = "auto"
) -> bytes:
    """Serialize a tree in the given encoding."""
    return b"".join(_encode_chunks(doc, format, float_size, encoding))


def write_bytes(scene: Scene, format: str = "txt", float_size: int = 32, encoding: str = "auto") -> bytes:
    """Serialize a typed scene in the given encoding."""
    from .encode import encode_scene

    return write_tree_bytes(encode_scene(scene), format, float_size, _scene_encoding(scene, encoding))


def write_tree(
    path: str | os.PathLike, doc: Document, format: str = "txt", float_size: int = 32, encoding: str = "auto"
) -> None:
    """Write a tree to ``path`` atomically."""
    write_atomically(path, _encode_chunks(doc, format, float_size, encoding), verify=check_header_on_disk)


def write_file(
    path: str | os.PathLike, scene: Scene, format: str = "txt", float_size: int = 32, encoding: str = "auto"
) -> None:
    """Write a scene to ``path`` atomically: an existing file is replaced only by a complete one.

    ``encoding`` (auto, utf-8, shift-jis, windows-1252) is for names and strings that were
    not read from a file; auto writes them as the file they came from was, else as UTF-8."""
    from .encode import encode_scene

    encoding = _scene_encoding(scene, encoding)
    write_atomically(path, _encode_chunks(encode_scene(scene), format, float_size, encoding),
                     verify=check_header_on_disk)


def _scene_encoding(scene: Scene, encoding: str) -> str:
    """auto: the encoding the scene's file was read with, when it had one."""
    return (scene.encoding or "auto") if encoding in ("auto", "", None) else encoding


def check_header_on_disk(path: str) -> None:
    """Read a written file's 16-byte header back: XFileError unless it is a `.x` header."""
    with open(path, "rb") as fh:
        parse_header(fh.read(HEADER_SIZE), source=path)
