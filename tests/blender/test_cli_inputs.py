# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert as a new user runs it: inputs never replaced, existing outputs kept, folders, globs, lists."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

pytestmark = pytest.mark.needs_exporter


@pytest.fixture
def pair(sample_x, xdir) -> Path:
    """Two .x files in a scratch folder: ROOM.X (upper-case extension) and sub/cube.x."""
    shutil.copy(sample_x, xdir / "ROOM.X")
    (xdir / "sub").mkdir()
    shutil.copy(sample_x, xdir / "sub" / "cube.x")
    return xdir


def run(addon, capsys, *argv) -> tuple[int, list[str], list[str]]:
    rc = addon.cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out.splitlines(), out.err.splitlines()


def test_o_onto_its_own_input_is_refused(addon, pair, capsys):
    src = pair / "ROOM.X"
    before = src.read_bytes()
    rc, out, err = run(addon, capsys, "--format", "bin", "-o", src, src)
    assert rc == 1
    assert f"FAILED {src}: the output {src} would replace itself" in err
    assert out[-1] == "0 of 1 converted (1 failed)"
    assert src.read_bytes() == before


def test_upper_case_extension_gets_the_encoding_infix(addon, pair, capsys):
    src = pair / "ROOM.X"
    rc, out, _ = run(addon, capsys, "--format", "bzip", src)
    assert rc == 0
    assert out == [f"ok {src} -> {pair / 'ROOM.bzip.x'}", "1 of 1 converted"]
    assert (pair / "ROOM.bzip.x").read_bytes()[:16] == b"xof 0303bzip0032"


def test_no_snowballing_and_existing_outputs_are_kept(addon, pair, capsys):
    src = pair / "ROOM.X"
    run(addon, capsys, "--format", "bzip", src)
    first = pair / "ROOM.bzip.x"
    stamp = first.stat().st_mtime_ns
    # Again, on both the input and its output (a second `x_convert --format bzip *.x`):
    # nothing is replaced, nothing is named .bzip.bzip.x, and nothing failed.
    rc, out, err = run(addon, capsys, "--format", "bzip", src, first)
    assert rc == 0
    assert err[:2] == [f"skipped {src}: {first} exists (--overwrite replaces it)",
                       f"skipped {first}: its name already says bzip"]
    assert out[-1] == "0 of 2 converted (2 skipped)"
    assert first.stat().st_mtime_ns == stamp
    assert not list(pair.glob("*.bzip.bzip.x"))
    # With --overwrite, an output that is also an input is still never written over.
    rc, _, err = run(addon, capsys, "--format", "bzip", "--overwrite", src, first)
    assert rc == 1
    assert f"FAILED {src}: the output {first} would replace the input {first}" in err
    assert first.stat().st_mtime_ns == stamp
    # Only --overwrite replaces an existing output.
    rc, out, _ = run(addon, capsys, "--format", "bzip", "--overwrite", src)
    assert rc == 0 and out[-1] == "1 of 1 converted"
    # Another encoding of an output replaces the infix.
    rc, out, _ = run(addon, capsys, "--format", "txt", first)
    assert out[0] == f"ok {first} -> {pair / 'ROOM.txt.x'}"


def test_an_output_never_replaces_another_input(addon, pair, capsys, xdir):
    # cube.x -> cube.txt.x, where the user also passes a cube.txt.x as an input.
    shutil.copy(pair / "sub" / "cube.x", pair / "sub" / "cube.txt.x")
    before = (pair / "sub" / "cube.txt.x").read_bytes()
    rc, _, err = run(addon, capsys, "--overwrite", pair / "sub" / "cube.x", pair / "sub" / "cube.txt.x")
    assert rc == 1
    assert any("would replace the input" in line or "would replace itself" in line for line in err)
    assert (pair / "sub" / "cube.txt.x").read_bytes() == before


def test_folder_glob_and_list_inputs(addon, pair, capsys, xdir):
    out_dir = xdir / "out"
    # A folder is searched recursively; its sub-folders are kept below --out-dir.
    rc, out, _ = run(addon, capsys, "--format", "bin", "--out-dir", out_dir, pair)
    assert rc == 0
    assert sorted(p.relative_to(out_dir).as_posix() for p in out_dir.rglob("*.x")) == ["ROOM.x", "sub/cube.x"]
    assert out[-1] == "2 of 2 converted"
    # A quoted glob is expanded by x_convert itself (blender -c on Windows gets it unexpanded).
    rc, out, _ = run(addon, capsys, "--to", ".x", "--out-dir", xdir / "g", f"{pair}/s*/**/*.x")
    assert rc == 0 and out[-1] == "1 of 1 converted"
    assert (xdir / "g" / "cube.x").is_file()
    rc, _, err = run(addon, capsys, f"{pair}/*.nothing")
    assert rc == 1 and f"FAILED {pair}/*.nothing: no file matches" in err
    # @LIST: one path a line, blank lines and comments skipped.
    listing = xdir / "list.txt"
    listing.write_text(f"# two files\n{pair / 'ROOM.X'}\n\n{pair / 'sub' / 'cube.x'}\n")
    rc, out, _ = run(addon, capsys, "--format", "tzip", "--out-dir", xdir / "l", f"@{listing}")
    assert rc == 0 and out[-1] == "2 of 2 converted"
    assert (xdir / "l" / "ROOM.x").read_bytes()[:16] == b"xof 0303tzip0032"


