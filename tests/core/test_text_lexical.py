# SPDX-License-Identifier: GPL-3.0-or-later
"""Space and comments anywhere the format allows them read the same as none.

The class, not the case: every text file of the corpus (and files our writer makes) is cut
into its lexemes and written again with random legal space, line ends and `//`/`#` comments
between them and at the end; each variant must parse to the same tree, in `txt` and `tzip`.
The lexer's two paths (the whole-file pass and token by token) must give the same tokens on
every file and every variant, so neither can drift from the other.
"""

from __future__ import annotations

import random
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from xsamples import CORPUS, CORRUPT, corpus_files, rich_scene

from xfile_core import XFileError, read_tree_bytes, write_bytes
from xfile_core import tokens as T
from xfile_core.header import HEADER_SIZE
from xfile_core.mszip import compress, decompress
from xfile_core.strings import shift_jis_pairs
from xfile_core.text_lexer import _GUID, TextLexer
from xfile_core.tree import DataObject, Document, Rows


def _text_payloads() -> dict[str, bytes]:
    """Every readable corpus file in a text encoding, as its bytes after the header (inflated)."""
    out = {}
    for rel in corpus_files():
        if rel in CORRUPT:
            continue
        data = (CORPUS / rel).read_bytes()
        if data[8:12] == b"txt ":
            out[rel] = data
        elif data[8:12] == b"tzip":
            out[rel] = data[:8] + b"txt " + data[12:16] + bytes(decompress(data, HEADER_SIZE))
    return out


TEXT_FILES = _text_payloads()
SMALL_TEXT_FILES = sorted(rel for rel, data in TEXT_FILES.items() if len(data) <= 200_000)


def _generated() -> dict[str, bytes]:
    scene = rich_scene()
    return {f"generated-{fmt}-{bits}": write_bytes(scene, format="txt", float_size=bits)
            for fmt, bits in (("txt", 32), ("txt", 64))}


GENERATED = _generated()


# -- comparing what was read ----------------------------------------------------------------
def _value_key(value):
    if isinstance(value, Rows):
        return ("rows", value.flat.astype(np.float64).tobytes(), value.starts.tolist())
    if isinstance(value, np.ndarray):
        return ("array", value.shape, value.astype(np.float64).tobytes())
    if isinstance(value, dict):
        return ("struct", tuple((k, _value_key(v)) for k, v in value.items()))
    if isinstance(value, list):
        return ("list", tuple(_value_key(v) for v in value))
    if isinstance(value, float):
        return ("float", np.float64(value).tobytes())
    return value


def _object_key(obj):
    if not isinstance(obj, DataObject):
        return ("ref", obj.name, obj.guid)
    return (obj.template, obj.name, obj.guid, tuple((k, _value_key(v)) for k, v in obj.members.items()),
            tuple(_object_key(c) for c in obj.children))


def tree_key(doc: Document) -> tuple:
    """Everything a read gives, but positions: templates, objects, members, references."""
    templates = tuple((t.name, t.guid, tuple((m.name, m.type, m.dims) for m in t.members), str(t.restriction))
                      for t in doc.templates)
    return templates, tuple(_object_key(o) for o in doc.objects), len(doc.warnings)


# -- the two lexer paths ---------------------------------------------------------------------
def _token_key(token: tuple) -> tuple:
    kind, value, offset = token
    if kind == T.NUMBERS:
        return (kind, value.dtype.str, value.tobytes(), offset)
    return (kind, value, offset)


def lexer_tokens(data: bytes, bulk: bool, pairs: bool) -> list[tuple] | None:
    """The tokens of a text file's payload by one path; None when the bulk pass declines it."""
    lexer = TextLexer(data, "t.x", HEADER_SIZE, shift_jis=pairs, bulk=bulk)
    if bulk and not lexer.is_bulk:
        return None
    out = []
    while True:
        token = lexer.next()
        out.append(_token_key(token))
        if token[0] == T.EOF_:
            return out


