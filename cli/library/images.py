# SPDX-License-Identifier: GPL-3.0-or-later
"""An asset's images, copied into the library beside its ``.blend`` and named by ``//`` paths.

So a library is whole in itself: moved or copied elsewhere, its assets still find their
textures. A texture below the model's folder keeps its sub-path there (``textures/a.png``),
any other its file name. Only files that are images (``common.image_files``, as the importer
takes them) are copied; the placeholder of a missing texture is pointed at where it would be
beside the ``.blend``, with a warning. Names go through the write policy: a different file of
the same name beside the ``.blend`` (another model's texture) is kept and the copy becomes
``NAME_1.EXT``; the same bytes are shared. The library's own files (its sheets and catalogs)
are never a texture's name. Workers copy under the library's lock, one after the other.
"""

from __future__ import annotations

import os
from pathlib import Path

import bpy

from ...common import image_files
from ...common.write_policy import SAME, WritePolicy, free_name, same_file
from ...xfile_core.atomic import write_atomically
from .catalogs import CATS_FILE, LOCK_FILE
from .contact_sheet import SHEET_NAME
from .file_lock import locked

LIBRARY_FILES = frozenset(n.lower() for n in (SHEET_NAME, CATS_FILE, LOCK_FILE, CATS_FILE + "~"))
CHUNK = 1 << 20


def _below(path: str, folder: Path) -> str:
    """``path`` relative to ``folder`` ('/'-separated) when it lies below it, else its file name."""
    try:
        rel = os.path.relpath(path, folder)
    except ValueError:  # another drive
        rel = ""
    if not rel or rel.startswith(os.pardir) or os.path.isabs(rel):
        rel = os.path.basename(path)
    return Path(rel).as_posix()


def is_real_image(image: bpy.types.Image, path: str) -> bool:
    """An image file the importer would take: an image format's first bytes, or an image
    extension that Blender decoded."""
    if not os.path.isfile(path):
        return False
    if image_files.file_image_format(path) is not None:
        return True
    return image_files.has_image_extension(path) and image.size[0] > 0


def _chunks(path: str):
    with open(path, "rb") as fh:
        yield from iter(lambda: fh.read(CHUNK), b"")


def localize(blend_dir: Path, model_dir: Path, policy: WritePolicy, lock: Path) -> tuple[int, list[str]]:
    """Copy the images of the current file beside its ``.blend`` in ``blend_dir`` and point them
    there with ``//`` paths (before the file is saved there); (image files it uses, warnings)."""
    given: dict[str, str] = {}  # source file -> its path beside the .blend
    warnings: list[str] = []
    with locked(lock):
        for img in bpy.data.images:
            if img.source != "FILE" or img.packed_file is not None or not img.filepath:
                continue
            path = os.path.normpath(bpy.path.abspath(img.filepath))
            rel = _below(path, model_dir)
            if not is_real_image(img, path):
                img.filepath = "//" + rel
                warnings.append(f"image '{img.name}': {path} is missing or not an image; the asset looks "
                                f"for it as {rel} beside its .blend")
                continue
            if path not in given:
                sub, _, base = rel.rpartition("/")
                folder = blend_dir / sub if sub else blend_dir
                def reserved(n: str, f: Path = folder) -> bool:
                    return f == blend_dir and n.lower() in LIBRARY_FILES

                name, verdict = free_name(str(folder), base, policy, same_file(path), taken=reserved)
                if verdict != SAME:
                    folder.mkdir(parents=True, exist_ok=True)
                    write_atomically(folder / name, _chunks(path))
                given[path] = f"{sub}/{name}" if sub else name
            img.filepath = "//" + given[path]
    return len(given), warnings
