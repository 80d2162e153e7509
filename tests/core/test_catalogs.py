# SPDX-License-Identifier: GPL-3.0-or-later
"""The asset library's catalog file: paths cleaned as Blender cleans them, UUIDs derived from
the path, the file parsed as Blender parses it, and merges from processes running at once."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import uuid
from pathlib import Path

import pytest
from io_scene_x.cli.library import catalogs

REPO = Path(__file__).resolve().parents[2]


def test_paths_are_cleaned_as_blender_cleans_them():
    assert catalogs.clean_path(" characters \\ tiny //") == "characters/tiny"
    assert catalogs.clean_path("a:b/ c ") == "a-b/c"
    assert catalogs.clean_path("") == "" and catalogs.clean_path("//") == ""
    assert catalogs.with_parents(["a/b/c", "a/d", ""]) == {"a", "a/b", "a/b/c", "a/d"}


def test_the_uuid_is_the_paths_everywhere():
    # The value the prototype measured on 4.2, 5.0 and 5.3: a fixed namespace, version 5.
    assert catalogs.catalog_id("characters/tiny") == "2ad5d22e-623d-52e4-87d2-61a193207978"
    assert catalogs.catalog_id(" characters\\tiny/") == catalogs.catalog_id("characters/tiny")
    assert catalogs.catalog_id("characters/Tiny") != catalogs.catalog_id("characters/tiny")
    assert uuid.UUID(catalogs.catalog_id("x")).version == 5


def test_simple_names_as_blender_makes_them():
    assert catalogs.simple_name("props/air") == "props-air"
    long = "/".join(["folder"] * 12)  # 83 characters
    name = catalogs.simple_name(long)
    assert name.startswith("...") and len(name) == 63 and long.replace("/", "-").endswith(name[3:])
    assert catalogs.simple_name("x" * 62) == "x" * 62  # under MAX_NAME - 1: kept
    assert len(catalogs.simple_name("é" * 40).encode()) <= 63  # cut in bytes, never inside a character


def test_parse_reads_what_blender_reads():
    a, b = catalogs.catalog_id("a"), catalogs.catalog_id("a/b")
    text = (f"# comment\n\n  VERSION 1  \n{a}:a:a\n  {b} : a/ b :simple \nnot-a-uuid:x:x\n"
            f"{uuid.UUID(int=5)}\n{uuid.UUID(int=6)}::empty path\n")
    found = catalogs.parse(text)
    assert found == {a: catalogs.Catalog("a", "a"), b: catalogs.Catalog("a/b", "simple")}
    for bad in ("VERSION 2\n", f"{a}:a:a\n", "VERSION1\n"):
        with pytest.raises(catalogs.CatalogError, match="VERSION 1"):
            catalogs.parse(bad)
    assert catalogs.parse("# only comments\n") == {}


def test_render_then_parse_gives_the_catalogs_back_by_path():
    cats = {catalogs.catalog_id(p): catalogs.Catalog(p, catalogs.simple_name(p)) for p in ("b", "a/c", "a")}
    text = catalogs.render(cats)
    assert text.startswith("# This is an Asset Catalog Definition file for Blender.")
    body = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    assert body[0] == "VERSION 1"
    assert [ln.split(":")[1] for ln in body[1:]] == ["a", "a/c", "b"]
    assert catalogs.parse(text) == cats


def test_merge_adds_parents_keeps_others_and_is_idempotent(tmp_path):
    mine = str(uuid.uuid4())
    (tmp_path / catalogs.CATS_FILE).write_text(f"VERSION 1\n{mine}:made/in blender:mine\n", encoding="utf-8")
    assert catalogs.merge(tmp_path, ["props/air", "animals"]) == 3
    first = (tmp_path / catalogs.CATS_FILE).read_bytes()
    found = catalogs.read(tmp_path)
    assert {c.path for c in found.values()} == {"made/in blender", "props", "props/air", "animals"}
    assert found[mine] == catalogs.Catalog("made/in blender", "mine")
    assert catalogs.merge(tmp_path, ["props/air"]) == 0
    assert (tmp_path / catalogs.CATS_FILE).read_bytes() == first


def test_merge_leaves_a_file_blender_would_not_read(tmp_path):
    path = tmp_path / catalogs.CATS_FILE
    path.write_text("some notes\n", encoding="utf-8")
    with pytest.raises(catalogs.CatalogError, match="left as it is"):
        catalogs.merge(tmp_path, ["a"])
    path.write_bytes(b"VERSION 1\n\xff\xfe\n")
    with pytest.raises(catalogs.CatalogError, match="UTF-8"):
        catalogs.merge(tmp_path, ["a"])
    assert path.read_bytes() == b"VERSION 1\n\xff\xfe\n"


_MERGER = textwrap.dedent("""
    import sys
    sys.path[:0] = [{tests!r}, {scripts!r}]
    import conftest  # loads the checkout as the package io_scene_x
    from io_scene_x.cli.library import catalogs
    for i in range(40):
        catalogs.merge({lib!r}, [f"{{sys.argv[1]}}/{{i}}"])
""")


def test_processes_merging_at_once_lose_no_line(tmp_path):
    code = _MERGER.format(tests=str(REPO / "tests"), scripts=str(REPO / "scripts"), lib=str(tmp_path))
    procs = [subprocess.Popen([sys.executable, "-c", code, name]) for name in ("left", "right", "middle")]
    assert [p.wait(timeout=120) for p in procs] == [0, 0, 0]
    paths = {c.path for c in catalogs.read(tmp_path).values()}
    want = {f"{n}/{i}" for n in ("left", "right", "middle") for i in range(40)} | {"left", "right", "middle"}
    assert paths == want
    assert not [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
