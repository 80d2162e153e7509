# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert never destroys an output: a write that fails half way (file size limit, full disk)
keeps every old file, legal 255-byte names work, and files written beside an output (copied
images, a glTF's .bin) never replace another output or input of the run, nor another file
unless --overwrite."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

pytestmark = pytest.mark.needs_exporter

FORMATS = (".x", ".glb", ".gltf", ".fbx", ".obj", ".blend")
DRIVER = Path(__file__).with_name("limited_x_convert.py")


def grid_x(addon, path: Path, n: int = 60) -> Path:
    """A text .x file of one n x n quad grid: its outputs are over 40 KB (their companions aside)."""
    x = addon.xfile_core
    xs, ys = np.meshgrid(np.arange(n + 1, dtype=np.float64), np.arange(n + 1, dtype=np.float64))
    pos = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    i = np.arange(n)[None, :] + (n + 1) * np.arange(n)[:, None]
    quads = np.stack([i, i + 1, i + n + 2, i + n + 1], axis=-1).reshape(-1, 4)
    mesh = x.Mesh(name="Grid", positions=pos, faces=x.FaceList(np.full(len(quads), 4), quads.ravel()))
    x.write_file(str(path), x.Scene(frames=[x.Frame("Grid", None, meshes=[mesh])]))
    return path


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file in ``folder`` by name, with its bytes (temporary files would show up too)."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def run(addon, capsys, *argv) -> tuple[int, list[str]]:
    rc = addon.cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    lines = (out.out + out.err).splitlines()
    return rc, [ln for ln in lines if ln.startswith(("ok ", "FAILED ", "warning "))]


def limited(limit: int | str, *runs: list) -> subprocess.CompletedProcess:
    """limited_x_convert.py in its own process: x_convert runs with writes failing past ``limit``."""
    argv = [str(limit)]
    for k, r in enumerate(runs):
        argv += (["::"] if k else []) + [str(a) for a in r]
    return subprocess.run([sys.executable, str(DRIVER), *argv], capture_output=True, text=True, timeout=600,
                          check=False)


@pytest.fixture
def outputs(addon, capsys, xdir) -> tuple[Path, Path, dict[str, bytes]]:
    """(source grid.x, out/ holding a good output of it in every format, out/'s files)."""
    src = grid_x(addon, xdir / "grid.x")
    out = xdir / "out"
    for ext in FORMATS:
        rc, lines = run(addon, capsys, "--to", ext, "--out-dir", out, src)
        assert rc == 0, lines
    files = snapshot(out)
    assert sorted(files) == ["grid.bin", "grid.blend", "grid.fbx", "grid.glb", "grid.gltf", "grid.mtl",
                             "grid.obj", "grid.x"]
    assert all(len(data) > 40_000 for name, data in files.items() if name not in ("grid.mtl", "grid.gltf"))
    return src, out, files


def test_writes_that_fail_half_way_keep_every_old_output(outputs):
    """The file size limit makes every format's writer fail mid-file, as a full disk does; Blender's
    OBJ exporter does not even notice (it used to leave a cut .obj, an empty .mtl and say ok)."""
    src, out, before = outputs
    proc = limited(32_768, *[["--to", ext, "--out-dir", out, "--overwrite", src] for ext in FORMATS])
    assert [ln for ln in proc.stdout.splitlines() if ln.startswith("rc ")] == ["rc 1"] * len(FORMATS), \
        proc.stdout + proc.stderr
    failed = [ln for ln in proc.stderr.splitlines() if ln.startswith("FAILED ")]
    assert len(failed) == len(FORMATS)
    assert failed[0] == f"FAILED {src}: {out / 'grid.x'}: cannot write the file: File too large"
    assert "the output reached the file size limit (32768 bytes, ulimit -f)" in failed[4]  # .obj
    assert "[Errno 27] File too large" in failed[1] and "Traceback" not in failed[1]  # glTF's own error
    assert snapshot(out) == before  # every old file as it was, no temporary file left


def on_small_disk(disk: Path, script: str) -> subprocess.CompletedProcess | None:
    """Run the shell ``script`` with ``disk`` a 400 KB tmpfs of its own (a user and mount
    namespace: no root needed where the system allows those); None where it does not."""
    disk.mkdir()
    if shutil.which("unshare") is None:
        return None
    mount = f"mount -t tmpfs -o size=400k none '{disk}'"
    if subprocess.run(["unshare", "-rm", "sh", "-c", mount], capture_output=True, check=False).returncode:
        return None
    return subprocess.run(["unshare", "-rm", "sh", "-c", f"{mount} && {script}"], capture_output=True,
                          text=True, timeout=600, check=False)


def test_a_full_disk_keeps_the_old_outputs(outputs, xdir):
    """A real full disk: the old .obj and .glb on a 400 KB disk with no room for new ones."""
    src, out, files = outputs
    disk, after = xdir / "disk", xdir / "after"
    names = ("grid.obj", "grid.mtl", "grid.glb")
    convert = " :: ".join(f"--to {ext} --out-dir '{disk}' --overwrite '{src}'" for ext in (".obj", ".glb"))
    proc = on_small_disk(disk, " && ".join([
        "cp " + " ".join(f"'{out / n}'" for n in names) + f" '{disk}'",
        f"'{sys.executable}' '{DRIVER}' none {convert}",
        f"cp -a '{disk}' '{after}'"]))
    if proc is None:
        pytest.skip("no user namespace for a small tmpfs here (the file size limit test covers every format)")
    assert [ln for ln in proc.stdout.splitlines() if ln.startswith("rc ")] == ["rc 1", "rc 1"], \
        proc.stdout + proc.stderr
    failed = [ln for ln in proc.stderr.splitlines() if ln.startswith("FAILED ")]
    assert failed == [f"FAILED {src}: the disk holding {disk} is full",
                      f"FAILED {src}: Blender's exporter or importer failed: OSError: [Errno 28] No space "
                      "left on device"]
    assert snapshot(after) == {n: files[n] for n in names}


@pytest.mark.parametrize("length", [242, 255])
def test_output_names_of_up_to_255_bytes(addon, capsys, xdir, length):
    src = grid_x(addon, xdir / "grid.x", n=4)
    out = xdir / "long"
    out.mkdir()
    for ext in FORMATS:
        name = "n" * (length - len(ext)) + ext
        rc, lines = run(addon, capsys, "-o", out / name, src)
        assert rc == 0, lines
        assert (out / name).stat().st_size > 0
    stem = "n" * (length - len(".gltf"))
    assert (out / (stem + ".bin")).is_file()  # the glTF's buffer, named after it
    assert (out / ("n" * (length - 4) + ".mtl")).is_file()
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]
    assert (out / ("n" * (length - 4) + ".glb")).read_bytes()[:4] == b"glTF"


