# SPDX-License-Identifier: GPL-3.0-or-later
"""`python -m xfile_core` and the second reader every written file must satisfy: Assimp."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import needs
import numpy as np
import pytest
from xsamples import CORPUS, rich_scene

from xfile_core import VertexColors, read_file, write_file
from xfile_core.__main__ import main

TINY = CORPUS / "directx-sdk-legacy-samples/Media/Tiny/tiny.x"
CORRUPT = CORPUS / "assimp/test/models/X/OV_GetNextToken"


def test_info_lists_frames_meshes_materials_skin_and_animation(capsys):
    assert main(["info", str(TINY)]) == 0
    out = capsys.readouterr().out
    assert "frames: 48" in out
    assert "  (unnamed): 4432 vertices, 6841 faces, 4432 normals, uv, 1 materials, skin: 35 bones" in out
    assert "texture 'Tiny_skin.dds'" in out
    assert "  (unnamed): 47 animations, 2794 keys (matrix)" in out
    assert out.rstrip().endswith("warnings: 0")


def test_validate_exit_status(capsys):
    assert main(["validate", str(TINY)]) == 0
    assert main(["validate", str(CORRUPT)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "compressed block inflates to 2797 bytes" in err


def test_convert_keeps_the_tree(tmp_path, capsys):
    out = tmp_path / "tiny_bzip.x"
    assert main(["convert", str(TINY), str(out), "--format", "bzip", "--float", "64"]) == 0
    assert out.read_bytes()[:16] == b"xof 0303bzip0064"
    assert len(read_file(out).all_meshes()[0].faces) == 6841
    assert main(["convert", str(TINY), str(tmp_path / "missing" / "x.x")]) == 1
    assert "the folder" in capsys.readouterr().err


def test_runs_as_a_module():
    repo = Path(__file__).resolve().parents[2]
    result = subprocess.run(
        [sys.executable, "-m", "xfile_core", "validate", str(TINY)],
        capture_output=True,
        text=True,
        cwd=repo,
        check=False,
    )
    assert result.returncode == 0 and "OK" in result.stdout


ASSIMP = shutil.which("assimp")


def assimp_counts(path) -> dict[str, int]:
    result = subprocess.run([ASSIMP, "info", str(path), "-r"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout[-500:] + result.stderr[-500:]
    counts = {}
    for key in ("Meshes", "Faces", "Bones", "Materials", "Animations", "Nodes"):
        m = re.search(rf"^{key}:\s+(\d+)", result.stdout, re.M)
        counts[key.lower()] = int(m.group(1)) if m else None
    return counts


@pytest.mark.parametrize("fmt", ["txt", "bin", "tzip", "bzip"])
@pytest.mark.parametrize("size", [32, 64])
def test_assimp_reads_what_we_write(tmp_path, fmt, size):
    needs.assimp()
    path = tmp_path / f"rich_{fmt}{size}.x"
    scene = rich_scene()
    mesh = scene.frames[0].meshes[0]
    # Assimp refuses MeshVertexColors that do not list every vertex (valid .x: docs/format.md#meshes).
    mesh.vertex_colors = VertexColors(np.arange(5), np.tile([0.5, 0.25, 1.0, 1.0], (5, 1)))
    # Assimp cannot read a {Name} mesh reference inside a Frame: no instancing here
    # (docs/format.md#mesh-references-in-frames).
    scene.frames[0].children.pop()
    write_file(path, scene, fmt, size)
    counts = assimp_counts(path)
    # rich_scene: frames Root > Bone > Tip; one mesh (2 faces, 2 materials: one Assimp mesh each); bones
    # weights split across the two meshes (Bone in both, the empty Tip in none), one animation set.
    assert counts == {"meshes": 2, "faces": 2, "bones": 2, "materials": 2, "animations": 1, "nodes": 3}


@pytest.mark.parametrize("fmt", ["txt", "bin", "bzip"])
def test_assimp_reads_a_converted_corpus_file_with_the_same_counts(tmp_path, fmt):
    needs.assimp()
    original = assimp_counts(TINY)
    path = tmp_path / f"tiny_{fmt}.x"
    write_file(path, read_file(TINY), fmt, 32)
    assert assimp_counts(path) == original
