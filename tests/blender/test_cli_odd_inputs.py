# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert on inputs that are not plain model files: folders with link loops, one file under
many names, named pipes and devices, empty files. Each is settled before any Blender work."""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import bpy
import pytest

pytestmark = pytest.mark.needs_exporter


def run(addon, capsys, *argv) -> tuple[int, list[str], list[str]]:
    rc = addon.cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out.splitlines(), [ln for ln in out.err.splitlines() if not ln.startswith("progress")]


@pytest.fixture
def looped(sample_x, xdir) -> Path:
    """in/a.x, in/sub/b.x, two links back up (in/sub/up -> .., in/here -> .) and in/again.x -> a.x."""
    root = xdir / "in"
    (root / "sub").mkdir(parents=True)
    shutil.copy(sample_x, root / "a.x")
    shutil.copy(sample_x, root / "sub" / "b.x")
    os.symlink("..", root / "sub" / "up")
    os.symlink(".", root / "here")
    os.symlink("a.x", root / "again.x")
    return root


def test_a_glob_through_link_loops_gives_each_file_once(repo_root, looped, xdir):
    """Python's glob followed both loops until the path was too long (minutes, over a gigabyte,
    one file 41 times); in its own process, so that a regression fails on the timeout."""
    out = xdir / "out"
    proc = subprocess.run([sys.executable, str(repo_root / "scripts" / "x_convert.py"), "--out-dir", str(out),
                           f"{looped}/**/*.x"], capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("ok ") or ln.endswith(" converted")]
    assert lines == [f"ok {looped / 'a.x'} -> {out / 'a.x'}",
                                        f"ok {looped / 'sub' / 'b.x'} -> {out / 'b.x'}", "2 of 2 converted"]


def test_a_folder_walk_follows_links_but_gives_each_file_once(addon, capsys, looped, xdir):
    linked = xdir / "elsewhere"
    linked.mkdir()
    shutil.copy(looped / "a.x", linked / "c.x")
    os.symlink(linked, looped / "more")  # a linked folder outside the tree is walked too
    expand_inputs = importlib.import_module(addon.__name__ + ".cli.inputs").expand_inputs
    found, problems = expand_inputs([str(looped), str(looped / "again.x"), str(linked)], ".x")
    assert problems == []
    assert [p for p, _ in found] == [looped / "a.x", looped / "more" / "c.x", looped / "sub" / "b.x"]
    rc, out, _ = run(addon, capsys, "--out-dir", xdir / "out", looped)
    assert rc == 0 and out[-1] == "3 of 3 converted"
    assert sorted(p.relative_to(xdir / "out").as_posix() for p in (xdir / "out").rglob("*.x")) == \
        ["a.x", "more/c.x", "sub/b.x"]


@pytest.fixture
def pipes(xdir) -> list[Path]:
    """Named pipes model.x and models/piped.x; a writer opens each after 20 s, so that a reader
    that would block on them fails the test instead of hanging it."""
    (xdir / "models").mkdir()
    paths = [xdir / "model.x", xdir / "models" / "piped.x"]
    done = threading.Event()

    def unblock() -> None:
        if not done.wait(20):
            for path in paths:
                with open(path, "wb"):
                    pass

    for path in paths:
        os.mkfifo(path)
    t = threading.Thread(target=unblock, daemon=True)
    t.start()
    yield paths
    done.set()
    t.join()


def test_pipes_and_devices_are_not_regular_files(addon, capsys, pipes, xdir):
    pipe, folder = pipes[0], pipes[1].parent
    os.symlink(os.devnull, xdir / "null.x")
    os.symlink(pipe, folder / "same.x")  # the first pipe again, under another name: given once
    # --blender names a program that cannot be a worker: a worker started for any of them would
    # fail with "no worker process would start" instead.
    rc, out, err = run(addon, capsys, "--jobs", "2", "--blender", "/bin/false", "--to", ".glb",
                       pipe, xdir / "null.x", "/dev/zero", folder)
    assert rc == 1
    assert err == [f"FAILED {pipe}: not a regular file (a named pipe)",
                   f"FAILED {xdir / 'null.x'}: not a regular file (a character device)",
                   "FAILED /dev/zero: not a regular file (a character device)",
                   f"FAILED {pipes[1]}: not a regular file (a named pipe)"]
    assert out == ["0 of 4 converted (4 failed)"]
    # The operator says the same, and never opens it either.
    with pytest.raises(RuntimeError, match=r"model\.x: not a regular file \(a named pipe\)"):
        bpy.ops.import_scene.directx_x(filepath=str(pipe))


def test_empty_and_headerless_files_fail_before_any_blender_work(addon, capsys, clean_scene, xdir):
    """10,000 empty files to .glb took 72 s: Blender's home file was read for each one first."""
    files = []
    for i in range(300):
        files.append(xdir / f"empty{i:03}.x")
        files[-1].write_bytes(b"")
    (xdir / "text.x").write_text("not a model, only a line of text\n")
    (xdir / "empty.fbx").write_bytes(b"")
    sentinel = bpy.data.objects.new("Sentinel", None)
    clean_scene.collection.objects.link(sentinel)
    rc, out, err = run(addon, capsys, "--to", ".glb", "--out-dir", xdir / "out", *files, xdir / "text.x")
    assert rc == 1 and out == ["0 of 301 converted (301 failed)"]
    assert err[0] == f"FAILED {files[0]}: {files[0]}: byte 0x0: expected a 16-byte 'xof ' header, found 0 " \
                     "bytes"
    assert err[-1] == (f"FAILED {xdir / 'text.x'}: {xdir / 'text.x'}: byte 0x0: expected magic 'xof ', found "
                       "b'not ': not a DirectX .x file")
    rc, _, err = run(addon, capsys, "--to", ".x", "--out-dir", xdir / "out", xdir / "empty.fbx")
    assert err == [f"FAILED {xdir / 'empty.fbx'}: {xdir / 'empty.fbx'}: the file is empty"]
    # No home file was read (it would have emptied the scene), and nothing was written.
    assert bpy.context.scene.objects.get("Sentinel") is not None
    assert not (xdir / "out").exists() or not list((xdir / "out").iterdir())
