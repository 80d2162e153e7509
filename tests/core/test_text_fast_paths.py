# SPDX-License-Identifier: GPL-3.0-or-later
"""The text reader's fast paths give exactly what the token-by-token path gives.

Clean files are tokenized in one pass with all numbers parsed at once, and long runs of
``%f`` decimals are read as integers and scaled; both must be bit for bit the plain parse.
"""

from __future__ import annotations

import gc
import weakref

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from xfile_core import XFileError, read_bytes, read_tree_bytes
from xfile_core import reader as R
from xfile_core import text_lexer as TL
from xfile_core import text_numbers as TN
from xfile_core.tree import Rows

MESH = b"""xof 0303txt 0032
Frame Root {
  FrameTransformMatrix { 1.000000,0.000000,0.000000,0.000000,0.000000,-0.000000,1.000000,0.000000,
    0.000000,1.000000,0.000000,0.000000,0.250000,-2.500000,1.000000,1.000000;; }
  Mesh Box {  // a comment inside the object
    4;
    -0.500000;-0.500000;0.000000;,
    0.500000;-0.500000;-0.000000;,
    0.500000;0.500000;0.000000;,
    -0.500000;0.500000;0.000000;;
    2;
    3;0,1,2;,
    3;0,2,3;;
    MeshMaterialList { 1; 2; 0, 0;; Material Red { 1.0;0.0;0.0;1.0;; 5.0; 0.0;0.0;0.0;; 0.0;0.0;0.0;; } }
  }
}
"""


def _incremental(data: bytes):
    """The same bytes through the token-by-token lexer (the bulk pass switched off)."""
    saved = TL._bulk_tokens
    TL._bulk_tokens = lambda *args: None
    try:
        return read_tree_bytes(data)
    finally:
        TL._bulk_tokens = saved


def _member_values(doc):
    """Every member value of every data object of ``doc``, depth first."""
    stack = list(reversed(doc.objects))
    while stack:
        obj = stack.pop()
        yield from obj.members.values()
        stack.extend(reversed([c for c in obj.children if hasattr(c, "members")]))


def _values(doc) -> list:
    out = []
    for value in _member_values(doc):
        if isinstance(value, Rows):
            out.append((value.flat.dtype.str, value.flat.tobytes(), value.starts.tolist()))
        elif isinstance(value, np.ndarray):
            out.append((value.dtype.str, value.tobytes()))
        elif isinstance(value, dict):
            out.append(sorted(value))
        else:
            out.append(np.float64(value).tobytes() if isinstance(value, float) else value)
    return out


def test_bulk_pass_is_taken_and_matches_the_token_path():
    assert TL._bulk_tokens(MESH, 16, {}) is not None
    fast, slow = read_tree_bytes(MESH), _incremental(MESH)
    assert _values(fast) == _values(slow)
    mesh = fast.objects[0].children[1]
    assert mesh.name == "Box" and mesh.members["nVertices"] == 4
    assert mesh.members["vertices"].table()[0].tolist() == [-0.5, -0.5, 0.0]
    matrix = fast.objects[0].children[0].members["frameMatrix"]["matrix"]
    assert np.signbit(matrix[5]) and matrix[13] == -2.5  # '-0.000000' stays negative zero


def test_bulk_errors_keep_line_and_column():
    broken = MESH.replace(b"0.500000;0.500000;0.000000;,", b"0.500000;0.500000;0.000000;, Mesh")
    assert TL._bulk_tokens(broken, 16, {}) is not None
    with pytest.raises(XFileError) as fast:
        read_tree_bytes(broken)
    with pytest.raises(XFileError) as slow:
        _incremental(broken)
    assert str(fast.value) == str(slow.value)
    assert str(fast.value).startswith("<data>:6:5: expected 12 numbers for Mesh.vertices of Mesh Box")


def test_files_the_bulk_pass_does_not_cover_use_the_token_path():
    data = MESH.replace(b"0.250000,-2.500000", b"1.#QNAN0,-2.500000")
    assert TL._bulk_tokens(data, 16, {}) is None
    doc = read_tree_bytes(data)
    assert doc.objects[0].children[1].members["nFaces"] == 2
    assert any("1 MSVC special values" in w for w in doc.warnings)


def _special_by_search(data: bytes, start: int) -> bool:
    at = data.find(b".#", start)
    while at >= 0:
        if TL._SPECIAL_TAIL.match(data, at + 1):
            return True
        at = data.find(b".#", at + 2)
    return False


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from([b"#", b".#", b"1.#QNAN0", b"-1.#IND00", b"# comment\n", b"0.5", b" ", b"."]),
                max_size=200), st.integers(0, 5))
