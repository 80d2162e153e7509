# SPDX-License-Identifier: GPL-3.0-or-later
"""The main job: read each .x file, convert it to binary, import it, save a .blend, render a preview,
export it in every encoding and ask the independent readers whether they load the exports.

    python samples/main_job.py [--out DIR] [FILES...]                       (the PyPI bpy module)
    blender -b --python samples/main_job.py -- [--out DIR] [FILES...]       (a Blender binary)

Without FILES it runs on samples/sample.x. For each NAME.x it writes, beside the
input or in --out DIR: NAME.bin.x (the same file in binary encoding, read back
and compared), NAME.blend, NAME.png (a 256x256 Cycles CPU preview of the frame in
the middle of the playing animation) and NAME.export.{txt,bin,tzip,bzip}.x (the
imported scene exported again with the default options). Where the readers of
../shared/tools/clients are installed (and `assimp`), it prints one line per reader
saying which of those exports it loads. The extension is loaded from this checkout
as Blender loads an installed one.
Exit status: 0 when every file went through, 1 when any failed, 2 when the
importer is missing.
"""

from __future__ import annotations

import argparse
import importlib
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
CLIENTS = HERE.parent.parent / "shared" / "tools" / "clients"
ENCODINGS = ("txt", "bin", "tzip", "bzip")
sys.path.insert(0, str(HERE.parent / "scripts"))

import dev_extension

# Before the first `import bpy`: module-mode Blender must not touch the user's preferences.
dev_extension.isolate_user_resources()

import bpy


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="main_job", description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="*", type=Path, default=[HERE / "sample.x"], metavar="FILES")
    p.add_argument("--out", type=Path, help="directory for the outputs (default: beside each input)")
    p.add_argument("--no-render", action="store_true", help="skip the preview render")
    return p.parse_args(argv)


def summary(scene) -> str:
    """One line on a read model, like `python -m xfile_core info`."""
    meshes = scene.all_meshes()
    verts = sum(len(m.positions) for m in meshes)
    faces = sum(len(m.faces) for m in meshes)
    mats = {id(mat) for m in meshes if m.material_list for mat in m.material_list.materials}
    frames = sum(1 for _ in scene.all_frames())
    return (f"{frames} frames, {len(meshes)} meshes, {verts} vertices, {faces} faces, "
            f"{len(mats)} materials, {len(scene.animation_sets)} animation sets")


def codec_step(ext, src: Path, out_dir: Path) -> None:
    """Read the file with the codec, convert it to binary with x_convert, read that back and compare."""
    core = ext.module.xfile_core
    scene = core.read_file(str(src))
    print(f"  read     {src.name}: {summary(scene)}")
    for w in scene.warnings:
        print(f"  warning  {w}")
    dst = out_dir / f"{src.stem}.bin.x"
    if ext.module.cli.main([str(src), "--format", "bin", "-o", str(dst)]) != 0:
        raise RuntimeError(f"x_convert could not convert {src} to binary")
    back = summary(core.read_file(str(dst)))
    if back != summary(scene):
        raise RuntimeError(f"the binary copy reads differently: {back}")
    print(f"  binary   {dst.name}: {dst.stat().st_size} bytes, reads back the same")


def importer_available(ext) -> str | None:
    """None when importer.import_file exists, else why not."""
    try:
        mod = importlib.import_module(ext.package + ".importer")
    except ImportError as e:
        return f"the importer package cannot be imported ({e})"
    if not hasattr(mod, "import_file"):
        return "importer.import_file does not exist yet"
    return None


