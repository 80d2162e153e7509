# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert (cli.main) and the operators' error reporting, on real files."""

from __future__ import annotations

import importlib
import shutil
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

HEADER = {("txt", 32): b"xof 0303txt 0032", ("bin", 32): b"xof 0303bin 0032",
          ("tzip", 64): b"xof 0303tzip0064", ("bzip", 32): b"xof 0303bzip0032"}


@pytest.fixture
def sample_copy(sample_x, xdir) -> Path:
    """The bundled sample and its texture in a scratch directory."""
    for name in (sample_x.name, "checker.bmp"):
        shutil.copy(sample_x.parent / name, xdir / name)
    return xdir / sample_x.name


def _lines(capsys) -> list[str]:
    """x_convert's result lines: ok on stdout, FAILED on stderr (its summary line is left out)."""
    out = capsys.readouterr()
    return [line for line in (out.out + out.err).splitlines() if line.startswith(("ok ", "FAILED "))]


# --- no importer, exporter or writer needed --------------------------------------------------


def test_missing_file_fails_with_a_reason(addon, xdir, capsys):
    missing = xdir / "missing.x"
    assert addon.cli.main([str(missing)]) == 1
    assert _lines(capsys) == [f"FAILED {missing}: no such file"]


def test_every_input_gets_a_result_line(addon, xdir, capsys):
    missing, notes, model = xdir / "missing.x", xdir / "notes.txt", xdir / "model.obj"
    notes.write_text("not a model")
    model.write_text("v 0 0 0\n")
    assert addon.cli.main([str(missing), str(notes), str(model), "--to", ".fbx"]) == 1
    assert _lines(capsys) == [f"FAILED {missing}: no such file",
                              f"FAILED {notes}: one side must be .x, not .txt -> .fbx",
                              f"FAILED {model}: one side must be .x, not .obj -> .fbx"]


def test_two_inputs_never_share_an_output(addon, xdir, capsys):
    (xdir / "a").mkdir()
    first, second = xdir / "cube.obj", xdir / "a" / "cube.obj"
    assert addon.cli.main([str(first), str(second), "--out-dir", str(xdir / "o")]) == 1
    lines = _lines(capsys)
    assert lines[1] == f"FAILED {second}: {xdir / 'o' / 'cube.x'} is already the output of {first}"


def test_unsupported_extension(addon, sample_copy, capsys):
    assert addon.cli.main([str(sample_copy), "--to", ".stl"]) == 1
    assert _lines(capsys) == [f"FAILED {sample_copy}: unsupported extension .stl"]


@pytest.mark.parametrize("argv", [["--format", "zip", "a.x"], [], ["-o", "out.x", "a.x", "b.x"],
                                  ["--to", ".glb", "-o", "out.x", "a.x"]])
def test_usage_errors_return_2(addon, argv, capsys):
    assert addon.cli.main(argv) == 2
    assert "x_convert" in capsys.readouterr().err


def test_help_returns_0(addon, capsys):
    assert addon.cli.main(["--help"]) == 0
    assert "INPUTS" in capsys.readouterr().out


