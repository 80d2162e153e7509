# SPDX-License-Identifier: GPL-3.0-or-later
"""Text `.x` lexer: bytes to the shared token stream.

Runs of numbers with their separators become one NUMBERS token parsed by
numpy in C; everything else is matched by a small regular expression.
"""

from __future__ import annotations

import re
import warnings

import numpy as np

from . import tokens as T
from .errors import XFileError
from .strings import NAME_BYTES, SINGLE_BYTE_NAME_BYTES, shift_jis_pairs

_GUID = re.compile(rb"<\s*([0-9A-Fa-f]{8}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{12})\s*>")
# Names: ASCII identifiers, and other scripts' bytes (strings.py); each pattern that holds a
# name comes in two forms, with and without Shift-JIS pairs (chosen per file).
_NAMES = {True: re.compile(NAME_BYTES), False: re.compile(SINGLE_BYTE_NAME_BYTES)}
# Space and comments, then one token kind: 1 number, 2 punctuation, 3 name, 4 string, 5 GUID.
# (A name that starts with a digit is taken as a number first and re-read as a name.)
_TOKENS = {pairs: re.compile(
    rb"(?:[ \t\r\n\x00]+|//[^\r\n]*|#[^\r\n]*)*"
    rb"(?:([-+]?\.?\d)|([{}()\[\].,;])|(" + name + rb")|(\")|(<))?"
) for pairs, name in ((True, NAME_BYTES), (False, SINGLE_BYTE_NAME_BYTES))}
_PUNCT_TOKENS = {key[0]: (kind, key.decode()) for key, kind in T.PUNCTUATION.items()}
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?:#(?:QNAN|SNAN|IND|INF)\d*)?")
# A run ends at the first byte that cannot be part of numbers and their separators.
_RUN_END = re.compile(rb"[^0-9.eE+\-;, \t\r\n]")
_MSVC_SPECIAL = re.compile(rb"[-+]?\d*\.?\d*#(?:QNAN|SNAN|IND|INF)\d*")
_SPECIAL_TAIL = re.compile(rb"#(?:QNAN|SNAN|IND|INF)\d*")
_RUN_BYTES = b"0123456789.eE+-;, \t\r\n"
_SEPARATORS_TO_SPACE = bytes.maketrans(b";,\t\r\n", b"     ")
# Separators to spaces, the other bytes of a run kept, every other byte to NUL: one pass that
# both checks a long run and readies it for numpy.
_RUN_TO_SPACED = bytes(
    32 if c in b";,\t\r\n " else c if c in _RUN_BYTES else 0 for c in range(256)
)
# Bytes a name may continue with after digits ('3dsBox', '3号機'): ASCII letters and other scripts.
_NAME_BYTES = frozenset(b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_") | frozenset(
    range(0x80, 0x100))
_KEYWORDS = {
    "WORD",
    "DWORD",
    "FLOAT",
    "DOUBLE",
    "CHAR",
    "UCHAR",
    "SWORD",
    "SDWORD",
    "VOID",
    "STRING",
    "UNICODE",
    "CSTRING",
    "BYTE",
    "ULONGLONG",
    "LPSTR",
}


def _word_token(raw: bytes) -> tuple:
    """(kind, value) of a word: 'template', 'array', a type keyword or a name."""
    word = raw.decode("latin-1")
    upper = word.upper()
    if upper == "TEMPLATE":
        return (T.TEMPLATE, word)
    if upper == "ARRAY":
        return (T.ARRAY, word)
    if upper in _KEYWORDS:
        return (T.TYPE, upper)
    return (T.NAME, word)


class strict_numbers:
    """While active, numpy's "unmatched data" DeprecationWarning is an error.

    ``np.fromstring`` reports a run it cannot read to its end only by that warning; setting
    the filter once per document instead of a ``catch_warnings`` per run of numbers takes a
    third off the cost of a small object.
    """

    depth = 0

    def __enter__(self) -> strict_numbers:
        self._saved = warnings.catch_warnings()
        self._saved.__enter__()
        warnings.simplefilter("error", DeprecationWarning)
        strict_numbers.depth += 1
        return self

    def __exit__(self, *exc) -> None:
        strict_numbers.depth -= 1
        self._saved.__exit__(*exc)