def test_companions_never_replace_another_file(addon, capsys, sample_x, xdir):
    """A glTF's images and an OBJ's .mtl, named by Blender's exporters, go beside another file of
    the same name under a free name, and the output names that one."""
    import json

    for name in (sample_x.name, "checker.bmp"):
        shutil.copy(sample_x.parent / name, xdir / name)
    # The image's name is the glTF exporter's choice (checker.png; 5.3 keeps checker.bmp.png).
    assert run(addon, capsys, "--to", ".gltf", "--out-dir", xdir / "probe", xdir / "sample.x")[0] == 0
    (image,) = [im["uri"] for im in json.loads((xdir / "probe" / "sample.gltf").read_text())["images"]]
    stem, ext = os.path.splitext(image)
    out = xdir / "out"
    out.mkdir()
    for name in (image, "sample.mtl"):
        (out / name).write_bytes(b"someone else's file")
    rc, lines = run(addon, capsys, "--to", ".gltf", "--out-dir", out, xdir / "sample.x")
    assert rc == 0, lines
    rc, lines = run(addon, capsys, "--to", ".obj", "--out-dir", out, xdir / "sample.x")
    assert rc == 0, lines
    assert (out / image).read_bytes() == b"someone else's file"
    assert (out / "sample.mtl").read_bytes() == b"someone else's file"
    doc = json.loads((out / "sample.gltf").read_text())
    assert [im["uri"] for im in doc["images"]] == [f"{stem}_1{ext}"]
    assert (out / f"{stem}_1{ext}").read_bytes() == (xdir / "probe" / image).read_bytes()
    assert [b["uri"] for b in doc["buffers"]] == ["sample.bin"]
    assert "mtllib sample_1.mtl\n" in (out / "sample.obj").read_text()
    assert "newmtl Skin" in (out / "sample_1.mtl").read_text()
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]
    # The glTF loads back with its image.
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=str(out / "sample.gltf"))
    assert any(img.size[0] > 0 for img in bpy.data.images)


@pytest.mark.parametrize(("where", "says"), [
    ("/proc/nope", "--out-dir /proc/nope: cannot be made ("),
    ("FILE/sub", "--out-dir FILE/sub: cannot be made (Not a directory)"),
    ("FILE", "--out-dir FILE is a file, not a folder"),
])
def test_an_out_dir_that_cannot_be_made_stops_at_once(addon, capsys, xdir, where, says):
    src = grid_x(addon, xdir / "grid.x", n=2)
    afile = xdir / "afile"
    afile.write_text("not a folder")
    before = snapshot(xdir)
    out_dir = where.replace("FILE", str(afile))
    rc = addon.cli.main([str(src), "--to", ".blend", "--out-dir", out_dir])
    out = capsys.readouterr()
    assert rc == 2
    (line,) = out.err.splitlines()
    assert line.startswith(f"x_convert: {says.replace('FILE', str(afile))}")
    assert out.out == ""
    assert snapshot(xdir) == before  # nothing converted, nothing made


@pytest.mark.parametrize(("report", "says"), [
    ("/proc/nope/r.json", "--report /proc/nope/r.json: its folder: cannot be made ("),
    ("DIR", "--report DIR is a folder, not a file"),
])
def test_a_report_that_cannot_be_written_stops_before_any_conversion(addon, capsys, xdir, report, says):
    src = grid_x(addon, xdir / "grid.x", n=2)
    before = snapshot(xdir)
    report = report.replace("DIR", str(xdir))
    rc = addon.cli.main([str(src), "--to", ".blend", "--report", report])
    err = capsys.readouterr().err
    assert rc == 2
    (line,) = err.splitlines()
    assert line.startswith(f"x_convert: {says.replace('DIR', str(xdir))}")
    assert snapshot(xdir) == before
