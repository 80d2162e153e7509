# SPDX-License-Identifier: GPL-3.0-or-later
"""Text `.x` lexer: bytes to the shared token stream.

Runs of numbers with their separators become one NUMBERS token parsed by numpy in C
(:mod:`.text_numbers`); everything else is matched by small regular expressions.

Every pattern here runs in time linear in what it consumes: space and comments are skipped
by possessive loops that never give back what they took (a plain ``(?:\\s+|//.*)*`` tries
every split of trailing space when what follows fails, and backs into a comment to read its
words as tokens), and the end of a run of numbers is found by one forward scan of its bytes,
never by looking ahead to the end of the data.
"""

from __future__ import annotations

import re

import numpy as np

from . import tokens as T
from .errors import XFileError
from .strings import NAME_BYTES, SINGLE_BYTE_NAME_BYTES, shift_jis_pairs
from .text_numbers import SEPARATORS_TO_SPACE, integer_tail, run_arrays, spaced_values, strict_numbers

# Space (NUL included: some writers pad with it) and comments to the end of the line, `//` or
# `#`, which the format allows anywhere between tokens. Possessive: see the module docstring.
# Space first, outside the group: the common case (no comment) is one fast character loop,
# not a repeated group.
_SPACE = rb"[ \t\r\n\x00]*+"
_SKIP = _SPACE + rb"(?:(?://|#)[^\r\n]*+" + _SPACE + rb")*+"
_GUID_BODY = rb"([0-9A-Fa-f]{8}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{12})"
_GUID = re.compile(rb"<\s*+" + _GUID_BODY + rb"\s*+>")
# Names: ASCII identifiers, and other scripts' bytes (strings.py); each pattern that holds a
# name comes in two forms, with and without Shift-JIS pairs (chosen per file).
_NAME_PATTERNS = {True: NAME_BYTES, False: SINGLE_BYTE_NAME_BYTES}
_NAMES = {pairs: re.compile(name) for pairs, name in _NAME_PATTERNS.items()}
# Space and comments, then one token kind: 1 number, 2 punctuation, 3 name, 4 string, 5 GUID;
# none at the end of the data. (A name that starts with a digit is taken as a number first and
# re-read as a name.)
_TOKENS = {pairs: re.compile(
    _SKIP + rb"(?:([-+]?\.?\d)|([{}()\[\].,;])|(" + name + rb")|(\")|(<))?"
) for pairs, name in _NAME_PATTERNS.items()}
_PUNCT_TOKENS = {key[0]: (kind, key.decode()) for key, kind in T.PUNCTUATION.items()}
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?:#(?:QNAN|SNAN|IND|INF)\d*)?")
# The bytes of a run of numbers and their separators, scanned forward once.
_RUN_CLASS = rb"[0-9.eE+\-;, \t\r\n]"
_RUN_BODY = re.compile(_RUN_CLASS + rb"*+")
_MSVC_SPECIAL = re.compile(rb"[-+]?\d*\.?\d*#(?:QNAN|SNAN|IND|INF)\d*")
_SPECIAL_TAIL = re.compile(rb"#(?:QNAN|SNAN|IND|INF)\d*")
_SEPARATOR_BYTES = (b" ", b"\t", b"\r", b"\n", b";", b",")
# Bytes a name may continue with after digits ('3dsBox', '3号機'): ASCII letters and other scripts.
_NAME_CLASS = rb"[A-Za-z0-9_\x80-\xff]"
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


def run_end(data: bytes, pos: int) -> int | None:
    """Where the run of numbers that starts at ``pos`` ends; None when it is a name ('3dsBox').

    A run takes every following byte of numbers and separators. A number cannot run straight
    into a name, so when a name's byte follows, the run ends after its last separator (the
    numbers, then a child object's name); with no separator the whole word is a name.
    """
    end = _RUN_BODY.match(data, pos).end()
    while end < len(data) and data[end] == 0x23 and data[end - 1] == 0x2E:  # '1.#QNAN0', not a comment
        tail = _SPECIAL_TAIL.match(data, end)
        if not tail:
            break
        end = _RUN_BODY.match(data, tail.end()).end()
    if end < len(data) and data[end] in _NAME_BYTES:
        cut = max(data.rfind(c, pos, end) for c in _SEPARATOR_BYTES)
        if cut < pos:
            return None
        end = cut + 1
    return end