def assert_paths_agree(data: bytes) -> bool:
    """The token path gives the bulk pass's tokens; whether the bulk pass took the file."""
    pairs = shift_jis_pairs(data, "auto")
    fast = lexer_tokens(data, True, pairs)
    if fast is None:
        return False
    slow = lexer_tokens(data, False, pairs)
    assert len(fast) == len(slow)
    for a, b in zip(fast, slow, strict=True):
        assert a == b, (a[0], a[-1], b[0], b[-1])
    return True


# -- re-emitting a file with other space and comments ----------------------------------------
_RUN_PIECE = re.compile(rb"[^ \t\r\n;,]+|[;,]")


def lexemes(data: bytes) -> list[bytes]:
    """The file's payload as lexemes (names, numbers, separators, punctuation, strings, GUIDs),
    cut where its tokens are; space and comments dropped."""
    pairs = shift_jis_pairs(data, "auto")
    lexer = TextLexer(data, "t.x", HEADER_SIZE, shift_jis=pairs, bulk=False)
    out = []
    while True:
        start = lexer.pos
        kind, _, offset = lexer.next()
        if kind == T.EOF_:
            return out
        if kind == T.NUMBERS:
            if offset < start:  # an integer tail: part of the run taken with its head
                continue
            out.extend(_RUN_PIECE.findall(data[offset : lexer.pos]))
        elif kind == T.STRING:
            out.append(data[offset : data.index(b'"', offset + 1) + 1])
        elif kind == T.GUID:
            out.append(_GUID.match(data, offset).group())
        else:
            out.append(data[offset : lexer.pos] if kind in (T.NAME, T.TYPE, T.TEMPLATE, T.ARRAY)
                       else data[offset : offset + 1])


_GLUE = frozenset(b"{}()[],;")  # lexemes that end or start a word, so no space is needed beside them
_FILLS = [b" ", b"\t", b"\n", b"\r\n", b"\r", b"  \t ", b"\n\n\n", b" // a comment { } 12 ;\n",
          b"# another 3.5 } comment\r\n", b"//\n", b"#\n", b"\t// End of Frame\r\n", b"\x00"]
_ENDS = [b"", b"\n", b"// End of the file", b" // } not a brace", b"# 12", b"\n// 12", b" \n \n",
         b"//", b"#", b"   ", b"\r\n\r\n", b"\x00\x00"]


def re_emit(header: bytes, parts: list[bytes], rng: random.Random, end: bytes = b"") -> bytes:
    """``parts`` joined with random legal space and comments, then ``end``."""
    out = [header, rng.choice(_FILLS)]
    previous = b"{"
    for lexeme in parts:
        glued = (previous[-1] in _GLUE and lexeme[0] != 0x2E) or (lexeme[0] in _GLUE and previous[-1] != 0x2E)
        roll = rng.random()
        if glued and roll < 0.3:
            pass
        elif roll < 0.85:
            out.append(rng.choice(_FILLS[:6]))
        else:
            out.append(rng.choice(_FILLS))
        out.append(lexeme)
        previous = lexeme
    out.append(end)
    return b"".join(out)


def _tzip(data: bytes) -> bytes:
    return data[:8] + b"tzip" + data[12:16] + compress(data[HEADER_SIZE:])


def _read_key(data: bytes):
    try:
        return tree_key(read_tree_bytes(data, "t.x"))
    except XFileError as exc:
        return ("error", exc.reason)


# -- the cases users met ---------------------------------------------------------------------
FRAME = b"xof 0303txt 0032\nFrame A {\n}"
CUBE = b"""xof 0303txt 0032
Frame Box {
  FrameTransformMatrix { 1.0,0.0,0.0,0.0, 0.0,1.0,0.0,0.0, 0.0,0.0,1.0,0.0, 0.0,0.0,0.0,1.0;; }
  Mesh Cube { 3; 0.0;0.0;0.0;, 1.0;0.0;0.0;, 0.0;1.0;0.0;; 1; 3;0,1,2;;
    MeshMaterialList { 1; 1; 0;; Material Red { 1.0;0.0;0.0;1.0;; 5.0; 0.0;0.0;0.0;; 0.0;0.0;0.0;; } }
  }
}
AnimationSet Global { Animation { {Box} AnimationKey { 0; 1; 0;4;1.0,0.0,0.0,0.0;;; } } }
"""


