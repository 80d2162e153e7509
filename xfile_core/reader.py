# SPDX-License-Identifier: GPL-3.0-or-later
"""Entry points for reading: bytes or a path to a Document (tree) or a Scene (model)."""

from __future__ import annotations

import os
import stat

from .binary_lexer import BinaryLexer
from .errors import XFileError
from .header import HEADER_SIZE, parse_header
from .model import Scene
from .mszip import decompress
from .parser import Parser
from .standard_templates import standard_registry
from .strings import decode_document as decode_strings
from .strings import normalize, shift_jis_pairs
from .text_lexer import TextLexer
from .tree import Document


def _parse(lexer, header, registry, source: str) -> Document:
    doc = Document(header=header, registry=registry, source=source, error_at=lexer.error)
    try:
        Parser(lexer, registry, doc).parse_document()
    finally:
        lexer.finish()
    return doc


def _parse_text(payload: bytes, source: str, start: int, base: int, header, registry, encoding: str):
    """(lexer, tree) of text, its names split as ``strings.shift_jis_pairs`` guesses; when that
    fails, as the other way (a Windows-1252 'é' before '}' looks like Shift-JIS to the guess,
    and a Shift-JIS file read with another encoding still holds pairs). The first error is
    the one raised when both fail."""
    pairs = shift_jis_pairs(payload, encoding)
    lexer = TextLexer(payload, source, start, base, pairs)
    try:
        return lexer, _parse(lexer, header, registry.copy(), source)
    except XFileError as first:
        if payload.isascii():
            raise
        lexer = TextLexer(payload, source, start, base, not pairs)
        try:
            return lexer, _parse(lexer, header, registry, source)
        except XFileError:
            raise first from None


def read_tree_bytes(
    data: bytes, source: str = "", encoding: str = "auto", max_inflated: int | None = None
) -> Document:
    """Parse a whole file's bytes into the lossless tree.

    ``encoding`` decodes names and strings: auto (UTF-8, else Shift-JIS, else Windows-1252),
    utf-8, shift-jis or windows-1252 (:mod:`.strings`); decoded text keeps its bytes.
    ``max_inflated``: the largest compressed payload inflated (``mszip.MAX_INFLATED``)."""
    encoding = normalize(encoding)
    header = parse_header(data, source)
    try:
        payload, start, base = data, HEADER_SIZE, 0
        if header.is_compressed:
            payload, start, base = decompress(data, HEADER_SIZE, source, max_inflated), 0, HEADER_SIZE
        registry = standard_registry()
        if header.is_binary:
            lexer = BinaryLexer(payload, source, header.float_size, start, base)
            doc = _parse(lexer, header, registry, source)
        else:
            lexer, doc = _parse_text(payload, source, start, base, header, registry, encoding)
        if payload.isascii():  # no name or string can be other than ASCII: nothing to decode
            doc.encoding = ""
        else:
            decode_strings(doc, encoding)
    except RecursionError:
        raise XFileError("data nests too deeply to read", source=source) from None
    except MemoryError:
        raise XFileError("data needs more memory than is available", source=source) from None
    special = getattr(lexer, "special_numbers", 0)
    if special:
        doc.warnings.append(
            f"{source or '<data>'}: {special} MSVC special values (1.#QNAN0, 1.#IND00) read as 0"
        )
    return doc


def read_tree(path: str | os.PathLike, encoding: str = "auto", max_inflated: int | None = None) -> Document:
    """Read a file into the lossless tree."""
    return read_tree_bytes(read_data(path), os.fspath(path), encoding, max_inflated)


def read_bytes(
    data: bytes, source: str = "", encoding: str = "auto", max_inflated: int | None = None
) -> Scene:
    """Parse a whole file's bytes into the typed model."""
    from .decode import decode_document

    doc = read_tree_bytes(data, source, encoding, max_inflated)
    try:
        return decode_document(doc)
    except MemoryError:
        raise XFileError("data needs more memory than is available", source=source) from None


def read_file(path: str | os.PathLike, encoding: str = "auto", max_inflated: int | None = None) -> Scene:
    """Read a `.x` file into the typed model (``encoding``: see :func:`read_tree_bytes`)."""
    return read_bytes(read_data(path), os.fspath(path), encoding, max_inflated)


_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a pipe (FIFO)"), (stat.S_ISCHR, "a device"),
          (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket"))


def read_data(path: str | os.PathLike) -> bytes:
    """The bytes of a regular file, read up to the size it had when opened.

    Opened without blocking and checked before any read: a FIFO would wait forever for a
    writer, and a link to ``/dev/zero`` would read until memory runs out."""
    source = os.fspath(path)
    try:
        fd = os.open(source, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except OSError as exc:
        raise XFileError(f"cannot read the file: {exc.strerror or exc}", source=source) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = next((name for test, name in _KINDS if test(info.st_mode)), "not a regular file")
            raise XFileError(f"cannot read the file: it is {kind}, not a regular file", source=source)
        chunks, left = [], info.st_size
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 30))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        return chunks[0] if len(chunks) == 1 else b"".join(chunks)
    except OSError as exc:
        raise XFileError(f"cannot read the file: {exc.strerror or exc}", source=source) from None
    finally:
        os.close(fd)
