# SPDX-License-Identifier: GPL-3.0-or-later
"""Where Luanti (Minetest) finds a model's textures: by bare file name, in every mod (no bpy here).

Luanti sends the files of every loaded mod's ``textures``, ``sounds``, ``media``, ``models``,
``locale`` and ``fonts`` folders, subfolders included except those whose names start with ``_``
or ``.``, under their bare names, and a model names its textures by those names (lua_api.md,
"Mod directory structure"; ``Server::fillMediaCache``). Mods are loaded from ``mods/``,
``games/<game>/mods/`` and ``worlds/<world>/worldmods/`` (a world's own ``game/mods/``
replaces the others); a folder holding ``modpack.conf`` or ``modpack.txt`` is a mod pack whose
subfolders are mods. The game's ``textures`` folder and ``textures/server`` are sent too.

So a model in ``.../mods/NAME/models/`` may name a texture of any mod of the tree its ``mods``
folder is in: :func:`tree_root` finds that tree (the folder above ``mods``; above a game or a
world, the folder holding ``games``/``worlds``), :func:`media_index` lists the tree's media
once (bounded: :data:`MAX_FOLDERS` folders, :data:`MEDIA_DEPTH` subfolder levels) and keeps
it per tree, checked against the folders' modification times before each reuse, so a folder of
1,000 models is walked once. Only the files the caller accepts (images) are indexed.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field

MEDIA_FOLDERS = ("textures", "media", "models", "sounds", "locale", "fonts")
MOD_FOLDERS = ("mods", "worldmods")
MODPACK_FILES = ("modpack.conf", "modpack.txt")
MAX_FOLDERS = 5000  # folders listed in one tree at most
MEDIA_DEPTH = 8  # subfolder levels below a media folder
PACK_DEPTH = 4  # mod packs inside mod packs
CACHED_TREES = 8


@dataclass
class MediaIndex:
    """The image files of one Luanti tree, by the key of their bare names."""

    root: str
    files: dict[str, list[str]] = field(default_factory=dict)  # key -> paths, in Luanti's order
    media_folders: int = 0
    truncated: bool = False  # the walk stopped at MAX_FOLDERS
    listed: dict[str, int] = field(default_factory=dict, repr=False)  # folder -> mtime_ns when listed

    def find(self, key: str, near: str) -> str | None:
        """The file of that key nearest to folder ``near`` (most path in common: the model's own
        mod first), then the one least deep in its folders, then the first walked."""
        paths = self.files.get(key)
        if not paths:
            return None
        near = os.path.abspath(near)
        best, score = None, None
        for p in paths:
            try:
                common = len(os.path.commonpath([p, near]))
            except ValueError:
                common = 0
            rank = (common, -p.count(os.sep))
            if score is None or rank > score:
                best, score = p, rank
        return best

    def is_current(self) -> bool:
        """Whether no folder listed changed since (a file added, removed or renamed in it)."""
        for folder, mtime in self.listed.items():
            try:
                if os.stat(folder).st_mtime_ns != mtime:
                    return False
            except OSError:
                return False
        return True


def _named(folder: str, names: tuple[str, ...]) -> bool:
    return os.path.basename(folder).lower() in names


def _is_world(folder: str) -> bool:
    return os.path.isfile(os.path.join(folder, "world.mt")) or _named(os.path.dirname(folder), ("worlds",))


def tree_root(folder: str) -> str | None:
    """The folder whose mods a model in ``folder`` sees, or None when ``folder`` is not inside
    a mod (``.../mods/NAME/...`` or ``.../worldmods/NAME/...``)."""
    folder = os.path.abspath(folder)
    mods, probe = None, folder
    while os.path.dirname(probe) != probe:
        probe = os.path.dirname(probe)
        if _named(probe, MOD_FOLDERS):
            mods = probe
            break
    if mods is None:
        return None
    above = os.path.dirname(mods)  # a game, a world, a world's own game, or the user's folder
    if _named(mods, ("worldmods",)) or (_named(above, ("game",)) and _is_world(os.path.dirname(above))):
        world = above if _named(mods, ("worldmods",)) else os.path.dirname(above)
        if os.path.isdir(os.path.join(world, "game")) or not _named(os.path.dirname(world), ("worlds",)):
            return world  # a world with its own game loads nothing from elsewhere
        return os.path.dirname(os.path.dirname(world))  # the folder holding worlds/, games/, mods/
    if os.path.isfile(os.path.join(above, "game.conf")) or _named(os.path.dirname(above), ("games",)):
        # A game: its mods and the user's (or the server's) mods beside it are loaded together.
        root = os.path.dirname(above)
        return os.path.dirname(root) if _named(root, ("games",)) else root
    return above


class _Walk:
    """One bounded listing of a tree's media folders into a MediaIndex."""

    def __init__(self, root: str, key: Callable[[str], str], accept: Callable[[str], bool]) -> None:
        self.index = MediaIndex(root)
        self.key = key
        self.accept = accept
        self.budget = MAX_FOLDERS

    def entries(self, folder: str) -> list[os.DirEntry]:
        if self.budget <= 0:
            self.index.truncated = True
            return []
        self.budget -= 1
        try:
            mtime = os.stat(folder).st_mtime_ns
            with os.scandir(folder) as it:
                found = sorted(it, key=lambda e: e.name)
        except OSError:
            return []
        self.index.listed[folder] = mtime
        return found

    @staticmethod
    def dirs(entries: list[os.DirEntry]) -> list[os.DirEntry]:
        out = []
        for e in entries:
            try:
                if e.is_dir() and not e.name.startswith("."):
                    out.append(e)
            except OSError:
                continue
        return out

    def media(self, folder: str) -> None:
        """A media folder and its subfolders, parents first (their files win, as in Luanti)."""
        self.index.media_folders += 1
        level = [folder]
        for _depth in range(MEDIA_DEPTH + 1):
            below = []
            for f in level:
                entries = self.entries(f)
                for e in entries:
                    try:
                        is_file = e.is_file()
                    except OSError:
                        continue
                    if is_file and self.accept(e.name):
                        self.index.files.setdefault(self.key(e.name), []).append(e.path)
                below += [e.path for e in self.dirs(entries) if not e.name.startswith("_")]
            level = below
            if not level:
                break

    def mod(self, entries: list[os.DirEntry]) -> None:
        """A mod's media folders, from the listing of the mod's folder."""
        for e in self.dirs(entries):
            if e.name.lower() in MEDIA_FOLDERS:
                self.media(e.path)

    def mod_folder(self, folder: str, depth: int = 0) -> None:
        """Every mod of a ``mods`` folder (or mod pack), mod packs opened."""
        for e in self.dirs(self.entries(folder)):
            entries = self.entries(e.path)
            names = {x.name.lower() for x in entries}
            if any(n in names for n in MODPACK_FILES) and depth < PACK_DEPTH:
                self.mod_folder(e.path, depth + 1)
            else:
                self.mod(entries)

    def game_or_world(self, folder: str, depth: int = 0) -> None:
        """The mods of a game or a world (and of a world's own game); a game's own textures."""
        entries = self.entries(folder)
        is_game = any(e.name.lower() in ("game.conf", "mods") for e in entries)
        for e in self.dirs(entries):
            name = e.name.lower()
            if name in MOD_FOLDERS:
                self.mod_folder(e.path)
            elif name == "textures" and is_game:
                self.media(e.path)
            elif name == "game" and depth == 0:
                self.game_or_world(e.path, 1)

    def run(self) -> MediaIndex:
        for e in self.dirs(self.entries(self.index.root)):
            name = e.name.lower()
            if name in MOD_FOLDERS:
                self.mod_folder(e.path)
            elif name in ("games", "worlds"):
                for g in self.dirs(self.entries(e.path)):
                    self.game_or_world(g.path)
            elif name == "textures":
                server = os.path.join(e.path, "server")
                if os.path.isdir(server):
                    self.media(server)
            elif name == "game":
                self.game_or_world(e.path, 1)
            else:
                self.game_or_world(e.path)  # a game or world kept right in the tree (a server's)
        return self.index


_CACHE: OrderedDict[tuple, MediaIndex] = OrderedDict()


def media_index(root: str, key: Callable[[str], str], accept: Callable[[str], bool]) -> MediaIndex:
    """The files ``accept`` takes (by name) in the media of the tree at ``root``, by ``key`` of
    their names; walked once and reused while none of the tree's folders changed."""
    root = os.path.abspath(root)
    cache_key = (root, key, accept)
    found = _CACHE.get(cache_key)
    if found is not None and found.is_current():
        _CACHE.move_to_end(cache_key)
        return found
    found = _Walk(root, key, accept).run()
    _CACHE[cache_key] = found
    _CACHE.move_to_end(cache_key)
    while len(_CACHE) > CACHED_TREES:
        _CACHE.popitem(last=False)
    return found


def cached_roots() -> list[str]:
    """The trees whose media are cached, least recently used first."""
    return [k[0] for k in _CACHE]


def forget() -> None:
    """Drop every cached tree (tests, and scripts that rearrange trees between imports)."""
    _CACHE.clear()
