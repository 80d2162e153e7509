# SPDX-License-Identifier: GPL-3.0-or-later
"""Crafted inputs read in time linear in their size and memory in proportion to them.

Each case is generated here (none is stored), and each asserts a clean result (a read, or an
XFileError with its position) within a bound that is a ratio: to reading an ordinary file
of the same size, or to the same case at a quarter of the size, so the bounds hold on a slow
or busy machine. Times are CPU seconds of this process, the best of a few runs.
"""

from __future__ import annotations

import contextlib
import os
import struct
import subprocess
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import pytest

from xfile_core import XFileError, read_bytes, read_file, read_tree_bytes
from xfile_core.mszip import MAX_INFLATED, compress

TXT = b"xof 0303txt 0032\n"
CUBE = TXT + b"Frame A { Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; } }\n"
GUID = b"<%08X-0000-0000-0000-000000000000>"


def cpu_time(read, data: bytes, runs: int = 3) -> float:
    """The best CPU time of ``read(data)`` over ``runs``; an XFileError counts as a read."""
    best = float("inf")
    for _ in range(runs):
        start = time.process_time()
        with contextlib.suppress(XFileError):
            read(data, "h.x")
        best = min(best, time.process_time() - start)
    return best


def assert_linear(make, n: int, read=read_bytes, factor: float = 8.0) -> None:
    """``make(4n)`` reads in at most ``factor`` times what ``make(n)`` takes: linear work gives
    4, quadratic 16."""
    small, large = cpu_time(read, make(n)), cpu_time(read, make(4 * n))
    assert large <= factor * small + 0.02, f"{n}: {small:.3f} s, {4 * n}: {large:.3f} s"


def assert_like(hostile: bytes, ordinary: bytes, factor: float = 20.0, read=read_bytes) -> None:
    """``hostile`` reads in at most ``factor`` times what ``ordinary`` takes (plus a floor for
    files too small to time)."""
    a, b = cpu_time(read, hostile), cpu_time(read, ordinary)
    assert a <= factor * b + 0.05, f"hostile {a:.3f} s, ordinary {b:.3f} s"


def peak_memory(read, data: bytes) -> int:
    tracemalloc.start()
    with contextlib.suppress(XFileError):
        read(data, "h.x")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def error_of(data: bytes, read=read_bytes) -> str:
    with pytest.raises(XFileError) as caught:
        read(data, "h.x")
    return str(caught.value)


def tzip(payload: bytes, level: int = 1) -> bytes:
    return b"xof 0303tzip0032" + compress(payload, level)


# -- whitespace and comments at the end (once exponential in their length) -------------------
@pytest.mark.parametrize("tail", [b" " * 10_000, b"\r\n" * 5_000, b"\x00" * 10_000, b"\t \n" * 3_000,
                                  b"// c\n" * 2_000, b"\n# c" * 2_000])