def _fromstring(text: bytes, dtype) -> np.ndarray | None:
    """numpy's C parser; None if any word is not a number of that type."""
    if strict_numbers.depth:
        try:
            return np.fromstring(text, dtype=dtype, sep=" ")
        except (DeprecationWarning, ValueError):
            return None
    with strict_numbers():
        return _fromstring(text, dtype)


def _decimals(text: bytes) -> int:
    """The count of decimals when the first numbers with a dot all have the same, else 0.

    A look at a few numbers before paying for a parse as integers that would be thrown away
    for files written with varying decimals (``0.5``, ``0.25``).
    """
    first = text.find(b".")
    if first < 0:
        return 0
    k = 0
    while first + k + 1 < len(text) and 48 <= text[first + k + 1] <= 57:
        k += 1
    if not 1 <= k <= 9:
        return 0
    dot = first
    for _ in range(8):
        if text[dot + 1 : dot + k + 1].isdigit() and text[dot + k + 1 : dot + k + 2] in (b" ", b""):
            dot = text.find(b".", dot + 1)
            if dot < 0:
                break
        else:
            return 0
    return k


def _fixed_point(text: bytes) -> np.ndarray | None:
    """Numbers written with one count of decimals (``%f``: ``-0.250000``), read as integers.

    numpy reads integers three times faster than floats. With the dots deleted every number
    is an integer; dividing by ``10**k`` is one correctly rounded operation on two exact
    doubles, so the result is bit for bit what a float parser gives. ``text`` has spaces as
    its only separators; integers may lead (a count, skin indices). None when the numbers do
    not have that form (exponents, mixed decimals, long mantissas, integers further on).
    """
    k = _decimals(text)
    if not k:
        return None
    first = text.find(b".")
    b = np.frombuffer(text, np.uint8)
    dots = np.flatnonzero(b == 46)
    if dots[-1] + k + 1 >= len(b):
        return None
    # Every dot is followed by exactly k digits and then a space: the k + 2 bytes from each
    # dot, gathered as rows of a strided view of the text.
    rows = np.lib.stride_tricks.as_strided(b, (len(b) - k - 1, k + 2), (1, 1))[dots]
    if ((rows[:, 1 : k + 1] - 48) > 9).any() or (rows[:, k + 1] != 32).any():
        return None  # uint8: bytes below '0' wrap round to large values
    ints = _fromstring(text.translate(None, b"."), np.int64)
    if ints is None:
        return None
    # Integers before the first decimal (no dot, so unscaled); each later number holds one dot.
    head = text[: text.rfind(b" ", 0, first) + 1].split()
    lead = len(head)
    if len(ints) != lead + len(dots) or not len(dots):
        return _mixed_decimals(text, b, ints, k)  # integers between the decimals (IndexedColor)
    if int(np.abs(ints).max()) >= 2**53:
        return None
    out = ints / 10.0**k
    if lead:
        out[:lead] = ints[:lead]
        if b" -0 " in b" " + text[:first]:
            out[[i for i, word in enumerate(head) if word == b"-0"]] = -0.0
    zeros = np.flatnonzero(ints[lead:] == 0)
    if len(zeros):  # '-0.000000' is negative zero: look at the bytes before its dot
        at = dots[zeros]
        before = b[np.maximum(at - 1, 0)]
        two = b[np.maximum(at - 2, 0)]
        if ((before == 48) & (two == 48)).any():
            return None  # '00.000000': not worth reading here
        negative = (before == 45) | ((before == 48) & (two == 45) & (at >= 2))
        out[lead + zeros[negative]] = -0.0
    return out


def _floats(text: bytes) -> np.ndarray | None:
    """A run of numbers as float64: fixed-point integers when the run is long enough to pay."""
    if len(text) > 32768:  # below this its dozen numpy passes cost about what they save
        values = _fixed_point(text + b" ")
        if values is not None:
            return values
    return _fromstring(text, np.float64)


