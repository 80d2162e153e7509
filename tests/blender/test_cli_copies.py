# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert's texture copies: named by the models, they never replace an output of the run nor
another file unless --overwrite; and .x -> .x honours --path-mode too."""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import bpy
import numpy as np
import pytest

pytestmark = pytest.mark.needs_exporter

RED, GREEN, BLUE = (1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0)


def run(addon, capsys, *argv) -> tuple[int, list[str], list[str]]:
    rc = addon.cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out.splitlines(), [ln for ln in out.err.splitlines() if not ln.startswith("progress")]


def png(path: Path, rgba) -> Path:
    """A 4x4 PNG of one colour at ``path``, whatever its extension."""
    path.parent.mkdir(parents=True, exist_ok=True)
    img = bpy.data.images.new("swatch", 4, 4)
    img.pixels.foreach_set(np.tile(np.asarray(rgba, np.float32), 16))
    img.filepath_raw = str(path.with_suffix(".png"))
    img.file_format = "PNG"
    img.save()
    bpy.data.images.remove(img)
    os.replace(path.with_suffix(".png"), path)
    return path


def textured_obj(folder: Path, name: str, texture: str) -> Path:
    """``name``.obj, a triangle whose material's colour map is ``texture`` (relative to ``folder``)."""
    (folder / f"{name}.mtl").write_text(f"newmtl Paint{name}\nKd 1 1 1\nmap_Kd {texture}\n")
    (folder / f"{name}.obj").write_text(f"mtllib {name}.mtl\no {name}\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                        f"vt 0 0\nvt 1 0\nvt 0 1\nusemtl Paint{name}\nf 1/1 2/2 3/3\n")
    return folder / f"{name}.obj"


def texture_names(addon, path: Path) -> list[str | None]:
    """The TextureFilename of each material of the file's one mesh."""
    (mesh,) = addon.xfile_core.read_file(str(path)).all_meshes()
    return [m.texture_filename for m in mesh.material_list.materials]


def texture_of(addon, path: Path) -> str:
    return texture_names(addon, path)[0]


def test_copies_never_replace_an_output_of_the_run(addon, capsys, xdir):
    src, out = xdir / "src", xdir / "out"
    tex = {"a": png(src / "tex" / "b.x", GREEN),  # named like b's output, which is not written yet
           "c": png(src / "tex" / "c.x", RED),  # named like its own model's output
           "d": png(src / "tex" / "a.x", BLUE)}  # named like a's output, written before
    models = [textured_obj(src, name, f"tex/{tex[name].name}") if name in tex else
              textured_obj(src, name, "tex/none.png") for name in "abcd"]
    rc, lines, err = run(addon, capsys, "--path-mode", "copy", "--out-dir", out, *models)
    assert lines[-1] == "4 of 4 converted" and rc == 0, err
    for name in "abcd":
        assert (out / f"{name}.x").read_bytes()[:4] == b"xof ", name
    assert texture_of(addon, out / "a.x") == "b_1.x"
    assert texture_of(addon, out / "c.x") == "c_1.x"
    assert texture_of(addon, out / "d.x") == "a_1.x"
    for copy, original in (("b_1.x", tex["a"]), ("c_1.x", tex["c"]), ("a_1.x", tex["d"])):
        assert (out / copy).read_bytes() == original.read_bytes(), copy
    assert f"warning {models[2]}: material 'Paintc': '{out / 'c.x'}' is another file or an output, and is " \
           f"kept; the image '{tex['c']}' is copied as 'c_1.x'" in err


def test_copies_replace_another_file_only_with_overwrite(addon, capsys, xdir):
    src, out = xdir / "src", xdir / "out"
    texture = png(src / "t.png", RED)
    model = textured_obj(src, "m", "t.png")
    out.mkdir()
    (out / "t.png").write_bytes(b"someone else's texture")
    old = time.time() - 3600
    os.utime(out / "t.png", (old, old))
    rc, _, err = run(addon, capsys, "--path-mode", "copy", "--out-dir", out, model)
    assert rc == 0
    assert texture_of(addon, out / "m.x") == "t_1.png"
    assert (out / "t.png").read_bytes() == b"someone else's texture"
    assert (out / "t_1.png").read_bytes() == texture.read_bytes()
    # --overwrite replaces outputs and older files, with a warning; never one this run wrote.
    rc, _, err = run(addon, capsys, "--path-mode", "copy", "--overwrite", "--out-dir", out, model)
    assert rc == 0
    assert texture_of(addon, out / "m.x") == "t.png"
    assert (out / "t.png").read_bytes() == texture.read_bytes()
    assert f"warning {model}: replaced the existing '{out / 't.png'}' with the image '{texture}'" in err


@pytest.fixture
def textured_x(sample_x, xdir) -> Path:
    """The bundled sample (naming checker.bmp) and its texture in xdir/in."""
    folder = xdir / "in"
    folder.mkdir()
    for name in (sample_x.name, "checker.bmp"):
        shutil.copy(sample_x.parent / name, folder / name)
    return folder / sample_x.name


@pytest.mark.parametrize(("flags", "written"), [
    ([], "checker.bmp"),  # auto: a re-encode keeps the file's own names
    (["--path-mode", "strip"], "checker.bmp"),
    (["--path-mode", "relative"], "../in/checker.bmp"),
    (["--path-mode", "absolute"], "{in}/checker.bmp"),
    (["--path-mode", "copy"], "checker.bmp"),
])
def test_x_to_x_honours_the_path_mode(addon, capsys, textured_x, xdir, flags, written):
    out = xdir / "out"
    rc, _, err = run(addon, capsys, "--format", "bin", "--out-dir", out, *flags, textured_x)
    assert rc == 0, err
    names = texture_names(addon, out / textured_x.name)
    assert names == [None, written.format(**{"in": textured_x.parent.as_posix()}), None]
    copied = (out / "checker.bmp").is_file()
    assert copied == ("copy" in flags)
    if copied:
        assert (out / "checker.bmp").read_bytes() == (textured_x.parent / "checker.bmp").read_bytes()


def test_x_to_x_keeps_a_texture_it_cannot_find(addon, capsys, textured_x, xdir):
    (textured_x.parent / "checker.bmp").unlink()
    out = xdir / "out"
    rc, _, err = run(addon, capsys, "--out-dir", out, "--path-mode", "copy", textured_x)
    assert rc == 0
    assert texture_names(addon, out / textured_x.name) == [None, "checker.bmp", None]
    (warning,) = [ln for ln in err if ln.startswith("warning")]
    assert warning.startswith(f"warning {textured_x}: texture 'checker.bmp' not found in ")
    assert not (out / "checker.bmp").exists()
