# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert's inputs: files, folders, globs and ``@LIST`` files, each file once. No bpy here.

Folders are walked and ``**`` globs expanded here rather than by ``os.walk``/``glob``, which
either skip linked folders or follow link loops until the path is too long (a folder with two
loops ran for minutes at over a gigabyte and gave one file 41 times). Linked folders are
followed, but no folder is entered twice (by device and inode), and no file is given twice
however many names lead to it. Named pipes and devices are inputs that cannot be converted:
``file_checks.not_regular`` says what they are, and nothing here opens them.
"""

from __future__ import annotations

import fnmatch
import os
import re
from collections.abc import Iterator
from pathlib import Path

from ..common.file_checks import not_regular

X_EXT = ".x"
FPE_EXT = ".fpe"
BLENDER_FORMATS = (".blend", ".glb", ".gltf", ".fbx", ".obj")
_GLOB_CHARS = set("*?[")


def readable_extensions(to: str, entities: bool = False) -> tuple[str, ...]:
    """The extensions a folder is searched for: whatever converts to ``to``; with ``entities``
    the entity files (``.fpe``) alone, which name the models."""
    if entities:
        return (FPE_EXT,)
    return (X_EXT, *BLENDER_FORMATS) if to == X_EXT else (X_EXT,)


def _identity(path: Path) -> tuple:
    """What makes two names one file: (device, inode), or the resolved path when there is none."""
    try:
        st = os.stat(path)
        return (st.st_dev, st.st_ino)
    except OSError:
        return (os.path.normcase(os.path.realpath(path)),)


def _scandir(folder: Path) -> list[os.DirEntry]:
    try:
        with os.scandir(folder) as it:
            return sorted(it, key=lambda e: e.name)
    except OSError:
        return []


def _is_dir(entry: os.DirEntry) -> bool:
    try:
        return entry.is_dir()  # follows links
    except OSError:
        return False


def _folders(top: Path, skip: tuple | None, seen: set[tuple], hidden: bool = True) -> Iterator[Path]:
    """``top`` and every folder below it, top-down in sorted order; links followed, none twice
    (``seen``: identities already entered); ``hidden``: also folders whose names start with '.'."""
    stack = [top]
    while stack:
        folder = stack.pop()
        ident = _identity(folder)
        if ident in seen or ident == skip:
            continue
        seen.add(ident)
        yield folder
        stack.extend(Path(e.path) for e in reversed(_scandir(folder))
                     if (hidden or not e.name.startswith(".")) and _is_dir(e))


def walk(folder: Path, exts: tuple[str, ...], skip: Path | None = None) -> list[Path]:
    """Every file below ``folder`` with one of ``exts`` (any case), in sorted order; nothing below
    ``skip`` (the output folder, so that a second run does not convert its own outputs)."""
    skip_id = _identity(skip) if skip is not None and skip.exists() else None
    files = []
    for sub in _folders(folder, skip_id, set()):
        files.extend(Path(e.path) for e in _scandir(sub)
                     if os.path.splitext(e.name)[1].lower() in exts and not _is_dir(e))
    return files


def _split(pattern: str) -> tuple[Path, list[str]]:
    """The folder a glob starts from (its parts without wildcards) and the parts left."""
    parts = re.split(r"[/\\]+" if os.sep == "\\" else "/+", pattern)
    anchor = Path(os.sep) if pattern.startswith(("/", os.sep)) else Path()
    if parts and parts[0] == "":
        parts = parts[1:]
    if os.sep == "\\" and parts and re.fullmatch(r"[A-Za-z]:", parts[0]):
        anchor, parts = Path(parts[0] + "\\"), parts[1:]
    i = 0
    while i < len(parts) - 1 and not (_GLOB_CHARS & set(parts[i])):
        i += 1
    return anchor.joinpath(*parts[:i]) if parts[:i] else anchor, [p for p in parts[i:] if p]


def _visible(name: str, part: str) -> bool:
    """As glob does: wildcards match hidden names only when the pattern part starts with '.'."""
    return not name.startswith(".") or part.startswith(".")


def glob_paths(pattern: str) -> list[Path]:
    """The paths ``pattern`` matches, sorted, each once: ``*``, ``?``, ``[...]`` within a name,
    ``**`` for any number of folders (links followed, no folder twice)."""
    base, parts = _split(pattern)
    found: dict[tuple, Path] = {}
    visited: set[tuple] = set()  # (part index, folder identity): each folder once per ``**``

    def match(folder: Path, i: int) -> None:
        if i == len(parts):
            found.setdefault(_identity(folder), folder)
            return
        part = parts[i]
        if part == "**":
            for sub in _folders(folder, None, set(), hidden=False):
                key = (i, _identity(sub))
                if key not in visited:
                    visited.add(key)
                    match(sub, i + 1)
            return
        if not (_GLOB_CHARS & set(part)):
            nxt = folder / part
            if os.path.lexists(nxt) and (i + 1 == len(parts) or nxt.is_dir()):
                match(nxt, i + 1)
            return
        for entry in _scandir(folder):
            wanted = _visible(entry.name, part) and fnmatch.fnmatch(entry.name, part)
            if wanted and (i + 1 == len(parts) or _is_dir(entry)):
                match(Path(entry.path), i + 1)

    if base.is_dir() or not parts:
        match(base, 0)
    return sorted(found.values(), key=str)


def has_glob(arg: str) -> bool:
    """Whether an argument holds wildcards."""
    return bool(_GLOB_CHARS & set(arg))


def expand_inputs(args: list[str], to: str, out_dir: Path | None = None, entities: bool = False,
                  exts: tuple[str, ...] | None = None
                  ) -> tuple[list[tuple[Path, Path | None]], list[tuple[str, str]]]:
    """(input file, the folder argument it was found under or None) in order, each file once, and
    (argument, problem).

    Folders are walked recursively in sorted order (``out_dir`` left out); globs are expanded;
    ``@LIST`` reads one path a line (blank lines and ``#`` comments skipped), relative to the
    current folder. A file reached again by another name (a link, a second argument) is left out.
    ``exts``: the extensions folders are searched for, instead of :func:`readable_extensions`.
    """
    found: list[tuple[Path, Path | None]] = []
    seen: set[tuple] = set()
    problems: list[tuple[str, str]] = []
    exts = exts or readable_extensions(to, entities)
    pending = list(args)
    lists: set[tuple] = set()

    def add(path: Path, root: Path | None) -> None:
        ident = _identity(path)
        if ident not in seen:
            seen.add(ident)
            found.append((path, root))

    while pending:
        arg = pending.pop(0)
        if arg.startswith("@") and len(arg) > 1:
            listing = Path(arg[1:])
            if _identity(listing) in lists:
                problems.append((arg, "the list names itself"))
                continue
            lists.add(_identity(listing))
            why = not_regular(listing) if listing.exists() else ""
            if why:
                problems.append((arg, f"cannot read the list: {why}"))
                continue
            try:
                text = listing.read_text(encoding="utf-8-sig")
            except (OSError, UnicodeDecodeError) as e:
                problems.append((arg, f"cannot read the list: {getattr(e, 'strerror', None) or e}"))
                continue
            lines = [ln.strip() for ln in text.splitlines()]
            pending[:0] = [ln for ln in lines if ln and not ln.startswith("#")]
            continue
        path = Path(arg)
        if path.is_dir():
            for f in walk(path, exts, out_dir):
                add(f, path)
            continue
        if not os.path.lexists(path) and has_glob(arg):
            matches = glob_paths(arg)
            if not matches:
                problems.append((arg, "no file matches"))
            pending[:0] = [str(m) for m in matches]
            continue
        add(path, None)
    return found, problems