@pytest.mark.parametrize("tail", [
    b" // End of A\n", b" // End of A", b"\n// End of AnimationSet Global\n", b"\n// 12", b"\n# 12",
    b"# { Frame B {", b"\n#", b"//", b"\r\n// End\r\n", b"\r// End\r", b"\t#\t}\t",
])
@pytest.mark.parametrize("body", [FRAME, CUBE.rstrip()], ids=["frame", "cube"])
def test_comments_at_the_end_of_the_data(body, tail):
    plain = tree_key(read_tree_bytes(body))
    data = body + tail
    assert tree_key(read_tree_bytes(data)) == plain
    assert tree_key(read_tree_bytes(_tzip(data))) == plain
    assert assert_paths_agree(data)


def test_the_luanti_ending_reads():
    doc = read_tree_bytes(b"xof 0303txt 0032\nFrame A {\n} // End of A\n", "t.x")
    assert [o.name for o in doc.objects] == ["A"] and not doc.warnings


def test_comments_between_every_token():
    parts = lexemes(CUBE)
    plain = tree_key(read_tree_bytes(CUBE))
    for fill in (b"//c\n", b"#c\n", b"// { } 1 2 ;\r\n", b" # x\r"):
        data = CUBE[:HEADER_SIZE] + fill + fill.join(parts) + fill
        assert tree_key(read_tree_bytes(data)) == plain, fill
        assert tree_key(read_tree_bytes(_tzip(data))) == plain, fill
        assert assert_paths_agree(data)


def test_comments_glued_to_numbers_names_and_strings():
    data = (b'xof 0303txt 0032\ntemplate T//c\n{//c\n<11111111-2222-3333-4444-555555555555>#c\nDWORD n;#c\n'
            b'array FLOAT v[n];//c\nSTRING s;}\nT Obj{2;//c\n1.5;#c\n-0.25;//c\n"x//y#z";}//end')
    doc = read_tree_bytes(data)
    obj = doc.objects[0]
    assert obj.name == "Obj" and obj.members["v"].tolist() == [1.5, -0.25] and obj.members["s"] == "x//y#z"
    assert assert_paths_agree(data)


def test_msvc_specials_beside_hash_comments():
    data = b"xof 0303txt 0032\nT { 1.#QNAN0; # a comment\n 2.0; }"
    lexer = TextLexer(data, "t.x", HEADER_SIZE, bulk=False)
    kinds = [lexer.next()[0] for _ in range(6)]
    assert kinds == [T.NAME, T.OBRACE, T.NUMBERS, T.NUMBERS, T.CBRACE, T.EOF_]
    assert lexer.special_numbers == 1


# -- the two paths, and re-emitted variants, over the corpus ----------------------------------
@pytest.mark.parametrize("rel", sorted(TEXT_FILES) + sorted(GENERATED))
def test_both_lexer_paths_give_the_same_tokens(rel):
    data = TEXT_FILES.get(rel) or GENERATED[rel]
    assert_paths_agree(data)


@pytest.mark.slow
@pytest.mark.parametrize("rel", sorted(TEXT_FILES))
def test_every_text_file_re_emitted_reads_the_same(rel):
    data = TEXT_FILES[rel]
    plain = _read_key(data)
    rng = random.Random(rel)
    variant = re_emit(data[:HEADER_SIZE], lexemes(data), rng, rng.choice(_ENDS))
    assert _read_key(variant) == plain
    assert_paths_agree(variant)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rel=st.sampled_from(SMALL_TEXT_FILES + sorted(GENERATED)), seed=st.integers(0, 2**32 - 1),
       end=st.sampled_from(_ENDS))
def test_random_space_and_comments_read_the_same(rel, seed, end):
    data = TEXT_FILES.get(rel) or GENERATED[rel]
    variant = re_emit(data[:HEADER_SIZE], lexemes(data), random.Random(seed), end)
    plain = _read_key(data)
    assert _read_key(variant) == plain
    assert _read_key(_tzip(variant)) == plain
    assert_paths_agree(variant)