# The whole-file pass: every token of a clean file in one ``finditer``. A run of numbers must
# end at a separator or just before a brace, a quote or the end; anything this pattern does
# not cover (digit-led names, '#' specials, stray bytes) sends the file to the token-by-token
# lexer, which also gives the errors. Names are tried after numbers, as there: '3dsBox' is a
# name because no run of numbers can end inside it.
_BULKS = {pairs: re.compile(
    rb"(?:[ \t\r\n\x00]+|//[^\r\n]*)*"
    rb"(?:([-+]?\.?\d[0-9.eE+\-;, \t\r\n]{0,1024}(?:(?<=[;, \t\r\n])|(?=[{}\"\])]|\Z)))"
    rb"|([{}()\[\].,;])|(" + name + rb")|\"([^\"]*)\""
    rb"|<\s*([0-9A-Fa-f]{8}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{12})\s*>"
    rb"|([^ \t\r\n\x00]))"
) for pairs, name in ((True, NAME_BYTES), (False, SINGLE_BYTE_NAME_BYTES))}
_RUN = re.compile(rb"[-+]?\.?\d[0-9.eE+\-;, \t\r\n]*(?:(?<=[;, \t\r\n])|(?=[{}\"\])]|\Z))")
_SMALL_RUN = 4096  # runs up to this many bytes are parsed together
_BULK_TAIL = re.compile(rb"(?:[ \t\r\n\x00]+|//[^\r\n]*)*\Z")


def _long_run_end(data: bytes, pos: int) -> tuple[int, bytes | None] | None:
    """Where the run of numbers from ``pos`` ends, as ``_RUN`` says, by memchr-speed finds.

    A bulk array runs to the next brace, or to the last separator before a child object's
    name; a byte-by-byte pattern would walk all of it in Python's regex engine. Also gives
    the run with spaces for separators, when that came for free.
    """
    limit = len(data)
    for stop in (b"{", b"}", b'"', b"]", b")"):
        found = data.find(stop, pos, limit)
        if found >= 0:
            limit = found
    spaced = data[pos:limit].translate(_RUN_TO_SPACED)
    if spaced.find(b"\0") < 0:
        return limit, spaced
    body = data[pos:limit].rstrip(b" \t\r\n")
    cut = max(body.rfind(c) for c in (b" ", b"\t", b"\r", b"\n", b";", b","))
    if cut >= 0 and spaced.find(b"\0", 0, cut + 1) < 0:
        return pos + cut + 1, spaced[: cut + 1]
    m = _RUN.match(data, pos)
    return (m.end(), None) if m else None


def _run_arrays(run: bytes, spaced: bytes | None = None) -> list[tuple[np.ndarray, int]] | None:
    """A run's numbers as (array, offset in the run) pieces; None if one is not a number.

    numpy parses integers three times faster than floats, and bulk index data (faces) is
    integers after the last decimal point of a run: that tail is parsed as integers.
    ``spaced`` is the run already translated by ``_RUN_TO_SPACED``, when the caller has it.
    """
    text = spaced if spaced is not None else run.translate(_SEPARATORS_TO_SPACE)
    if b"e" not in text and b"E" not in text:
        dot = text.rfind(b".")
        split = text.find(b" ", dot) if dot >= 0 else 0
        if split >= 0 and len(text) - split > 64:
            head = _floats(text[:split]) if split else np.zeros(0)
            tail = _fromstring(text[split:], np.int64)
            if head is not None and tail is not None:
                return [(head, 0), (tail, split)] if len(head) else [(tail, 0)]
    values = _floats(text)
    return None if values is None else [(values, 0)]