def blender_step(ext, src: Path, out_dir: Path, render: bool) -> None:
    """Import with the operator, save a .blend, render a preview, export every encoding."""
    bpy.ops.wm.read_homefile(use_empty=True)
    t = time.perf_counter()
    result = bpy.ops.import_scene.directx_x(filepath=str(src))
    if result != {'FINISHED'}:
        raise RuntimeError(f"import_scene.directx_x returned {result}")
    objs = bpy.context.scene.objects
    print(f"  import   {len(objs)} objects ({', '.join(sorted(o.type for o in objs))})"
          f" in {time.perf_counter() - t:.2f} s")
    sc = bpy.context.scene
    if any(o.animation_data and o.animation_data.action for o in objs):
        sc.frame_set((sc.frame_start + sc.frame_end) // 2)
        print(f"  frame    {sc.frame_current} of {sc.frame_start}..{sc.frame_end}")
    blend = out_dir / f"{src.stem}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    print(f"  saved    {blend}")
    if render:
        png = out_dir / f"{src.stem}.png"
        t = time.perf_counter()
        render_preview(ext, png)
        print(f"  rendered {png} in {time.perf_counter() - t:.2f} s")
    exports = export_step(src, out_dir)
    for line in reader_lines(exports):
        print(f"  readers  {line}")


def export_step(src: Path, out_dir: Path) -> dict[str, Path]:
    """Export the imported scene once per encoding with the operator's defaults otherwise."""
    out = {}
    for fmt in ENCODINGS:
        dst = out_dir / f"{src.stem}.export.{fmt}.x"
        result = bpy.ops.export_scene.directx_x(filepath=str(dst), format=fmt)
        if result != {'FINISHED'}:
            raise RuntimeError(f"export_scene.directx_x ({fmt}) returned {result}")
        out[fmt] = dst
    print(f"  exported {', '.join(p.name for p in out.values())}")
    return out


# What each probe needs built by ../shared/tools/clients/setup.sh, in <tempdir>/clients.
CLIENT_BUILDS = {"d3dx.py": "d3dx_probe.exe", "irr.py": "irr_probe", "panda.py": "venv-panda"}


def _client_verdicts(script: str, paths: list[Path]) -> dict[str, bool] | None:
    """Run one of the clients' probes over ``paths``; None when it is not installed.

    Acceptance is D3DX's ``ok`` (every stage loaded) and the others' ``clean`` (loaded with no
    loader warning), as the clients' README defines them.
    """
    built = Path(tempfile.gettempdir()) / "clients" / CLIENT_BUILDS[script]
    if not (CLIENTS / script).exists() or not built.exists():
        return None
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "out.json"
        subprocess.run(["python3", str(CLIENTS / script), *map(str, paths), "-q", "-o", str(report)],
                       capture_output=True, text=True, timeout=600, check=False)
        data = json.loads(report.read_text()) if report.exists() else {}
    records = data.get("files") or data.get("results") or []
    key = "ok" if script == "d3dx.py" else "clean"
    by_name = {Path(r.get("path") or r.get("file") or "").name: bool(r.get(key)) for r in records}
    return {p.name: by_name.get(p.name, False) for p in paths}


def _assimp_verdicts(paths: list[Path]) -> dict[str, bool] | None:
    if shutil.which("assimp") is None:
        return None
    return {p.name: subprocess.run(["assimp", "info", str(p)], capture_output=True, timeout=120,
                                   check=False).returncode == 0 for p in paths}


def reader_lines(exports: dict[str, Path]) -> list[str]:
    """One line per installed reader: which encodings of the export it loads (what each reads)."""
    readers = [("D3DX (Wine)", "d3dx.py", ENCODINGS), ("Irrlicht 1.8", "irr.py", ("txt", "bin")),
               ("Panda3D 1.10", "panda.py", ("txt",)), ("Assimp", None, ENCODINGS)]
    lines = []
    for label, script, reads in readers:
        paths = [exports[f] for f in reads]
        verdicts = _assimp_verdicts(paths) if script is None else _client_verdicts(script, paths)
        if verdicts is None:
            lines.append(f"{label:13} not installed")
            continue
        cells = [f"{f} {'ok' if verdicts.get(exports[f].name) else 'REJECTED'}" for f in reads]
        lines.append(f"{label:13} " + "  ".join(cells))
    return lines


def render_preview(ext, png: Path, size: int = 256) -> None:
    """A small Cycles CPU render of every mesh, framed as the asset library frames its previews
    (the extension's blender/preview.py), on the world's grey."""
    preview = importlib.import_module(ext.package + ".blender.preview")
    sc = bpy.context.scene
    preview.render_png(sc, list(sc.objects), png, size, samples=16, transparent=False)


def run_file(ext, src: Path, out_dir: Path, render: bool) -> list[str]:
    """Both steps on one file; the Blender step runs even when the codec step failed. Returns errors."""
    errors = []
    steps = [("codec", lambda: codec_step(ext, src, out_dir)),
             ("blender", lambda: blender_step(ext, src, out_dir, render))]
    for name, step in steps:
        try:
            step()
        except (RuntimeError, OSError, ext.module.xfile_core.XFileError) as e:
            errors.append(f"{name} step: {e}")
            print(f"  error    {name} step: {e}")
    return errors


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    ext = dev_extension.enable()
    try:
        missing = importer_available(ext)
        if missing:
            print(f"main_job: cannot import into Blender: {missing}", file=sys.stderr)
            for src in args.files:
                codec_step(ext, src, args.out or src.resolve().parent)
            return 2
        failed = []
        for src in args.files:
            out_dir = args.out or src.resolve().parent
            out_dir.mkdir(parents=True, exist_ok=True)
            print(f"{src}:")
            if run_file(ext, src, out_dir, render=not args.no_render):
                failed.append(src)
        for src in failed:
            print(f"FAILED {src}")
        print(f"main_job: {len(args.files) - len(failed)} of {len(args.files)} files went through")
        return 1 if failed else 0
    finally:
        # bpy 4.2 segfaults at exit while the extension's operators are registered.
        dev_extension.disable(ext)


if __name__ == "__main__":
    dev_extension.leave(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]))
