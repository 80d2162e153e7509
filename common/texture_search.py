# SPDX-License-Identifier: GPL-3.0-or-later
"""Where the file a TextureFilename names is found. No bpy here: x_convert uses it too.

Every way of reading the name is tried (``name_variants``: the decoded string and, where the
string still holds the file's bytes, those bytes as UTF-8, Shift-JIS and Windows-1252), each
split into folders at either kind of slash (doubled backslashes collapse) and matched
case-insensitively, because `.x` assets come from Windows. First hit wins:

1. an absolute path that exists as written;
2. a relative path below the model's folder, then below each user-given search folder, then
   below every folder above the model (the game's working folder: ``data/TEXTURE/x.jpg`` from
   a model in ``data/MODEL``);
3. the tails of the path, longest first down to the bare file name, below the same folders
   (``C:\\Users\\me\\game\\data\\TEXTURE\\x.jpg`` finds ``data/TEXTURE/x.jpg`` above the model).

A bare file name (or the last tail) is looked for in the ``textures`` folders inside and
beside the model's folder right after the model's folder itself, then (after the user's search
folders) as Luanti finds it: in the media folders of every mod of the Luanti tree a model in
``.../mods/NAME/...`` belongs to (``luanti_media``), the nearest first.

When none of that exists, the same steps run again accepting the same name with another
image extension (``x.tga`` finds ``x.dds``, as FPS Creator loads whichever exists).

MikuMikuDance writes ``color.bmp*sphere.sph``: the part before ``*`` is the colour
texture, the part after it a sphere map (``.sph`` multiplies, ``.spa`` adds). A lone
``.sph``/``.spa`` name is a sphere map too.
"""

from __future__ import annotations

import os
import unicodedata
from dataclasses import dataclass, field

from . import image_files, luanti_media

SPHERE_EXTENSIONS = (".sph", ".spa")
NAME_ENCODINGS = ("utf-8", "cp932", "cp1252")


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


def name_variants(name: str, raw: bytes | None = None) -> list[str]:
    """Every reading of a file's string: its bytes as UTF-8, Shift-JIS, Windows-1252, and the
    string as decoded.

    The bytes are ``raw``, else the string's own ``raw`` attribute (a str that carries the
    file's bytes), else the string itself when it holds only code points below 256 (a codec
    that maps bytes one to one, as Latin-1 does). Valid decodings come first, in that order.
    """
    if raw is None:
        raw = getattr(name, "raw", None)
    if not isinstance(raw, (bytes, bytearray)):
        try:
            raw = name.encode("latin-1")
        except UnicodeEncodeError:
            raw = None
    out: list[str] = []
    if raw:
        for enc in NAME_ENCODINGS:
            try:
                text = bytes(raw).decode(enc)
            except UnicodeDecodeError:
                continue
            if text not in out:
                out.append(text)
    if str(name) not in out:
        out.append(str(name))
    return out


def path_parts(name: str) -> list[str]:
    """Path components of a file's texture name, with either kind of separator."""
    return [p for p in name.strip().replace("\\", "/").split("/") if p not in ("", ".")]


def is_absolute(name: str) -> bool:
    """True for ``/x``, ``\\x`` and Windows drive paths such as ``C:\\art\\x.bmp``."""
    raw = name.strip().replace("\\", "/")
    return raw.startswith("/") or (len(raw) >= 2 and raw[1] == ":" and raw[0].isalpha())


def _tail_parts(name: str) -> list[str]:
    """The components a tail can be cut from: no drive, no ``..``."""
    parts = path_parts(name)
    if parts and len(parts[0]) == 2 and parts[0][1] == ":":
        parts = parts[1:]
    return [p for p in parts if p != ".."]


def _key(name: str) -> str:
    """How names compare: case-insensitively, composed and decomposed accents alike (macOS)."""
    return unicodedata.normalize("NFC", name).casefold()


def _inside(path: str, folder: str) -> bool:
    try:
        return os.path.commonpath([os.path.abspath(path), folder]) == folder
    except ValueError:  # another drive
        return False


@dataclass
class Found:
    """A file a texture name led to; ``substitute``: it has another extension than the name's."""

    path: str
    substitute: bool = False