def test_output_naming(addon, tmp_path):
    out = importlib.import_module(addon.__name__ + ".cli.plan").output_path
    src = tmp_path / "cube.x"
    assert out(src, ".glb", None, "txt") == tmp_path / "cube.glb"
    assert out(src, "blend", tmp_path / "o", "txt") == tmp_path / "o" / "cube.blend"
    # Never overwrite the input: a .x beside it carries the encoding in its name.
    assert out(src, ".x", None, "bin") == tmp_path / "cube.bin.x"
    assert out(src, ".x", tmp_path / "o", "bin") == tmp_path / "o" / "cube.x"
    # The stem keeps its case; a .X input is a .x input too.
    assert out(tmp_path / "ROOM.X", ".x", None, "bzip") == tmp_path / "ROOM.bzip.x"
    assert out(tmp_path / "ROOM.X", ".glb", None, "bzip") == tmp_path / "ROOM.glb"
    # An encoding already in the name is replaced, never repeated.
    assert out(tmp_path / "Cube.bzip.x", ".x", None, "txt") == tmp_path / "Cube.txt.x"
    assert out(tmp_path / "Cube.BZIP.x", ".x", None, "bzip") == tmp_path / "Cube.bzip.x"
    assert out(tmp_path / "Cube.bzip.x", ".x", tmp_path / "o", "txt") == tmp_path / "o" / "Cube.x"
    assert out(tmp_path / "my.model.x", ".x", None, "bin") == tmp_path / "my.model.bin.x"
    # Below a folder argument, the sub-folders are kept under --out-dir.
    nested = tmp_path / "in" / "a" / "b.x"
    assert out(nested, ".glb", tmp_path / "o", "txt", tmp_path / "in") == tmp_path / "o" / "a" / "b.glb"


# --- .x -> .x: the codec's writer ------------------------------------------------------------


@pytest.mark.needs_exporter
@pytest.mark.parametrize(("fmt", "size"), list(HEADER))
def test_x_to_x_in_another_encoding(addon, write_tree, sample_copy, xdir, capsys, fmt, size):
    out_dir = xdir / "out"
    argv = [str(sample_copy), "--format", fmt, "--float", str(size), "--out-dir", str(out_dir)]
    assert addon.cli.main(argv) == 0
    dst = out_dir / "sample.x"
    assert _lines(capsys) == [f"ok {sample_copy} -> {dst}"]
    assert dst.read_bytes()[:16] == HEADER[fmt, size]
    core = addon.xfile_core
    a, b = core.read_file(str(sample_copy)).all_meshes()[0], core.read_file(str(dst)).all_meshes()[0]
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-6)
    np.testing.assert_array_equal(a.faces.indices, b.faces.indices)
    np.testing.assert_allclose(a.uvs, b.uvs, atol=1e-6)
    assert [m.texture_filename for m in b.material_list.materials] == [None, "checker.bmp", None]


# --- .x -> Blender formats: our importer -----------------------------------------------------


@pytest.mark.needs_importer
def test_x_to_blend_and_a_failure_does_not_stop_the_batch(addon, import_file, sample_copy, xdir, capsys):
    dst, missing = xdir / "sample.blend", xdir / "missing.x"
    assert addon.cli.main([str(missing), str(sample_copy), "--to", ".blend"]) == 1
    assert sorted(_lines(capsys)) == [f"FAILED {missing}: no such file", f"ok {sample_copy} -> {dst}"]
    with bpy.data.libraries.load(str(dst)) as (src, _):
        assert "Body" in src.meshes
        assert {"Cloth", "Skin", "Metal"} <= set(src.materials)


@pytest.mark.needs_importer
def test_x_to_obj_resets_the_scene_between_files(addon, import_file, sample_copy, xdir):
    second = xdir / "again.x"
    shutil.copy(sample_copy, second)
    assert addon.cli.main([str(sample_copy), str(second), "--to", ".obj", "--out-dir", str(xdir / "o")]) == 0
    for name in ("sample.obj", "again.obj"):
        assert "usemtl Skin" in (xdir / "o" / name).read_text()
    # The last file's scene is what is left: one import, not two.
    assert len([o for o in bpy.context.scene.objects if o.type == 'MESH']) == 1