# The whole-file pass: every token of a clean file in one ``finditer``. The run branch is
# ``run_end`` as a pattern: the whole run when no name's byte follows, else back to its last
# separator. Names are tried after numbers, as there: '3dsBox' is a name because no run of
# numbers can end inside it. Anything this pattern does not cover (MSVC specials, stray bytes:
# the last branch) sends the file to the token-by-token lexer, which also gives the errors.
# The token is optional, so at the end of the data (after space and comments) the pattern
# matches without one, and every position of the data is inside some match: no byte is ever
# skipped unseen, as ``finditer`` would do when a match failed.
_LONG_RUN = 2048  # the bulk pattern looks this far into a run; ``_long_run`` finds longer ones' ends
_CAP = b"{0,%d}" % _LONG_RUN
_BULKS = {pairs: re.compile(
    _SKIP
    + rb"(?:([-+]?\.?\d(?:" + _RUN_CLASS + _CAP + rb"+(?!" + _NAME_CLASS + rb"|" + _RUN_CLASS + rb")"
    + rb"|" + _RUN_CLASS + _CAP + rb"(?<=[;, \t\r\n])))"
    + rb"|([-+]?\.?\d" + _RUN_CLASS + b"{%d})" % _LONG_RUN
    + rb"|([{}()\[\].,;])|(" + name + rb")|\"([^\"]*+)\""
    rb"|<\s*+" + _GUID_BODY + rb"\s*+>"
    rb"|([^ \t\r\n\x00]))?"
) for pairs, name in _NAME_PATTERNS.items()}
_RUN_SET = frozenset(b"0123456789.eE+-;, \t\r\n")
_RUN_TO_SPACED = bytes(
    32 if c in b";,\t\r\n " else c if c in b"0123456789.eE+-;, \t\r\n" else 0 for c in range(256)
)


# The largest window ``_long_run`` translates at once: the last window of a run is mostly past
# its end, so doubling without a bound translated up to twice the file (skinned 1M text: 400 of
# 1,300 ms); a bound of 256 KiB wastes at most that much per run, in a few calls more.
_WINDOW_CAP = 1 << 18


def _long_run(data: bytes, pos: int) -> tuple[int, bytes] | None:
    """``run_end`` for a long run, and the run with spaces for separators, by translating
    windows that double in size up to ``_WINDOW_CAP``: the bytes are seen once, by
    ``bytes.translate``, which both checks them and readies them for numpy. None when the
    run is a name."""
    pieces = []
    window, at = 2 * _LONG_RUN, pos
    while True:
        piece = data[at : at + window].translate(_RUN_TO_SPACED)
        stop = piece.find(b"\0")
        if stop >= 0 or at + window >= len(data):
            pieces.append(piece if stop < 0 else piece[:stop])
            end = at + len(pieces[-1])
            break
        pieces.append(piece)
        at += window
        window = min(2 * window, _WINDOW_CAP)
    spaced = b"".join(pieces)
    if end < len(data) and data[end] in _NAME_BYTES:
        cut = spaced.rfind(b" ")
        if cut < 0:
            return None
        end = pos + cut + 1
        spaced = spaced[: cut + 1]
    return end, spaced


# '#' looked at one by one before the search turns to '.#' (a file of '#' comments).
_HASHES_SEEN = 64


def _has_special_value(data: bytes, start: int) -> bool:
    """Whether ``data`` from ``start`` holds an MSVC special value (``1.#QNAN0``, ``1.#IND00``).

    Most files have no '#' at all, and ``find`` of one byte is memchr, 15x faster than finding
    ``.#`` in text that is a tenth dots (about 10% of reading a large text file). After a few
    '#' that are not such values (comments) the search goes on for ``.#``: linear either way.
    """
    at = data.find(b"#", start)
    for _ in range(_HASHES_SEEN):
        if at < 0:
            return False
        if at > start and data[at - 1] == 0x2E and _SPECIAL_TAIL.match(data, at):
            return True
        at = data.find(b"#", at + 1)
    if at < 0:
        return False
    at = data.find(b".#", max(at - 1, start))
    while at >= 0:
        if _SPECIAL_TAIL.match(data, at + 1):
            return True
        at = data.find(b".#", at + 2)
    return False


# Runs up to this many bytes (a small mesh's vertices or faces) join the short ones in one
# parse; longer ones are parsed alone, so their spaced copies are freed at once.
_JOINED_RUN = 65536


def _bulk_tokens(data: bytes, start: int, words: dict, pairs: bool = True) -> tuple[list, dict] | None:
    """All tokens of ``data`` from ``start``, and where each run of numbers ends; None if not clean.

    The runs of numbers are joined and parsed by one numpy call, then cut back into one
    NUMBERS token per run, so a file of a thousand small objects costs one parse, not a
    thousand. Runs keep the dtypes the token-by-token lexer gives them (an integer tail
    after a run's last decimal point is int64), so both paths build the same tree.
    """
    if _has_special_value(data, start):
        return None
    tokens: list = []
    runs: list = []  # (index in tokens, start, end, the run's arrays when parsed already)
    pos = start
    while pos is not None and pos < len(data):
        pos = _scan(data, pos, _BULKS[pairs], words, tokens, runs)
    if pos is None:
        return None
    numbers = _bulk_numbers(data, runs)
    if numbers is None:
        return None
    run_ends, heads, tails = numbers
    if runs:
        tokens = _placed(tokens, heads, tails)
    tokens.append((T.EOF_, None, len(data)))
    return tokens, run_ends