def test_space_at_the_end_reads_as_fast_as_none(tail):
    assert read_bytes(CUBE + tail).meshes == [] and len(read_bytes(CUBE + tail).frames) == 1
    assert_like(CUBE + tail, CUBE + b"Frame B { }\n" * (len(tail) // 12))


def test_a_small_tzip_of_spaces_reads_at_once():
    data = tzip(b"Frame A {\n}\n" + b" " * 32_768, 9)
    assert len(data) < 400
    assert [f.name for f in read_bytes(data).frames] == ["A"]
    assert cpu_time(read_bytes, data) < 0.5  # it never finished in two minutes


def _fan_out(depth: int, leaf: bytes = b"DWORD x;", tail: bytes = b"") -> bytes:
    lines = [b"template B0 { " + GUID % 0 + b" " + leaf + b" }"]
    for k in range(1, depth + 1):
        lines.append(b"template B%d { " % k + GUID % k + b" B%d a; B%d b; %s }" % (k - 1, k - 1, tail))
    return TXT + b"\n".join(lines) + b"\nB%d obj { 1; 2; 3; }\n" % depth


def _chain(depth: int) -> bytes:
    lines = [b"template B0 { " + GUID % 0 + b" DWORD x; }"]
    for k in range(1, depth + 1):
        lines.append(b"template B%d { " % k + GUID % k + b" B%d a; DWORD b; }" % (k - 1))
    return TXT + b"\n".join(lines) + b"\nB%d obj { 1; 2; 3; }\n" % depth


@pytest.mark.parametrize("leaf, tail", [(b"DWORD x;", b""), (b"VOID x;", b""), (b"DWORD x;", b"STRING s;")])
def test_templates_that_fan_out_are_measured_not_expanded(leaf, tail):
    data = _fan_out(30, leaf, tail)
    assert "B30 holds" in error_of(data) and "values, more than the" in error_of(data)
    assert_like(data, _chain(30))
    assert peak_memory(read_bytes, data) < 2_000_000


def test_templates_that_fan_out_within_the_data_read():
    data = _fan_out(4) .replace(b"B4 obj { 1; 2; 3; }", b"B4 obj { " + b"7; " * 16 + b"}")
    obj = read_tree_bytes(data).objects[0]
    assert obj.members["a"]["a"]["a"]["a"]["x"] == 7 and obj.members["b"]["b"]["b"]["b"]["x"] == 7


# -- references, stray tokens, undeclared templates: one lookup each, not a scan -------------
def test_many_references_to_one_name_resolve_in_linear_time():
    same = TXT + b"Frame A { }\n" + b"Frame A { {A} }\n" * 20_000
    scene = read_bytes(same)
    assert len(scene.frames) == 20_001
    assert_like(same, TXT + b"".join(b"Frame F%05d { }\n" % i for i in range(20_000)), factor=5)


def test_many_references_to_one_mesh_keep_it_once_per_frame():
    data = TXT + b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; }\nFrame A { " + b"{M} " * 20_000 + b"}\n"
    frame = read_bytes(data).frames[0]
    assert len(frame.meshes) == 1
    assert_linear(lambda n: TXT + b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; }\nFrame A { "
                  + b"{M} " * n + b"}\n", 5_000)


def test_stray_braces_and_undeclared_templates_are_summed_up():
    doc = read_tree_bytes(TXT + b"Frame A { }\n" + b"}\n" * 50_000)
    assert [w for w in doc.warnings if "stray '}'" in w] == [
        "<data>:3:1: stray '}' at top level ignored (and 49999 more)"]
    doc = read_tree_bytes(TXT + b"".join(b"U%d { 1; }\n" % i for i in range(5_000)))
    assert len(doc.warnings) == 21
    assert doc.warnings[-1].endswith("4980 more undeclared templates: 4980 objects skipped")
    assert_linear(lambda n: TXT + b"".join(b"U%d { 1; }\n" % i for i in range(n)), 5_000, read_tree_bytes)


def test_the_token_path_is_linear_too():
    """An MSVC special sends a file to the token-by-token lexer, which looked to the next brace
    from every run of numbers."""
    def make(n: int) -> bytes:
        return TXT + b"Frame F { FrameTransformMatrix { 1.#QNAN0; " + b'1.0; "s"; ' * n + b" } }\n"
    assert_linear(make, 20_000, read_tree_bytes)


def test_one_long_line_of_strings_is_linear():
    """The guess of Shift-JIS pairs looked back to the line start from each non-UTF-8 byte."""
    assert_linear(lambda n: TXT + b"Frame A { } " + b'"\xff" ' * n, 25_000)


# -- counts that lie -------------------------------------------------------------------------
@pytest.mark.parametrize("count", [b"268435456", b"2147483648", b"4294967295"])
def test_a_lying_face_count_allocates_nothing(count):
    data = TXT + b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; " + count + b"; 3;0,1,2;; }\n"
    assert "elements of Mesh.faces of Mesh M need" in error_of(data)
    assert peak_memory(read_bytes, data) < 1_000_000


def test_a_lying_key_count_allocates_nothing():
    data = TXT + b"AnimationSet S { Animation { AnimationKey { 0; 268435456; 0;4;1,0,0,0;;; } } }"
    assert "elements of AnimationKey.keys" in error_of(data)
    assert peak_memory(read_bytes, data) < 1_000_000


def test_a_lying_count_in_binary_allocates_nothing():
    def tok(code: int, *fmt_values) -> bytes:
        return struct.pack("<H", code) + b"".join(struct.pack(f, v) for f, v in fmt_values)

    data = (b"xof 0303bin 0032" + tok(1, ("<I", 4)) + b"Mesh" + tok(10)
            + tok(6, ("<I", 1), ("<I", 3)) + tok(7, ("<I", 9), *[("<f", 0.0)] * 9)
            + tok(6, ("<I", 2), ("<I", 0x7FFFFFFF), ("<I", 3))
            + tok(6, ("<I", 3), ("<I", 0), ("<I", 1), ("<I", 2)) + tok(11))
    assert "elements of Mesh.faces" in error_of(data)
    assert peak_memory(read_bytes, data) < 1_000_000


# -- MSZIP bombs ---------------------------------------------------------------------------
def test_an_inflated_payload_is_held_once():
    size = 48 << 20
    data = tzip(b"Frame A {\n}\n" + b" " * size, 9)
    assert len(data) < 100_000
    assert [f.name for f in read_bytes(data).frames] == ["A"]
    assert peak_memory(read_bytes, data) < 1.3 * size  # blocks and their join held it twice