def _bulk_tokens(data: bytes, start: int, words: dict, pairs: bool = True) -> tuple[list, dict] | None:
    """All tokens of ``data`` from ``start``, and where each run of numbers ends; None if not clean.

    The runs of numbers are joined and parsed by one numpy call, then cut back into one
    NUMBERS token per run, so a file of a thousand small objects costs one parse, not a
    thousand. Runs keep the dtypes the token-by-token lexer gives them (an integer tail
    after a run's last decimal point is int64), so both paths build the same tree.
    """
    if data.find(b"#", start) >= 0:
        return None
    tokens: list = []
    append = tokens.append
    runs: list = []  # (index in tokens, start, end, the run's arrays, the run with spaces, or None)
    punct = _PUNCT_TOKENS
    end = start
    # The pattern's last branch takes any other byte but space, so no byte is skipped unseen.
    finditer = _BULKS[pairs].finditer
    matches = finditer(data, start)
    while (m := next(matches, None)) is not None:
        kind = m.lastindex
        if kind == 2:
            at = m.start(2)
            append((*punct[data[at]], at))
        elif kind == 3:
            word = m.group(3)
            hit = words.get(word)
            if hit is None:
                hit = words[word] = _word_token(word)
            append((*hit, m.start(3)))
        elif kind == 1:
            at, end = m.start(1), m.end()
            spaced = None
            if end - at >= 512:  # the pattern stops after 1 KiB: find a long run's end with finds
                found = _long_run_end(data, at)
                if found is None:
                    return None
                end, spaced = found
                matches = finditer(data, end)
                if end - at > _SMALL_RUN:  # parsed now, so its translated copy is freed now
                    spaced = _run_arrays(data[at:end], spaced)
                    if spaced is None:
                        return None
            runs.append((len(tokens), at, end, spaced))
            append(None)
            continue
        elif kind == 4:
            append((T.STRING, m.group(4).decode("latin-1"), m.start(4) - 1))
        elif kind == 5:
            append((T.GUID, m.group(5).decode().upper(), m.start() + m.group().find(b"<")))
        else:
            return None
        end = m.end()
    if not _BULK_TAIL.match(data, end):
        return None
    run_ends = _bulk_numbers(data, tokens, runs) if runs else {}
    if run_ends is None:
        return None
    tokens.append((T.EOF_, None, len(data)))
    return tokens, run_ends


def _mixed_decimals(
    text: bytes, b: np.ndarray, ints: np.ndarray, k: int, starts: np.ndarray | None = None
) -> np.ndarray | None:
    """``ints`` (``text`` read as integers with its dots deleted) scaled where a number had a
    dot k places before its end; None unless every dot is such a one."""
    space = (b == 32).view(np.int8)
    edge = np.diff(space)
    if starts is None:
        starts = np.flatnonzero(edge == -1) + 1
        if len(b) and not space[0]:
            starts = np.concatenate(([0], starts))
    ends = np.flatnonzero(edge == 1) + 1
    if len(b) and not space[-1]:
        ends = np.concatenate((ends, [len(b)]))
    if not len(ints) or len(ints) != len(starts) or len(ends) != len(starts):
        return None
    at = ends - (k + 1)
    decimal = at >= starts
    decimal &= b[np.where(decimal, at, 0)] == 46
    if int(np.count_nonzero(decimal)) != text.count(b".") or int(np.abs(ints).max()) >= 2**53:
        return None
    values = ints.astype(np.float64)
    values[decimal] /= 10.0**k
    zeros = np.flatnonzero(ints == 0)
    if len(zeros):
        values[zeros[b[starts[zeros]] == 45]] = -0.0
    return values


