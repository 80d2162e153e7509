# SPDX-License-Identifier: GPL-3.0-or-later
"""Ctrl-C during x_convert, for real (a SIGINT): the batch stops at once, says
``interrupted after N of M``, leaves no partial output, exits 130, and the same command resumes.

In this process the SIGINT comes inside Blender's FBX exporter (an operator, which turns the
KeyboardInterrupt into a printed traceback and a RuntimeError) or inside our importer; with
``--jobs 2`` x_convert runs in its own process group, which gets the SIGINT as a terminal's
Ctrl-C gives it."""

from __future__ import annotations

import argparse
import importlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.needs_exporter


def inputs(sample_x: Path, folder: Path, n: int) -> Path:
    folder.mkdir(parents=True)
    for i in range(n):
        shutil.copy(sample_x, folder / f"m{i}.x")
    return folder


def interrupting(fn, on_call: int):
    """``fn`` that sends this process a SIGINT on its ``on_call``-th call, as Ctrl-C would."""
    calls = {"n": 0}

    def wrapped(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == on_call:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the KeyboardInterrupt is raised here, inside the call
        return fn(*args, **kwargs)

    return wrapped


def started_until_ok(cmd: list[str], env: dict | None = None) -> tuple[subprocess.Popen, str]:
    """``cmd`` started in a process group of its own, and its first ``ok`` line once printed.

    Its output is read as unbuffered bytes: a text stream's readline reads ahead, and what it
    holds then never reaches communicate() (which reads the pipe itself), losing an ``ok`` line
    that came with the first. A raw stream's readline takes the bytes of one line only."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=0,
                            start_new_session=True, env=env)
    first = ""
    while not first.startswith("ok "):  # Blender may print its own start-up lines first
        line = proc.stdout.readline()
        assert line, proc.stderr.read().decode(errors="replace")
        first = line.decode(errors="replace")
    return proc, first


def rest_of(proc: subprocess.Popen) -> tuple[str, str]:
    """The rest of ``proc``'s standard output and its standard error, once it has ended."""
    out, err = proc.communicate(timeout=300)
    return out.decode(errors="replace"), err.decode(errors="replace")


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".xtmp"))


@pytest.mark.parametrize("where", ["fbx operator", "our importer"])
def test_ctrl_c_stops_the_batch_and_the_next_run_resumes(addon, sample_x, xdir, capfd, monkeypatch, where):
    src = inputs(sample_x, xdir / "in", 4)
    out = xdir / "out"
    if where == "fbx operator":
        import io_scene_fbx.export_fbx_bin as fbx

        monkeypatch.setattr(fbx, "save", interrupting(fbx.save, 2))
    else:
        monkeypatch.setattr(addon.importer, "import_file", interrupting(addon.importer.import_file, 2))
    capfd.readouterr()
    rc = addon.cli.main(["--to", ".fbx", "--out-dir", str(out), str(src)])
    got = capfd.readouterr()
    assert rc == 130
    assert got.err.strip().splitlines()[-1] == "interrupted after 1 of 4"
    assert "Traceback" not in got.err and "FAILED" not in got.err
    assert sorted(p.name for p in out.iterdir()) == ["m0.fbx"]  # nothing half-written
    monkeypatch.undo()
    rc = addon.cli.main(["--to", ".fbx", "--out-dir", str(out), str(src)])
    assert rc == 0
    assert capfd.readouterr().out.strip().splitlines()[-1] == "3 of 4 converted (1 skipped)"
    assert sorted(p.name for p in out.iterdir()) == [f"m{i}.fbx" for i in range(4)]