def test_a_declared_size_above_the_limit_is_refused_before_inflating():
    data = bytearray(tzip(b"Frame A {\n}\n" + b" " * 100_000))
    data[16:20] = struct.pack("<I", 0xFFFFFFFF)
    message = error_of(bytes(data))
    assert f"declares 4294967279 bytes, more than the {MAX_INFLATED} this reader inflates" in message
    assert message.startswith("h.x: byte 0x10: ")
    small = tzip(b"Frame A {\n}\n" + b" " * 100_000)
    limited = error_of(small, lambda d, s: read_bytes(d, s, max_inflated=50_000))
    assert "more than the 50000 this reader inflates" in limited
    assert read_bytes(small, max_inflated=200_000).frames[0].name == "A"


def test_a_declared_size_the_blocks_cannot_hold_is_refused():
    data = bytearray(tzip(b"Frame A {\n}\n"))
    data[16:20] = struct.pack("<I", 900_000_000)
    assert "more than its blocks can hold" in error_of(bytes(data))
    assert peak_memory(read_bytes, bytes(data)) < 1_000_000


# -- numbers that are no counts ------------------------------------------------------------
@pytest.mark.parametrize("count, message", [
    (b"1e400", "Mesh.faces of Mesh M: element 0 has a size of inf, which is not a count"),
    (b"-1", "element 0 has a size of -1, which is not a count"),
    (b"2.5", "element 0 has a size of 2.5, which is not a count"),
])
def test_a_face_size_that_is_no_count(count, message):
    data = TXT + b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; " + count + b";0,1,2;; }\n"
    assert message in error_of(data)


@pytest.mark.parametrize("value", [float("inf"), float("nan"), 1e30])
def test_a_face_size_that_is_no_count_in_binary(value):
    def tok(code: int, *fmt_values) -> bytes:
        return struct.pack("<H", code) + b"".join(struct.pack(f, v) for f, v in fmt_values)

    data = (b"xof 0303bin 0032" + tok(1, ("<I", 4)) + b"Mesh" + tok(10) + tok(6, ("<I", 1), ("<I", 3))
            + tok(7, ("<I", 9), *[("<f", 0.0)] * 9) + tok(6, ("<I", 1), ("<I", 1))
            + tok(7, ("<I", 4), ("<f", value), ("<f", 0.0), ("<f", 1.0), ("<f", 2.0)) + tok(11))
    assert "Mesh.faces of Mesh: element 0 has a size of" in error_of(data)


@pytest.mark.parametrize("dims", [b"[4294967296][4294967296]", b"[18446744073709551616]",
                                  b"[0][99999999999]"])
def test_template_sizes_whose_product_overflows(dims):
    data = TXT + b"template T { " + GUID % 3 + b" array DWORD x" + dims + b"; }\nT t { %s }\n" % (
        b"" if dims.startswith(b"[0]") else b"1;")
    if dims.startswith(b"[0]"):
        assert read_tree_bytes(data).objects[0].members["x"].shape == (0, 99999999999)
        return
    assert "template T holds" in error_of(data)


def test_key_times_that_are_no_numbers():
    data = TXT + b"AnimationSet S { Animation { AnimationKey { 2; 1; 1e400;3;1,0,0;;; } } }"
    assert "key times must be whole tick counts" in error_of(data)


@pytest.mark.parametrize("command", ["info", "validate"])
def test_the_command_line_says_it_in_one_line(command, tmp_path):
    path = tmp_path / "bad.x"
    path.write_bytes(TXT + b"Mesh M { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 1e400;0,1,2;; }\n")
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-m", "xfile_core", command, str(path)], cwd=root,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert "element 0 has a size of inf, which is not a count" in done.stderr + done.stdout


# -- files that are not regular files --------------------------------------------------------
@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_a_named_pipe_is_refused_without_waiting(tmp_path):
    pipe = tmp_path / "pipe.x"
    os.mkfifo(pipe)
    # A writer that turns up late makes a blocking open return instead of hanging the suite.
    late = threading.Timer(20, lambda: open(pipe, "wb").close())
    late.start()
    try:
        start = time.monotonic()
        with pytest.raises(XFileError, match=r"it is a pipe \(FIFO\), not a regular file"):
            read_file(pipe)
        assert time.monotonic() - start < 5
    finally:
        late.cancel()


def test_a_link_to_a_device_is_refused(tmp_path):
    link = tmp_path / "zero.x"
    link.symlink_to("/dev/zero")
    with pytest.raises(XFileError, match="it is a device, not a regular file"):
        read_file(link)
    with pytest.raises(XFileError, match="it is a folder, not a regular file"):
        read_file(tmp_path)
