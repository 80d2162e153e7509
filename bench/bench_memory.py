# SPDX-License-Identifier: GPL-3.0-or-later
"""Peak memory of a skinned import: our `.x` importer beside Blender's C++ FBX and glTF importers.

The rig of bench_skinned_import.py (``--triangles``, default 1M; 64 bones, 4 weights a vertex,
500 keys a bone), written as binary and text `.x` by our codec and exported as FBX and glTF
by Blender from our import of it, so every importer reads the same rig. Each import runs in
a fresh process (peak resident memory is a high-water mark, so runs cannot share one) and
reports the process's peak RSS (``VmHWM``) before the import, with bpy loaded and the
importer's add-on enabled, and after it; the table shows the peak and the import's share.

Goal: our import's peak at most the C++ FBX importer's.

    ~/.cache/io_scene_x/venv-bpy-5.0.1/bin/python bench/bench_memory.py [--triangles N] [--out DIR]
"""

from __future__ import annotations

import importlib
import json
import resource
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_skinned_import as skinned
import blender_runs as runs  # before bpy: it isolates the user resources (docs/development.md#module-mode)
import bpy
import generate


def peak_rss_mb() -> float:
    """This process's peak resident memory so far, in MB.

    ``VmHWM`` belongs to the process's own address space; ``ru_maxrss`` on Linux carries the
    parent's peak over fork and exec, so a child would report the parent's 1M-rig build.
    """
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def child(kind: str, path: Path) -> int:
    """Import ``path`` with ``kind``'s importer into an empty scene; print the peaks as JSON."""
    with runs.dev_extension_enabled() as ext:
        importer = importlib.import_module(ext.package + ".importer")
        if kind == "gltf":
            runs.enable_addon("gltf")
        runs.empty_scene()
        before = peak_rss_mb()
        if kind.startswith("x "):
            runs.import_x(importer, path)
        elif kind == "fbx C++":
            runs.import_fbx_cpp(path)
        else:
            runs.import_gltf(path)
        after = peak_rss_mb()
        verts = sum(len(ob.data.vertices) for ob in bpy.data.objects if ob.type == "MESH")
        print("PEAK " + json.dumps({"before": before, "after": after, "verts": verts}), flush=True)
    return 0


def measure(kind: str, path: Path) -> dict | None:
    """The child's report for one importer, or None when it failed (its error is printed)."""
    done = subprocess.run([sys.executable, __file__, "--child", kind, str(path)],
                          capture_output=True, text=True)
    for line in done.stdout.splitlines():
        if line.startswith("PEAK "):
            return json.loads(line[5:])
    print(f"  {kind}: no measurement (rc {done.returncode}): {done.stderr.strip()[-300:]}")
    return None


def main(argv: list[str]) -> int:
    if argv[:1] == ["--child"]:
        return child(argv[1], Path(argv[2]))
    ap = runs.arg_parser(__doc__, 1_000_000, "fbxcpp, gltf")
    args = runs.parse_args(ap, argv, "bench-memory-")
    out, skip = args.out, args.skip
    with runs.dev_extension_enabled() as ext:
        importer = importlib.import_module(ext.package + ".importer")
        paths = generate.write_bench_files(out, args.triangles, skinned=True, formats=("bin", "txt"))
        fbx, glb = out / f"skinned_{args.triangles}.fbx", out / f"skinned_{args.triangles}.glb"
        skinned._export_rig(importer, paths["bin"], fbx, glb, skip)
        has_cpp = runs.has_cpp_fbx_importer()
    rows = [("x bin", paths["bin"]), ("x txt", paths["txt"])]
    if has_cpp and "fbxcpp" not in skip and fbx.exists():
        rows.append(("fbx C++", fbx))
    if "gltf" not in skip and glb.exists():
        rows.append(("gltf", glb))
    peaks = {}
    print(f"{args.triangles} triangles, skinned, Blender {bpy.app.version_string}: peak resident memory")
    print(f"  {'importer':<8} {'peak MB':>8} {'import MB':>10} {'verts':>8}")
    for kind, path in rows:
        got = measure(kind, path)
        if got is None:
            continue
        peaks[kind] = got["after"]
        print(f"  {kind:<8} {got['after']:8.0f} {got['after'] - got['before']:10.0f} {got['verts']:8}")
    targets = []
    if "fbx C++" in peaks:
        for kind in ("x bin", "x txt"):
            if kind in peaks:
                targets.append((f"{kind} peak {peaks[kind] / peaks['fbx C++']:.2f}x fbx C++'s (goal <= 1.0x)",
                                peaks[kind] <= peaks["fbx C++"]))
    runs.print_targets(targets, indent="  ")
    return runs.exit_code(targets, args.check)


if __name__ == "__main__":
    runs.finish(main(runs.script_args()))
