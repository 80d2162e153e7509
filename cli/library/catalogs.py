# SPDX-License-Identifier: GPL-3.0-or-later
"""The asset library's catalogs: ``OUT/blender_assets.cats.txt``, one catalog per folder (no bpy).

Blender reads the catalogs of a library from this one file at its root. After comments
(``#``) and blank lines, its first line must be ``VERSION 1``; then one catalog a line,
``UUID:catalog/path:simple name``. A catalog path is cleaned as Blender cleans it: ``/`` or
``\\`` separate, each part is trimmed, ``:`` becomes ``-``, empty parts are dropped.

A catalog's UUID is derived from its cleaned path (a name-based UUID, version 5, in this
project's own namespace), so two runs, or two shards on two machines, give the same
catalogs; merging adds only what a file lacks. Every shard merges its catalogs into the one
file under a lock (``file_lock``) and writes it whole (``xfile_core.atomic``): nothing of
another shard's lines is lost, and a reader never sees half a file.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from ...xfile_core.atomic import write_atomically
from .file_lock import locked

CATS_FILE = "blender_assets.cats.txt"
LOCK_FILE = ".x_convert.lock"  # beside the catalogs: held while a run writes the library's shared files
NIL_ID = "00000000-0000-0000-0000-000000000000"  # an asset in no catalog
NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "https://github.com/io_scene_x/asset-catalogs")
MAX_NAME = 64  # Blender's char[64] for a simple name, with its terminating zero
_TRIM = " \t\n\v\f\r"  # what Blender's StringRef::trim() takes off
HEADER = """\
# This is an Asset Catalog Definition file for Blender.
#
# Empty lines and lines starting with `#` will be ignored.
# The first non-ignored line should be the version indicator.
# Other lines are of the format "UUID:catalog/path/for/assets:simple catalog name"

VERSION 1

"""


class CatalogError(Exception):
    """The library's catalog file cannot be merged; the message says why."""


@dataclass(frozen=True)
class Catalog:
    path: str
    simple_name: str


def clean_path(path: str) -> str:
    """A catalog path as Blender cleans it (``AssetCatalogPath::cleanup``)."""
    parts = (p.strip(_TRIM).replace(":", "-") for p in path.replace("\\", "/").split("/"))
    return "/".join(p for p in parts if p)


def catalog_id(path: str) -> str:
    """The UUID of the catalog at ``path``: the same for the same cleaned path, everywhere."""
    return str(uuid.uuid5(NAMESPACE, clean_path(path)))


def simple_name(path: str) -> str:
    """The simple name Blender would give the catalog (``sensible_simple_name_for_path``)."""
    name = clean_path(path).replace("/", "-")
    raw = name.encode("utf-8")
    if len(raw) < MAX_NAME - 1:
        return name
    return "..." + raw[-60:].decode("utf-8", "ignore")


def with_parents(paths: Iterable[str]) -> set[str]:
    """The cleaned paths and every catalog above them (``a/b/c`` -> ``a``, ``a/b``, ``a/b/c``)."""
    out: set[str] = set()
    for p in paths:
        parts = clean_path(p).split("/")
        out.update("/".join(parts[:i]) for i in range(1, len(parts) + 1) if parts[0])
    return out


def parse(text: str, source: str = CATS_FILE) -> dict[str, Catalog]:
    """UUID -> Catalog, as Blender reads a catalog definition file; CatalogError when Blender
    would ignore the whole file (its first line is not ``VERSION 1``). Lines Blender skips (a bad
    UUID, no path) are left out."""
    out: dict[str, Catalog] = {}
    seen_version = False
    for raw in text.splitlines():
        line = raw.strip(_TRIM)
        if not line or line.startswith("#"):
            continue
        if not seen_version:
            if not (line.startswith("VERSION ") and line[8:].strip(_TRIM) == "1"):
                raise CatalogError(f"{source}: the first line is not 'VERSION 1' but {line[:40]!r}, so "
                                   "Blender ignores the file; it was left as it is")
            seen_version = True
            continue
        ident, sep, rest = line.partition(":")
        if not sep:
            continue
        try:
            key = str(uuid.UUID(ident.strip(_TRIM)))
        except ValueError:
            continue
        path, _, simple = rest.partition(":")
        if not path:
            continue
        out[key] = Catalog(clean_path(path), simple.strip(_TRIM))
    return out


def render(catalogs: dict[str, Catalog]) -> str:
    """The file's text: the header and one line per catalog, by path and then UUID, as Blender
    writes them."""
    lines = sorted((c.path, key, c.simple_name) for key, c in catalogs.items())
    return HEADER + "".join(f"{key}:{path}:{simple}\n" for path, key, simple in lines)


def read(library: str | os.PathLike) -> dict[str, Catalog]:
    """The catalogs of the library at ``library`` (none when it has no catalog file)."""
    path = Path(library) / CATS_FILE
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return {}
    except UnicodeDecodeError:
        raise CatalogError(f"{path} is not UTF-8 text, which Blender cannot read; it was left as it is") \
            from None
    return parse(text, str(path))


def merge(library: str | os.PathLike, paths: Iterable[str]) -> int:
    """Add a catalog for each of ``paths`` and their parents to the library's catalog file, under
    the library's lock, written whole; the number of catalogs added. Catalogs already there
    (this project's or anyone's) are kept as they are."""
    wanted = with_parents(paths)
    root = Path(library)
    with locked(root / LOCK_FILE):
        known = read(root)
        added = 0
        for p in sorted(wanted):
            key = catalog_id(p)
            if key not in known:
                known[key] = Catalog(p, simple_name(p))
                added += 1
        if added or not (root / CATS_FILE).exists():
            write_atomically(root / CATS_FILE, [render(known).encode("utf-8")])
    return added
