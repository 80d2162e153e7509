# SPDX-License-Identifier: GPL-3.0-or-later
"""Runs of numbers in text `.x` to numpy arrays, bit for bit what a float parser gives.

numpy's C parser reads a run with spaces for separators. Runs written with one count of
decimals (``%f``) are read as integers and scaled, three times faster; other decimals and
exponents (``1.056794E-03``) as integer mantissas and exponents, one exact scaling each
(``exact_decimals``); integer tails (face indices after the last decimal point) stay int64,
as the token-by-token lexer gives them.
"""

from __future__ import annotations

import warnings

import numpy as np

SEPARATORS_TO_SPACE = bytes.maketrans(b";,\t\r\n", b"     ")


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


def parse_spaced(text: bytes, dtype) -> np.ndarray | None:
    """numpy's C parser; None if any word is not a number of that type."""
    if strict_numbers.depth:
        try:
            return np.fromstring(text, dtype=dtype, sep=" ")
        except (DeprecationWarning, ValueError):
            return None
    with strict_numbers():
        return parse_spaced(text, dtype)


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


def _words(b: np.ndarray) -> int:
    """How many space-separated words the bytes ``b`` hold (a count without the list of
    ``split``: the integers before a run's decimals can be a SkinWeights' thirty thousand)."""
    if not len(b):
        return 0
    word = b != 32
    return int(word[0]) + int(np.count_nonzero(word[1:] & ~word[:-1]))


def _lanes(byte: int, lanes: range) -> int:
    return sum(byte << 8 * j for j in lanes)


def _k_digits_then_space(b: np.ndarray, dots: np.ndarray, k: int) -> bool:
    """Whether every dot in ``b`` (the bytes, ``dots`` their '.' positions, the last one at
    least k + 2 bytes before the end) is followed by exactly k digits and then a space.

    For k <= 6 the 8 bytes from each dot are read as one little-endian uint64 (a view with a
    stride of one byte) and tested lane by lane with masks: a byte is a digit when its high
    nibble is 3 and its low nibble plus 6 carries nothing into bit 4. One gather and a few
    passes over the dots, twice as fast as gathering (dots, k + 2) byte rows. Dots too
    near the end for 8 bytes, and longer decimals, take the byte rows.
    """
    fits = len(b) - 7
    head = np.searchsorted(dots, fits) if k <= 6 and fits > 0 else 0
    if head:
        words = np.ndarray((fits,), "<u8", buffer=b, strides=(1,))[dots[:head]]
        digits = range(1, k + 1)
        shape = _lanes(0xF0, digits) | 0xFF << 8 * (k + 1)
        if not ((words & np.uint64(shape)) == np.uint64(_lanes(0x30, digits) | 0x20 << 8 * (k + 1))).all():
            return False
        np.bitwise_and(words, np.uint64(_lanes(0x0F, digits)), out=words)  # in place: one array
        words += np.uint64(_lanes(0x06, digits))
        if (words & np.uint64(_lanes(0x10, digits))).any():
            return False
    rows = np.lib.stride_tricks.as_strided(b, (len(b) - k - 1, k + 2), (1, 1))[dots[head:]]
    # uint8: bytes below '0' wrap round to large values
    return not (((rows[:, 1 : k + 1] - 48) > 9).any() or (rows[:, k + 1] != 32).any())


def fixed_point(text: bytes) -> np.ndarray | None:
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
    if not _k_digits_then_space(b, dots, k):
        return None
    ints = parse_spaced(text.translate(None, b"."), np.int64)
    if ints is None:
        return None
    # Integers before the first decimal (no dot, so unscaled); each later number holds one dot.
    head_end = text.rfind(b" ", 0, first) + 1
    lead = _words(b[:head_end])
    if len(ints) != lead + len(dots) or not len(dots):
        return _mixed_decimals(text, b, ints, k)  # integers between the decimals (IndexedColor)
    if int(np.abs(ints).max()) >= 2**53:
        return None
    out = ints / 10.0**k
    if lead:
        out[:lead] = ints[:lead]
        if text.startswith(b"-0 ") or text.find(b" -0 ", 0, head_end) >= 0:
            out[[i for i, word in enumerate(text[:head_end].split()) if word == b"-0"]] = -0.0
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
    """A run of numbers as float64: fixed-point integers when the run is long enough to pay,
    then mantissas and exponents as integers (``exact_decimals``), else numpy's float parser."""
    if len(text) > 32768:  # below this its dozen numpy passes cost about what they save
        values = fixed_point(text + b" ")
        if values is None:
            values = exact_decimals(text)
        if values is not None:
            return values
    return parse_spaced(text, np.float64)


# 10**0 .. 10**22: every one a double exactly, so one multiplication or division by it is
# correctly rounded.
_POWERS = np.array([float(10**i) for i in range(23)])
_MANTISSAS = bytes.maketrans(b"eE", b"  ")  # with the dots deleted: mantissa, then exponent


