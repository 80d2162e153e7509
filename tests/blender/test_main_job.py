# SPDX-License-Identifier: GPL-3.0-or-later
"""samples/main_job.py, the job `make demo` runs, in its own process as a user runs it."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from xfile_core import FaceList, Frame, Material, MaterialList, Mesh, Scene, write_file


def drawn_fraction(png: Path) -> float:
    """The share of pixels that differ from the corner pixel (the world's background)."""
    img = bpy.data.images.load(str(png))
    try:
        px = np.empty(img.size[0] * img.size[1] * 4, np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    rgb = px.reshape(-1, 4)[:, :3]
    return float(np.mean(np.abs(rgb - rgb[0]).max(axis=1) > 0.05))


def write_cube(path: Path, size: float, center: tuple[float, float, float]) -> None:
    """A closed cube of edge ``size`` around ``center`` (file units), one orange material."""
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    quads = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    mat = Material(name="Orange", face_color=np.array([1.0, 0.5, 0.1, 1.0]))
    mesh = Mesh(name="Box", positions=corners * size + np.array(center), faces=FaceList.triangles(tris),
                material_list=MaterialList(1, np.zeros(len(tris), np.int64), [mat]))
    write_file(path, Scene(frames=[Frame(name="Box", matrix=np.eye(4), meshes=[mesh])]), "txt", 32)


@pytest.mark.slow
@pytest.mark.needs_importer
def test_main_job_writes_binary_blend_and_preview(repo_root, import_file, sample_x, xdir):
    proc = subprocess.run([sys.executable, str(repo_root / "samples" / "main_job.py"), "--out", str(xdir),
                           str(sample_x)], capture_output=True, text=True, check=False, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "main_job: 1 of 1 files went through" in proc.stdout
    assert (xdir / "sample.bin.x").read_bytes()[:16] == b"xof 0303bin 0032"
    with bpy.data.libraries.load(str(xdir / "sample.blend")) as (blend, _):
        assert blend.meshes == ["Body"]
        assert sorted(blend.materials) == ["Cloth", "Metal", "Skin"]
        # Bob moves the Hips frame (an empty) and the Head bone: one action per ID before 4.4's
        # slotted actions ("Bob|Spine" for the armature), one shared action from 4.4 on.
        assert {a.split("|")[0] for a in blend.actions} == {"Bob", "Wave"}
    # The preview shows the middle of the playing animation (Wave: 0 to 2 s at 24 fps).
    assert "  frame    24 of 0..48" in proc.stdout
    for fmt in ("txt", "bin", "tzip", "bzip"):
        assert (xdir / f"sample.export.{fmt}.x").read_bytes()[8:12] == fmt.ljust(4).encode()
    # One line per reader; every installed reader loads every encoding it reads.
    readers = [line for line in proc.stdout.splitlines() if line.startswith("  readers  ")]
    assert [line.split()[1] for line in readers] == ["D3DX", "Irrlicht", "Panda3D", "Assimp"]
    assert not any("REJECTED" in line for line in readers), "\n".join(readers)
    png = (xdir / "sample.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", png[16:24]) == (256, 256)
    # The character shows: a good part of the frame is not the background (about 7.5% is the
    # character, posed mid-wave; an empty render is 0).
    assert drawn_fraction(xdir / "sample.png") > 0.05


@pytest.mark.slow
@pytest.mark.needs_importer
def test_preview_camera_clips_around_models_far_larger_and_smaller_than_its_defaults(repo_root, xdir):
    # The camera's default clip range (0.1 to 100) would show nothing of either cube.
    write_cube(xdir / "huge.x", 2000.0, (5000.0, 300.0, -800.0))
    write_cube(xdir / "speck.x", 0.004, (0.0, 0.01, 0.0))
    proc = subprocess.run([sys.executable, str(repo_root / "samples" / "main_job.py"), "--out", str(xdir),
                           str(xdir / "huge.x"), str(xdir / "speck.x")],
                          capture_output=True, text=True, check=False, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for name in ("huge", "speck"):
        assert drawn_fraction(xdir / f"{name}.png") > 0.1, name


def test_main_job_fails_on_a_missing_file(repo_root, xdir):
    proc = subprocess.run([sys.executable, str(repo_root / "samples" / "main_job.py"), "--out", str(xdir),
                           "--no-render", str(xdir / "missing.x")],
                          capture_output=True, text=True, check=False, timeout=600)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "FAILED" in proc.stdout


@pytest.mark.slow
@pytest.mark.needs_importer
def test_the_demo_ends_with_a_small_asset_library_and_its_sheet(repo_root, xdir):
    demo = repo_root / "samples" / "library_demo.py"
    proc = subprocess.run([sys.executable, str(demo), "--out", str(xdir)], capture_output=True, text=True,
                          check=False, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "5 of 5 converted" in proc.stdout
    library = xdir / "library"
    assert sorted(p.relative_to(library).as_posix() for p in library.rglob("*.blend")) == [
        "characters/sample.blend", "characters/sample_waving.blend", "variants/sample_bzip.blend",
        "variants/sample_painted.blend", "variants/sample_still.blend"]
    sheet = (library / "index.png").read_bytes()
    assert sheet[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", sheet[16:24]) == (800, 592)
    still = library / "variants" / "sample_still.blend"
    with bpy.data.libraries.load(str(still), assets_only=True) as (src, _):
        assert src.collections == ["sample_still"]
