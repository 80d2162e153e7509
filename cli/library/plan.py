# SPDX-License-Identifier: GPL-3.0-or-later
"""``x_convert --asset-library OUT``: which input becomes which asset ``.blend`` (no bpy).

Every ``.x`` model (and, with ``--entities``, every ``.fpe`` entity too) found in the inputs
becomes ``OUT/<its folder below the folder given>/<stem>.blend``; an entity whose ``.blend``
would be a model's is ``<stem>.fpe.blend``. Its catalog is that folder (``catalogs``),
none for a file given by itself. The outputs are placed over the whole input list before
``--shard`` takes its share, so every shard names every file as one unsharded run does. An
existing ``.blend`` is skipped (resuming a run) unless ``--overwrite``.

A task's ``asset`` entry holds: ``library`` (OUT), ``catalog`` (its path, "" for none),
``source`` (the input's path relative to the folder it was found in), ``previews``, ``size``
and ``samples`` (of the preview render).
"""

from __future__ import annotations

import argparse
import contextlib
import os
from dataclasses import dataclass
from pathlib import Path

from ...common.file_checks import not_regular
from ...common.write_policy import path_key
from ..arguments import animation_options, parse_shard
from ..inputs import FPE_EXT, X_EXT, expand_inputs
from ..plan import Record, Task, output_path
from .catalogs import NIL_ID, catalog_id, clean_path

BLEND = ".blend"
ENTITY_STEM_SUFFIX = ".fpe"  # tiny.fpe beside tiny.x: tiny.fpe.blend


@dataclass(frozen=True)
class Placement:
    """Where one input goes: its ``.blend`` and source path, or why it cannot go anywhere."""

    src: Path
    dst: Path
    source: str
    catalog: str
    why: str = ""


def library_extensions(entities: bool) -> tuple[str, ...]:
    """What folders are searched for: the models, and with ``entities`` the entities too."""
    return (X_EXT, FPE_EXT) if entities else (X_EXT,)


def place(found: list[tuple[Path, Path | None]], library: Path) -> list[Placement]:
    """The ``.blend`` of every input, in input order; a second input for one ``.blend`` gets a reason."""
    def base(src: Path, root: Path | None) -> Path:
        return output_path(src, BLEND, library, "txt", root)

    models = {path_key(base(src, root)) for src, root in found if src.suffix.lower() == X_EXT}
    taken: dict[str, Path] = {}
    out = []
    for src, root in found:
        dst = base(src, root)
        if src.suffix.lower() == FPE_EXT and path_key(dst) in models:
            dst = dst.with_name(dst.stem + ENTITY_STEM_SUFFIX + BLEND)
        earlier = taken.setdefault(path_key(dst), src)
        source = src.name
        if root is not None:
            with contextlib.suppress(ValueError):
                source = src.relative_to(root).as_posix()
        folder = os.path.relpath(dst.parent, library)
        catalog = clean_path("" if folder == os.curdir else Path(folder).as_posix())
        why = "" if earlier is src else f"{dst} is already the asset of {earlier}"
        out.append(Placement(src, dst, source, catalog, why))
    return out


def asset_entry(args: argparse.Namespace, p: Placement) -> dict:
    """The ``asset`` entry of a task (see the module docstring)."""
    return {"library": os.path.abspath(args.asset_library), "catalog": p.catalog, "source": p.source,
            "previews": not args.no_previews, "size": args.preview_size, "samples": args.preview_samples}


def catalog_entry(catalog: str) -> dict:
    """What a record says of an asset's catalog."""
    return {"catalog": catalog, "catalog_id": catalog_id(catalog) if catalog else NIL_ID}


def plan_library(args: argparse.Namespace) -> list[Task | Record]:
    """One entry per input, in input order: a Task to run, or the Record of an input already
    settled (failed before it started, or skipped: its ``.blend`` exists)."""
    library = Path(args.asset_library)
    found, problems = expand_inputs(args.files, BLEND, library, exts=library_extensions(args.entities))
    items: list[Task | Record] = [Record(arg, None, "failed", why) for arg, why in problems]
    placed = place(found, library)
    if args.shard:
        shard, count = parse_shard(args.shard)
        placed = placed[shard - 1::count]
    import_kw, _ = animation_options(args)
    for p in placed:
        src, dst = str(p.src), str(p.dst)
        why = p.why or not_regular(p.src)
        if not why and p.src.suffix.lower() not in (X_EXT, FPE_EXT):
            why = "an asset library is made of .x models and .fpe entities"
        if why:
            items.append(Record(src, dst, "failed", why))
        elif p.dst.exists() and not args.overwrite:
            items.append(Record(src, dst, "skipped", f"{dst} exists (--overwrite replaces it)",
                                asset=catalog_entry(p.catalog)))
        else:
            items.append(Task(src, dst, import_kw=import_kw, overwrite=bool(args.overwrite),
                              asset=asset_entry(args, p)))
    return items
