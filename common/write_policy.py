# SPDX-License-Identifier: GPL-3.0-or-later
"""Which files an export may create or replace beside its output. No bpy here.

Copies of images (Path Mode Copy) and the files Blender's exporters write beside theirs (a
glTF's ``.bin`` and textures, an OBJ's ``.mtl``) land in the output's folder under names the
model chose, so a model must not decide what they replace. Such a file never replaces an
output or input of the same run (another model's ``a.x``), nor a file that was already there
unless the user asked for it (``x_convert --overwrite``), nor a file written since the run
began; a file with the same bytes is simply kept. Where a name is taken, the next free
``NAME_1.EXT``, ``NAME_2.EXT``... is used, and the reference names that one.
"""

from __future__ import annotations

import filecmp
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

NAME_MAX = 255  # bytes in one file name on the usual file systems

# What a target can do with a companion file; "" (falsy): the name is taken.
NEW, SAME, REPLACE, TAKEN = "new", "same", "replace", ""


def path_key(path: str | os.PathLike) -> str:
    """A path as the file system compares it (links resolved, case folded where it is)."""
    return os.path.normcase(os.path.realpath(path))


@dataclass(frozen=True)
class WritePolicy:
    """What companion files may do: replace other files (``overwrite``), never ``reserved`` ones
    (path keys), never files changed since ``since_ns`` (``time.time_ns()`` at the run's start)."""

    overwrite: bool = False
    reserved: frozenset[str] = field(default_factory=frozenset)
    since_ns: int | None = None

    def reserving(self, paths: Iterable[str | os.PathLike]) -> WritePolicy:
        """This policy with ``paths`` reserved too (an export's own outputs)."""
        return WritePolicy(self.overwrite, self.reserved | {path_key(p) for p in paths}, self.since_ns)

    def verdict(self, target: str, same: Callable[[str], bool]) -> str:
        """NEW, SAME (``same(target)``: the file there holds these bytes), REPLACE or TAKEN."""
        if path_key(target) in self.reserved:
            return TAKEN
        try:
            st = os.stat(target)
        except FileNotFoundError:
            return NEW
        except OSError:
            return TAKEN
        if not os.path.isfile(target):
            return TAKEN
        if same(target):
            return SAME
        recent = self.since_ns is not None and st.st_mtime_ns >= self.since_ns
        return REPLACE if self.overwrite and not recent else TAKEN


def same_file(source: str) -> Callable[[str], bool]:
    """``same`` for :meth:`WritePolicy.verdict`: the target holds the bytes of file ``source``."""
    def same(target: str) -> bool:
        try:
            return filecmp.cmp(source, target, shallow=False)
        except OSError:
            return False
    return same


def same_bytes(data: bytes) -> Callable[[str], bool]:
    """``same`` for :meth:`WritePolicy.verdict`: the target holds ``data``."""
    def same(target: str) -> bool:
        try:
            if os.path.getsize(target) != len(data):
                return False
            with open(target, "rb") as fh:
                return fh.read() == data
        except OSError:
            return False
    return same


def numbered(name: str, n: int) -> str:
    """``NAME_n.EXT`` for ``NAME.EXT`` (n > 0), the stem cut so that the name fits NAME_MAX bytes."""
    if n <= 0:
        return name
    stem, ext = os.path.splitext(name)
    tail = f"_{n}{ext}"
    room = NAME_MAX - len(os.fsencode(tail))
    raw = os.fsencode(stem)
    if len(raw) > room:
        stem = raw[:room].decode("utf-8", "ignore")
    return stem + tail


def free_name(folder: str, name: str, policy: WritePolicy, same: Callable[[str], bool],
              taken: Callable[[str], bool] = lambda n: False) -> tuple[str, str]:
    """(file name, verdict) of the first of ``name``, ``name_1``... in ``folder`` that the policy
    lets this content have and ``taken`` (names already given out) does not exclude."""
    n = 0
    while True:
        candidate = numbered(name, n)
        if not taken(candidate):
            verdict = policy.verdict(os.path.join(folder, candidate), same)
            if verdict:
                return candidate, verdict
        n += 1
