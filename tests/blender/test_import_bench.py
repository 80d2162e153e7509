"""The import benchmark runs end to end on a tiny mesh (its timings are never asserted)."""

from __future__ import annotations

import re
import subprocess
import sys


def test_import_benchmark_runs_tiny(repo_root, tmp_path):
    # A subprocess: the benchmark enables the extension itself, as a user runs it.
    proc = subprocess.run(
        [sys.executable, str(repo_root / "bench" / "bench_import.py"), "--triangles", "2000",
         "--repeat", "1", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300, cwd=repo_root)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout
    # Every importer read the same 1936-triangle grid (generate.grid_dims(2000) = 44 x 22 quads).
    for name in ("x bin", "x txt", "obj", "fbx py", "gltf"):
        assert re.search(rf"^  {re.escape(name)}: \d+ verts, 1936 faces, custom normals True, 1 UV maps$",
                         out, re.M), (name, out)
    assert re.search(r"^  x bin +\d+\.\d{3} +\d+\.\d{2}$", out, re.M)
    assert "target 2000: x bin <= 0.8x obj:" in out
