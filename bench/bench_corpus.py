# SPDX-License-Identifier: GPL-3.0-or-later
"""Real files: our codec against `assimp info -r` on every corpus file over 300 KB.

    python bench/bench_corpus.py [--corpus DIR] [--min-kb 300] [--repeat 3] [--wall] [--imports 4]

Real files are many small data objects (hundreds of meshes, thousands of animation keys)
rather than a few bulk arrays. Each file is read with ``read_file`` (tree and typed model)
and with ``assimp info FILE -r``; Assimp's process start (the same command on a one-frame
file) is taken off its time. Both sides are CPU seconds (``process_time`` for us, the
child's user+system time for Assimp), best of --repeat: on a shared machine wall clocks
swing by 2x between runs while CPU time stays put; ``--wall`` times wall clocks instead.
Targets: the total at most 0.7x Assimp's, no file above 1.5x.

Then (where ``bpy`` imports, ``--imports N``, 0 to skip) the N largest skinned, animated
corpus files are imported by our importer into an empty scene, that scene is exported to
FBX by Blender, and the FBX is imported by Blender's C++ FBX importer (5.0+): wall seconds,
best of --repeat. Target: our import no slower than C++ FBX on the same scene.

Where the time goes (cProfile, before the work on real files; ROOM.X, 130 meshes and
1,050 objects, 35 ms):
  - the text lexer, 45%: per token a whitespace match, a number-start match, then the
    kind's own match; a ``warnings.catch_warnings`` per run of numbers (a third of a small
    object's cost) and a fresh decode and upper-casing of every name;
  - parsing members, 30%: an f-string naming each member for error messages, built for
    every member of every object although only errors read it; a template lookup that
    lower-cases the name each time;
  - decoding into the model, 20% (``decode.py``);
  - binary files (miko.X): one view over the whole rest of the file per run of repeated
    ``ILIST FLIST`` keys, quadratic in the number of key lists (37 of 42 ms).
What changed: a clean text file is tokenized in one ``finditer`` (space, comments and each
token's kind in one match; long runs of numbers end by memchr-speed finds) and all its short
runs of numbers are parsed by one numpy call; long runs of ``%f`` decimals are read as
integers and scaled (bit for bit the float parse); each distinct word is decoded once; the
number warning filter is set once per file; member descriptions are formatted only when an
error needs them; structs of numbers only (Material, colors) come from one slice; templates
are looked up through a per-file cache; repeated binary list headers are compared in growing
windows. After that (ROOM.X 28 ms): the tokens and the numbers 35%, the parser's per-object
Python 40%, decoding into the model 25%; Assimp needs 4-5 ms for the whole file.
A second round (docs/benchmarks.md, 2026-12-23) joined runs up to 64 KB to the one parse,
read other decimals and exponents as integers scaled exactly, and cut per-object steps in
the parser and the decoder: all 26 files 1.16x -> 0.94x Assimp, ROOM.X 6.3x -> 5.0x.
"""

from __future__ import annotations

import argparse
import importlib.util
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from xfile_core import XFileError, read_file

DEFAULT_CORPUS = Path(__file__).resolve().parents[2] / "shared" / "corpus"
TINY = b"xof 0303txt 0032\nFrame a {\n}\n"


def corpus_files(root: Path, min_bytes: int) -> list[Path]:
    """Every `.x` file of at least ``min_bytes`` under ``root``, smallest first."""
    found = [p for p in root.rglob("*") if p.suffix.lower() == ".x" and p.is_file()]
    return sorted((p for p in found if p.stat().st_size >= min_bytes), key=lambda p: p.stat().st_size)


def ours_seconds(path: Path, repeat: int, wall: bool) -> float:
    clock = time.perf_counter if wall else time.process_time
    best = float("inf")
    for _ in range(repeat):
        start = clock()
        read_file(path)
        best = min(best, clock() - start)
    return best


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def assimp_seconds(exe: str, path: Path, repeat: int, wall: bool) -> float:
    """Best of ``repeat`` runs of `assimp info PATH -r` (CPU or wall seconds)."""
    best = float("inf")
    for _ in range(repeat):
        cpu, start = _children_cpu(), time.perf_counter()
        subprocess.run([exe, "info", str(path), "-r"], check=True, capture_output=True)
        spent = time.perf_counter() - start if wall else _children_cpu() - cpu
        best = min(best, spent)
    return best


def skinned_animated(files: list[Path]) -> list[Path]:
    """The files whose tree holds both SkinWeights and AnimationKey objects."""
    from xfile_core import read_tree

    found = []
    for path in files:
        try:
            doc = read_tree(path)
        except XFileError:
            continue
        kinds: set[str] = set()
        stack = list(doc.objects)
        while stack:
            obj = stack.pop()
            kinds.add(obj.template.lower())
            stack.extend(c for c in obj.children if hasattr(c, "children"))
        if {"skinweights", "animationkey"} <= kinds:
            found.append(path)
    return found