def _scan(data: bytes, start: int, pattern: re.Pattern, words: dict, tokens: list, runs: list) -> int | None:
    """Tokens from ``start`` into ``tokens`` (a None in each run's place, the run in ``runs``)
    up to the end of the data, or of a long run; where it stopped, None if not clean."""
    append = tokens.append
    punct = _PUNCT_TOKENS
    for m in pattern.finditer(data, start):
        kind = m.lastindex
        if kind == 3:
            at = m.start(3)
            append((*punct[data[at]], at))
        elif kind == 4:
            word = m.group(4)
            hit = words.get(word)
            if hit is None:
                hit = words[word] = _word_token(word)
            append((*hit, m.start(4)))
        elif kind == 1 and (m.end() == len(data) or data[m.end()] not in _RUN_SET):
            runs.append((len(tokens), *m.span(1), None))
            append(None)
        elif kind == 1 or kind == 2:
            # Longer than the pattern looks (or numbers, then a name that starts with digits).
            at = m.start(kind)
            found = _long_run(data, at)
            if found is None:
                return None
            end, spaced = found
            if end - at <= _JOINED_RUN:
                runs.append((len(tokens), at, end, None))
                append(None)
                return end
            parts = run_arrays(spaced, spaced=True)  # parsed now, so its copy is freed now
            if parts is None:
                return None
            runs.append((len(tokens), at, end, parts))
            append(None)
            return end
        elif kind == 5:
            append((T.STRING, m.group(5).decode("latin-1"), m.start(5) - 1))
        elif kind == 6:
            append((T.GUID, m.group(6).decode().upper(), m.start() + m.group().find(b"<")))
        elif kind is None and m.end() == len(data):
            return len(data)
        else:
            return None
    return len(data)


def _bulk_numbers(data: bytes, runs: list) -> tuple[dict, dict, list] | None:
    """The NUMBERS tokens of the runs; None if any fails.

    Long runs (bulk arrays over ``_JOINED_RUN`` bytes) are parsed one by one, as the
    token-by-token lexer does; the others, one or a few per small object and a small mesh's
    arrays, are joined and parsed by one numpy call.
    Gives where each run (and integer tail) ends, each run's token by its index, and the
    (index, token) of integer tails, which follow their runs' heads.
    """
    run_ends: dict[int, int] = {}
    heads: dict[int, tuple] = {}
    tails: list = []
    small = []
    for index, a, b, parts in runs:
        run_ends[a] = b
        if parts is None:
            small.append((index, a, b))
            continue
        heads[index] = (T.NUMBERS, parts[0][0], a)
        if len(parts) == 2:
            tails.append((index, (T.NUMBERS, parts[1][0], a + parts[1][1])))
            run_ends[a + parts[1][1]] = b
    if small and not _small_runs(data, heads, small, tails, run_ends):
        return None
    return run_ends, heads, tails


def _placed(tokens: list, heads: dict, tails: list) -> list:
    """``tokens`` with each run's NUMBERS token(s) in its place (slices, not a loop per token)."""
    for index, head in heads.items():
        tokens[index] = head
    if not tails:
        return tokens
    out: list = []
    previous = 0
    for index, tail in sorted(tails, key=lambda t: t[0]):
        out.extend(tokens[previous : index + 1])
        out.append(tail)
        previous = index + 1
    out.extend(tokens[previous:])
    return out


def _small_runs(data: bytes, tokens: dict, runs: list, extra: list, run_ends: dict) -> bool:
    pieces = [data[a:b] for _, a, b in runs]
    joined = b" ".join(pieces).translate(SEPARATORS_TO_SPACE)
    parsed = spaced_values(joined)
    if parsed is None:
        return False
    values, starts = parsed
    lengths = np.fromiter((len(p) + 1 for p in pieces), np.int64, len(pieces))
    begins = np.concatenate(([0], np.cumsum(lengths)[:-1]))
    first = [*np.searchsorted(starts, begins).tolist(), len(values)]
    begins = begins.tolist()
    for r, (index, a, b) in enumerate(runs):
        lo, hi = first[r], first[r + 1]
        split = integer_tail(joined[begins[r] : begins[r] + b - a]) if b - a > 64 else None
        if split is None:
            tokens[index] = (T.NUMBERS, values[lo:hi], a)
            continue
        cut = int(np.searchsorted(starts, begins[r] + split))
        if b - a > _LONG_RUN and cut < hi and np.abs(values[cut:hi]).max() >= 2.0**53:
            # A longer run's integers as the run alone gives them: parsed as integers, exact.
            parts = run_arrays(joined[begins[r] : begins[r] + b - a], spaced=True)
            if parts is None:
                return False
            tokens[index] = (T.NUMBERS, parts[0][0], a)
            if len(parts) == 2:
                extra.append((index, (T.NUMBERS, parts[1][0], a + parts[1][1])))
                run_ends[a + parts[1][1]] = b
            continue
        tail = values[cut:hi].astype(np.int64)
        if cut == lo:
            tokens[index] = (T.NUMBERS, tail, a)
            continue
        tokens[index] = (T.NUMBERS, values[lo:cut], a)
        extra.append((index, (T.NUMBERS, tail, a + split)))
        run_ends[a + split] = b
    return True