def test_special_values_are_found_as_a_search_for_dot_hash_finds_them(parts, start):
    """The '#'-first search (and its turn to '.#' after many comments) finds what '.#' finds."""
    data = b"".join(parts)
    assert TL._has_special_value(data, start) == _special_by_search(data, start)


def test_a_special_value_after_many_comments_is_found():
    data = b"# c\n" * (TL._HASHES_SEEN + 5) + b"1.5;1.#INF0;"
    assert TL._has_special_value(data, 0)
    assert not TL._has_special_value(data.replace(b".#", b". #"), 0)


def test_names_that_start_with_digits_read_alike_on_both_paths():
    data = MESH.replace(b"Mesh Box", b"Mesh 3dsBox_1.5e3")
    assert TL._bulk_tokens(data, 16, {}) is not None
    fast, slow = read_tree_bytes(data), _incremental(data)
    assert fast.objects[0].children[1].name == slow.objects[0].children[1].name == "3dsBox_1.5e3"
    assert _values(fast) == _values(slow)


def test_fixed_point_is_bit_identical_to_float_parsing():
    rng = np.random.default_rng(7)
    values = np.concatenate([rng.uniform(-1000, 1000, 5000), [0.0, -0.0, 1e-6, -1e-6]])
    text = b" ".join(b"%.6f" % v for v in values) + b" "
    fixed = TN.fixed_point(text)
    plain = np.fromstring(text, dtype=np.float64, sep=" ")
    assert fixed is not None and fixed.tobytes() == plain.tobytes()
    lead = b"12 -0 " + text  # integers before the decimals stay unscaled
    assert TN.fixed_point(lead).tobytes() == np.fromstring(lead, dtype=np.float64, sep=" ").tobytes()
    spaced = TN.spaced_values(b"3 0.500000 7 -0.000000 -2.250000")
    assert spaced[0].tolist() == [3.0, 0.5, 7.0, -0.0, -2.25] and np.signbit(spaced[0][3])
    assert spaced[1].tolist() == [0, 2, 11, 13, 23]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from([b"0", b"-0", b"7", b"-12", b"30000"]), max_size=30),
       st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=30),
       st.sampled_from([b" ", b"  ", b"   "]))
def test_integers_before_fixed_point_decimals_stay_integers(head, decimals, gap):
    """However many integers (``-0`` among them) and spaces lead, the decimals read as a float
    parser reads them, or not at all."""
    text = gap.join(head + [b"%.6f" % v for v in decimals]) + b" "
    if text.startswith(b" "):
        text = text.lstrip()
    fixed = TN.fixed_point(text)
    plain = np.fromstring(text, dtype=np.float64, sep=" ")
    assert fixed is None or fixed.tobytes() == plain.tobytes()


def _decimals_check_against_the_bytes(text: bytes, k: int) -> bool:
    """``_k_digits_then_space`` on ``text``, asserted equal to reading the bytes after each dot."""
    b = np.frombuffer(text, np.uint8)
    dots = np.flatnonzero(b == 46)
    dots = dots[dots + k + 1 < len(b)]
    expected = all(text[d + 1 : d + k + 1].isdigit() and text[d + k + 1] == 32 for d in dots.tolist())
    assert TN._k_digits_then_space(b, dots, k) == expected
    return expected


@settings(max_examples=500, deadline=None)
@given(st.binary(max_size=80).map(lambda raw: bytes(b"0123456789.e+- :?/"[c % 18] for c in raw) + b"9" * 10),
       st.integers(1, 9))
def test_the_decimals_check_reads_every_dot_as_the_bytes_say(text, k):
    """The uint64 lanes and the byte rows agree with reading the bytes after each dot."""
    _decimals_check_against_the_bytes(text, k)


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 9), st.lists(st.floats(-1e5, 1e5, allow_nan=False), min_size=1, max_size=40),
       st.integers(0, 400), st.sampled_from(b"0 .-e5:?/"))
def test_the_decimals_check_finds_one_byte_changed_among_well_formed_decimals(k, values, where, byte):
    text = b" ".join(b"%.*f" % (k, v) for v in values) + b" "
    at = where % len(text)
    assert _decimals_check_against_the_bytes(text, k)
    _decimals_check_against_the_bytes(text[:at] + bytes([byte]) + text[at + 1 :], k)


@pytest.mark.parametrize("text", [b"1.5 2.25 ", b"1.500000 2.5 ", b"1.500000e3 ", b"1.500000 5. "])
def test_fixed_point_refuses_what_it_cannot_read_exactly(text):
    assert TN.fixed_point(text) is None


