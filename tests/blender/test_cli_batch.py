# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert on an archive: worker processes, a crashed worker, a corrupt file, report, shards, resume.

Each run is scripts/x_convert.py in its own process, as a user runs it; the workers are
more processes of the same script, or of tests/blender/blender_stand_in.py standing in for a
Blender binary (``--blender``), which can also crash or hang at a file, as a Blender would.
"""

from __future__ import annotations

import importlib
import json
import os
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.needs_exporter

CORPUS_FILES = ("directx-sdk-legacy-samples/Direct3D/PixelMotionBlur/quad.x",
                "directx-sdk-legacy-samples/Media/misc/cell.x",
                "directx-sdk-legacy-samples/Media/misc/Cube.x",
                "assimp/test/models/X/test_cube_text.x",
                "assimp/test/models/X/test_cube_binary.x",
                "assimp/test/models/X/test_cube_compressed.x")


@pytest.fixture
def archive(corpus_dir, xdir) -> Path:
    """Six corpus files in nested folders, plus one corrupt file."""
    root = xdir / "archive"
    for rel in CORPUS_FILES:
        dst = root / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(corpus_dir / rel, dst)
    (root / "broken").mkdir()
    (root / "broken" / "corrupt.x").write_bytes(b"xof 0303txt 0032\nFrame f { FrameTransformMatrix { 1.0, 2")
    return root


def x_convert(repo_root, *argv, env=None) -> subprocess.CompletedProcess:
    full_env = {**os.environ, **(env or {})}
    return subprocess.run([sys.executable, str(repo_root / "scripts" / "x_convert.py"), *map(str, argv)],
                          capture_output=True, text=True, check=False, timeout=600, env=full_env)


def stand_in_blender(folder: Path) -> tuple[Path, dict[str, str]]:
    """A program that takes a Blender binary's worker command line (blender_stand_in.py), and the
    environment it logs its starts through."""
    binary = folder / "blender"
    stand_in = Path(__file__).with_name("blender_stand_in.py")
    binary.write_text(f'#!/bin/sh\nexec "{sys.executable}" "{stand_in}" "$@"\n')
    binary.chmod(0o755)
    return binary, {"STAND_IN_LOG": str(folder / "stand_in.log")}


def records(path: Path) -> dict[str, dict]:
    data = json.loads(path.read_text())
    return {Path(r["input"]).name: r for r in data["records"]}


def test_two_workers_a_corrupt_file_and_a_killed_worker(addon, repo_root, archive, xdir):
    out, report = xdir / "out", xdir / "report.json"
    binary, env = stand_in_blender(xdir)
    proc = x_convert(repo_root, "--blender", binary, "--jobs", "2", "--format", "bzip", "--out-dir", out,
                     "--report", report, archive, env={**env, "STAND_IN_CRASH_ON": "cell.x"})
    assert proc.returncode == 1, proc.stderr
    # Everything but the corrupt file and the one whose worker died was converted.
    assert proc.stdout.splitlines()[-1] == "5 of 7 converted (2 failed)"
    failed = sorted(line for line in proc.stderr.splitlines() if line.startswith("FAILED"))
    assert len(failed) == 2
    assert failed[0].startswith(f"FAILED {archive / 'broken' / 'corrupt.x'}: ")
    assert "corrupt.x" in failed[0].split(": ", 1)[1]  # the codec's located message
    assert failed[1] == (f"FAILED {archive / 'directx-sdk-legacy-samples/Media/misc/cell.x'}: the worker "
                         "converting it died (killed by signal SIGKILL); a new worker goes on with the rest")
    assert "progress: 7/7 (2 failed" in proc.stderr
    recs = records(report)
    assert len(recs) == 7
    # The report is in input order (the folder's sorted walk), not the order the workers finished in.
    found, _ = importlib.import_module(addon.__name__ + ".cli.inputs").expand_inputs([str(archive)], ".x")
    assert [r["input"] for r in json.loads(report.read_text())["records"]] == [str(p) for p, _ in found]
    assert {n for n, r in recs.items() if r["status"] == "ok"} == \
        {"quad.x", "Cube.x", "test_cube_text.x", "test_cube_binary.x", "test_cube_compressed.x"}
    cube = recs["test_cube_text.x"]
    assert cube["counts"]["meshes"] == 1 and cube["counts"]["frames"] >= 1
    assert cube["seconds"] >= 0 and cube["output"] == str(out / "assimp/test/models/X/test_cube_text.x")
    assert (out / "assimp/test/models/X/test_cube_text.x").read_bytes()[:16] == b"xof 0303bzip0032"
    assert not (out / "directx-sdk-legacy-samples/Media/misc/cell.x").exists()
    assert recs["corrupt.x"]["status"] == "failed" and recs["corrupt.x"]["reason"]

    # Resume: the five outputs are skipped, the two failures are tried again (now no crash).
    proc = x_convert(repo_root, "--jobs", "2", "--format", "bzip", "--out-dir", out, "--skip-existing",
                     "--report", report, archive)
    assert proc.stdout.splitlines()[-1] == "1 of 7 converted (5 skipped, 1 failed)"
    recs = records(report)
    assert recs["cell.x"]["status"] == "ok"
    assert recs["quad.x"]["status"] == "skipped"


def test_shards_cover_the_archive_once(repo_root, archive, xdir):
    seen: list[str] = []
    for i in (1, 2, 3):
        report = xdir / f"shard{i}.json"
        proc = x_convert(repo_root, "--shard", f"{i}/3", "--to", ".x", "--out-dir", xdir / "out",
                         "--report", report, archive)
        names = [r["input"] for r in json.loads(report.read_text())["records"]]
        assert len(names) in (2, 3), proc.stderr
        seen += names
    assert sorted(seen) == sorted(str(p) for p in archive.rglob("*.x"))
    proc = x_convert(repo_root, "--shard", "4/3", archive)
    assert proc.returncode == 2 and "--shard takes I/N" in proc.stderr


def test_glb_output_keeps_stdout_to_the_result_lines(repo_root, archive, xdir):
    """glTF's exporter logs a dozen lines a file; x_convert's stdout keeps only its own."""
    src = archive / "assimp/test/models/X/test_cube_text.x"
    proc = x_convert(repo_root, "--to", ".glb", "--out-dir", xdir / "glb", src, archive / "broken")
    assert proc.stdout.splitlines() == [f"ok {src} -> {xdir / 'glb' / 'test_cube_text.glb'}",
                                        "1 of 2 converted (1 failed)"]
    assert (xdir / "glb" / "test_cube_text.glb").read_bytes()[:4] == b"glTF"


def test_timeout_stops_a_hanging_file_and_goes_on(repo_root, archive, xdir):
    report = xdir / "report.json"
    binary, env = stand_in_blender(xdir)
    proc = x_convert(repo_root, "--blender", binary, "--timeout", "8", "--to", ".x",
                     "--out-dir", xdir / "out", "--report", report, archive / "assimp",
                     env={**env, "STAND_IN_HANG_ON": "test_cube_text.x"})
    assert proc.returncode == 1
    assert proc.stdout.splitlines()[-1] == "2 of 3 converted (1 failed)"
    recs = records(report)
    assert recs["test_cube_text.x"]["reason"] == ("took longer than 8 s and its worker was stopped; "
                                                   "a new worker goes on with the rest")
    assert recs["test_cube_binary.x"]["status"] == recs["test_cube_compressed.x"]["status"] == "ok"


def test_workers_run_in_the_blender_binary_given(repo_root, archive, xdir):
    """--blender PATH starts each worker as ``PATH --background --command x_convert --worker``,
    ignores the start-up lines a binary prints, and does not hand it the checkout's isolated
    user resources (a real Blender finds the installed extension in the user's own)."""
    binary, env = stand_in_blender(xdir)
    log = Path(env["STAND_IN_LOG"])
    out = xdir / "out"
    proc = x_convert(repo_root, "--blender", binary, "--jobs", "2", "--format", "bin", "--out-dir", out,
                     archive / "assimp", env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "3 of 3 converted"
    assert (out / "test/models/X/test_cube_text.x").read_bytes()[:16] == b"xof 0303bin 0032"
    starts = [json.loads(line) for line in log.read_text().splitlines()]
    assert 1 <= len(starts) <= 2
    assert all(s["args"] == ["--background", "--command", "x_convert", "--worker"] for s in starts)
    # The checkout's own isolated folder is not handed on; one the user set is.
    own = os.environ.get("BLENDER_USER_RESOURCES")
    passed_on = None if own is None or own == os.environ.get("IO_SCENE_X_ISOLATED_RESOURCES") else own
    assert all(s["resources"] == passed_on for s in starts)

    missing = x_convert(repo_root, "--blender", xdir / "no_blender", "--to", ".x", "--out-dir", out,
                        "--overwrite", archive / "assimp" / "test/models/X/test_cube_text.x")
    assert missing.returncode == 2
    assert f"--blender: '{xdir / 'no_blender'}' is not a program that can be run" in missing.stderr


def test_a_blender_whose_workers_never_start_fails_the_batch_once(repo_root, archive, xdir):
    """A binary that runs but never says it is ready (no extension there) is tried a few times,
    not a few times for every file."""
    log = xdir / "starts.log"
    binary = xdir / "blender"
    binary.write_text(f'#!/bin/sh\necho start >> "{log}"\nexit 1\n')
    binary.chmod(0o755)
    proc = x_convert(repo_root, "--blender", binary, "--jobs", "2", "--to", ".x", "--out-dir", xdir / "out",
                     archive)
    assert proc.returncode == 1
    assert proc.stdout.splitlines()[-1] == "0 of 7 converted (7 failed)"
    failed = [line for line in proc.stderr.splitlines() if line.startswith("FAILED")]
    assert len(failed) == 7 and all(line.endswith("no worker process would start (exit code 1)")
                                    for line in failed)
    assert len(log.read_text().splitlines()) <= 2 * 3  # each of the two threads tries three times at most


def _glb_json(path: Path) -> dict:
    data = path.read_bytes()
    assert data[:4] == b"glTF"
    (length,) = struct.unpack("<I", data[12:16])
    return json.loads(data[20:20 + length])


def test_an_entity_bank_converts_as_the_game_shows_it(repo_root, xdir):
    from test_fpe import make_entity_folder

    bank = make_entity_folder(xdir).parent
    out = xdir / "glb"
    proc = x_convert(repo_root, "--entities", "--to", ".glb", "--out-dir", out, bank)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "2 of 2 converted"  # the .fpe files, not AI.X itself
    for entity, skin in (("AI (Assault)", "ai_3_D2"), ("AI (Pistol)", "ai_5_D2")):
        doc = _glb_json(out / "characters" / f"{entity}.glb")
        names = [img.get("name", "") + img.get("uri", "") for img in doc.get("images", [])]
        assert any(skin in n for n in names), names
        assert doc.get("animations"), entity
    # One entity to .x: the model, skinned as the entity says.
    one = xdir / "pistol.x"
    proc = x_convert(repo_root, "-o", one, bank / "characters" / "AI (Pistol).fpe")
    assert proc.returncode == 0, proc.stderr
    assert "ai_5_D2.dds" in one.read_text()
    proc = x_convert(repo_root, "-o", xdir / "back.fpe", one)
    assert proc.returncode == 1 and "entities (.fpe) are read, not written" in proc.stderr
    # Beside the entity its .x is NAME.FORMAT.x, and never the entity's own model.
    model = bank / "characters" / "AI.X"
    before = model.read_bytes()
    entity = bank / "characters" / "AI (Pistol).fpe"
    proc = x_convert(repo_root, "--format", "bin", entity)
    assert proc.returncode == 0, proc.stderr
    assert (bank / "characters" / "AI (Pistol).bin.x").read_bytes()[:16] == b"xof 0303bin 0032"
    proc = x_convert(repo_root, "--overwrite", "-o", model, entity)
    assert proc.returncode == 1 and f"the output would replace the entity's model {model}" in proc.stderr
    assert model.read_bytes() == before
