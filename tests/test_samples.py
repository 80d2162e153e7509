"""The bundled sample: in sync with its generator, and read alike by Assimp and by our codec."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess

import numpy as np

import xfile_core


def _generator(repo_root):
    spec = importlib.util.spec_from_file_location("make_sample", repo_root / "samples" / "make_sample.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_committed_sample_matches_its_generator(repo_root, sample_x, tmp_path):
    assert _generator(repo_root).main([str(tmp_path)]) == 0
    assert (tmp_path / "sample.x").read_bytes() == sample_x.read_bytes()
    assert (tmp_path / "checker.bmp").read_bytes() == (sample_x.parent / "checker.bmp").read_bytes()


def test_sample_header_and_texture(sample_x):
    data = sample_x.read_bytes()
    assert data[:17] == b"xof 0303txt 0032\n"
    bmp = (sample_x.parent / "checker.bmp").read_bytes()
    assert bmp[:2] == b"BM" and int.from_bytes(bmp[2:6], "little") == len(bmp)


def test_codec_reads_the_sample(sample_x):
    scene = xfile_core.read_file(sample_x)
    assert scene.warnings == []
    frames = [(f.name, p.name if p else None) for f, p in scene.all_frames()]
    assert frames == [("Root", None), ("Cube", "Root")]
    (mesh,) = scene.all_meshes()
    assert mesh.name == "CubeMesh"
    assert mesh.positions.shape == (24, 3)
    np.testing.assert_array_equal(np.abs(mesh.positions), 1.0)
    assert mesh.faces.sizes.tolist() == [4] * 6
    assert mesh.normals.vectors.shape == (6, 3)
    assert mesh.uvs.shape == (24, 2)
    ml = mesh.material_list
    assert ml.per_face(6).tolist() == [1, 1, 1, 1, 0, 0]
    assert [(m.name, m.texture_filename) for m in ml.materials] == [("Red", None), ("Checker", "checker.bmp")]
    cube = scene.frames[0].children[0]
    np.testing.assert_allclose(cube.matrix[3], [0, 1, 0, 1])


def test_assimp_reads_the_sample(sample_x):
    assert shutil.which("assimp"), "assimp is missing: `make setup` installs assimp-utils"
    out = subprocess.run(["assimp", "info", str(sample_x)], capture_output=True, text=True, check=True).stdout
    assert re.search(r"^Vertices:\s+24$", out, re.MULTILINE)
    assert re.search(r"^Faces:\s+12$", out, re.MULTILINE)  # Assimp triangulates the 6 quads
    assert "'Red'" in out and "'Checker'" in out
    assert "'checker.bmp'" in out
