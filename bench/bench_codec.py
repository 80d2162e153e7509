# SPDX-License-Identifier: GPL-3.0-or-later
"""Codec throughput: our reader and writer against `assimp info -r` on the same files.

    python bench/bench_codec.py [--triangles 100000 1000000] [--repeat 3] [--out DIR]

For every size it writes a grid mesh (normals, UVs, two materials) and a skinned, animated
version (64 bones, 4 weights per vertex, 500 keys per bone) in all four encodings, then
prints seconds, MB/s and ratios, each the best of --repeat runs, all measured in this run.
Targets (1M triangles; issues 2 and 11): binary read >= 5x faster than Assimp, text read at
least 1.5x Assimp's speed (numpy only, no compiled extension), binary and bzip writing at
most 1.5x their reads, and writing any encoding no slower than twice reading the same file.

Where the time goes (cProfile, 1M-triangle grid):
  - text read (93 MB): parsing numbers is 55-60%. numpy's float parser reads ~120 MB/s, its
    integer parser three times that, so ``%f`` decimals (what our writer and most exporters
    write) are read as integers with the dots deleted and divided by 10**6, bit for bit the
    float parse (text_numbers.fixed_point): that part of the parse takes about half as long;
    the check that makes it exact (every dot k digits before a space) reads the 8 bytes from
    each dot as one uint64. numpy's ``fromstring`` is now half of the read (0.54 of 1.11 s
    on the skinned text), the byte passes (a run's end and separators to spaces in one
    ``translate`` of 256 KiB windows, deleting dots) about a sixth, the rest small: text
    reads at 1.76x / 1.81x Assimp's speed (grid / skinned, 2026-12-24).
  - binary write: ``encode_scene`` (model to tree) about 40%, the bytes 25% (number lists
    now go to the file as array views rather than ``tobytes`` copies), the file system the
    rest (replacing the old file frees its blocks).
  - bzip write: deflate at level 1 is 70-80%, on both cores. Loading the previous block as
    dictionary cost as much as deflating it; writers now give 4 KiB of it (mszip.compress).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from generate import grid_scene

from xfile_core import read_file, write_file

FORMATS = ("txt", "bin", "tzip", "bzip")


def best_of(repeat: int, fn) -> float:
    """The fastest of ``repeat`` runs, in seconds (the machine is shared: the minimum is the signal)."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def assimp_seconds(path: Path, repeat: int) -> float | None:
    exe = shutil.which("assimp")
    if exe is None:
        return None

    def run() -> None:
        subprocess.run([exe, "info", str(path), "-r"], check=True, capture_output=True)

    return best_of(repeat, run)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--triangles", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None, help="keep the generated files here")
    args = parser.parse_args(argv)
    workdir = args.out or Path(tempfile.mkdtemp(prefix="xbench_"))
    workdir.mkdir(parents=True, exist_ok=True)
    print(
        f"{'file':34} {'MB':>7} {'read s':>8} {'MB/s':>7} {'assimp s':>9} {'assimp/ours':>11} "
        f"{'write s':>8} {'write/read':>10}"
    )
    verdicts = []
    for n in args.triangles:
        for skinned in (False, True):
            scene = grid_scene(n, skinned=skinned)
            for fmt in FORMATS:
                path = workdir / f"{'skinned' if skinned else 'grid'}_{n}_{fmt}.x"
                write = best_of(args.repeat, lambda p=path, f=fmt, s=scene: write_file(p, s, f, 32))
                read = best_of(args.repeat, lambda p=path: read_file(p))
                mb = path.stat().st_size / 1e6
                theirs = assimp_seconds(path, args.repeat) if fmt in ("txt", "bin", "bzip") else None
                ratio = theirs / read if theirs else None
                print(
                    f"{path.name:34} {mb:7.1f} {read:8.3f} {mb / read:7.1f} "
                    f"{theirs if theirs is not None else float('nan'):9.3f} "
                    f"{ratio if ratio is not None else float('nan'):11.2f} {write:8.3f} {write / read:10.2f}"
                )
                if fmt == "txt" and ratio is not None:  # the goal holds for every text file
                    text = f"{path.name}: text read {ratio:.2f}x assimp's speed (goal >= 1.5x)"
                    verdicts.append((text, ratio >= 1.5))
                if n >= 1_000_000:
                    if fmt == "bin" and ratio is not None:
                        verdicts.append(
                            (f"{path.name}: binary read {ratio:.1f}x faster than assimp", ratio >= 5)
                        )
                    limit = 1.5 if fmt in ("bin", "bzip") else 2.0
                    text = f"{path.name}: write {write / read:.2f}x the read (goal <= {limit}x)"
                    verdicts.append((text, write / read <= limit))
    if verdicts:
        print("\ntargets:")
        for text, ok in verdicts:
            print(f"  {'met ' if ok else 'MISS'} {text}")
    if args.out is None:
        shutil.rmtree(workdir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