def _run_file(*runs: bytes) -> bytes:
    return b"xof 0303txt 0032\n" + b"".join(b"Frame F%d {\n%s\n}\n" % (i, run) for i, run in enumerate(runs))


def test_runs_of_a_small_mesh_join_the_one_parse(monkeypatch):
    """Runs up to ``_JOINED_RUN`` bytes are parsed with the short ones, longer ones alone."""
    vertices = b",\n".join(b"%d.250000;-0.500000;%d.125000;" % (i, -i) for i in range(200)) + b";"
    faces = b",\n".join(b"3;%d,%d,%d;" % (i, i + 1, i + 2) for i in range(300)) + b";"
    big = b",\n".join(b"%d.500000;1.000000;0.000000;" % i for i in range(3000)) + b";"
    assert TL._LONG_RUN < len(vertices) <= TL._JOINED_RUN < len(big)
    alone = []
    real = TL.run_arrays
    monkeypatch.setattr(TL, "run_arrays", lambda *a, **k: alone.append(1) or real(*a, **k))
    tokens, _ = TL._bulk_tokens(_run_file(vertices, faces, big), 16, {})
    assert len(alone) == 1  # only the run over _JOINED_RUN bytes
    numbers = [t[1] for t in tokens if t[0] == TL.T.NUMBERS]
    assert [a.dtype.kind for a in numbers] == ["f", "i", "f"]
    assert numbers[0][:3].tolist() == [0.25, -0.5, 0.125] and numbers[1][:4].tolist() == [3, 0, 1, 2]


def _run_by_definition(data: bytes, pos: int):
    """Where a run of number bytes from ``pos`` ends, and its bytes with spaces for separators,
    backed off to its last separator when a name's byte follows it; None when none is left."""
    end = pos
    while end < len(data) and data[end] in TL._RUN_SET:
        end += 1
    spaced = data[pos:end].translate(TL._RUN_TO_SPACED)
    if end < len(data) and data[end] in TL._NAME_BYTES:
        cut = spaced.rfind(b" ")
        if cut < 0:
            return None
        end, spaced = pos + cut + 1, spaced[: cut + 1]
    return end, spaced


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 40_000), st.sampled_from([b"}", b"x1", b"", b"\x01", b"Name"]),
       st.sampled_from([4096, 8192, 1 << 18]))