@pytest.mark.needs_importer
def test_script_converts_x_to_glb(repo_root, import_file, sample_copy, xdir):
    """scripts/x_convert.py in its own process (bpy 4.2 crashes at exit after a glTF export otherwise)."""
    proc = subprocess.run([sys.executable, str(repo_root / "scripts" / "x_convert.py"), str(sample_copy),
                           "--to", ".glb", "--out-dir", str(xdir / "o")],
                          capture_output=True, text=True, check=False, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    dst = xdir / "o" / "sample.glb"
    assert f"ok {sample_copy} -> {dst}" in proc.stdout.splitlines()
    data = dst.read_bytes()
    assert data[:4] == b"glTF"
    assert b"Body" in data


@pytest.mark.needs_importer
def test_import_operator_reports_a_missing_file(addon, import_file, clean_scene, xdir):
    with pytest.raises(RuntimeError, match=r"missing\.x"):
        bpy.ops.import_scene.directx_x(filepath=str(xdir / "missing.x"))
    assert len(clean_scene.objects) == 0


@pytest.mark.needs_importer
def test_import_operator_reports_a_bad_file(addon, import_file, clean_scene, xdir):
    bad = xdir / "bad.x"
    bad.write_bytes(b"xof 0303txt 0032\nMesh m { 3; 0.0;0.0;0.0;, 1.0;0.0;0.0;, 0.0;1.0")
    with pytest.raises(RuntimeError, match=r"bad\.x"):
        bpy.ops.import_scene.directx_x(filepath=str(bad))
    assert len(clean_scene.objects) == 0


@pytest.mark.needs_importer
def test_import_operator_takes_several_files(addon, import_file, clean_scene, sample_copy, xdir):
    shutil.copy(sample_copy, xdir / "again.x")
    result = bpy.ops.import_scene.directx_x(
        directory=str(xdir), files=[{"name": "sample.x"}, {"name": "again.x"}])
    assert result == {'FINISHED'}
    assert len([o for o in clean_scene.objects if o.type == 'MESH']) == 2


# --- Blender formats -> .x: our exporter -----------------------------------------------------


@pytest.mark.needs_exporter
def test_obj_to_x(addon, export_file, clean_scene, xdir, capsys):
    bpy.ops.mesh.primitive_cube_add()
    obj = xdir / "cube.obj"
    bpy.ops.wm.obj_export(filepath=str(obj))
    capsys.readouterr()
    assert addon.cli.main([str(obj), "--format", "tzip"]) == 0
    dst = xdir / "cube.x"
    assert _lines(capsys) == [f"ok {obj} -> {dst}"]
    assert dst.read_bytes()[:16] == b"xof 0303tzip0032"
    meshes = addon.xfile_core.read_file(str(dst)).all_meshes()
    assert len(meshes) == 1
    assert len(meshes[0].faces) in (6, 12)
    np.testing.assert_allclose(np.abs(meshes[0].positions), 1.0, atol=1e-5)


@pytest.mark.needs_exporter
def test_export_operator_reports_an_unwritable_path(addon, export_file, clean_scene, xdir):
    bpy.ops.mesh.primitive_cube_add()
    blocker = xdir / "file"
    blocker.write_text("")
    with pytest.raises(RuntimeError):
        bpy.ops.export_scene.directx_x(filepath=str(blocker / "cube.x"))


@pytest.mark.needs_exporter
def test_blend_and_fbx_to_x(addon, export_file, clean_scene, xdir, capsys):
    bpy.ops.mesh.primitive_cube_add()
    bpy.ops.wm.save_as_mainfile(filepath=str(xdir / "scene.blend"), copy=True)
    bpy.ops.export_scene.fbx(filepath=str(xdir / "model.fbx"))
    capsys.readouterr()
    assert addon.cli.main([str(xdir / "scene.blend"), str(xdir / "model.fbx"), "--format", "bin"]) == 0
    assert _lines(capsys) == [f"ok {xdir / 'scene.blend'} -> {xdir / 'scene.x'}",
                              f"ok {xdir / 'model.fbx'} -> {xdir / 'model.x'}"]
    for name in ("scene.x", "model.x"):
        assert (xdir / name).read_bytes()[:16] == b"xof 0303bin 0032"
        assert len(addon.xfile_core.read_file(str(xdir / name)).all_meshes()) == 1
    # Opening a .blend keeps the preferences, so the extension is still there.
    assert hasattr(bpy.types, "IMPORT_SCENE_OT_directx_x")
