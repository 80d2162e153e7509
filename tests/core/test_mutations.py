# SPDX-License-Identifier: GPL-3.0-or-later
"""Damaged input gives XFileError or a successful read, in bounded time, never another exception."""

from __future__ import annotations

import random
import re
import signal
from contextlib import contextmanager

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from xsamples import CORPUS

from xfile_core import Scene, XFileError, read_bytes, read_tree_bytes

SAMPLES = [
    "assimp/test/models/X/test_cube_text.x",  # text, skinned
    "assimp/test/models/X/test_cube_binary.x",  # binary
    "assimp/test/models/X/test_cube_compressed.x",  # bzip
    "directx-sdk-legacy-samples/Media/misc/cell.x",  # text with templates and materials
    "dark-basic-pro/Install/Help/examples/memblocks/mesh.X",
]


@contextmanager
def time_limit(seconds: int):
    """Fail instead of hanging: a hang is a bug the suite must report."""

    def on_alarm(signum, frame):
        raise AssertionError(f"reading took longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


_KEY_WIDTHS = {0: 4, 1: 3, 2: 3, 3: 16, 4: 16}


def assert_consistent(scene: Scene) -> None:
    """What a successful read may return: every index inside what it indexes, every table of
    the width its template gives. A reader that accepted garbage would break one of these."""
    for mesh in scene.all_meshes():
        n = len(mesh.positions)
        assert mesh.positions.shape == (n, 3)
        faces = mesh.faces
        assert int(faces.sizes.sum()) == len(faces.indices) and (faces.sizes >= 0).all()
        assert not len(faces.indices) or 0 <= faces.indices.min() <= faces.indices.max() < n
        if mesh.normals is not None:
            k = len(mesh.normals.vectors)
            idx = mesh.normals.faces.indices
            assert mesh.normals.vectors.shape == (k, 3)
            assert not len(idx) or 0 <= idx.min() <= idx.max() < k
        if mesh.uvs is not None:
            assert mesh.uvs.ndim == 2 and mesh.uvs.shape[1] == 2
        if mesh.vertex_colors is not None:
            idx = mesh.vertex_colors.indices
            assert not len(idx) or 0 <= idx.min() <= idx.max() < n
        for skin in mesh.skin_weights:
            assert len(skin.indices) == len(skin.weights) and skin.offset.shape == (4, 4)
            assert not len(skin.indices) or 0 <= skin.indices.min() <= skin.indices.max() < n
    for frame, _ in scene.all_frames():
        assert frame.matrix is None or frame.matrix.shape == (4, 4)
    for aset in scene.animation_sets:
        for anim in aset.animations:
            for key in anim.keys:
                assert key.values.shape == (len(key.times), _KEY_WIDTHS[key.key_type])


def read_or_xfile_error(data: bytes) -> Scene | None:
    """The scene of a read that succeeds (checked for consistency), None for an XFileError."""
    try:
        scene = read_bytes(data, "mutant.x")
    except XFileError as exc:
        assert str(exc).startswith("mutant.x")
        return None
    assert_consistent(scene)
    return scene


def _top_level(data: bytes) -> list:
    return [(o.template, o.name, len(o.children)) for o in read_tree_bytes(data).objects]


@pytest.mark.parametrize("path", SAMPLES)
def test_truncations(path):
    """A cut file reads only when the cut falls between top-level objects, and then it reads
    as the objects before the cut: never as a half object taken for a whole one."""
    data = (CORPUS / path).read_bytes()
    whole = _top_level(data) if data[8:12] in (b"txt ", b"bin ") else None
    cuts = sorted(set(range(0, len(data), max(1, len(data) // 60))) | {len(data) - 1, len(data) - 2})
    with time_limit(60):
        for cut in cuts:
            if read_or_xfile_error(data[:cut]) is not None and whole is not None:
                part = _top_level(data[:cut])
                assert part == whole[: len(part)], cut


@pytest.mark.parametrize("path", SAMPLES)
def test_flipped_bytes(path):
    data = (CORPUS / path).read_bytes()
    rng = random.Random(path)
    with time_limit(60):
        for _ in range(150):
            mutant = bytearray(data)
            for _ in range(rng.randint(1, 4)):
                pos = rng.randrange(16, len(mutant))
                mutant[pos] = rng.randrange(256)
            read_or_xfile_error(bytes(mutant))


def test_huge_counts_in_text():
    data = (CORPUS / SAMPLES[0]).read_bytes()
    numbers = [m.start() for m in re.finditer(rb"(?<=[\s;,])\d+(?=;)", data)]
    rng = random.Random(7)
    with time_limit(60):
        for pos in rng.sample(numbers, 60):
            end = data.index(b";", pos)
            read_or_xfile_error(data[:pos] + b"4000000000" + data[end:])


def test_huge_counts_in_binary():
    data = bytearray((CORPUS / SAMPLES[1]).read_bytes())
    list_heads = [m.start() for m in re.finditer(rb"[\x06\x07]\x00", bytes(data))]
    with time_limit(60):
        for pos in list_heads[:80]:
            mutant = bytearray(data)
            mutant[pos + 2 : pos + 6] = (0x7FFFFFFF).to_bytes(4, "little")
            read_or_xfile_error(bytes(mutant))


def test_deep_nesting_reads_without_recursion():
    depth = 50_000
    text = b"xof 0303txt 0032\n" + b"Frame f {\n" * depth + b"}\n" * depth
    with time_limit(60):
        scene = read_bytes(text)
    count = sum(1 for _ in scene.all_frames())
    assert count == depth


def test_deep_nesting_unclosed():
    text = b"xof 0303txt 0032\n" + b"Frame f {" * 20_000
    with time_limit(60), pytest.raises(XFileError, match="expected '}' to close Frame f"):
        read_bytes(text)


def test_deeply_nested_templates_are_refused():
    lines = [b"xof 0303txt 0032", b"template T0 { <00000000-0000-0000-0000-000000000000> DWORD a; }"]
    for i in range(1, 60):
        lines.append(b"template T%d { <00000000-0000-0000-0000-%012d> T%d a; }" % (i, i, i - 1))
    with pytest.raises(XFileError, match="nests structs 33 deep"):
        read_bytes(b"\n".join(lines))


def test_template_declarations_mutated():
    """Swap types, sizes and names inside the file's own template declarations."""
    data = (CORPUS / "directx-sdk-legacy-samples/Media/misc/cell.x").read_bytes()
    words = [
        m
        for m in re.finditer(
            rb"\b(DWORD|FLOAT|WORD|STRING|array|Vector|Coords2d|MeshFace)\b|\[\w+\]",
            data[: data.index(b"Mesh ")],
        )
    ]
    swaps = [b"DWORD", b"FLOAT", b"STRING", b"", b"[2]", b"[nFaces]", b"Vector", b"ColorRGBA", b"[0]"]
    rng = random.Random(3)
    with time_limit(60):
        for _ in range(200):
            mutant = data
            for m in sorted(rng.sample(words, 3), key=lambda m: -m.start()):
                mutant = mutant[: m.start()] + rng.choice(swaps) + mutant[m.end() :]
            read_or_xfile_error(mutant)


# -- a fuzzer over mutated corpus files ------------------------------------------------------
_HOSTILE = [b"{", b"}", b";", b",", b"0", b"-1", b"4294967295", b"2147483648", b"1e400", b"nan", b"1.#QNAN0",
            b"//", b"#", b'"', b"<", b"template", b"array", b"DWORD", b"Mesh", b"Frame", b"{A}", b" ", b"\n",
            b"\x00", b"\xff", b"\x81}", b"9" * 40, b"-0.0", b".5", b"3dsBox"]
_FUZZ_SAMPLES = [*SAMPLES, "assimp/test/models/X/anim_test.x",
                 "directx-sdk-legacy-samples/Media/misc/tiger.x"]
_FUZZ_DATA = {path: (CORPUS / path).read_bytes() for path in _FUZZ_SAMPLES if (CORPUS / path).exists()}


@st.composite
def mutants(draw) -> bytes:
    data = bytearray(_FUZZ_DATA[draw(st.sampled_from(sorted(_FUZZ_DATA)))])
    for _ in range(draw(st.integers(1, 6))):
        if len(data) <= 17:
            break
        at = draw(st.integers(16, len(data) - 1))
        kind = draw(st.sampled_from(["flip", "insert", "delete", "duplicate", "truncate", "word"]))
        if kind == "flip":
            data[at] = draw(st.integers(0, 255))
        elif kind == "insert":
            data[at:at] = draw(st.sampled_from(_HOSTILE))
        elif kind == "delete":
            del data[at : at + draw(st.integers(1, 64))]
        elif kind == "duplicate":
            data[at:at] = data[at : at + draw(st.integers(1, 256))]
        elif kind == "truncate":
            del data[at:]
        else:  # a number or a word replaced by a hostile one
            m = re.compile(rb"[-0-9.eE]+|[A-Za-z_]+").search(bytes(data), at)
            if m:
                data[m.start() : m.end()] = draw(st.sampled_from(_HOSTILE))
    return bytes(data)


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutant=mutants())
def test_mutated_files_give_a_scene_or_an_xfile_error(mutant):
    with time_limit(30):
        read_or_xfile_error(mutant)
