"""Export benchmark: our `.x` exporter (bin, txt) against Blender's OBJ, FBX and glTF exporters.

All exporters write the same scene, one smooth, UV-mapped, wavy grid of about
``--triangles`` triangles with one material, once each; the script prints seconds and the
ratio to the C++ OBJ exporter (``wm.obj_export``). Targets (issue 5): binary `.x` no
slower than OBJ, text within 2x of it, both faster than FBX and glTF.

    ~/.cache/io_scene_x/venv-bpy-5.0.1/bin/python bench/bench_export.py [--triangles N]

``--check`` exits 1 when a target is missed; without it the exit code is 0 whatever the
timings (tests run it tiny for correctness only).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import dev_extension

dev_extension.isolate_user_resources()

import bpy  # noqa: E402  (after isolate_user_resources, on purpose)
import numpy as np  # noqa: E402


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


def timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def main(argv: list[str]) -> int:
    """Run every exporter once on the same scene; print seconds and ratios to OBJ."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--out", type=Path, default=None, help="folder for the files (default: a temp dir)")
    ap.add_argument("--check", action="store_true", help="exit 1 when a target is missed")
    ap.add_argument("--skip", default="", help="comma-separated: fbx, gltf")
    args = ap.parse_args(argv)
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    out = args.out or Path(tempfile.mkdtemp(prefix="bench-export-"))
    out.mkdir(parents=True, exist_ok=True)

    import addon_utils  # only importable once bpy is

    ext = dev_extension.enable()
    try:
        import importlib

        exporter = importlib.import_module(ext.package + ".exporter")
        ExportOptions = importlib.import_module(ext.package + ".exporter.options").ExportOptions
        bpy.ops.wm.read_homefile(use_empty=True)
        ob = build_grid(args.triangles)
        n_tris = len(ob.data.polygons)
        print(f"scene: {n_tris} triangles, {len(ob.data.vertices)} vertices; "
              f"Blender {bpy.app.version_string}")

        times: dict[str, float] = {}
        sizes: dict[str, int] = {}

        def ours(fmt: str) -> None:
            exporter.export_file(bpy.context, str(out / f"grid_{fmt}.x"), ExportOptions(format=fmt))

        for fmt in ("bin", "txt"):
            times[f"x {fmt}"] = timed(lambda fmt=fmt: ours(fmt))
            sizes[f"x {fmt}"] = os.path.getsize(out / f"grid_{fmt}.x")
        times["obj"] = timed(lambda: bpy.ops.wm.obj_export(filepath=str(out / "grid.obj"),
                                                           export_materials=False))
        sizes["obj"] = os.path.getsize(out / "grid.obj")
        if "fbx" not in skip:
            addon_utils.enable("io_scene_fbx", default_set=False)
            times["fbx"] = timed(lambda: bpy.ops.export_scene.fbx(filepath=str(out / "grid.fbx")))
            sizes["fbx"] = os.path.getsize(out / "grid.fbx")
        if "gltf" not in skip:
            addon_utils.enable("io_scene_gltf2", default_set=False)
            times["gltf"] = timed(lambda: bpy.ops.export_scene.gltf(filepath=str(out / "grid.glb"),
                                                                    export_format="GLB"))
            sizes["gltf"] = os.path.getsize(out / "grid.glb")

        base = times["obj"]
        print(f"{'exporter':<8} {'seconds':>8} {'x OBJ':>7} {'MB':>8}")
        for name, sec in times.items():
            print(f"{name:<8} {sec:8.3f} {sec / base:7.2f} {sizes[name] / 1e6:8.1f}")
        targets = [("x bin <= OBJ", times["x bin"] <= base),
                   ("x txt <= 2x OBJ", times["x txt"] <= 2.0 * base)]
        for other in ("fbx", "gltf"):
            if other in times:
                slowest = max(times["x bin"], times["x txt"])
                targets.append((f"x bin and txt < {other}", slowest < times[other]))
        for label, ok in targets:
            print(f"target {label}: {'met' if ok else 'MISSED'}")
        return 1 if args.check and not all(ok for _, ok in targets) else 0
    finally:
        # bpy 4.2 segfaults at exit while add-on operators are still registered.
        for name in ("io_scene_fbx", "io_scene_gltf2"):
            addon_utils.disable(name, default_set=False)
        dev_extension.disable(ext)


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    rc = main(argv)
    sys.stdout.flush()
    sys.stderr.flush()
    # bpy 4.2's module crashes during interpreter teardown once the glTF add-on has run
    # (rc 139 even after disabling it); skip the teardown, the results are printed.
    os._exit(rc)