def exact_decimals(text: bytes, b: np.ndarray | None = None, starts: np.ndarray | None = None
                   ) -> np.ndarray | None:
    """Every number of ``text`` (spaces between) as float64, bit for bit what a float parser
    gives, read with numpy's integer parser, about twice as fast as its float parser.

    Each number ``[-+]?digits[.digits][(e|E)[-+]digits]`` is its mantissa as an integer M (the
    dot deleted, at most 15 digits so that M < 2**53) times ten to a power k (its exponent less
    its decimals). For |k| <= 22, 10**|k| is a double exactly and M * 10**k (or M / 10**-k) is
    one correctly rounded operation on exact operands: the correctly rounded value, which is
    what a float parser returns (Clinger's fast path). None for anything else, left to the
    float parser: other bytes, malformed numbers, longer mantissas, larger powers.
    """
    if any(len(word) > 22 for word in text[:256].split()[:8]):
        return None  # long numbers (%.17g) at the start: not worth the passes below
    if b is None:
        b = np.frombuffer(text, np.uint8)
    space = b == 32
    if starts is None:
        starts = np.flatnonzero(np.diff(space.view(np.int8)) == -1) + 1
        if len(b) and not space[0]:
            starts = np.concatenate(([0], starts))
    n = len(starts)
    if not n:
        return None
    ends = np.flatnonzero(np.diff(space.view(np.int8)) == 1) + 1
    if not space[-1]:
        ends = np.concatenate((ends, [len(b)]))
    is_sign = (b == 43) | (b == 45)
    exps = np.flatnonzero((b | 32) == 101)
    dots = np.flatnonzero(b == 46)
    n_signs = int(np.count_nonzero(is_sign))
    others = len(exps) + len(dots) + n_signs + int(np.count_nonzero(space))
    if len(ends) != n or others + int(np.count_nonzero((b - 48) < 10)) != len(b):
        return None  # a byte that is none of these (uint8: bytes below '0' wrap round)
    at_e = np.full(n, -1)
    at_dot = np.full(n, -1)
    for positions, into in ((exps, at_e), (dots, at_dot)):
        if len(positions):
            owner = np.searchsorted(starts, positions, "right") - 1
            if len(owner) > 1 and not (np.diff(owner) > 0).all():
                return None  # two in one number
            into[owner] = positions
    has_e = at_e >= 0
    has_dot = at_dot >= 0
    if ((at_dot > at_e) & has_e).any():
        return None  # a dot in the exponent
    # Signs: one may start a number and one may follow its 'e'; any other is malformed.
    lead = is_sign[starts]
    after_e = has_e & is_sign[np.minimum(at_e + 1, len(b) - 1)]
    if int(np.count_nonzero(lead)) + int(np.count_nonzero(after_e)) != n_signs:
        return None
    mantissa_end = np.where(has_e, at_e, ends)
    digits = mantissa_end - starts - has_dot - lead
    exponent_digits = ends - at_e - 1 - after_e
    if not ((digits >= 1) & (digits <= 15)).all() or not (
            ((exponent_digits >= 1) & (exponent_digits <= 5)) | ~has_e).all():
        return None
    ints = parse_spaced(text.translate(_MANTISSAS, b"."), np.int64)
    n_e = int(np.count_nonzero(has_e))
    if ints is None or len(ints) != n + n_e:
        return None
    where = np.arange(n) + (np.cumsum(has_e) - has_e)
    mantissas = ints[where]
    power = -np.where(has_dot, mantissa_end - at_dot - 1, 0)
    if n_e:
        power[has_e] += ints[where[has_e] + 1]
    if (np.abs(power) > 22).any():
        return None
    scale = _POWERS[np.abs(power)]
    values = mantissas.astype(np.float64)
    values = np.where(power >= 0, values * scale, values / scale)
    zeros = np.flatnonzero(mantissas == 0)
    if len(zeros):  # '-0.0' is negative zero
        values[zeros[b[starts[zeros]] == 45]] = -0.0
    return values


def integer_tail(text: bytes) -> int | None:
    """Where the integers after the last decimal point of a spaced run start, when they are
    more than 64 bytes (worth a parse of their own); None for runs with exponents."""
    if b"e" in text or b"E" in text:
        return None
    dot = text.rfind(b".")
    split = text.find(b" ", dot) if dot >= 0 else 0
    return split if split >= 0 and len(text) - split > 64 else None


def run_arrays(run: bytes, spaced: bool = False) -> list[tuple[np.ndarray, int]] | None:
    """A run's numbers as (array, offset in the run) pieces; None if one is not a number.

    numpy parses integers three times faster than floats, and bulk index data (faces) is
    integers after the last decimal point of a run: that tail is parsed as integers.
    ``spaced``: the run has spaces for separators already.
    """
    text = run if spaced else run.translate(SEPARATORS_TO_SPACE)
    split = integer_tail(text)
    if split is not None:
        head = _floats(text[:split]) if split else np.zeros(0)
        tail = parse_spaced(text[split:], np.int64)
        if head is not None and tail is not None:
            return [(head, 0), (tail, split)] if len(head) else [(tail, 0)]
    values = _floats(text)
    return None if values is None else [(values, 0)]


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


def spaced_values(text: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """Every number of ``text`` (spaces between) as float64, and where each starts.

    Numbers written with one count of decimals are read as integers and scaled (see
    ``fixed_point``); integers among them stay as they are.
    """
    b = np.frombuffer(text, np.uint8)
    space = (b == 32).view(np.int8)
    starts = np.flatnonzero(np.diff(space) == -1) + 1
    if len(b) and not space[0]:
        starts = np.concatenate(([0], starts))
    k = _decimals(text)
    if k and text.find(b"e") < 0 and text.find(b"E") < 0:
        ints = parse_spaced(text.translate(None, b"."), np.int64)
        if ints is not None:
            values = _mixed_decimals(text, b, ints, k, starts)
            if values is not None:
                return values, starts
    values = exact_decimals(text, b, starts)
    if values is None:
        values = parse_spaced(text, np.float64)
    if values is None or len(values) != len(starts):
        return None
    return values, starts