def test_a_long_run_ends_where_its_number_bytes_end_whatever_the_windows(length, after, cap):
    """The windows ``_long_run`` translates (doubling up to ``_WINDOW_CAP``) give the run's end
    and spaced bytes exactly, wherever the end falls among them."""
    body = (b"1.250000;-2.5,\n" * (length // 16 + 1))[:length]
    data = b"xof " + body + after + b" tail"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(TL, "_WINDOW_CAP", cap)
        assert TL._long_run(data, 4) == _run_by_definition(data, 4)


def test_a_joined_run_keeps_its_large_integers_exact():
    """Integers of 2**53 and more after a longer run's decimals are int64 as the run alone
    gives them, not rounded through the floats of the joined parse."""
    head = b" ".join(b"%d.500000;" % i for i in range(400))
    huge = [2**53 + 1, 2**54 + 1, 2**60 + 3, 2**62 + 5, 2**53 + 7]
    run = head + b" " + b", ".join(b"%d" % n for n in huge) + b";"
    assert TL._LONG_RUN < len(run) <= TL._JOINED_RUN
    data = _run_file(run)
    fast = [t for t in TL._bulk_tokens(data, 16, {})[0] if t[0] == TL.T.NUMBERS]
    lexer = TL.TextLexer(data, "t.x", 16, bulk=False)
    slow = []
    while (token := lexer.next())[0] != TL.T.EOF_:
        if token[0] == TL.T.NUMBERS:
            slow.append(token)
    assert [(t[1].dtype.str, t[1].tobytes(), t[2]) for t in fast] == [
        (t[1].dtype.str, t[1].tobytes(), t[2]) for t in slow]
    assert fast[-1][1].tolist() == huge


KEYS = b"""xof 0303txt 0032
Frame b {}
AnimationSet s { Animation { {b}
  AnimationKey { 2; 3; 0;3;1.5,2,3;;, 10;3;4,5,6.25;;, 20;3;7,8,9;;; }
  AnimationKey { 0; 2; 0;4;1,0,0,0;;, 5;4;0.5,0.5,0.5,0.5;;; }
  AnimationKey { 4; 2; 0;16;1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1;;, 9;16;1,0,0,0,0,1,0,0,0,0,1,0,1,2,3,1;;; }
} }
Mesh m { 3; 0;0;0;, 1;0;0;, 0;1;0;; 2; 3;0,1,2;, 4;0,1,2,0;; }
"""


def _rows_of(doc) -> list:
    return [(v.template, v.flat.dtype.str, v.flat.tobytes(), v.starts.tolist(), v.width)
            for v in _member_values(doc) if isinstance(v, Rows)]


def _long_way(monkeypatch, data: bytes):
    """``data`` read with the one-size rows fast path switched off."""
    from xfile_core.parser import Parser
    with monkeypatch.context() as m:
        m.setattr(Parser, "_uniform_rows", lambda *args: None)
        try:
            return _rows_of(read_tree_bytes(data))
        except XFileError as exc:
            return str(exc)


@pytest.mark.parametrize("edit", [
    (b"", b""),  # keys of one size, faces of two sizes
    (b"10;3;4,5,6.25;;", b"10;2;4,5;;"),  # a shorter key among them
    (b"20;3;7,8,9;;;", b"20;3;7,8,9;;, 30;3;1,2,3;;;"),  # more keys than nKeys says
    (b"3;0,1,2;,", b"1.#QNAN0;0,1,2;,"),  # a count that is not one
    (b"2; 3;0,1,2;", b"3; 3;0,1,2;"),  # elements that run past the numbers
])
def test_rows_of_one_size_read_as_the_long_way_reads_them(monkeypatch, edit):
    data = KEYS.replace(*edit)
    try:
        fast = _rows_of(read_tree_bytes(data))
    except XFileError as exc:
        fast = str(exc)
    assert fast == _long_way(monkeypatch, data)
    if edit[0] == b"":
        assert [row[4] for row in fast] == [5, 6, 18, 3, None]


_NUMBER_PIECES = st.sampled_from(list("0123456789") * 3 + list(".eE+-"))
_FINITE = st.floats(allow_nan=False, allow_infinity=False)
_WRITTEN = st.one_of(
    st.builds(lambda d, v: b"%.*f" % (d, v), st.integers(0, 12), st.floats(-1e9, 1e9)),
    st.builds(lambda d, v: b"%.*E" % (d, v), st.integers(0, 16), _FINITE),
    st.builds(lambda d, v: b"%.*g" % (d, v), st.integers(1, 17), _FINITE),
    st.builds(lambda v: repr(v).encode(), _FINITE),
    st.integers(-(10**17), 10**17).map(lambda v: b"%d" % v),
    st.lists(_NUMBER_PIECES, min_size=1, max_size=7).map(lambda p: "".join(p).encode()),  # malformed too
)


@settings(max_examples=3000, deadline=None)
@given(st.lists(_WRITTEN, min_size=1, max_size=6))
def test_exact_decimals_is_the_float_parse_or_declines(words):
    """Mantissa and exponent as integers give the float parser's bits, or None (never another
    value, never a number for what the float parser refuses)."""
    text = b" ".join(words)
    got = TN.exact_decimals(text)
    try:
        with TN.strict_numbers():
            plain = TN.parse_spaced(text, np.float64)
    except ValueError:
        plain = None
    if got is not None:
        assert plain is not None and got.tobytes() == plain.tobytes(), text


@pytest.mark.parametrize("text", [b"1.5E-03 -2.25e+02 7 -0.0E+00 .5 5. +.5e1 1.e5 -0",
                                  b"2.901961E-01 1.00E+00"])
def test_exact_decimals_reads_what_exporters_write(text):
    got = TN.exact_decimals(text)
    assert got is not None and got.tobytes() == np.fromstring(text, dtype=np.float64, sep=" ").tobytes()


@pytest.mark.parametrize("text", [b"1.5.2", b"1e5e3", b"1-2", b"--1", b"1e", b"e5", b".", b"-", b"1.5e2.5",
                                  b"1234567890123456", b"1e23", b"1e-23", b"1.5 x"])
def test_exact_decimals_declines_what_it_cannot_read_exactly(text):
    assert TN.exact_decimals(text) is None


@pytest.mark.parametrize("bulk", [True, False])
def test_the_file_is_freed_when_the_read_returns_not_when_the_collector_runs(monkeypatch, bulk):
    """No reference cycle keeps the lexer (the file's bytes and every token) after the read:
    an import that follows must not carry the whole file through its peak."""
    lexers = []

    class Recorded(TL.TextLexer):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **{**kwargs, "bulk": bulk})
            lexers.append(weakref.ref(self))

    monkeypatch.setattr(R, "TextLexer", Recorded)
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        scene = read_bytes(MESH)
        assert lexers and all(ref() is None for ref in lexers)
    finally:
        if was_enabled:
            gc.enable()
    assert len(scene.frames[0].meshes[0].positions) == 4
