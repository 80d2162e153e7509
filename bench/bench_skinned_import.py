"""Skinned import benchmark: our `.x` importer (bin, txt) against Blender's FBX and glTF importers.

One rig per size: a wavy grid of about ``--triangles`` triangles, 64 bones in a chain, up to
4 weights per vertex and 500 keys per bone (bench/generate.py). It is written as binary and
text `.x` by our codec, imported once by our importer, and that Blender scene is exported by
Blender's own FBX and glTF exporters, so every importer reads the same rig. Then each importer
runs once into an empty scene and the script prints seconds and ratios to the C++ FBX
importer (``wm.fbx_import``, Blender 5.0+), or to the Python one where that is missing.

Targets (issue 4): binary `.x` faster than all three; text within 2x of the C++ FBX importer.

    ~/.cache/io_scene_x/venv-bpy-5.0.1/bin/python bench/bench_skinned_import.py [--triangles N ...]

``--check`` exits 1 when a target is missed; without it the exit code is 0 whatever the
timings (tests run it tiny for correctness only).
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


REPEAT = 1  # --repeat: best of N runs, against a busy machine's noise


def _timed(fn) -> float:
    best = float("inf")
    for _ in range(REPEAT):
        _empty()
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _has_cpp_fbx() -> bool:
    """True where Blender has its C++ FBX importer (4.5+); bpy.ops attributes exist for any name."""
    try:
        bpy.ops.wm.fbx_import.get_rna_type()
    except (KeyError, AttributeError):
        return False
    return True


def _show(line: str, quiet: bool) -> None:
    if not quiet:
        print(line)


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
    import addon_utils

    if (fbx.exists() or ("fbx" in skip and "fbxcpp" in skip)) and (glb.exists() or "gltf" in skip):
        return
    _empty()
    importer.import_file(bpy.context, str(x_bin), importer.ImportOptions())
    # The exporters bake the animation frame by frame; the 1M-vertex deformation on every
    # frame is not what we measure, so the Armature modifiers rest while they export.
    for ob in bpy.data.objects:
        for mod in ob.modifiers:
            if mod.type == "ARMATURE":
                mod.show_viewport = False
    if not fbx.exists() and not ("fbx" in skip and "fbxcpp" in skip):
        addon_utils.enable("io_scene_fbx", default_set=False)
        bpy.ops.export_scene.fbx(filepath=str(fbx), add_leaf_bones=False, bake_anim=True,
                                 bake_anim_use_nla_strips=False, bake_anim_use_all_actions=False,
                                 bake_anim_simplify_factor=0.0)
    if not glb.exists() and "gltf" not in skip:
        addon_utils.enable("io_scene_gltf2", default_set=False)
        bpy.ops.export_scene.gltf(filepath=str(glb), export_format="GLB", export_animations=True)


def run_size(importer, out: Path, triangles: int, skip: set[str], quiet: bool = False) -> dict[str, float]:
    """Time every importer on the rig of one size; returns {importer: seconds}."""
    import addon_utils

    paths = generate.write_bench_files(out, triangles, skinned=True, formats=("bin", "txt"))
    fbx = out / f"skinned_{triangles}.fbx"
    glb = out / f"skinned_{triangles}.glb"
    _export_rig(importer, paths["bin"], fbx, glb, skip)

    times: dict[str, float] = {}
    for fmt in ("bin", "txt"):
        times[f"x {fmt}"] = _timed(lambda fmt=fmt: importer.import_file(
            bpy.context, str(paths[fmt]), importer.ImportOptions()))
        _show(f"  x {fmt}: {_stats()}", quiet)
    if "fbxcpp" not in skip and _has_cpp_fbx() and fbx.exists():
        times["fbx C++"] = _timed(lambda: bpy.ops.wm.fbx_import(filepath=str(fbx)))
        _show(f"  fbx C++: {_stats()}", quiet)
    if "fbx" not in skip and fbx.exists():
        addon_utils.enable("io_scene_fbx", default_set=False)
        times["fbx py"] = _timed(lambda: bpy.ops.import_scene.fbx(filepath=str(fbx)))
        _show(f"  fbx py: {_stats()}", quiet)
    if "gltf" not in skip and glb.exists():
        addon_utils.enable("io_scene_gltf2", default_set=False)
        times["gltf"] = _timed(lambda: bpy.ops.import_scene.gltf(filepath=str(glb)))
        _show(f"  gltf: {_stats()}", quiet)
    return times


def report(triangles: int, times: dict[str, float]) -> list[tuple[str, bool]]:
    """Print the table for one size and return the targets with whether each is met."""
    base_name = "fbx C++" if "fbx C++" in times else ("fbx py" if "fbx py" in times else "x bin")
    base = times[base_name]
    print(f"{triangles} triangles, Blender {bpy.app.version_string}")
    print(f"  {'importer':<8} {'seconds':>8} {'x ' + base_name:>12}")
    for name, sec in times.items():
        print(f"  {name:<8} {sec:8.3f} {sec / base:12.2f}")
    targets = []
    others = [n for n in ("fbx C++", "fbx py", "gltf") if n in times]
    if others:
        targets.append((f"{triangles}: x bin faster than {', '.join(others)}",
                        all(times["x bin"] < times[n] for n in others)))
    if "fbx C++" in times:
        targets.append((f"{triangles}: x txt within 2x of fbx C++", times["x txt"] <= 2.0 * times["fbx C++"]))
    for label, ok in targets:
        print(f"  target {label}: {'met' if ok else 'MISSED'}")
    return targets


def main(argv: list[str]) -> int:
    """Run every importer once per size; print seconds and ratios."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, nargs="+", default=[100_000, 1_000_000])
    ap.add_argument("--out", type=Path, default=None, help="folder for the files (default: a temp dir)")
    ap.add_argument("--check", action="store_true", help="exit 1 when a target is missed")
    ap.add_argument("--skip", default="", help="comma-separated: fbx, fbxcpp, gltf")
    ap.add_argument("--repeat", type=int, default=1, help="time each importer N times, keep the best")
    args = ap.parse_args(argv)
    global REPEAT
    REPEAT = max(1, args.repeat)
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    out = args.out or Path(tempfile.mkdtemp(prefix="bench-skinned-"))
    out.mkdir(parents=True, exist_ok=True)

    ext = dev_extension.enable()
    try:
        importer = importlib.import_module(ext.package + ".importer")
        # Warm-up: every importer once on a tiny rig, so first-use costs (module imports and
        # compilation, numpy's first calls) stay out of the timings for all of them alike.
        run_size(importer, out, 300, skip, quiet=True)
        targets = []
        for n in args.triangles:
            targets += report(n, run_size(importer, out, n, skip))
        return 1 if args.check and not all(ok for _, ok in targets) else 0
    finally:
        import addon_utils

        # bpy 4.2 segfaults at exit while add-on operators are still registered (blender-notes §0).
        for name in ("io_scene_fbx", "io_scene_gltf2"):
            addon_utils.disable(name, default_set=False)
        dev_extension.disable(ext)


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    rc = main(argv)
    if bpy.app.version < (4, 3, 0):
        # The 4.2 module segfaults in interpreter teardown once the glTF add-on has imported a
        # file, even after disabling it; the results are printed, so skip the teardown.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)
    sys.exit(rc)