class TextLexer:
    """Tokens from the text encoding; ``position(offset)`` gives line and column for messages."""

    def __init__(self, data: bytes, source: str = "", start: int = 0, base: int = 0,
                 shift_jis: bool | None = None, bulk: bool = True) -> None:
        """``shift_jis``: names may hold Shift-JIS pairs (None: ``strings.shift_jis_pairs``
        decides from the bytes, as for an Auto encoding). ``bulk``: tokenize the whole data
        at once when it is clean (off: token by token, which gives the same tokens)."""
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
        found = None
        if bulk:
            with strict_numbers():  # set once for every run of the data, not per run
                found = _bulk_tokens(data, start, self._words, shift_jis)
        self._tokens, self._run_ends = found if found is not None else (None, None)
        self._index = 0
        if self._tokens is not None:
            self._last = len(self._tokens) - 1
            self.next = self._next_bulk  # no check per token; a cycle that ``finish`` breaks
        self._line_ends: np.ndarray | None = None

    def finish(self) -> None:
        """Drop what only the parse needs: the tokens, and ``next`` bound over the instance.
        That binding is a reference cycle, which kept the lexer (the file's bytes and every
        token) alive after the read until the garbage collector ran, through a whole import
        (the 1M skinned text: a peak of 846 MB instead of 624). ``error`` still works."""
        self.__dict__.pop("next", None)
        self._tokens = self._run_ends = None

    @property
    def is_bulk(self) -> bool:
        """Whether the whole data was tokenized at once (asked before ``finish``)."""
        return self._tokens is not None

    def error(self, message: str, offset: int) -> XFileError:
        line, column = self.position(offset)
        return XFileError(message, source=self.source, line=line, column=column)

    def position(self, offset: int) -> tuple[int, int]:
        """Line and column of ``offset``: a search in the line starts, found once per data, so
        a file with many warnings (each with its position) stays linear."""
        if self._line_ends is None:
            self._line_ends = np.flatnonzero(np.frombuffer(self.data, np.uint8) == 10)
        line = int(np.searchsorted(self._line_ends, offset))
        line_start = int(self._line_ends[line - 1]) + 1 if line else 0
        return line + 1, offset - line_start + 1

    def _next_bulk(self) -> tuple:
        """``next`` over the tokens found at once (bound as ``next`` when there are any)."""
        i = self._index
        tok = self._tokens[i]
        if i < self._last:
            self._index = i + 1
        # the end of a run of numbers (for object names that are numbers), else the token's start
        self.pos = self._run_ends[tok[2]] if tok[0] == T.NUMBERS else tok[2]
        return tok

    def next(self) -> tuple:
        """The next token, read from the data (a bulk lexer has ``_next_bulk`` bound over this)."""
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
            word = m.group()
            hit = self._words.get(word)
            if hit is None:
                hit = self._words[word] = _word_token(word)
            return (*hit, pos)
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
        end = run_end(self.data, pos)
        if end is None:
            return None
        run = self.data[pos:end]
        if b"#" in run:
            self.special_numbers += len(_MSVC_SPECIAL.findall(run))
            run = _MSVC_SPECIAL.sub(b"0", run)
        values = self._parse_run(run, pos)
        self.pos = end
        return (T.NUMBERS, values, pos)

    def _parse_run(self, run: bytes, pos: int) -> np.ndarray:
        parts = run_arrays(run)
        if parts is not None:
            if len(parts) == 2:
                self.pending.append((T.NUMBERS, parts[1][0], pos + parts[1][1]))
            return parts[0][0]
        # Slow path only to find the bad number and say where it is.
        for piece in re.finditer(rb"[^ \t\r\n;,]+", run):
            if not _NUMBER.fullmatch(piece.group()):
                raise self.error(
                    f"expected a number, found {piece.group()[:20].decode('latin-1')!r}", pos + piece.start()
                )
        raise self.error("malformed numbers", pos)
