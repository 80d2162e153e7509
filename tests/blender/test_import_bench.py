# SPDX-License-Identifier: GPL-3.0-or-later
"""The import benchmark runs end to end on a tiny mesh (its timings are never asserted)."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys

import bpy
import pytest

# Blender's C++ FBX importer, wm.fbx_import, came with 4.5: 5.0 has it, 4.2 does not.
HAS_CPP_FBX = bpy.app.version >= (4, 5, 0)


def _blender_runs(repo_root):
    spec = importlib.util.spec_from_file_location("blender_runs", repo_root / "bench" / "blender_runs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_operator_detection_tells_missing_operators(repo_root):
    runs = _blender_runs(repo_root)
    assert runs.has_operator("wm", "obj_import")
    assert not runs.has_operator("wm", "no_such_importer")
    assert not runs.has_operator("no_such_module", "fbx_import")
    assert runs.has_cpp_fbx_importer() is HAS_CPP_FBX


def test_import_benchmark_runs_tiny(repo_root, tmp_path):
    # A subprocess: the benchmark enables the extension itself, as a user runs it.
    proc = subprocess.run(
        [sys.executable, str(repo_root / "bench" / "bench_import.py"), "--triangles", "2000",
         "--repeat", "1", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300, cwd=repo_root)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout
    # Every importer read the same 1936-triangle grid (generate.grid_dims(2000) = 44 x 22 quads).
    assert bool(re.search(r"^  fbx C\+\+ ", out, re.M)) is HAS_CPP_FBX, out
    for name in ("x bin", "x txt", "obj", "fbx py", "gltf") + (("fbx C++",) if HAS_CPP_FBX else ()):
        assert re.search(rf"^  {re.escape(name)}: \d+ verts, 1936 faces, custom normals True, 1 UV maps$",
                         out, re.M), (name, out)
    assert re.search(r"^  x bin +\d+\.\d{3} +\d+\.\d{2}$", out, re.M)
    assert "target 2000: x bin <= 0.8x obj:" in out
    others = "fbx C++, fbx py, gltf" if HAS_CPP_FBX else "fbx py, gltf"
    assert re.search(rf"^  target 2000: x bin faster than {re.escape(others)}: (met|MISSED)$", out, re.M), out


def _real_file_bench(repo_root, corpus_dir, name: str) -> str:
    """bench_real_import.py on one corpus file, once; its standard output."""
    proc = subprocess.run(
        [sys.executable, str(repo_root / "bench" / "bench_real_import.py"), "--corpus", str(corpus_dir),
         "--only", name, "--repeat", "1"],
        capture_output=True, text=True, timeout=300, cwd=repo_root)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def test_real_file_benchmark_runs_on_one_corpus_file(repo_root, corpus_dir):
    # The real-file comparison (bench_real_import.py) on one small corpus file: the table row,
    # the total and the goals print, and Blender's own output stays out of the table.
    out = _real_file_bench(repo_root, corpus_dir, "Sphere2.X")
    assert "CPU seconds (process_time)" in out
    fbx = r" +\d+\.\d{3}" if HAS_CPP_FBX else r" +n/a"
    assert re.search(rf"^Sphere2\.X +\d+ +\d+\.\d{{3}}{fbx} +\d+\.\d{{3}} ", out, re.M), out
    assert re.search(r"^total ", out, re.M), out
    assert re.search(r"^  target faster than glTF on [01] of 1 files.*: (met|MISSED)$", out, re.M), out
    assert bool(re.search(r"^  target total .* \(goal <= 1\.0x\): (met|MISSED)$", out, re.M)) is HAS_CPP_FBX
    assert "Primitives created" not in out and "FBX import of" not in out


@pytest.mark.skipif(not HAS_CPP_FBX, reason="the C++ FBX importer came with 4.5")
def test_real_file_benchmark_gives_fbx_every_animation_set(repo_root, corpus_dir):
    # Testwuson.X has three AnimationSets: the FBX the C++ importer reads holds all three (the
    # scene's animation alone would be the set that plays, a third of the keys).
    out = _real_file_bench(repo_root, corpus_dir, "Testwuson.X")
    assert "(Testwuson.X: 3 AnimationSets, 3 actions after the FBX import (every set as an AnimStack))" \
        in out, out
