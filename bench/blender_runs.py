# SPDX-License-Identifier: GPL-3.0-or-later
"""What the Blender benchmarks share: timed runs, Blender's own importers and exporters, the tables.

Imported by bench_import.py, bench_skinned_import.py and bench_export.py before they import bpy:
importing this module isolates the user resources first (docs/development.md#module-mode) and puts
scripts/ (dev_extension) on sys.path.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import dev_extension

dev_extension.isolate_user_resources()

import bpy  # noqa: E402 (after isolate_user_resources, on purpose)

# isort: split
import addon_utils  # noqa: E402 (on sys.path only once bpy is imported)

# Blender's Python add-ons the benchmarks enable; disabled again before exit (4.2 crashes otherwise).
ADDONS = {"fbx": "io_scene_fbx", "gltf": "io_scene_gltf2"}


def script_args() -> list[str]:
    """The script's own arguments, also under ``blender -b --python SCRIPT -- ARGS``."""
    return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]


def arg_parser(doc: str, triangles: int | list[int], skip: str) -> argparse.ArgumentParser:
    """The options every benchmark takes: --triangles, --out, --check, --skip (``skip``: its names)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    if isinstance(triangles, list):
        ap.add_argument("--triangles", type=int, nargs="+", default=triangles)
    else:
        ap.add_argument("--triangles", type=int, default=triangles)
    ap.add_argument("--out", type=Path, default=None, help="folder for the files (default: a temp dir)")
    ap.add_argument("--check", action="store_true", help="exit 1 when a target is missed")
    ap.add_argument("--skip", default="", help=f"comma-separated: {skip}")
    return ap


def parse_args(ap: argparse.ArgumentParser, argv: list[str], prefix: str) -> argparse.Namespace:
    """Parse; ``skip`` becomes a set of names and ``out`` an existing folder (a new temp dir if not given)."""
    args = ap.parse_args(argv)
    args.skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    args.out = args.out or Path(tempfile.mkdtemp(prefix=prefix))
    args.out.mkdir(parents=True, exist_ok=True)
    return args


def empty_scene() -> None:
    """An empty file, and no orphans left for the next run to pay for."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.data.orphans_purge(do_recursive=True)


def best_of(fn: Callable[[], object], repeat: int = 1, *, empty: bool = True) -> float:
    """Seconds of the fastest of ``repeat`` runs (the machine is shared), each into an empty scene."""
    best = float("inf")
    for _ in range(max(1, repeat)):
        if empty:
            empty_scene()
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def has_operator(module: str, name: str) -> bool:
    """True when ``bpy.ops.<module>.<name>`` is registered.

    ``hasattr`` cannot tell: bpy.ops makes an attribute for any name. Looking the operator's
    RNA type up raises KeyError for one that does not exist (and ``bpy.types`` does not list
    C++ operators such as WM_OT_fbx_import either).
    """
    try:
        getattr(getattr(bpy.ops, module), name).get_rna_type()
    except (AttributeError, KeyError):
        return False
    return True


def has_cpp_fbx_importer() -> bool:
    """True where Blender has its C++ FBX importer ``wm.fbx_import`` (4.5 and later, not 4.2)."""
    return has_operator("wm", "fbx_import")


def enable_addon(kind: str) -> None:
    """Enable Blender's Python add-on for ``kind`` ("fbx" or "gltf") for this session only."""
    addon_utils.enable(ADDONS[kind], default_set=False)


@contextlib.contextmanager
def dev_extension_enabled() -> Iterator[dev_extension.DevExtension]:
    """This checkout enabled as an extension; on the way out it and the add-ons are disabled."""
    ext = dev_extension.enable()
    try:
        yield ext
    finally:
        # bpy 4.2 segfaults at exit while add-on operators are still registered
        # (docs/development.md#module-mode).
        for module in ADDONS.values():
            addon_utils.disable(module, default_set=False)
        dev_extension.disable(ext)


def finish(rc: int) -> None:
    """Exit with ``rc``, skipping the teardown where bpy 4.x crashes in it (after any glTF run)."""
    dev_extension.leave(rc)


# --- our importer and Blender's importers and exporters, one call each ------------------------


