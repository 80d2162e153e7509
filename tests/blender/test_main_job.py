"""samples/main_job.py, the job `make demo` runs, in its own process as a user runs it."""

from __future__ import annotations

import struct
import subprocess
import sys

import bpy
import pytest


@pytest.mark.slow
@pytest.mark.needs_importer
def test_main_job_writes_binary_blend_and_preview(repo_root, import_file, sample_x, xdir):
    proc = subprocess.run([sys.executable, str(repo_root / "samples" / "main_job.py"), "--out", str(xdir),
                           str(sample_x)], capture_output=True, text=True, check=False, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "main_job: 1 of 1 files went through" in proc.stdout
    assert (xdir / "sample.bin.x").read_bytes()[:16] == b"xof 0303bin 0032"
    with bpy.data.libraries.load(str(xdir / "sample.blend")) as (blend, _):
        assert blend.meshes == ["CubeMesh"]
        assert sorted(blend.materials) == ["Checker", "Red"]
    png = (xdir / "sample.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", png[16:24]) == (256, 256)


def test_main_job_fails_on_a_missing_file(repo_root, xdir):
    proc = subprocess.run([sys.executable, str(repo_root / "samples" / "main_job.py"), "--out", str(xdir),
                           "--no-render", str(xdir / "missing.x")],
                          capture_output=True, text=True, check=False, timeout=600)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "FAILED" in proc.stdout
