# SPDX-License-Identifier: GPL-3.0-or-later
"""Real files: our import against Blender's C++ FBX and glTF importers on the same scenes.

    python bench/bench_real_import.py [--corpus DIR] [--min-kb 200] [--repeat 2] [--check] [--only NAME ...]

Every corpus file over --min-kb is imported through our operator (``import_scene.directx_x``,
default options) into an empty scene; Blender exports that scene to FBX and to glTF (GLB), and
those files are imported by Blender's C++ FBX importer (``wm.fbx_import``, 5.0+) and its
glTF importer (a file of several AnimationSets goes to FBX with every action as an AnimStack
of its own, as glTF carries them; see FBX_EXPORT_SETS). Each import is timed in CPU seconds
(``process_time``, best of --repeat, each into an empty scene): the machine is shared and wall
clocks swing by 2x while CPU time stays put. CPU time counts every thread of the process
(Blender's workers and numpy's too), so the wall seconds of the fastest run are printed beside
it; the goals are judged on CPU time.

Real files are many small objects, one material each and hundreds of short animation
channels, where the synthetic benchmarks measure a few bulk arrays. Goals: our total at most
1.0x C++ FBX's, no file over 2x, and faster than glTF on every file.

Where the time went (cProfile of the operator, before the work on real files):
  - miko.X (1 mesh, 17 bones): the animation pass, 0.32 of 0.36 s: per channel numpy calls on
    arrays of a few dozen values (sampling, the between-key checks, the F-curve fills);
  - ROOM.X (130 meshes, 130 materials): materials 0.13 of 0.24 s (PrincipledBSDFWrapper's
    set-up per material, texture lookups repeated per material), the parse 0.05, meshes 0.03.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_runs as runs  # before bpy: it isolates the user resources (docs/development.md#module-mode)
import bpy
from bench_corpus import DEFAULT_CORPUS, corpus_files

FBX_EXPORT = dict(add_leaf_bones=False, bake_anim=True, bake_anim_use_nla_strips=False,
                  bake_anim_use_all_actions=False, bake_anim_simplify_factor=0.0)
# A file of several AnimationSets imports as several actions: the FBX then holds each as an
# AnimStack of its own, or it would carry only the set that plays (a third of Testwuson.X's
# keys). With one set the scene's animation is the same scene (all actions would make one
# action per object instead).
FBX_EXPORT_SETS = dict(FBX_EXPORT, bake_anim_use_all_actions=True)


def imported_sets(set_key: str) -> int:
    """How many AnimationSets the last import of ours made actions of (``set_key``: the action
    property that holds a set's place, contract.SET_INDEX)."""
    return len({a[set_key] for a in bpy.data.actions if set_key in a})


@contextlib.contextmanager
def quiet():
    """Blender's and the importers' own prints (one line per glTF primitive, each report) go
    to /dev/null meanwhile, so that the table stays readable."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(os.devnull, "wb") as null:
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
    try:
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])


def best_cpu(fn, repeat: int) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of the fastest of ``repeat`` runs, each into an empty scene."""
    cpu = wall = float("inf")
    for _ in range(max(1, repeat)):
        runs.empty_scene()
        c0, w0 = time.process_time(), time.perf_counter()
        fn()
        cpu, wall = min(cpu, time.process_time() - c0), min(wall, time.perf_counter() - w0)
    return cpu, wall


def import_ours(path: Path) -> None:
    result = bpy.ops.import_scene.directx_x(filepath=str(path))
    if result != {"FINISHED"}:
        raise RuntimeError(f"{path.name}: import returned {result}")


def measure(path: Path, tmp: Path, repeat: int, notes: list[str],
            set_key: str) -> dict[str, tuple[float, float] | None]:
    """{"x", "fbx", "gltf": (cpu, wall) or None} for one file."""
    out: dict[str, tuple[float, float] | None] = {"x": best_cpu(lambda: import_ours(path), repeat)}
    fbx, glb = tmp / (path.stem + ".fbx"), tmp / (path.stem + ".glb")
    # The scene the last timed run left is the one the other formats get.
    sets = imported_sets(set_key)
    try:
        runs.export_fbx(fbx, **(FBX_EXPORT_SETS if sets > 1 else FBX_EXPORT))
    except RuntimeError as exc:
        notes.append(f"{path.name}: FBX export failed: {exc}")
    try:
        runs.export_gltf(glb)
    except RuntimeError as exc:
        notes.append(f"{path.name}: glTF export failed: {exc}")
    cpp = runs.has_cpp_fbx_importer()
    out["fbx"] = best_cpu(lambda: runs.import_fbx_cpp(fbx), repeat) if cpp and fbx.exists() else None
    if sets > 1 and out["fbx"]:
        notes.append(f"{path.name}: {sets} AnimationSets, {len(bpy.data.actions)} actions after the "
                     "FBX import (every set as an AnimStack)")
    out["gltf"] = best_cpu(lambda: runs.import_gltf(glb), repeat) if glb.exists() else None
    return out


def _cell(value: tuple[float, float] | None, index: int = 0) -> str:
    return f"{value[index]:8.3f}" if value else f"{'n/a':>8}"


def _ratio(a: float, b: tuple[float, float] | None) -> str:
    return f"{a / b[0]:6.2f}" if b else f"{'n/a':>6}"


def targets(rows: dict[str, dict]) -> list[tuple[str, bool]]:
    """The goals, each as (text with the figures, met)."""
    with_fbx = {n: r for n, r in rows.items() if r["fbx"]}
    out: list[tuple[str, bool]] = []
    if with_fbx:
        ours = sum(r["x"][0] for r in with_fbx.values())
        theirs = sum(r["fbx"][0] for r in with_fbx.values())
        out.append((f"total {ours:.3f} s against C++ FBX {theirs:.3f} s: {ours / theirs:.2f}x (goal <= 1.0x)",
                    ours <= theirs))
        name, worst = max(((n, r["x"][0] / r["fbx"][0]) for n, r in with_fbx.items()), key=lambda p: p[1])
        out.append((f"worst file {name} {worst:.2f}x C++ FBX (goal <= 2x)", worst <= 2.0))
    with_gltf = {n: r for n, r in rows.items() if r["gltf"]}
    if with_gltf:
        slower = [n for n, r in with_gltf.items() if r["x"][0] >= r["gltf"][0]]
        shown = ", ".join(slower[:5]) + (f" and {len(slower) - 5} more" if len(slower) > 5 else "")
        out.append((f"faster than glTF on {len(with_gltf) - len(slower)} of {len(with_gltf)} files"
                    + (f" (not: {shown})" if slower else "") + " (goal: every file)", not slower))
    return out


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS)
    ap.add_argument("--min-kb", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--check", action="store_true", help="exit 1 when a goal is missed")
    ap.add_argument("--only", nargs="*", default=None, help="file names to run (default: all)")
    args = ap.parse_args(argv)
    files = corpus_files(args.corpus, args.min_kb * 1000)
    if args.only:
        wanted = {n.lower() for n in args.only}
        files = [p for p in files if p.name.lower() in wanted]
    if not files:
        print(f"no .x files over {args.min_kb} KB under {args.corpus}")
        return 1
    print(f"bpy {bpy.app.version_string}: CPU seconds (process_time), best of {args.repeat}; "
          "wall seconds beside them")
    print(f"{'file':28} {'KB':>5} {'x':>8} {'fbx C++':>8} {'gltf':>8} {'/fbx':>6} {'/gltf':>6}"
          f" {'x wall':>8} {'fbx wall':>8}")
    rows: dict[str, dict] = {}
    with runs.dev_extension_enabled() as ext, tempfile.TemporaryDirectory() as tmp:
        set_key = importlib.import_module(ext.package + ".common.contract").SET_INDEX
        with quiet():
            runs.best_of(lambda: import_ours(files[-1]), 1)  # warm-up: first-use costs of every pass
        for path in files:
            notes: list[str] = []
            with quiet():
                row = measure(path, Path(tmp), args.repeat, notes, set_key)
            for note in notes:
                print(f"  ({note})")
            rows[path.name] = row
            x = row["x"][0]
            print(f"{path.name[:28]:28} {path.stat().st_size // 1000:5} {x:8.3f} {_cell(row['fbx'])} "
                  f"{_cell(row['gltf'])} {_ratio(x, row['fbx'])} {_ratio(x, row['gltf'])} "
                  f"{row['x'][1]:8.3f} {_cell(row['fbx'], 1)}", flush=True)
        tot = {k: sum(r[k][0] for r in rows.values() if r[k]) for k in ("x", "fbx", "gltf")}
        print(f"{'total':28} {'':5} {tot['x']:8.3f} {tot['fbx']:8.3f} {tot['gltf']:8.3f}")
        goals = targets(rows)
        print("goals:")
        runs.print_targets(goals, indent="  ")
    return runs.exit_code(goals, args.check)


if __name__ == "__main__":
    runs.finish(main(runs.script_args()))