def import_x(importer, path: Path) -> None:
    """Our importer with its default options."""
    importer.import_file(bpy.context, str(path), importer.ImportOptions())


def import_obj(path: Path) -> None:
    bpy.ops.wm.obj_import(filepath=str(path))


def import_fbx_cpp(path: Path) -> None:
    bpy.ops.wm.fbx_import(filepath=str(path))


def import_fbx_py(path: Path) -> None:
    enable_addon("fbx")
    bpy.ops.import_scene.fbx(filepath=str(path))


def import_gltf(path: Path) -> None:
    enable_addon("gltf")
    bpy.ops.import_scene.gltf(filepath=str(path))


def export_obj(path: Path, **options) -> None:
    bpy.ops.wm.obj_export(filepath=str(path), **options)


def export_fbx(path: Path, **options) -> None:
    enable_addon("fbx")
    bpy.ops.export_scene.fbx(filepath=str(path), **options)


def export_gltf(path: Path, **options) -> None:
    enable_addon("gltf")
    bpy.ops.export_scene.gltf(filepath=str(path), export_format="GLB", **options)


def x_importers(importer, paths: dict[str, Path]) -> list[tuple[str, Callable[[], None]]]:
    """(row name, run) of our importer for the binary and the text file, as "x bin" and "x txt"."""
    return [(f"x {fmt}", lambda path=paths[fmt]: import_x(importer, path)) for fmt in ("bin", "txt")]


def blender_importers(files: dict[str, Path], skip: set[str]) -> list[tuple[str, Callable[[], None]]]:
    """(row name, run) for each of Blender's importers that exists here, is not skipped and has its file.

    ``files`` maps "obj", "fbx" and "gltf" to the file each importer reads; "fbxcpp" in
    ``skip`` leaves out the C++ FBX importer only, "fbx" the Python one.
    """
    rows: list[tuple[str, str, str, Callable[[Path], None]]] = [
        ("obj", "obj", "obj", import_obj),
        ("fbx C++", "fbxcpp", "fbx", import_fbx_cpp),
        ("fbx py", "fbx", "fbx", import_fbx_py),
        ("gltf", "gltf", "gltf", import_gltf),
    ]
    runs = []
    for name, key, kind, fn in rows:
        if key in skip or kind not in files or not files[kind].exists():
            continue
        if key == "fbxcpp" and not has_cpp_fbx_importer():
            continue
        runs.append((name, lambda fn=fn, path=files[kind]: fn(path)))
    return runs


def time_runs(runs: list[tuple[str, Callable[[], object]]], repeat: int,
              after: Callable[[str], None] | None = None, *, empty: bool = True) -> dict[str, float]:
    """{name: best seconds} for each run in order; ``after(name)`` sees the scene that run left."""
    times: dict[str, float] = {}
    for name, fn in runs:
        times[name] = best_of(fn, repeat, empty=empty)
        if after is not None:
            after(name)
    return times


# --- the printed tables ----------------------------------------------------------------------


def print_ratios(times: dict[str, float], base: str, *, kind: str, ratio_label: str, ratio_width: int,
                 indent: str = "", extra: tuple[str, dict[str, str]] | None = None) -> None:
    """One row per run: name, seconds and the ratio to ``base``; ``extra`` = (header, {name: cell})."""
    head = f"{indent}{kind:<8} {'seconds':>8} {ratio_label:>{ratio_width}}"
    if extra is not None:
        head += f" {extra[0]:>8}"
    print(head)
    for name, sec in times.items():
        row = f"{indent}{name:<8} {sec:8.3f} {sec / times[base]:{ratio_width}.2f}"
        if extra is not None:
            row += f" {extra[1][name]:>8}"
        print(row)


def print_targets(targets: list[tuple[str, bool]], indent: str = "") -> None:
    """``target LABEL: met`` or ``MISSED`` for each."""
    for label, ok in targets:
        print(f"{indent}target {label}: {'met' if ok else 'MISSED'}")


def exit_code(targets: list[tuple[str, bool]], check: bool) -> int:
    """1 under ``--check`` when a target is missed, else 0 (tiny test runs check nothing)."""
    return 1 if check and not all(ok for _, ok in targets) else 0