def test_ctrl_c_with_two_workers(repo_root, sample_x, xdir):
    """The terminal's Ctrl-C goes to x_convert's process group; the workers, in sessions of
    their own, are stopped by x_convert, which removes what they were writing."""
    src = inputs(sample_x, xdir / "in", 6)
    out = xdir / "out"
    report = xdir / "report.json"
    cmd = [sys.executable, str(repo_root / "scripts" / "x_convert.py"), "--jobs", "2", "--to", ".fbx",
           "--out-dir", str(out), "--report", str(report), str(src)]
    proc, first = started_until_ok(cmd)
    os.killpg(proc.pid, signal.SIGINT)
    rest, err = rest_of(proc)
    ok = [first] + [ln for ln in rest.splitlines() if ln.startswith("ok ")]
    assert proc.returncode == 130, err
    said = [ln for ln in err.splitlines() if ln.startswith("interrupted")]
    assert said == [f"interrupted after {len(ok)} of 6"]
    assert "Traceback" not in err
    assert leftovers(out) == []
    assert len(list(out.glob("*.fbx"))) == len(ok)
    doc = json.loads(report.read_text())
    assert doc["interrupted"] is True and len(doc["records"]) == len(ok)
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    assert again.returncode == 0, again.stderr
    assert again.stdout.strip().splitlines()[-1] == f"{6 - len(ok)} of 6 converted ({len(ok)} skipped)"


def test_a_file_finished_as_ctrl_c_came_is_reported(repo_root, sample_x, xdir):
    """A worker stopped after renaming its output into place but before reporting it: the file
    is whole (outputs are renamed whole), so it is reported done, not left unnamed in the folder."""
    from test_cli_batch import stand_in_blender

    src = inputs(sample_x, xdir / "in", 3)
    out = xdir / "out"
    binary, env = stand_in_blender(xdir)
    cmd = [sys.executable, str(repo_root / "scripts" / "x_convert.py"), "--blender", str(binary),
           "--to", ".fbx", "--out-dir", str(out), str(src)]
    proc, first = started_until_ok(cmd, {**os.environ, **env, "STAND_IN_MUTE_ON": "m1.x"})
    deadline = time.monotonic() + 120
    while not (out / "m1.fbx").exists():  # written and renamed; its record is held back
        assert time.monotonic() < deadline and proc.poll() is None, proc.stderr.read()
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGINT)
    rest, err = rest_of(proc)
    assert proc.returncode == 130, err
    ok = [first.strip()] + [ln for ln in rest.splitlines() if ln.startswith("ok ")]
    assert ok == [f"ok {src / f'm{i}.x'} -> {out / f'm{i}.fbx'}" for i in (0, 1)]
    assert [ln for ln in err.splitlines() if ln.startswith("interrupted")] == ["interrupted after 2 of 3"]
    assert "finished as the batch was stopped" in err
    assert sorted(p.name for p in out.iterdir()) == ["m0.fbx", "m1.fbx"]


def test_a_file_counted_by_the_batch_is_a_file_printed(addon, monkeypatch, capsys):
    """A Ctrl-C between counting a finished file and printing its line (with two workers it
    came so) still prints the line: ``interrupted after N`` matches the lines shown."""
    batch = importlib.import_module(f"{addon.__name__}.cli.batch")
    interrupt = importlib.import_module(f"{addon.__name__}.cli.interrupt")
    real = batch.print_record
    calls = []

    def print_after_a_ctrl_c(rec, verbose=False):
        calls.append(rec.input)
        if len(calls) == 2:
            os.kill(os.getpid(), signal.SIGINT)  # the record is counted already; its line comes next
        real(rec, verbose)

    monkeypatch.setattr(batch, "print_record", print_after_a_ctrl_c)
    items = [batch.Record(f"m{i}.x", f"m{i}.fbx", "ok") for i in range(4)]
    args = argparse.Namespace(jobs=1, timeout=None, blender=None, verbose=False, report=None,
                              asset_library=None)
    with interrupt.Handling():
        rc = batch._run(args, items, [])
    got = capsys.readouterr()
    assert rc == interrupt.EXIT_CODE
    shown = [line for line in got.out.splitlines() if line.startswith("ok ")]
    assert shown == ["ok m0.x -> m0.fbx", "ok m1.x -> m1.fbx"]
    assert got.err.strip().splitlines()[-1] == f"interrupted after {len(shown)} of 4"
