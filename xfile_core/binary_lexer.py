# SPDX-License-Identifier: GPL-3.0-or-later
"""Binary `.x` lexer (docs/format.md#binary-tokens): WORD token codes to the shared token stream."""

from __future__ import annotations

import struct

import numpy as np

from . import tokens as T
from .errors import XFileError

_KEYWORD_CODES = {
    40: "WORD",
    41: "DWORD",
    42: "FLOAT",
    43: "DOUBLE",
    44: "CHAR",
    45: "UCHAR",
    46: "SWORD",
    47: "SDWORD",
    48: "VOID",
    49: "STRING",
    50: "UNICODE",
    51: "CSTRING",
}
_PUNCT_CODES = {
    10: T.OBRACE,
    11: T.CBRACE,
    12: T.OPAREN,
    13: T.CPAREN,
    14: T.OBRACKET,
    15: T.CBRACKET,
    16: None,
    17: None,
    18: T.DOT,
    19: T.COMMA,
    20: T.SEMICOLON,
}
_PUNCT_TEXT = {
    T.OBRACE: "{",
    T.CBRACE: "}",
    T.OPAREN: "(",
    T.CPAREN: ")",
    T.OBRACKET: "[",
    T.CBRACKET: "]",
    T.DOT: ".",
    T.COMMA: ",",
    T.SEMICOLON: ";",
}


def guid_from_bytes(raw: bytes) -> str:
    """Windows GUID memory layout (Data1 DWORD, Data2/3 WORD, Data4 bytes) to its text form."""
    d1, d2, d3 = struct.unpack_from("<IHH", raw)
    d4 = raw[8:16].hex().upper()
    return f"{d1:08X}-{d2:04X}-{d3:04X}-{d4[:4]}-{d4[4:]}"


_U4 = np.dtype("<u4")


def _pair_fields(tag: str, code: int, count: int, float_dtype: np.dtype) -> list[tuple]:
    """The fields of one list token (code, count, values) in a structured dtype."""
    dtype = np.dtype("<u4") if code == 6 else float_dtype
    return [(f"c{tag}", "<u2"), (f"n{tag}", "<u4"), (f"v{tag}", dtype, (count,))]


