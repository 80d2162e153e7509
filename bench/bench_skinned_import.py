# SPDX-License-Identifier: GPL-3.0-or-later
"""Skinned import benchmark: our `.x` importer (bin, txt) against Blender's FBX and glTF importers.

One rig per size: a wavy grid of about ``--triangles`` triangles, 64 bones in a chain, up to
4 weights per vertex and 500 keys per bone (bench/generate.py). It is written as binary and
text `.x` by our codec, imported once by our importer, and that Blender scene is exported by
Blender's own FBX and glTF exporters, so every importer reads the same rig. Then each importer
runs once into an empty scene and the script prints seconds and ratios to the C++ FBX
importer (``wm.fbx_import``, Blender 5.0+), or to the Python one where that is missing.

Targets: binary `.x` faster than all three, text within 2x of the C++ FBX importer; and the
stricter goals, binary at most 1.0x and text at most 1.5x of the C++ FBX importer's time.

    ~/.cache/io_scene_x/venv-bpy-5.0.1/bin/python bench/bench_skinned_import.py [--triangles N ...]

Where the time goes (profile: cProfile and perf_counter/process_time around the
passes of importer/__init__.py, bpy 5.0.1, 2 shared cores, CPU seconds, best of 3):

    1M triangles (501k vertices, 2M weights)   bin    txt
      read_file (xfile_core)                  0.10   1.21
      geometry.prepare (numpy)                0.14   0.14
      create_mesh: Blender builds the mesh    0.25   0.27   add(), foreach_set, update(calc_edges)
        normals check (normals.py)            0.11   0.11   mostly Blender computing vertex normals
      vertex groups (armature.py)             0.39   0.43   VertexGroup.add: ~0.15 us a weight in Blender
      rest of armatures + skin checks         0.08   0.08
      animation (animation.py)                0.09   0.09   64 bones x 500 keys, the same at every size
      view_layer.update, selection, snapshot  0.08   0.08   the Armature modifier deforms once
    100k triangles (50k vertices): read 0.03 / 0.14, prepare 0.02, mesh 0.02, normals check
    0.04 + custom normals 0.05 (the file's normals are not Blender's at this density:
    normals_split_custom_set_from_vertices, needed so that they follow the Armature
    modifier), vertex groups 0.04-0.06, animation 0.07, the rest 0.03.

The normals check is cheap when it passes (smooth file normals equal Blender's: no scatter
of every corner, planarity only when it decides) and when it fails (a sample of faces
proves custom normals are needed; the fan-space path then reuses the normals it computed).
Measured in one process against the previous code: the check's own numpy work 65 -> 16 ms
at 1M, check + custom normals 73 -> 60 ms at 100k, skin_header_warnings 47 -> 22 ms and the
weight sort of the vertex groups ~3x faster (radix sort of ranks). Ratios to C++ FBX on the
shared machine (wall, best of 3; they move by +-20% from run to run): 1M bin ~0.8x, txt ~1.6x;
100k bin ~1.3-1.7x, txt ~2.0-2.5x. What is left is Blender's own work (vertex-group adds,
mesh building, normal computation), the text parse, and at 100k the animation pass, which
alone is ~40% of C++ FBX's whole import.

``--check`` exits 1 when a target is missed; without it the exit code is 0 whatever the
timings (tests run it tiny for correctness only).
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
    """What the last import made: vertices, bones, F-curve keys (to see that all importers agree)."""
    verts = sum(len(ob.data.vertices) for ob in bpy.data.objects if ob.type == "MESH")
    bones = sum(len(a.bones) for a in bpy.data.armatures)
    groups = sum(len(ob.vertex_groups) for ob in bpy.data.objects if ob.type == "MESH")
    keys = 0
    for act in bpy.data.actions:
        if hasattr(act, "layers") and act.layers:
            for layer in act.layers:
                for strip in layer.strips:
                    for bag in strip.channelbags:
                        keys += sum(len(fc.keyframe_points) for fc in bag.fcurves)
        elif hasattr(act, "fcurves"):
            keys += sum(len(fc.keyframe_points) for fc in act.fcurves)
    return f"{verts} verts, {bones} bones, {groups} groups, {keys} keys"


def _export_rig(importer, x_bin: Path, fbx: Path, glb: Path, skip: set[str]) -> None:
    """Build the rig in Blender from the binary .x once, and export it as FBX and glTF."""
    if (fbx.exists() or ("fbx" in skip and "fbxcpp" in skip)) and (glb.exists() or "gltf" in skip):
        return
    runs.empty_scene()
    runs.import_x(importer, x_bin)
    # The exporters bake the animation frame by frame; the 1M-vertex deformation on every
    # frame is not what we measure, so the Armature modifiers rest while they export.
    for ob in bpy.data.objects:
        for mod in ob.modifiers:
            if mod.type == "ARMATURE":
                mod.show_viewport = False
    if not fbx.exists() and not ("fbx" in skip and "fbxcpp" in skip):
        runs.export_fbx(fbx, add_leaf_bones=False, bake_anim=True, bake_anim_use_nla_strips=False,
                        bake_anim_use_all_actions=False, bake_anim_simplify_factor=0.0)
    if not glb.exists() and "gltf" not in skip:
        runs.export_gltf(glb, export_animations=True)


def run_size(importer, out: Path, triangles: int, skip: set[str], repeat: int,
             quiet: bool = False) -> dict[str, float]:
    """Time every importer on the rig of one size (best of ``repeat``); returns {importer: seconds}."""
    paths = generate.write_bench_files(out, triangles, skinned=True, formats=("bin", "txt"))
    files = {"fbx": out / f"skinned_{triangles}.fbx", "gltf": out / f"skinned_{triangles}.glb"}
    _export_rig(importer, paths["bin"], files["fbx"], files["gltf"], skip)
    theirs = [(name, fn) for name, fn in runs.blender_importers(files, skip) if name != "obj"]
    show = None if quiet else lambda name: print(f"  {name}: {_stats()}")
    return runs.time_runs(runs.x_importers(importer, paths) + theirs, repeat, show)


def report(triangles: int, times: dict[str, float]) -> list[tuple[str, bool]]:
    """Print the table for one size and return the targets with whether each is met."""
    base_name = "fbx C++" if "fbx C++" in times else ("fbx py" if "fbx py" in times else "x bin")
    print(f"{triangles} triangles, Blender {bpy.app.version_string}")
    runs.print_ratios(times, base_name, kind="importer", ratio_label="x " + base_name, ratio_width=12,
                      indent="  ")
    targets = []
    others = [n for n in ("fbx C++", "fbx py", "gltf") if n in times]
    if others:
        targets.append((f"{triangles}: x bin faster than {', '.join(others)}",
                        all(times["x bin"] < times[n] for n in others)))
    if "fbx C++" in times:
        cpp = times["fbx C++"]
        targets.append((f"{triangles}: x txt within 2x of fbx C++", times["x txt"] <= 2.0 * cpp))
        # The stricter goals: binary no slower than the C++ FBX importer, text within 1.5x of it.
        targets.append((f"{triangles}: x bin {times['x bin'] / cpp:.2f}x fbx C++ (goal <= 1.0x)",
                        times["x bin"] <= cpp))
        targets.append((f"{triangles}: x txt {times['x txt'] / cpp:.2f}x fbx C++ (goal <= 1.5x)",
                        times["x txt"] <= 1.5 * cpp))
    runs.print_targets(targets, indent="  ")
    return targets


def main(argv: list[str]) -> int:
    """Run every importer on each size; print seconds and ratios."""
    ap = runs.arg_parser(__doc__, [100_000, 1_000_000], "fbx, fbxcpp, gltf")
    ap.add_argument("--repeat", type=int, default=1, help="time each importer N times, keep the best")
    args = runs.parse_args(ap, argv, "bench-skinned-")
    out, skip = args.out, args.skip

    with runs.dev_extension_enabled() as ext:
        importer = importlib.import_module(ext.package + ".importer")
        # Warm-up: every importer once on a tiny rig, so first-use costs (module imports and
        # compilation, numpy's first calls) stay out of the timings for all of them alike.
        run_size(importer, out, 300, skip, 1, quiet=True)
        targets = []
        for n in args.triangles:
            targets += report(n, run_size(importer, out, n, skip, args.repeat))
        return runs.exit_code(targets, args.check)


if __name__ == "__main__":
    runs.finish(main(runs.script_args()))
