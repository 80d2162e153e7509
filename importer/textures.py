# SPDX-License-Identifier: GPL-3.0-or-later
"""Load the images that TextureFilename names, where ``common.texture_search`` finds them.

A file found is turned into an image only when its first bytes are an image format's
(``image_files``), or its extension is an image one and Blender decodes it; anything else
becomes a placeholder with a warning, so a model cannot make Blender (and a later export
with Copy Images) pick up a file that is not its texture. A name found with another image
extension gives one info line. Textures found outside the model's folder tree (and the
user's search folders) are listed in one warning.

A missing image becomes a placeholder datablock whose filepath is where the file was
expected (so that it loads once the user puts it there), with one warning per name saying
where it was looked for.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import bpy

from ..common import image_files
from ..common.texture_search import TextureFinder, is_absolute, name_variants, path_parts
from .build import ImportBuild


@dataclass
class TextureCache:
    """The images of one import, by file, and the files found outside the model's folder."""

    images: dict[str, bpy.types.Image] = field(default_factory=dict)
    outside: list[str] = field(default_factory=list)
    placeholders: set[int] = field(default_factory=set)  # as_pointer() of the placeholders made

    def is_placeholder(self, image: bpy.types.Image) -> bool:
        """True for an image this import made because the file was missing or no image."""
        return image.as_pointer() in self.placeholders


def report_outside(build: ImportBuild, finder: TextureFinder, cache: TextureCache) -> None:
    """One warning listing the textures taken from outside the model's folder tree."""
    if not cache.outside:
        return
    shown = ", ".join(cache.outside[:3])
    more = len(cache.outside) - 3
    build.warn(f"{len(cache.outside)} texture file{'s' if len(cache.outside) != 1 else ''} found outside "
               f"the model's folder {finder.x_dir}: {shown}" + (f" and {more} more" if more > 0 else ""))


def load_image(build: ImportBuild, finder: TextureFinder, cache: TextureCache | dict,
               name: str, variants: list[str] | None = None, quiet: bool = False) -> bpy.types.Image:
    """The image for a texture name: loaded once per import, or a placeholder with a warning.

    ``quiet``: no info line when another extension stands in (the caller reports the file)."""
    images = cache.images if isinstance(cache, TextureCache) else cache
    variants = variants or name_variants(name)
    shown = variants[0]  # the best reading, for names the user sees
    found = finder.find(name, variants)
    path = found.path if found else None
    key = path or ("missing:" + shown.lower())
    image = images.get(key)
    if image is not None:
        return image
    image = None
    if path is not None:
        image = _load_checked(build, path, shown)
        if image is not None:
            if found.substitute and not quiet:
                build.info(f"texture '{shown}' not found; used '{path}' (the same name, another extension)")
            if finder.is_outside(path) and isinstance(cache, TextureCache) and path not in cache.outside:
                cache.outside.append(path)
        path = None if image is None else path
    else:
        build.warn(f"texture '{shown}' not found (looked in {finder.where_looked()}); using a placeholder")
    if image is None:
        parts = path_parts(shown)
        base = parts[-1] if parts else shown
        image = build.track(bpy.data.images.new(base, 1, 1))
        image.source = "FILE"
        # Where the user can put the file: as written below the .x file's folder, or just its
        # base name there when the file names an absolute (often Windows) path or leaves it.
        if is_absolute(shown) or ".." in parts:
            parts = parts[-1:]
        image.filepath = os.path.join(finder.x_dir, *parts)
        if isinstance(cache, TextureCache):
            cache.placeholders.add(image.as_pointer())
    images[key] = image
    return image


def _load_checked(build: ImportBuild, path: str, name: str) -> bpy.types.Image | None:
    """Load ``path`` if it is an image; else None, with a warning saying why."""
    sniffed = image_files.file_image_format(path)
    if sniffed is None and not image_files.has_image_extension(path):
        build.warn(f"texture '{name}' names '{path}', which is not an image file; using a placeholder")
        return None
    before = len(bpy.data.images)
    try:
        image = bpy.data.images.load(path, check_existing=True)  # shares the user's copy too
    except RuntimeError as exc:
        build.warn(f"texture '{name}' could not be loaded ({exc}); using a placeholder")
        return None
    new = len(bpy.data.images) > before
    if new:
        build.track(image)
    if sniffed is None and tuple(image.size) == (0, 0):  # reading size makes Blender decode it
        if new:
            bpy.data.images.remove(image)
        build.warn(f"texture '{name}' names '{path}', which Blender cannot read as an image; "
                   "using a placeholder")
        return None
    return image
