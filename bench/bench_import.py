"""Import benchmark: our `.x` importer (bin, txt) against Blender's OBJ, FBX and glTF importers.

One mesh per run: a wavy grid of about ``--triangles`` triangles with per-vertex normals,
UVs and two materials (bench/generate.py), written as binary and text `.x` by our codec.
Our importer builds it in Blender once, and Blender's own exporters write that scene as
`.obj`, `.fbx` and `.glb`, so every importer reads the same mesh. Then each importer runs
``--repeat`` times (the best run counts: the machine is shared) into an empty scene, and
the script prints seconds and the ratio to the C++ OBJ importer (``wm.obj_import``):
ours, ``import_scene.fbx`` (Python), ``wm.fbx_import`` (C++, Blender 5.0+) and
``import_scene.gltf``.

Targets (issue 3): binary `.x` at most 0.8x OBJ and faster than both FBX importers and
glTF; text `.x` within 1.5x of OBJ.

    ~/.cache/io_scene_x/venv-bpy-5.0.1/bin/python bench/bench_import.py [--triangles N] [--profile]

``--check`` exits 1 when a target is missed; without it the exit code is 0 whatever the
timings (tests run it tiny for correctness only). ``--profile`` prints where the binary
import spends its time.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import dev_extension

dev_extension.isolate_user_resources()

import bpy  # noqa: E402 (after isolate_user_resources)
import generate  # noqa: E402


def _empty() -> None:
    bpy.ops.wm.read_homefile(use_empty=True)
    # Orphans of the previous run would make this one pay for their removal.
    bpy.data.orphans_purge(do_recursive=True)


REPEAT = 3


def _timed(fn) -> float:
    """The best of REPEAT runs, each into an empty scene: the machine is shared and noisy."""
    best = float("inf")
    for _ in range(REPEAT):
        _empty()
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _has_operator(module: str, name: str) -> bool:
    """True when the operator is registered (hasattr on bpy.ops is always True)."""
    try:
        getattr(getattr(bpy.ops, module), name).get_rna_type()
    except (AttributeError, KeyError):
        return False
    return True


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
    import addon_utils

    paths = {"obj": out / f"{stem}.obj", "fbx": out / f"{stem}.fbx", "gltf": out / f"{stem}.glb"}
    if all(p.exists() for p in paths.values()):
        return paths
    _empty()
    importer.import_file(bpy.context, str(x_bin), importer.ImportOptions())
    if not paths["obj"].exists():
        bpy.ops.wm.obj_export(filepath=str(paths["obj"]), export_normals=True, export_uv=True,
                              export_materials=True)
    if not paths["fbx"].exists() and not ({"fbx", "fbxcpp"} <= skip):
        addon_utils.enable("io_scene_fbx", default_set=False)
        bpy.ops.export_scene.fbx(filepath=str(paths["fbx"]))
    if not paths["gltf"].exists() and "gltf" not in skip:
        addon_utils.enable("io_scene_gltf2", default_set=False)
        bpy.ops.export_scene.gltf(filepath=str(paths["gltf"]), export_format="GLB")
    return paths


def run(importer, out: Path, triangles: int, skip: set[str]) -> dict[str, float]:
    """Time every importer once on the mesh of this size; returns {importer: seconds}."""
    import addon_utils

    xs = generate.write_bench_files(out, triangles, formats=("bin", "txt"))
    others = _export_others(importer, xs["bin"], out, f"grid_{triangles}", skip)
    times: dict[str, float] = {}
    for fmt in ("bin", "txt"):
        times[f"x {fmt}"] = _timed(lambda fmt=fmt: importer.import_file(
            bpy.context, str(xs[fmt]), importer.ImportOptions()))
        print(f"  x {fmt}: {_stats()}")
    times["obj"] = _timed(lambda: bpy.ops.wm.obj_import(filepath=str(others["obj"])))
    print(f"  obj: {_stats()}")
    if "fbxcpp" not in skip and _has_operator("wm", "fbx_import") and others["fbx"].exists():
        times["fbx C++"] = _timed(lambda: bpy.ops.wm.fbx_import(filepath=str(others["fbx"])))
        print(f"  fbx C++: {_stats()}")
    if "fbx" not in skip and others["fbx"].exists():
        addon_utils.enable("io_scene_fbx", default_set=False)
        times["fbx py"] = _timed(lambda: bpy.ops.import_scene.fbx(filepath=str(others["fbx"])))
        print(f"  fbx py: {_stats()}")
    if "gltf" not in skip and others["gltf"].exists():
        addon_utils.enable("io_scene_gltf2", default_set=False)
        times["gltf"] = _timed(lambda: bpy.ops.import_scene.gltf(filepath=str(others["gltf"])))
        print(f"  gltf: {_stats()}")
    return times


def report(triangles: int, times: dict[str, float]) -> list[tuple[str, bool]]:
    """Print seconds and ratios to OBJ; return the targets with whether each is met."""
    base = times["obj"]
    print(f"{triangles} triangles, Blender {bpy.app.version_string}")
    print(f"  {'importer':<8} {'seconds':>8} {'x obj':>8}")
    for name, sec in times.items():
        print(f"  {name:<8} {sec:8.3f} {sec / base:8.2f}")
    targets = [(f"{triangles}: x bin <= 0.8x obj", times["x bin"] <= 0.8 * base),
               (f"{triangles}: x txt <= 1.5x obj", times["x txt"] <= 1.5 * base)]
    others = [n for n in ("fbx C++", "fbx py", "gltf") if n in times]
    if others:
        targets.append((f"{triangles}: x bin faster than {', '.join(others)}",
                        all(times["x bin"] < times[n] for n in others)))
    for label, ok in targets:
        print(f"  target {label}: {'met' if ok else 'MISSED'}")
    return targets


def profile(importer, path: Path) -> None:
    """Print the 25 most expensive calls of one import."""
    import cProfile
    import pstats

    _empty()
    prof = cProfile.Profile()
    prof.enable()
    importer.import_file(bpy.context, str(path), importer.ImportOptions())
    prof.disable()
    pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


def main(argv: list[str]) -> int:
    """Run every importer once; print seconds and ratios."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--out", type=Path, default=None, help="folder for the files (default: a temp dir)")
    ap.add_argument("--check", action="store_true", help="exit 1 when a target is missed")
    ap.add_argument("--skip", default="", help="comma-separated: fbx, fbxcpp, gltf")
    ap.add_argument("--profile", action="store_true", help="profile the binary .x import")
    ap.add_argument("--repeat", type=int, default=3, help="runs per importer; the best one counts")
    args = ap.parse_args(argv)
    global REPEAT
    REPEAT = max(1, args.repeat)
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    out = args.out or Path(tempfile.mkdtemp(prefix="bench-import-"))
    out.mkdir(parents=True, exist_ok=True)

    ext = dev_extension.enable()
    try:
        importer = importlib.import_module(ext.package + ".importer")
        targets = report(args.triangles, run(importer, out, args.triangles, skip))
        if args.profile:
            profile(importer, generate.write_bench_files(out, args.triangles, formats=("bin",))["bin"])
        return 1 if args.check and not all(ok for _, ok in targets) else 0
    finally:
        import addon_utils

        # 4.2 segfaults at exit while add-ons enabled here keep operators registered.
        for module in ("io_scene_gltf2", "io_scene_fbx"):
            addon_utils.disable(module, default_set=False)
        dev_extension.disable(ext)


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    code = main(argv)
    if bpy.app.version < (4, 3, 0):
        # The bpy 4.2 module segfaults at interpreter exit once the glTF add-on has imported
        # a file (seen with 4.2.23, even after disabling it); the results are printed by now.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)
