# SPDX-License-Identifier: GPL-3.0-or-later
"""Every bpy-free module imports, and the codec reads a file, with Blender's modules unimportable.

Which modules are Blender-side is said once, in pyproject.toml's ruff per-file-ignores (the
modules allowed to import bpy); every other module of the extension must load without it.
"""

from __future__ import annotations

import fnmatch
import re
import subprocess
import sys
import textwrap
import tomllib

BLOCKED = ("bpy", "mathutils", "bmesh", "bpy_extras", "addon_utils")
NOT_THE_EXTENSION = ("tests", "bench", "samples", "scripts", "build", "docs")

_SCRIPT = textwrap.dedent("""
    import importlib, importlib.abc, importlib.util, sys

    BLOCKED = {blocked!r}

    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.partition(".")[0] in BLOCKED:
                raise ImportError(f"blocked in this test: {{name}}")
            return None

    sys.meta_path.insert(0, Block())
    sys.path.insert(0, {root!r})
    {extra}
    spec = importlib.util.spec_from_file_location(
        "io_scene_x", {root!r} + "/__init__.py", submodule_search_locations=[{root!r}])
    package = importlib.util.module_from_spec(spec)
    sys.modules["io_scene_x"] = package
    spec.loader.exec_module(package)
    for name in {modules!r}:
        importlib.import_module("io_scene_x." + name)
    import xfile_core
    scene = xfile_core.read_file({sample!r})
    assert not any(m.partition(".")[0] in BLOCKED for m in sys.modules), sorted(sys.modules)
    print("meshes", len(scene.all_meshes()))
""")


def _expand(pattern: str) -> list[str]:
    """``importer/{a,b}.py`` -> ``importer/a.py``, ``importer/b.py`` (ruff's brace sets)."""
    m = re.search(r"\{([^}]*)\}", pattern)
    if not m:
        return [pattern]
    head, tail = pattern[: m.start()], pattern[m.end():]
    return [x for alt in m.group(1).split(",") for x in _expand(head + alt + tail)]


def blender_side(repo_root) -> list[str]:
    """The glob patterns pyproject.toml lets import bpy."""
    config = tomllib.loads((repo_root / "pyproject.toml").read_text())
    ignores = config["tool"]["ruff"]["lint"]["per-file-ignores"]
    return [p for pattern, rules in ignores.items() if "TID251" in rules for p in _expand(pattern)]


def bpy_free_modules(repo_root) -> list[str]:
    """Dotted names of every module of the extension that pyproject.toml does not list."""
    allowed = blender_side(repo_root)
    out = []
    for path in sorted(repo_root.rglob("*.py")):
        rel = path.relative_to(repo_root)
        if rel.parts[0] in NOT_THE_EXTENSION or "__pycache__" in rel.parts or len(rel.parts) == 1:
            continue
        if any(fnmatch.fnmatch(rel.as_posix(), p) for p in allowed) or rel.name == "__main__.py":
            continue
        parts = rel.with_suffix("").parts
        out.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return out


def _run(repo_root, sample_x, modules, extra: str = "") -> subprocess.CompletedProcess:
    code = _SCRIPT.format(blocked=BLOCKED, root=str(repo_root), sample=str(sample_x), modules=modules,
                          extra=extra)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)


def test_the_list_names_the_packages(repo_root):
    modules = bpy_free_modules(repo_root)
    for expected in ("xfile_core.parser", "common.axes", "common.timebase", "fpe.entity", "cli.plan",
                     "importer.geometry", "importer.skeleton", "exporter.targets"):
        assert expected in modules
    for blender in ("ui.operators", "importer.mesh", "blender.compat", "cli.workers"):
        assert blender not in modules


def test_bpy_free_modules_import_without_blender(repo_root, sample_x):
    proc = _run(repo_root, sample_x, bpy_free_modules(repo_root))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["meshes", "1"]


def test_the_block_works(repo_root, sample_x):
    """A blocked import fails in the same script, so the pass above means something."""
    proc = _run(repo_root, sample_x, ["common.axes"], extra="import mathutils")
    assert proc.returncode != 0
    assert "blocked in this test: mathutils" in proc.stderr
    proc = _run(repo_root, sample_x, ["ui.operators"])
    assert proc.returncode != 0 and "blocked in this test: bpy" in proc.stderr