class BinaryLexer:
    """Tokens from the binary encoding. Offsets in messages count from the file's first byte."""

    def __init__(
        self, data: bytes, source: str = "", float_size: int = 32, start: int = 0, base: int = 0
    ) -> None:
        self.data = data
        self.source = source
        self.pos = start
        self.base = base
        self.float_dtype = np.dtype("<f4") if float_size == 32 else np.dtype("<f8")
        self._pairs: dict[tuple[int, int, int, int], np.dtype] = {}  # structured views of list pairs

    def finish(self) -> None:
        """Nothing to drop after the parse (see ``TextLexer.finish``)."""

    def error(self, message: str, offset: int) -> XFileError:
        return XFileError(message, source=self.source, offset=offset + self.base)

    def _need(self, pos: int, size: int, what: str, token: int | None = None) -> None:
        """Raise unless ``size`` bytes follow ``pos``; the message points at the token's start."""
        if pos + size > len(self.data):
            raise self.error(
                f"{what} truncated: needs {size} bytes, {len(self.data) - pos} remain",
                pos if token is None else token,
            )

    def _list_header(self, pos: int) -> tuple[int, int, int] | None:
        """(code, count, byte size) of the integer or float list token at ``pos``, or None."""
        data = self.data
        if pos + 6 > len(data):
            return None
        code, count = struct.unpack_from("<HI", data, pos)
        if code == 6:
            size = 6 + 4 * count
        elif code == 7:
            size = 6 + self.float_dtype.itemsize * count
        else:
            return None
        return (code, count, size) if pos + size <= len(data) else None

    def number_run(self) -> list[np.ndarray]:
        """Every integer/float list token from here on, as arrays, without the tokens one by one.

        Writers alternate integer and float lists per struct (AnimationKey's TimedFloatKeys:
        ``ILIST[2] FLIST[4]`` per key), so a repeating pair is cut out with one structured view.
        """
        out: list[np.ndarray] = []
        header = self._list_header
        first = header(self.pos)
        while first is not None:
            second = header(self.pos + first[2])
            if second is not None:
                repeated = self._repeated_pair(first, second)
                if repeated is not None:
                    out.append(repeated)
                    first = header(self.pos)
                    continue
            code, count, size = first
            out.append(np.frombuffer(self.data, _U4 if code == 6 else self.float_dtype, count, self.pos + 6))
            self.pos += size
            first = second
        return out

    def _repeated_pair(self, first: tuple[int, int, int], second: tuple[int, int, int]) -> np.ndarray | None:
        data, pos = self.data, self.pos
        size = first[2] + second[2]
        available = (len(data) - pos) // size
        # A cheap look at the next pair's two headers first: most lists do not repeat, and
        # building the structured view costs as much as reading dozens of lists one by one.
        at = pos + first[2]
        if available < 8 or (
            data[pos : pos + 6] != data[pos + size : pos + size + 6]
            or data[at : at + 6] != data[at + size : at + size + 6]
        ):
            return None
        key = (first[0], first[1], second[0], second[1])
        pair = self._pairs.get(key)
        if pair is None:
            pair = self._pairs[key] = np.dtype(
                _pair_fields("a", first[0], first[1], self.float_dtype)
                + _pair_fields("b", second[0], second[1], self.float_dtype)
            )
        # Compare headers in growing windows: a run of a few keys must not cost a view of the whole
        # rest of the file (a file of many short runs would be quadratic).
        k, window = 0, 64
        while k < available:
            m = min(window, available - k)
            view = np.frombuffer(self.data, pair, m, self.pos + k * pair.itemsize)
            same = (
                (view["ca"] == first[0])
                & (view["na"] == first[1])
                & (view["cb"] == second[0])
                & (view["nb"] == second[1])
            )
            if not same.all():
                k += int(np.argmin(same))
                break
            k += m
            window *= 4
        if k < 8:
            return None
        rows = np.frombuffer(self.data, pair, k, self.pos)
        self.pos += k * pair.itemsize
        a, b = rows["va"].reshape(k, first[1]), rows["vb"].reshape(k, second[1])
        if first[0] == 6 and second[0] == 6:
            return np.concatenate([a.astype(np.int64), b.astype(np.int64)], axis=1).reshape(-1)
        return np.concatenate([a.astype(np.float64), b.astype(np.float64)], axis=1).reshape(-1)

    def next(self) -> tuple:
        data, pos = self.data, self.pos
        if pos >= len(data):
            return (T.EOF_, None, pos)
        if pos + 2 > len(data):
            raise self.error("token truncated: one byte left where a 2-byte token code is expected", pos)
        (code,) = struct.unpack_from("<H", data, pos)
        body = pos + 2
        if code == 1 or code == 2:  # NAME, STRING
            self._need(body, 4, "name length" if code == 1 else "string length")
            (count,) = struct.unpack_from("<I", data, body)
            self._need(body + 4, count, "name" if code == 1 else "string", pos)
            text = data[body + 4 : body + 4 + count].decode("latin-1")
            end = body + 4 + count
            if code == 1:
                self.pos = end
                return (T.NAME, text, pos)
            self._need(end, 2, "string terminator")
            (term,) = struct.unpack_from("<H", data, end)
            if term not in (19, 20):
                raise self.error(f"expected ';' or ',' token after a string, found token code {term}", end)
            self.pos = end + 2
            return (T.STRING, text.rstrip("\x00"), pos)
        if code == 3:  # INTEGER
            self._need(body, 4, "integer")
            self.pos = body + 4
            return (T.NUMBERS, np.frombuffer(data, "<u4", 1, body).astype(np.int64), pos)
        if code == 5:  # GUID
            self._need(body, 16, "GUID")
            self.pos = body + 16
            return (T.GUID, guid_from_bytes(data[body : body + 16]), pos)
        if code == 6 or code == 7:  # INTEGER_LIST, FLOAT_LIST
            self._need(body, 4, "list length")
            (count,) = struct.unpack_from("<I", data, body)
            dtype = np.dtype("<u4") if code == 6 else self.float_dtype
            what = "integer list" if code == 6 else "float list"
            self._need(body + 4, count * dtype.itemsize, what, pos)
            values = np.frombuffer(data, dtype, count, body + 4)
            self.pos = body + 4 + count * dtype.itemsize
            return (T.NUMBERS, values, pos)
        if code in _PUNCT_CODES:
            kind = _PUNCT_CODES[code]
            if kind is None:  # '<' '>' only occur around GUIDs in text
                raise self.error(f"unexpected angle bracket token {code}", pos)
            self.pos = body
            return (kind, _PUNCT_TEXT[kind], pos)
        if code == 31:
            self.pos = body
            return (T.TEMPLATE, "template", pos)
        if code == 52:
            self.pos = body
            return (T.ARRAY, "array", pos)
        if code in _KEYWORD_CODES:
            self.pos = body
            return (T.TYPE, _KEYWORD_CODES[code], pos)
        raise self.error(f"unknown binary token code {code}", pos)