def import_table(files: list[Path], repeat: int) -> list[tuple[str, bool]]:
    """Our import of each file beside C++ FBX on the same scene exported by Blender."""
    import blender_runs as runs  # isolates Blender's user resources, then imports bpy

    targets = []
    print(f"\n{'import (wall s)':30} {'x':>8} {'fbx C++':>8} {'ratio':>6}")
    with runs.dev_extension_enabled() as ext, tempfile.TemporaryDirectory() as tmp:
        importer = importlib.import_module(ext.package + ".importer")
        runs.best_of(lambda: runs.import_x(importer, files[-1]), 1)  # warm-up: first-use costs
        for path in files:
            ours = runs.best_of(lambda p=path: runs.import_x(importer, p), repeat)
            fbx = Path(tmp) / (path.stem + ".fbx")
            runs.export_fbx(fbx, add_leaf_bones=False, bake_anim=True, bake_anim_use_nla_strips=False,
                            bake_anim_use_all_actions=False, bake_anim_simplify_factor=0.0)
            if not runs.has_cpp_fbx_importer():
                print(f"{path.name[:30]:30} {ours:8.3f} {'n/a':>8}")
                continue
            theirs = runs.best_of(lambda f=fbx: runs.import_fbx_cpp(f), repeat)
            print(f"{path.name[:30]:30} {ours:8.3f} {theirs:8.3f} {ours / theirs:6.2f}")
            text = f"import {path.name} {ours / theirs:.2f}x C++ FBX (goal <= 1.0x)"
            targets.append((text, ours <= theirs))
    return targets


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS)
    parser.add_argument("--min-kb", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--wall", action="store_true", help="wall-clock seconds instead of CPU seconds")
    parser.add_argument("--imports", type=int, default=4, help="import the N largest skinned files (0: none)")
    args = parser.parse_args(argv)
    exe = shutil.which("assimp")
    files = corpus_files(args.corpus, args.min_kb * 1000)
    if not files:
        print(f"no .x files over {args.min_kb} KB under {args.corpus}")
        return 1
    start_cost = 0.0
    if exe:
        with tempfile.TemporaryDirectory() as tmp:
            tiny = Path(tmp) / "tiny.x"
            tiny.write_bytes(TINY)
            start_cost = assimp_seconds(exe, tiny, max(args.repeat, 5), args.wall)
    unit = "wall s" if args.wall else "CPU s"
    print(f"{'file':30} {'format':6} {'KB':>6} {'ours ' + unit:>11} {'assimp':>8} {'ratio':>6}")
    total_ours = total_theirs = 0.0
    worst = (0.0, "")
    for path in files:
        fmt = path.read_bytes()[8:12].decode("latin-1").strip()
        ours = ours_seconds(path, args.repeat, args.wall)
        theirs = None
        if exe:
            theirs = max(assimp_seconds(exe, path, args.repeat, args.wall) - start_cost, 1e-4)
            total_theirs += theirs
            worst = max(worst, (ours / theirs, path.name))
        total_ours += ours
        ratio = f"{ours / theirs:6.2f}" if theirs else "   n/a"
        shown = f"{theirs:8.4f}" if theirs else "     n/a"
        print(f"{path.name[:30]:30} {fmt:6} {path.stat().st_size // 1000:6} {ours:11.4f} {shown} {ratio}")
    print(f"{'total':30} {'':6} {'':6} {total_ours:11.4f} {total_theirs:8.4f} "
          f"{total_ours / total_theirs if total_theirs else float('nan'):6.2f}")
    if exe:
        print(f"(assimp's process start, {start_cost:.4f} s, taken off each of its times)")
        total = total_ours / total_theirs
        print("\ntargets:")
        print(f"  {'met ' if total <= 0.7 else 'MISS'} total {total:.2f}x Assimp's time (goal <= 0.7x)")
        ok = worst[0] <= 1.5
        print(f"  {'met ' if ok else 'MISS'} worst file {worst[1]} {worst[0]:.2f}x (goal <= 1.5x)")
    if args.imports > 0:
        if importlib.util.find_spec("bpy") is None:  # not imported: blender_runs must come first
            print("\n(no bpy here: the import comparison needs Blender's Python module)")
            return 0
        everything = corpus_files(args.corpus, 0)
        chosen = skinned_animated(everything)[-args.imports:]
        for text, ok in import_table(chosen, args.repeat):
            print(f"  {'met ' if ok else 'MISS'} {text}")
    return 0


if __name__ == "__main__":
    rc = main()
    runs = sys.modules.get("blender_runs")
    if runs is not None:
        runs.finish(rc)  # bpy 4.x can crash in the interpreter's teardown
    sys.exit(rc)
