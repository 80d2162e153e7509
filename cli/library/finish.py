# SPDX-License-Identifier: GPL-3.0-or-later
"""The end of an ``x_convert --asset-library`` run: catalogs, contact sheets, registration.

Each shard (or run) merges the catalogs of its assets (written now or before: the skipped
ones too) into the library's one catalog file, then writes the sheets of the whole library
under the library's lock, so the shard that finishes last leaves sheets of every asset.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import bpy

from ...xfile_core.errors import XFileError
from ..plan import Record
from .catalogs import LOCK_FILE, CatalogError, merge
from .file_lock import locked


def register_refusal(args: argparse.Namespace) -> str:
    """Why ``--register`` cannot work in this Blender ("" when it can, or was not asked for)."""
    if not args.register:
        return ""
    from ...blender.asset_prefs import refusal

    return refusal()


def finish(args: argparse.Namespace, records: list[Record]) -> tuple[list[str], list[str]]:
    """Catalogs, sheets and registration after the tasks; (lines to print, errors)."""
    from .sheets import write_sheets

    library = Path(args.asset_library)
    lines, errors = [], []
    catalogs = {r.asset["catalog"] for r in records
                if r.status in ("ok", "skipped") and r.asset.get("catalog")}
    try:
        added = merge(library, catalogs)
        lines.append(f"catalogs: {len(catalogs)} folders with assets, {added} new catalogs in "
                     f"{library / 'blender_assets.cats.txt'}")
    except (CatalogError, OSError, XFileError) as e:
        errors.append(f"the catalogs could not be merged: {e}")
    try:
        with locked(library / LOCK_FILE):
            sheets, shown = write_sheets(library, args.preview_size)
        lines.append(f"sheets: {shown} assets in {sheets[0]}" + (f" and {len(sheets) - 1} folder sheets"
                                                                  if len(sheets) > 1 else ""))
    except (OSError, XFileError) as e:  # a full disk, a folder that cannot be written
        errors.append(f"the contact sheets could not be written: {e}")
    if args.register:
        from ...blender.asset_prefs import register

        try:
            lines.append("register: " + register(args.register, str(library.resolve())))
        except RuntimeError as e:
            errors.append(str(e))
    return lines, errors


def report_extra(args: argparse.Namespace) -> dict:
    """The report's top-level entries of an asset library run: the library and the Blender that wrote it
    (a library is read by that Blender version and later ones only)."""
    return {"library": str(Path(args.asset_library).resolve()), "blender": bpy.app.version_string}
