"""Find and load the images that TextureFilename names.

Lookup, first hit wins: the name as written relative to the `.x` file's folder
(backslashes are separators, doubled ones collapse), then its base name in that folder,
then in a ``textures`` folder (any case) inside it or beside it (``../textures``). Every
step matches names case-insensitively, because `.x` assets come from Windows.

MikuMikuDance writes ``color.bmp*sphere.sph``: the part before ``*`` is the colour
texture, the part after it a sphere map (``.sph`` multiplies, ``.spa`` adds). A lone
``.sph``/``.spa`` name is a sphere map too.

A missing image becomes a placeholder datablock whose filepath is where the file was
expected (so that it loads once the user puts it there), with one warning per name.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import bpy

from .build import ImportBuild

SPHERE_EXTENSIONS = (".sph", ".spa")


@dataclass(frozen=True)
class TextureRef:
    """The parts of one TextureFilename string."""

    color: str | None
    sphere: str | None


def split_texture_filename(raw: str) -> TextureRef:
    """Split an MMD ``color*sphere`` name; plain names give just the colour texture."""
    parts = [p.strip() for p in raw.split("*")]
    color, sphere = None, None
    for part in parts:
        if not part:
            continue
        if part.lower().endswith(SPHERE_EXTENSIONS):
            sphere = sphere or part
        else:
            color = color or part
    return TextureRef(color, sphere)


def _normalize(name: str) -> list[str]:
    """Path components of a file's texture name, with either kind of separator."""
    return [p for p in name.replace("\\", "/").split("/") if p not in ("", ".")]


def _is_absolute(name: str) -> bool:
    """True for ``/x``, ``\\x`` and Windows drive paths such as ``C:\\art\\x.bmp``."""
    raw = name.strip().replace("\\", "/")
    return raw.startswith("/") or (len(raw) >= 2 and raw[1] == ":" and raw[0].isalpha())


class TextureFinder:
    """Case-insensitive lookup of texture names around one `.x` file, with a listing cache."""

    def __init__(self, x_dir: str) -> None:
        self.x_dir = x_dir
        self._listings: dict[str, dict[str, str]] = {}

    def _listing(self, folder: str) -> dict[str, str]:
        found = self._listings.get(folder)
        if found is None:
            try:
                entries = os.listdir(folder)
            except OSError:
                entries = []
            found = {}
            for entry in sorted(entries):  # sorted: the same pick on every run when names differ by case
                found.setdefault(entry.lower(), entry)
            self._listings[folder] = found
        return found

    def _child(self, folder: str, name: str) -> str | None:
        if name == "..":
            return os.path.dirname(folder)
        real = self._listing(folder).get(name.lower())
        return None if real is None else os.path.join(folder, real)

    def _resolve(self, folder: str, parts: list[str]) -> str | None:
        path = folder
        for part in parts:
            nxt = self._child(path, part)
            if nxt is None:
                return None
            path = nxt
        return path if os.path.isfile(path) else None

    def search_folders(self) -> list[str]:
        """The folders a base name is looked up in, in order."""
        folders = [self.x_dir]
        for base in (self.x_dir, os.path.dirname(self.x_dir)):
            sub = self._child(base, "textures")
            if sub and os.path.isdir(sub) and sub not in folders:
                folders.append(sub)
        return folders

    def find(self, name: str) -> str | None:
        """Absolute path of the file ``name`` refers to, or None."""
        parts = _normalize(name)
        if not parts:
            return None
        raw = name.replace("\\", "/")
        if os.path.isabs(raw) and os.path.isfile(raw):
            return raw
        if not _is_absolute(name):
            hit = self._resolve(self.x_dir, parts)
            if hit:
                return hit
        for folder in self.search_folders():
            hit = self._resolve(folder, parts[-1:])
            if hit:
                return hit
        return None


def load_image(build: ImportBuild, finder: TextureFinder, cache: dict[str, bpy.types.Image],
               name: str) -> bpy.types.Image:
    """The image for a texture name: loaded once per import, or a placeholder with a warning."""
    path = finder.find(name)
    key = path or ("missing:" + name.lower())
    image = cache.get(key)
    if image is not None:
        return image
    base = _normalize(name)[-1] if _normalize(name) else name
    if path is not None:
        try:
            before = len(bpy.data.images)
            image = bpy.data.images.load(path, check_existing=True)  # shares the user's copy too
            if len(bpy.data.images) > before:
                build.track(image)
        except RuntimeError as exc:
            build.warn(f"texture '{name}' could not be loaded ({exc}); using a placeholder")
            image = None
    else:
        build.warn(f"texture '{name}' not found next to {os.path.basename(build.filepath) or 'the file'} "
                   "or in a textures folder; using a placeholder")
    if image is None:
        image = build.track(bpy.data.images.new(base, 1, 1))
        image.source = "FILE"
        # Where the user can put the file: as written below the .x file's folder, or just its
        # base name there when the file names an absolute (often Windows) path.
        parts = _normalize(name)
        if _is_absolute(name):
            parts = parts[-1:]
        image.filepath = path or os.path.join(finder.x_dir, *parts)
    cache[key] = image
    return image
