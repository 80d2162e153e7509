# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert --asset-library's plan (no bpy): where each model and entity goes, its catalog,
shards that name every file as one run does, resuming, and the flags that do not go with it."""

from __future__ import annotations

from pathlib import Path

import pytest
from io_scene_x.cli.arguments import build_parser, usage_error
from io_scene_x.cli.library.catalogs import catalog_id
from io_scene_x.cli.library.plan import plan_library
from io_scene_x.cli.plan import Record, Task

X = b"xof 0303txt 0032\n"


@pytest.fixture
def tree(tmp_path) -> Path:
    root = tmp_path / "in"
    for rel in ("chars/guard.x", "chars/guard.fpe", "chars/walker.fpe", "props/air/Heli.X", "loose.x"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_bytes(X)
    (root / "props/notes.txt").write_text("not a model")
    return root


def planned(*argv: str) -> list[Task | Record]:
    args = build_parser().parse_args(list(argv))
    assert usage_error(args) == ""
    return plan_library(args)


def test_every_model_and_entity_gets_its_blend_and_catalog(tree, tmp_path):
    out = tmp_path / "lib"
    items = planned("--asset-library", str(out), "--entities", str(tree), str(tree / "loose.x"))
    tasks = {Path(t.src).relative_to(tree).as_posix(): t for t in items}
    assert all(isinstance(t, Task) for t in items) and len(items) == 5  # loose.x once, notes.txt never
    assert {k: Path(t.dst).relative_to(out).as_posix() for k, t in tasks.items()} == {
        "chars/guard.x": "chars/guard.blend", "chars/guard.fpe": "chars/guard.fpe.blend",
        "chars/walker.fpe": "chars/walker.blend", "props/air/Heli.X": "props/air/Heli.blend",
        "loose.x": "loose.blend"}
    heli = tasks["props/air/Heli.X"].asset
    assert heli == {"library": str(out), "catalog": "props/air", "source": "props/air/Heli.X",
                    "previews": True, "size": 256, "samples": 8}
    assert tasks["loose.x"].asset["catalog"] == ""
    # Without --entities, folders give their models only.
    items = planned("--asset-library", str(out), "--no-previews", "--preview-size", "64", str(tree))
    assert sorted(Path(t.src).name for t in items) == ["Heli.X", "guard.x", "loose.x"]
    assert all(t.asset["previews"] is False and t.asset["size"] == 64 for t in items)


def test_a_given_file_of_another_kind_fails_and_the_library_is_not_an_input(tree):
    out = tree / "lib"  # inside the folder given: never walked
    (out / "old").mkdir(parents=True)
    (out / "old" / "x.x").write_bytes(X)
    items = planned("--asset-library", str(out), str(tree), str(tree / "props/notes.txt"))
    failed = [r for r in items if isinstance(r, Record)]
    assert [(Path(r.input).name, r.reason) for r in failed] == [
        ("notes.txt", "an asset library is made of .x models and .fpe entities")]
    assert not any("lib" in Path(t.src).parts for t in items if isinstance(t, Task))


def test_existing_assets_are_skipped_with_their_catalog_unless_overwrite(tree, tmp_path):
    out = tmp_path / "lib"
    (out / "chars").mkdir(parents=True)
    (out / "chars" / "guard.blend").write_bytes(b"BLENDER")
    items = planned("--asset-library", str(out), str(tree))
    skipped = [r for r in items if isinstance(r, Record)]
    assert [(Path(r.input).name, r.status) for r in skipped] == [("guard.x", "skipped")]
    assert skipped[0].asset == {"catalog": "chars", "catalog_id": catalog_id("chars")}
    assert all(isinstance(t, Task) for t in planned("--asset-library", str(out), "--overwrite", str(tree)))
    loose = planned("--asset-library", str(out), str(tree / "loose.x"))[0]
    assert loose.asset["catalog"] == ""


def test_shards_name_every_file_as_one_run_does(tree, tmp_path):
    out = str(tmp_path / "lib")
    whole = {(t.src, t.dst) for t in planned("--asset-library", out, "--entities", str(tree))}
    parts = [{(t.src, t.dst) for t in planned("--asset-library", out, "--entities", "--shard", f"{i}/3",
                                                 str(tree))} for i in (1, 2, 3)]
    assert set().union(*parts) == whole and sum(map(len, parts)) == len(whole)
    # guard.fpe is guard.fpe.blend in every shard, whichever shard guard.x is in.
    assert all(dst.endswith("guard.fpe.blend") for part in parts for src, dst in part if src.endswith(".fpe")
               and "guard" in src)


def test_flags_that_do_not_go_with_a_library(tmp_path):
    parse = build_parser().parse_args
    (tmp_path / "file").write_text("")
    assert "is a file, not a folder" in usage_error(parse(["--asset-library", str(tmp_path / "file"), "a.x"]))
    assert "--out-dir" in usage_error(parse(["--asset-library", "o", "--out-dir", "d", "a.x"]))
    assert "--to" in usage_error(parse(["--asset-library", "o", "--to", ".glb", "a.x"]))
    assert "-o/--output" in usage_error(parse(["--asset-library", "o", "-o", "b.blend", "a.x"]))
    assert "--preview-size" in usage_error(parse(["--asset-library", "o", "--preview-size", "4", "a.x"]))
    assert "--preview-samples" in usage_error(parse(["--asset-library", "o", "--preview-samples", "0",
                                                      "a.x"]))
    assert "--register" in usage_error(parse(["--register", "Lib", "a.x"]))
    assert usage_error(parse(["--asset-library", "o", "--register", "Lib", "--jobs", "2", "a.x"])) == ""
