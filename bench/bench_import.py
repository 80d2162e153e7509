# SPDX-License-Identifier: GPL-3.0-or-later
"""Import benchmark: our `.x` importer (bin, txt) against Blender's OBJ, FBX and glTF importers.

One mesh per run: a wavy grid of about ``--triangles`` triangles with per-vertex normals,
UVs and two materials (bench/generate.py), written as binary and text `.x` by our codec.
Our importer builds it in Blender once, and Blender's own exporters write that scene as
`.obj`, `.fbx` and `.glb`, so every importer reads the same mesh. Then each importer runs
``--repeat`` times (the best run counts: the machine is shared) into an empty scene, and
the script prints seconds and the ratio to the C++ OBJ importer (``wm.obj_import``):
ours, ``import_scene.fbx`` (Python), ``wm.fbx_import`` (C++, Blender 5.0+) and
``import_scene.gltf``.

Targets: binary `.x` at most 0.8x OBJ and faster than both FBX importers and
glTF; text `.x` within 1.5x of OBJ.

    ~/.cache/io_scene_x/venv-bpy-5.0.1/bin/python bench/bench_import.py [--triangles N] [--profile]

``--check`` exits 1 when a target is missed; without it the exit code is 0 whatever the
timings (tests run it tiny for correctness only). ``--profile`` prints where the binary
import spends its time.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_runs as runs  # before bpy: it isolates the user resources (docs/development.md#module-mode)
import bpy
import generate


def _stats() -> str:
    """What the last import made, to see that every importer read the same mesh."""
    meshes = [ob.data for ob in bpy.data.objects if ob.type == "MESH"]
    verts = sum(len(me.vertices) for me in meshes)
    faces = sum(len(me.polygons) for me in meshes)
    custom = all(me.has_custom_normals for me in meshes) if meshes else False
    uvs = sum(len(me.uv_layers) for me in meshes)
    return f"{verts} verts, {faces} faces, custom normals {custom}, {uvs} UV maps"


def _export_others(importer, x_bin: Path, out: Path, stem: str, skip: set[str]) -> dict[str, Path]:
    """Build the mesh from the binary .x once and write it with Blender's exporters."""
    paths = {"obj": out / f"{stem}.obj", "fbx": out / f"{stem}.fbx", "gltf": out / f"{stem}.glb"}
    if all(p.exists() for p in paths.values()):
        return paths
    runs.empty_scene()
    runs.import_x(importer, x_bin)
    if not paths["obj"].exists():
        runs.export_obj(paths["obj"], export_normals=True, export_uv=True, export_materials=True)
    if not paths["fbx"].exists() and not ({"fbx", "fbxcpp"} <= skip):
        runs.export_fbx(paths["fbx"])
    if not paths["gltf"].exists() and "gltf" not in skip:
        runs.export_gltf(paths["gltf"])
    return paths


def run(importer, out: Path, triangles: int, skip: set[str], repeat: int) -> dict[str, float]:
    """Time every importer on the mesh of this size (best of ``repeat``); returns {importer: seconds}."""
    xs = generate.write_bench_files(out, triangles, formats=("bin", "txt"))
    others = _export_others(importer, xs["bin"], out, f"grid_{triangles}", skip)
    return runs.time_runs(runs.x_importers(importer, xs) + runs.blender_importers(others, skip), repeat,
                          lambda name: print(f"  {name}: {_stats()}"))


def report(triangles: int, times: dict[str, float]) -> list[tuple[str, bool]]:
    """Print seconds and ratios to OBJ; return the targets with whether each is met."""
    base = times["obj"]
    print(f"{triangles} triangles, Blender {bpy.app.version_string}")
    runs.print_ratios(times, "obj", kind="importer", ratio_label="x obj", ratio_width=8, indent="  ")
    targets = [(f"{triangles}: x bin <= 0.8x obj", times["x bin"] <= 0.8 * base),
               (f"{triangles}: x txt <= 1.5x obj", times["x txt"] <= 1.5 * base)]
    others = [n for n in ("fbx C++", "fbx py", "gltf") if n in times]
    if others:
        targets.append((f"{triangles}: x bin faster than {', '.join(others)}",
                        all(times["x bin"] < times[n] for n in others)))
    runs.print_targets(targets, indent="  ")
    return targets


def profile(importer, path: Path) -> None:
    """Print the 25 most expensive calls of one import."""
    import cProfile
    import pstats

    runs.empty_scene()
    prof = cProfile.Profile()
    prof.enable()
    runs.import_x(importer, path)
    prof.disable()
    pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


def main(argv: list[str]) -> int:
    """Run every importer; print seconds and ratios."""
    ap = runs.arg_parser(__doc__, 1_000_000, "fbx, fbxcpp, gltf")
    ap.add_argument("--profile", action="store_true", help="profile the binary .x import")
    ap.add_argument("--repeat", type=int, default=3, help="runs per importer; the best one counts")
    args = runs.parse_args(ap, argv, "bench-import-")
    out, skip = args.out, args.skip

    with runs.dev_extension_enabled() as ext:
        importer = importlib.import_module(ext.package + ".importer")
        targets = report(args.triangles, run(importer, out, args.triangles, skip, args.repeat))
        if args.profile:
            profile(importer, generate.write_bench_files(out, args.triangles, formats=("bin",))["bin"])
        return runs.exit_code(targets, args.check)


if __name__ == "__main__":
    runs.finish(main(runs.script_args()))