def test_failures_go_to_stderr_and_ok_lines_to_stdout(addon, pair, capsys, xdir):
    bad = xdir / "bad.x"
    bad.write_bytes(b"xof 0303txt 0032\nMesh m { 3; 0.0;0.0;0.0;, 1.0")
    rc, out, err = run(addon, capsys, "--out-dir", xdir / "o", bad, pair / "ROOM.X")
    assert rc == 1
    assert out == [f"ok {pair / 'ROOM.X'} -> {xdir / 'o' / 'ROOM.x'}", "1 of 2 converted (1 failed)"]
    (failure,) = [line for line in err if line.startswith("FAILED")]
    assert failure.startswith(f"FAILED {bad}: ")
    assert "bad.x" in failure.split(": ", 1)[1]  # the codec's own located message


def test_path_mode_flags(addon, clean_scene, capsys, xdir):
    import bpy
    from test_export_common import cube_object, principled

    img = bpy.data.images.new("t", 2, 2)
    img.filepath_raw = str(xdir / "images" / "t.png")
    img.file_format = "PNG"
    (xdir / "images").mkdir()
    img.save()
    cube_object("Box").data.materials.append(principled("Painted", image=img))
    blend = xdir / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)

    def texture(path: Path) -> str:
        (mesh,) = addon.xfile_core.read_file(str(path)).all_meshes()
        return mesh.material_list.materials[0].texture_filename

    rc, _, _ = run(addon, capsys, "--out-dir", xdir / "strip", "--path-mode", "STRIP", blend)
    assert rc == 0 and texture(xdir / "strip" / "scene.x") == "t.png"
    assert not (xdir / "strip" / "t.png").exists()
    rc, _, _ = run(addon, capsys, "--out-dir", xdir / "rel", "--path-mode", "relative", blend)
    assert rc == 0 and texture(xdir / "rel" / "scene.x") == "../images/t.png"
    out = xdir / "copy"
    rc, _, _ = run(addon, capsys, "--out-dir", out, "--path-mode", "copy", blend)
    assert rc == 0 and texture(out / "scene.x") == "t.png"
    assert (out / "t.png").read_bytes() == (xdir / "images" / "t.png").read_bytes()


def test_many_warnings_of_one_file_are_cut_short(addon, capsys, corpus_dir, xdir):
    src = corpus_dir / "assimp/test/models/X/BCN_Epileptic.X"
    rc, _, err = run(addon, capsys, "--to", ".blend", "--out-dir", xdir, src)
    assert rc == 0
    lines = [line for line in err if line.startswith("warning ")]
    assert len(lines) == 3
    assert lines[2].startswith(f"warning {src}: ") and lines[2].endswith(
        " more warnings (--report or --verbose lists them all)")
    rc, _, err = run(addon, capsys, "--to", ".blend", "--out-dir", xdir, "--overwrite", "--verbose", src)
    assert len([line for line in err if line.startswith("warning ")]) > 3


def test_a_folder_run_twice_converts_neither_its_outputs_nor_its_out_dir(addon, pair, capsys):
    # --out-dir inside the input folder: the second run must not take the outputs as inputs.
    out_dir = pair / "out"
    rc, out, _ = run(addon, capsys, "--to", ".x", "--out-dir", out_dir, pair)
    assert rc == 0 and out[-1] == "2 of 2 converted"
    rc, out, _ = run(addon, capsys, "--to", ".x", "--out-dir", out_dir, pair)
    assert rc == 0 and out[-1] == "0 of 2 converted (2 skipped)"
    assert not (out_dir / "out").exists()
    # Beside the inputs: bzip, then txt of the same folder; NAME.bzip.x is not converted again.
    rc, out, _ = run(addon, capsys, "--format", "bzip", pair / "sub")
    assert rc == 0 and out[-1] == "1 of 1 converted"
    rc, out, err = run(addon, capsys, "--format", "txt", pair / "sub")
    assert rc == 0 and out[-1] == "1 of 2 converted (1 skipped)"
    sub = pair / "sub"
    assert [line for line in err if line.startswith("skipped")] == [
        f"skipped {sub / 'cube.bzip.x'}: {sub / 'cube.x'} gives the same output"]
    assert sorted(p.name for p in (pair / "sub").iterdir()) == ["cube.bzip.x", "cube.txt.x", "cube.x"]


def test_a_list_that_names_itself(addon, capsys, xdir):
    listing = xdir / "self.txt"
    listing.write_text(f"@{listing}\n")
    rc, _, err = run(addon, capsys, f"@{listing}")
    assert rc == 1 and f"FAILED @{listing}: the list names itself" in err
