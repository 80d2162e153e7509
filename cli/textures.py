# SPDX-License-Identifier: GPL-3.0-or-later
"""Texture paths of a re-encoded `.x` tree: x_convert ``.x -> .x`` with ``--path-mode``.

A re-encode writes the tree back as it was read, so with the default (auto) every
TextureFilename keeps its string. The other modes do what the exporter's Path Mode does:
each name (both parts of an MMD ``color*sphere`` name) is looked for as the importer looks
for textures (importer/textures.py), then written absolute, relative to the output's
folder, as its own path was (match), as a bare file name (strip), or, with copy, copied
beside the output and written as its bare name: only files whose bytes are an image
format's, under a name the write policy allows (never an output or input of the run, nor
another file unless ``--overwrite``: ``NAME_1.EXT`` then). A name whose file is not found
keeps its string, with a warning.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..common import image_files
from ..common.write_policy import SAME, WritePolicy, free_name, same_file
from ..xfile_core.tree import DataObject, Document

MODES = ("AUTO", "ABSOLUTE", "RELATIVE", "MATCH", "STRIP", "COPY")


def _texture_objects(objects: list) -> list[DataObject]:
    out, stack = [], list(objects)
    while stack:
        ob = stack.pop()
        if isinstance(ob, DataObject):
            if ob.is_a("TextureFilename") and isinstance(ob.members.get("filename"), str):
                out.append(ob)
            stack.extend(ob.children)
    return out


def _slashed(path: str) -> str:
    return path.replace("\\", "/")


def _is_absolute(name: str) -> bool:
    n = name.strip().replace("\\", "/")
    return n.startswith("/") or (len(n) > 2 and n[1] == ":" and n[2] == "/")


class _Rewriter:
    def __init__(self, src: Path, dst: Path, mode: str, policy: WritePolicy) -> None:
        from ..common.texture_search import TextureFinder

        self.finder = TextureFinder(os.path.dirname(os.path.abspath(src)))
        self.out_dir = os.path.dirname(os.path.abspath(dst))
        self.mode = mode
        self.policy = policy.reserving([dst])
        self.copied: dict[str, str] = {}  # source file -> name written beside the output
        self.warnings: list[str] = []

    def _warn(self, msg: str) -> None:
        if msg not in self.warnings:
            self.warnings.append(msg)

    def name(self, part: str) -> str:
        """What to write for one texture name."""
        from ..common.texture_search import name_variants

        if self.mode == "STRIP":
            return _slashed(part).rsplit("/", 1)[-1]
        found = self.finder.find(part, name_variants(part), substitute=False)
        if found is None:
            self._warn(f"texture '{part}' not found in {self.finder.where_looked(False)}; its name is kept")
            return part
        path = found.path
        if self.mode == "COPY":
            return self._copy(part, path)
        if self.mode == "ABSOLUTE" or (self.mode == "MATCH" and _is_absolute(part)):
            return _slashed(os.path.abspath(path))
        try:
            return _slashed(os.path.relpath(path, self.out_dir))
        except ValueError:  # another drive
            return _slashed(os.path.abspath(path))

    def _copy(self, part: str, path: str) -> str:
        from ..xfile_core.writer import write_atomically

        if path in self.copied:
            return self.copied[path]
        with open(path, "rb") as fh:
            data = fh.read()
        if image_files.image_format(data[:image_files.HEAD_BYTES]) is None:
            self._warn(f"texture '{part}': the file '{path}' is not an image; not copied, its name is kept")
            return part
        base = os.path.basename(path)
        same = same_file(path)
        name, verdict = free_name(self.out_dir, base, self.policy, same,
                                  taken=lambda n: n in self.copied.values())
        if name != base:
            self._warn(f"texture '{part}': '{os.path.join(self.out_dir, base)}' is another file or an "
                       f"output, and is kept; the image is copied as '{name}'")
        target = os.path.join(self.out_dir, name)
        if verdict != SAME and os.path.abspath(path) != os.path.abspath(target):
            write_atomically(target, [data])
        self.copied[path] = name
        return name


def rewrite_textures(doc: Document, src: Path, dst: Path, mode: str, policy: WritePolicy) -> list[str]:
    """Rewrite ``doc``'s TextureFilename strings for Path Mode ``mode`` (copying images with
    COPY) as the file ``src`` is re-encoded to ``dst``; the warnings. AUTO changes nothing."""
    if mode == "AUTO":
        return []
    rw = _Rewriter(src, dst, mode, policy)
    for ob in _texture_objects(doc.objects):
        raw = ob.members["filename"]
        parts = raw.split("*")
        new = []
        for p in parts:
            out = rw.name(p.strip()) if p.strip() else p
            new.append(p if out == p.strip() else out)
        if new != parts:
            ob.members["filename"] = "*".join(new)
    return rw.warnings