@dataclass
class TextureFinder:
    """Case-insensitive lookup of texture names around one `.x` file, with a listing cache."""

    x_dir: str
    extra_folders: tuple[str, ...] = ()
    _listings: dict[str, dict[str, str]] = field(default_factory=dict, repr=False)
    _dirs: dict[str, bool] = field(default_factory=dict, repr=False)
    _found: dict[tuple, Found | None] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self.x_dir = os.path.abspath(self.x_dir)
        extra = []
        for f in self.extra_folders:
            f = os.path.abspath(os.path.expanduser(f))
            if os.path.isdir(f) and f not in extra:
                extra.append(f)
        self.extra_folders = tuple(extra)
        above = []
        folder = self.x_dir
        while os.path.dirname(folder) != folder:
            folder = os.path.dirname(folder)
            above.append(folder)
        self.above: tuple[str, ...] = tuple(above)
        self.luanti_root = luanti_media.tree_root(self.x_dir)
        self._luanti: luanti_media.MediaIndex | None = None

    def _listing(self, folder: str) -> dict[str, str]:
        found = self._listings.get(folder)
        if found is None:
            try:
                entries = os.listdir(folder)
            except OSError:
                entries = []
            found = {}
            for entry in sorted(entries):  # sorted: the same pick on every run when names differ by case
                found.setdefault(_key(entry), entry)
            self._listings[folder] = found
        return found

    def _is_dir(self, path: str) -> bool:
        found = self._dirs.get(path)
        if found is None:
            found = self._dirs[path] = os.path.isdir(path)
        return found

    def _child(self, folder: str, name: str) -> str | None:
        if name == "..":
            return os.path.dirname(folder)
        real = self._listing(folder).get(_key(name))
        return None if real is None else os.path.join(folder, real)

    def _substitute(self, folder: str, name: str) -> str | None:
        """The file in ``folder`` with ``name``'s stem and another image extension, if any."""
        stem = _key(os.path.splitext(name)[0])
        listing = self._listing(folder)
        for ext in image_files.ALTERNATE_EXTENSIONS:
            real = listing.get(stem + ext)
            if real is not None and os.path.isfile(os.path.join(folder, real)):
                return os.path.join(folder, real)
        return None

    def _resolve(self, folder: str, parts: list[str], substitute: bool = False) -> str | None:
        path = folder
        for part in parts[:-1]:
            nxt = self._child(path, part)
            if nxt is None:
                return None
            path = nxt
        if not self._is_dir(path):
            return None
        if substitute:
            return self._substitute(path, parts[-1])
        hit = self._child(path, parts[-1])
        return hit if hit is not None and os.path.isfile(hit) else None

    def luanti(self) -> luanti_media.MediaIndex | None:
        """The media of the Luanti tree the model is in (walked on first use), or None."""
        if self.luanti_root is None:
            return None
        if self._luanti is None:
            self._luanti = luanti_media.media_index(self.luanti_root, _key, image_files.has_image_extension)
        return self._luanti

    def _in_luanti(self, name: str, substitute: bool) -> str | None:
        """A bare name in the Luanti tree's media (the same stem with another image extension
        when ``substitute``), the file nearest the model first."""
        index = self.luanti()
        if index is None:
            return None
        keys = [_key(name)] if not substitute else \
            [_key(os.path.splitext(name)[0]) + ext for ext in image_files.ALTERNATE_EXTENSIONS]
        for k in keys:
            hit = index.find(k, self.x_dir)
            if hit is not None and os.path.isfile(hit):
                return hit
        return None

    def _look(self, base: str | None, parts: list[str], substitute: bool) -> str | None:
        """``parts`` below ``base``; ``base`` None stands for the Luanti tree (bare names only)."""
        if base is None:
            return self._in_luanti(parts[-1], substitute) if len(parts) == 1 else None
        return self._resolve(base, parts, substitute)

    def textures_folders(self) -> list[str]:
        """The ``textures`` folders (any case) inside and beside the model's folder that exist."""
        out = []
        for base in (self.x_dir, os.path.dirname(self.x_dir)):
            sub = self._child(base, "textures")
            if sub and os.path.isdir(sub) and sub not in out:
                out.append(sub)
        return out

    def _find_one(self, name: str, substitute: bool) -> str | None:
        parts = path_parts(name)
        if not parts:
            return None
        absolute = is_absolute(name)
        raw = name.strip().replace("\\", "/")
        if absolute and os.path.isabs(raw):
            hit = self._resolve(os.sep, parts, substitute) if raw.startswith("/") else None
            if hit:
                return hit
        # A bare file name is looked for near the model first (its textures folders), then
        # where Luanti finds it (None: the tree's media); a path below the user's folders
        # before the folders above the model.
        bases = (self.x_dir, *self.extra_folders, *self.above)
        near = (self.x_dir, *self.textures_folders(), *self.extra_folders, None, *self.above)
        if not absolute:
            for base in near if len(parts) == 1 else bases:
                hit = self._look(base, parts, substitute)
                if hit:
                    return hit
        tail = _tail_parts(name)
        for start in range(0 if absolute or tail != parts else 1, len(tail)):
            for base in near if start == len(tail) - 1 else bases:
                hit = self._look(base, tail[start:], substitute)
                if hit:
                    return hit
        return None

    def find(self, name: str, variants: list[str] | None = None, substitute: bool = True) -> Found | None:
        """The file ``name`` (or one of its other readings) refers to, or None.

        ``substitute``: also accept the name with another image extension (for images only)."""
        names = variants or [name]
        key = (tuple(names), substitute)
        if key in self._found:  # materials often share a texture: one search per name and import
            return self._found[key]
        found = None
        for other_ext in (False, True) if substitute else (False,):
            for n in names:
                hit = self._find_one(n, other_ext)
                if hit:
                    found = Found(hit, other_ext)
                    break
            if found:
                break
        self._found[key] = found
        return found

    def is_outside(self, path: str) -> bool:
        """True for a file neither below the model's folder nor below a user-given search folder."""
        return not any(_inside(path, f) for f in (self.x_dir, *self.extra_folders))

    def where_looked(self, substitute: bool = True) -> str:
        """Where ``find`` looks, for the not-found warning."""
        text = self.x_dir
        if self.above:
            text += f" and the {len(self.above)} folders above it, by its path and the path's tails"
        more = self.textures_folders() + list(self.extra_folders)
        if more:
            text += ", in " + ", ".join(more)
        index = self.luanti()
        if index is not None:
            text += f", in the {index.media_folders} media folders of the Luanti tree {index.root}"
            if index.truncated:
                text += f" (the walk stopped at {luanti_media.MAX_FOLDERS} folders)"
        if not substitute:
            return text
        exts = "/".join(image_files.ALTERNATE_EXTENSIONS)
        return text + f", also as {exts}"