def _spaced_values(text: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """Every number of ``text`` (spaces between) as float64, and where each starts.

    Numbers written with one count of decimals are read as integers and scaled (see
    ``_fixed_point``); integers among them stay as they are.
    """
    b = np.frombuffer(text, np.uint8)
    space = (b == 32).view(np.int8)
    starts = np.flatnonzero(np.diff(space) == -1) + 1
    if len(b) and not space[0]:
        starts = np.concatenate(([0], starts))
    k = _decimals(text)
    if k and text.find(b"e") < 0 and text.find(b"E") < 0:
        ints = _fromstring(text.translate(None, b"."), np.int64)
        if ints is not None:
            values = _mixed_decimals(text, b, ints, k, starts)
            if values is not None:
                return values, starts
    values = _fromstring(text, np.float64)
    if values is None or len(values) != len(starts):
        return None
    return values, starts


def _bulk_numbers(data: bytes, tokens: list, runs: list) -> dict | None:
    """Parse the runs and put their NUMBERS token(s) in place; None if any fails.

    Long runs (bulk arrays) are parsed one by one, as the token-by-token lexer does; the
    short ones, one or a few per small object, are joined and parsed by one numpy call.
    """
    run_ends = {}
    extra = []  # (index, token) of integer tails, inserted after their run's head
    small = []
    for index, a, b, parsed in runs:
        run_ends[a] = b
        if b - a <= _SMALL_RUN:
            small.append((index, a, b))
            continue
        parts = parsed if isinstance(parsed, list) else _run_arrays(data[a:b], parsed)
        if parts is None:
            return None
        tokens[index] = (T.NUMBERS, parts[0][0], a)
        if len(parts) == 2:
            extra.append((index, (T.NUMBERS, parts[1][0], a + parts[1][1])))
            run_ends[a + parts[1][1]] = b
    if small and not _small_runs(data, tokens, small, extra, run_ends):
        return None
    for index, token in sorted(extra, key=lambda e: e[0], reverse=True):
        tokens.insert(index + 1, token)
    return run_ends


def _small_runs(data: bytes, tokens: list, runs: list, extra: list, run_ends: dict) -> bool:
    pieces = [data[a:b] for _, a, b in runs]
    joined = b" ".join(pieces).translate(_SEPARATORS_TO_SPACE)
    parsed = _spaced_values(joined)
    if parsed is None:
        return False
    values, starts = parsed
    lengths = np.fromiter((len(p) + 1 for p in pieces), np.int64, len(pieces))
    begins = np.concatenate(([0], np.cumsum(lengths)[:-1]))
    first = [*np.searchsorted(starts, begins).tolist(), len(values)]
    begins = begins.tolist()
    for r, (index, a, b) in enumerate(runs):
        lo, hi = first[r], first[r + 1]
        if b - a > 64:
            text = joined[begins[r] : begins[r] + b - a]
            if text.find(b"e") < 0 and text.find(b"E") < 0:
                # as _run_arrays: the integers after the last decimal point stay integers
                dot = text.rfind(b".")
                split = text.find(b" ", dot) if dot >= 0 else 0
                if split >= 0 and len(text) - split > 64:
                    cut = int(np.searchsorted(starts, begins[r] + split))
                    tail = values[cut:hi].astype(np.int64)
                    if cut == lo:
                        tokens[index] = (T.NUMBERS, tail, a)
                        continue
                    tokens[index] = (T.NUMBERS, values[lo:cut], a)
                    extra.append((index, (T.NUMBERS, tail, a + split)))
                    run_ends[a + split] = b
                    continue
        tokens[index] = (T.NUMBERS, values[lo:hi], a)
    return True


class TextLexer:
    """Tokens from the text encoding; ``position(offset)`` gives line and column for messages."""

    def __init__(self, data: bytes, source: str = "", start: int = 0, base: int = 0,
                 shift_jis: bool | None = None) -> None:
        """``shift_jis``: names may hold Shift-JIS pairs (None: ``strings.shift_jis_pairs``
        decides from the bytes, as for an Auto encoding)."""
        if shift_jis is None:
            shift_jis = shift_jis_pairs(data, "auto")
        self.data = data
        self._token, self._name = _TOKENS[shift_jis].match, _NAMES[shift_jis].match
        self.source = source
        self.pos = start
        self.base = base  # added to reported offsets (the header, for compressed text)
        self.special_numbers = 0  # count of 1.#QNAN0-style values read as 0
        self.pending: list[tuple] = []  # a run's integer tail, returned as the next token
        self._words: dict[bytes, tuple] = {}  # each distinct word's (kind, value), decoded once
        bulk = _bulk_tokens(data, start, self._words, shift_jis)
        self._tokens, self._run_ends = bulk if bulk is not None else (None, None)
        self._index = 0

    def error(self, message: str, offset: int) -> XFileError:
        line, column = self.position(offset)
        return XFileError(message, source=self.source, line=line, column=column)

    def position(self, offset: int) -> tuple[int, int]:
        line = self.data.count(b"\n", 0, offset) + 1
        line_start = self.data.rfind(b"\n", 0, offset) + 1
        return line, offset - line_start + 1

    def next(self) -> tuple:
        if self._tokens is not None:
            i = self._index
            if i < len(self._tokens) - 1:
                self._index = i + 1
            tok = self._tokens[i]
            # the end of a run of numbers (for object names that are numbers), else the token's start
            self.pos = self._run_ends[tok[2]] if tok[0] == T.NUMBERS else tok[2]
            return tok
        if self.pending:
            return self.pending.pop()
        data = self.data
        m = self._token(data, self.pos)  # one match skips space and comments and finds the kind
        kind = m.lastindex
        if kind == 2:  # punctuation
            pos = m.start(2)
            self.pos = pos + 1
            return _PUNCT_TOKENS[data[pos]] + (pos,)
        if kind == 3:  # a name or keyword
            pos = m.start(3)
            self.pos = m.end()
            word = m.group(3)
            hit = self._words.get(word)
            if hit is None:
                hit = self._words[word] = _word_token(word)
            return (*hit, pos)
        if kind == 1:
            pos = m.start(1)
            tok = self._numbers(pos)
            if tok is not None:
                return tok
            if data[pos] in _PUNCT_TOKENS:  # '.5x': a dot, then a name
                self.pos = pos + 1
                return _PUNCT_TOKENS[data[pos]] + (pos,)
            m = self._name(data, pos)  # '3dsBox': a name that starts with digits
            if m is None:
                raise self.error(f"unexpected character {data[pos : pos + 1].decode('latin-1')!r}", pos)
            self.pos = m.end()
            return (*_word_token(m.group()), pos)
        if kind == 4:
            pos = m.start(4)
            end = data.find(b'"', pos + 1)
            if end < 0:
                raise self.error("string is not closed: expected '\"' before the end of the data", pos)
            self.pos = end + 1
            return (T.STRING, data[pos + 1 : end].decode("latin-1"), pos)
        if kind == 5:
            pos = m.start(5)
            m = _GUID.match(data, pos)
            if not m:
                raise self.error("expected a GUID <XXXXXXXX-XXXX-XXXX-XXXX-XXXXXXXXXXXX>", pos)
            self.pos = m.end()
            return (T.GUID, m.group(1).decode().upper(), pos)
        pos = m.end()
        if pos >= len(data):
            self.pos = pos
            return (T.EOF_, None, pos)
        raise self.error(f"unexpected character {data[pos : pos + 1].decode('latin-1')!r}", pos)

    def _numbers(self, pos: int) -> tuple | None:
        """A NUMBERS token for the run of numbers starting at ``pos``, or None if it is a name."""
        data = self.data
        end = self._run_end(pos)
        while end < len(data) and data[end] == 0x23 and data[end - 1] == 0x2E:  # '1.#QNAN0', not a comment
            tail = _SPECIAL_TAIL.match(data, end)
            if not tail:
                break
            m = _RUN_END.search(data, tail.end())
            end = m.start() if m else len(data)
        if end < len(data) and data[end] in _NAME_BYTES:
            # A number cannot run straight into a name: back up to the last separator.
            cut = max(data.rfind(c, pos, end) for c in (b" ", b"\t", b"\r", b"\n", b";", b","))
            if cut < pos:
                return None  # e.g. '3dsBox': a name that starts with digits
            end = cut + 1
        run = data[pos:end]
        if b"#" in run:
            self.special_numbers += len(_MSVC_SPECIAL.findall(run))
            run = _MSVC_SPECIAL.sub(b"0", run)
        values = self._parse_run(run, pos)
        self.pos = end
        return (T.NUMBERS, values, pos)

    def _run_end(self, pos: int) -> int:
        """Where the run of numbers from ``pos`` ends.

        Runs end at a brace, a string, or a child object's name; memchr-speed finds plus a
        check of the bytes in between avoid a regular-expression scan of the whole run.
        """
        data = self.data
        limit = len(data)
        for stop in (b"{", b"}", b'"'):
            found = data.find(stop, pos, limit)
            if found >= 0:
                limit = found
        chunk = data[pos:limit]
        if not chunk.translate(None, _RUN_BYTES):
            return limit
        body = chunk.rstrip(b" \t\r\n")
        cut = max(body.rfind(c) for c in (b" ", b"\t", b"\r", b"\n", b";", b","))
        if cut >= 0 and not body[: cut + 1].translate(None, _RUN_BYTES):
            return pos + cut + 1  # numbers, then the name of a child object
        m = _RUN_END.search(data, pos)
        return m.start() if m else len(data)

    def _parse_run(self, run: bytes, pos: int) -> np.ndarray:
        parts = _run_arrays(run)
        if parts is not None:
            if len(parts) == 2:
                self.pending.append((T.NUMBERS, parts[1][0], pos + parts[1][1]))
            return parts[0][0]
        # Slow path only to find the bad number and say where it is.
        offset = 0
        for piece in re.finditer(rb"[^ \t\r\n;,]+", run):
            if not _NUMBER.fullmatch(piece.group()):
                offset = piece.start()
                raise self.error(
                    f"expected a number, found {piece.group()[:20].decode('latin-1')!r}", pos + offset
                )
        raise self.error("malformed numbers", pos)
