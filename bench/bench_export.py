# SPDX-License-Identifier: GPL-3.0-or-later
"""Export benchmark: our `.x` exporter (bin, txt) against Blender's OBJ, FBX and glTF exporters.

All exporters write the same scene, one smooth, UV-mapped, wavy grid of about
``--triangles`` triangles with one material, best of ``--repeat``; the script prints seconds and the
ratio to the C++ OBJ exporter (``wm.obj_export``). Targets: binary `.x` no
slower than OBJ, text within 2x of it, both faster than FBX and glTF.

    ~/.cache/io_scene_x/venv-bpy-5.0.1/bin/python bench/bench_export.py [--triangles N]

``--check`` exits 1 when a target is missed; without it the exit code is 0 whatever the
timings (tests run it tiny for correctness only).
"""

from __future__ import annotations

import importlib
import math
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_runs as runs  # before bpy: it isolates the user resources (docs/development.md#module-mode)
import bpy
import numpy as np


def build_grid(triangles: int) -> bpy.types.Object:
    """A smooth n x n quad grid split into 2 n^2 triangles, with a UV map and a material."""
    n = max(1, int(math.sqrt(triangles / 2)))
    xs = np.linspace(-1.0, 1.0, n + 1, dtype=np.float32)
    gx, gy = np.meshgrid(xs, xs, indexing="xy")
    gz = 0.1 * np.sin(6.0 * gx) * np.cos(5.0 * gy)
    co = np.stack([gx, gy, gz], axis=-1).reshape(-1, 3)
    i = np.arange(n, dtype=np.int32)
    a = (i[None, :] + (n + 1) * i[:, None]).ravel()  # lower-left corner of each quad
    b, c, d = a + 1, a + n + 2, a + n + 1
    tris = np.stack([np.stack([a, b, c], 1), np.stack([a, c, d], 1)], 1).reshape(-1, 3)
    me = bpy.data.meshes.new("Grid")
    me.vertices.add(len(co))
    me.loops.add(tris.size)
    me.polygons.add(len(tris))
    me.attributes["position"].data.foreach_set("vector", co.ravel())
    me.attributes[".corner_vert"].data.foreach_set("value", tris.ravel())
    me.polygons.foreach_set("loop_start", np.arange(0, tris.size, 3, dtype=np.int32))
    me.update(calc_edges=True)
    uv = ((co[:, :2] + 1.0) * 0.5)[tris.ravel()]
    me.uv_layers.new(name="UVMap").data.foreach_set("uv", uv.ravel())
    me.materials.append(bpy.data.materials.new("GridMat"))
    # Compute the corner normals once now, so no exporter pays Blender's lazy normal cache.
    me.corner_normals.foreach_get("vector", np.empty(3 * tris.size, np.float32))
    ob = bpy.data.objects.new("Grid", me)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.update()
    return ob


def main(argv: list[str]) -> int:
    """Run every exporter on the same scene (best of --repeat); print seconds and ratios to OBJ."""
    ap = runs.arg_parser(__doc__, 1_000_000, "fbx, gltf")
    ap.add_argument("--repeat", type=int, default=3, help="runs per exporter; the best one counts")
    args = runs.parse_args(ap, argv, "bench-export-")
    out, skip = args.out, args.skip

    with runs.dev_extension_enabled() as ext:
        exporter = importlib.import_module(ext.package + ".exporter")
        ExportOptions = importlib.import_module(ext.package + ".exporter.options").ExportOptions
        runs.empty_scene()
        ob = build_grid(args.triangles)
        print(f"scene: {len(ob.data.polygons)} triangles, {len(ob.data.vertices)} vertices; "
              f"Blender {bpy.app.version_string}")

        files = {"x bin": out / "grid_bin.x", "x txt": out / "grid_txt.x", "obj": out / "grid.obj",
                 "fbx": out / "grid.fbx", "gltf": out / "grid.glb"}
        writers = [(f"x {fmt}", lambda fmt=fmt: exporter.export_file(
            bpy.context, str(files[f"x {fmt}"]), ExportOptions(format=fmt))) for fmt in ("bin", "txt")]
        writers.append(("obj", lambda: runs.export_obj(files["obj"], export_materials=False)))
        if "fbx" not in skip:
            writers.append(("fbx", lambda: runs.export_fbx(files["fbx"])))
        if "gltf" not in skip:
            writers.append(("gltf", lambda: runs.export_gltf(files["gltf"])))
        # Best of --repeat each, into the scene built above (the export must not empty it).
        times = runs.time_runs(writers, args.repeat, empty=False)
        sizes = {name: f"{os.path.getsize(files[name]) / 1e6:.1f}" for name in times}

        base = times["obj"]
        runs.print_ratios(times, "obj", kind="exporter", ratio_label="x OBJ", ratio_width=7,
                          extra=("MB", sizes))
        targets = [("x bin <= OBJ", times["x bin"] <= base),
                   ("x txt <= 2x OBJ", times["x txt"] <= 2.0 * base)]
        for other in ("fbx", "gltf"):
            if other in times:
                slowest = max(times["x bin"], times["x txt"])
                targets.append((f"x bin and txt < {other}", slowest < times[other]))
        runs.print_targets(targets)
        return runs.exit_code(targets, args.check)


if __name__ == "__main__":
    runs.finish(main(runs.script_args()))
