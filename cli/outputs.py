# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert's outputs from Blender's exporters, staged so that an old output is never harmed.

Blender's exporters write in place: on a full disk a good ``.glb`` or ``.fbx`` was truncated, a
``.gltf``'s ``.bin`` cut short beside its old ``.gltf``, and an ``.obj`` cut mid-line (its
``.mtl`` empty) was even reported ok, since the OBJ exporter does not check its writes. So an
exporter writes to a temporary name in the output's folder (a ``.gltf`` into a temporary
folder there, with its own name: it names its ``.bin`` and images after it), relative paths
stay what they are beside the output, and :meth:`Staged.commit` then:

1. checks what was written: every file non-empty and below the process's file size limit,
   the disk not full, and the format's own frame (glb magic and length, glTF JSON and buffer
   sizes, FBX header and footer, .blend header, an OBJ that ends its last line and its .mtl);
2. syncs every file to the disk;
3. renames the companions (``.bin``, images, ``.mtl``) into place under names the write
   policy allows (write_policy: never an output or input of the run, nor another file unless
   ``--overwrite``; a taken name becomes ``NAME_1.EXT`` and the reference in the glTF or OBJ
   is rewritten), then the output itself.

Any failure raises OutputError; :meth:`Staged.discard` removes what was staged, so the old
outputs are left as they were. Temporary names are short (``xfile_core.atomic``), so a legal
255-byte output name works, and carry the process id, so a killed worker's leftovers can be
removed (:func:`remove_leftovers`). No bpy here.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
from pathlib import Path

from ..common.write_policy import SAME, WritePolicy, free_name, same_file
from ..xfile_core.atomic import file_mode, fsync_folder, fsync_path, temp_prefix

GLB_MAGIC = b"glTF"
FBX_MAGIC = b"Kaydara FBX Binary  \x00"
FBX_FOOTER = bytes.fromhex("f85a8c6adef5d97eece90ce3758f290b")
BLEND_MAGICS = (b"BLENDER", b"\x28\xb5\x2f\xfd")  # plain, zstd-compressed


class OutputError(Exception):
    """An output could not be written or did not check out; the message is the reason."""


class Staged:
    """One output of a Blender exporter: where to export to (``path``), then :meth:`commit`."""

    def __init__(self, dst: Path, policy: WritePolicy) -> None:
        self.dst = Path(dst)
        self.ext = self.dst.suffix.lower()
        self.policy = policy
        self.folder = self.dst.parent
        self.token = temp_prefix() + secrets.token_hex(4)
        self.dir: Path | None = None
        if self.ext == ".gltf":
            self.dir = self.folder / self.token
            self.dir.mkdir()
            self.path = self.dir / self.dst.name
        else:
            self.path = self.folder / (self.token + self.ext)

    # --- what was written --------------------------------------------------------------------

    def companions(self) -> list[Path]:
        """The files the exporter wrote beside the output."""
        if self.dir is not None:
            return sorted(p for p in self.dir.iterdir() if p != self.path)
        if self.ext == ".obj":
            mtl = self.path.with_suffix(".mtl")
            return [mtl] if mtl.exists() else []
        return []

    def check(self) -> None:
        """OutputError unless what was written is whole (see the module docstring)."""
        if not self.path.is_file():
            raise OutputError("the exporter wrote no file")
        files = [self.path, *self.companions()]
        if _disk_full(self.folder):
            raise OutputError(f"the disk holding {self.folder} is full")
        limit = _file_size_limit()
        for p in files:
            size = p.stat().st_size
            if limit is not None and size >= limit:
                raise OutputError(f"the {self._label(p)} reached the file size limit "
                                  f"({limit} bytes, ulimit -f)")
            if size == 0:
                raise OutputError(f"the exporter wrote an empty {self._label(p)}")
        check = _CHECKS.get(self.ext)
        if check is not None:
            check(self)

    def _label(self, p: Path) -> str:
        return "output" if p == self.path else self._wanted_name(p)

    # --- into place --------------------------------------------------------------------------

    def commit(self) -> None:
        """Check, sync and rename everything into place; OutputError when anything fails.

        Everything that can fail (the checks, a rewritten reference, the syncs) comes before
        the first rename, so a failure leaves every old file as it was."""
        try:
            self.check()
            plan = self._plan_companions()
            main = self._main_file({p.name: target.name for p, target, _ in plan})
            moving = [(p, target) for p, target, verdict in plan if verdict != SAME]
            for p in [main, *(p for p, _ in moving)]:
                fsync_path(str(p))
            for p, target in moving:
                os.chmod(p, file_mode(str(target)))
                os.replace(p, target)
            os.chmod(main, file_mode(str(self.dst)))
            os.replace(main, self.dst)
            fsync_folder(str(self.folder))
        except OSError as exc:
            raise OutputError(f"cannot write {exc.filename or self.dst}: {exc.strerror or exc}") from None

    def _plan_companions(self) -> list[tuple[Path, Path, str]]:
        """(staged file, where it goes, verdict) per companion, under names the policy allows
        (SAME: the same bytes are there already, nothing to move)."""
        plan: list[tuple[Path, Path, str]] = []
        taken: set[str] = set()
        for p in self.companions():
            name, verdict = free_name(str(self.folder), self._wanted_name(p), self.policy, same_file(str(p)),
                                      taken=lambda n: n in taken)
            taken.add(name)
            plan.append((p, self.folder / name, verdict))
        return plan

    def _main_file(self, renames: dict[str, str]) -> Path:
        """The staged output to rename into place, rewritten where it names its companions."""
        if self.ext == ".obj":
            return self._rewritten_obj(renames)
        if self.ext == ".gltf":
            return self._rewritten_gltf(renames)
        return self.path

    def _wanted_name(self, companion: Path) -> str:
        """A companion's own name beside the output: an OBJ's .mtl after the output's stem."""
        if self.ext == ".obj":
            return self.dst.stem + companion.suffix
        return companion.name

    def _rewritten_obj(self, renames: dict[str, str]) -> Path:
        """The OBJ with its ``mtllib`` naming the placed .mtl (its temporary name is in it)."""
        old_mtl = self.path.with_suffix(".mtl").name
        if old_mtl not in renames:
            return self.path
        out = self.folder / (self.token + "-obj.obj")
        with open(self.path, "rb") as src, open(out, "wb") as dst:
            head = src.read(1 << 16)
            line = b"mtllib " + os.fsencode(old_mtl)
            at = head.find(line)
            if at < 0:
                raise OutputError("the OBJ names no mtllib it wrote")
            dst.write(head[:at] + b"mtllib " + os.fsencode(renames[old_mtl]) + head[at + len(line):])
            shutil.copyfileobj(src, dst, 1 << 20)
            dst.flush()
            os.fsync(dst.fileno())
        return out

    def _rewritten_gltf(self, renames: dict[str, str]) -> Path:
        """The glTF with its buffer and image URIs naming the placed files where they moved."""
        moved = {old: new for old, new in renames.items() if old != new}
        if not moved:
            return self.path
        doc = _gltf_json(self.path)
        for item in (*doc.get("buffers", ()), *doc.get("images", ())):
            uri = item.get("uri")
            if isinstance(uri, str) and uri in moved:
                item["uri"] = moved[uri]
        out = self.dir / (self.token + ".gltf")
        out.write_text(json.dumps(doc, indent=2, ensure_ascii=False), encoding="utf-8")
        fsync_path(str(out))
        return out

    def discard(self) -> None:
        """Remove whatever is still staged (nothing of the old outputs)."""
        if self.dir is not None:
            shutil.rmtree(self.dir, ignore_errors=True)
        for p in self.folder.glob(self.token + "*"):
            if p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
            else:
                p.unlink(missing_ok=True)


def remove_leftovers(folder: Path, pid: int) -> None:
    """Remove the staged files a killed process ``pid`` left in ``folder``."""
    for p in Path(folder).glob(temp_prefix(pid) + "*"):
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


def _file_size_limit() -> int | None:
    try:
        import resource
    except ImportError:  # Windows
        return None
    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    return None if soft == resource.RLIM_INFINITY else int(soft)


def _disk_full(folder: Path) -> bool:
    try:
        st = os.statvfs(folder)
    except (AttributeError, OSError):  # Windows has no statvfs
        return False
    return st.f_bavail == 0


def _head_tail(path: Path, n: int) -> tuple[bytes, bytes]:
    with open(path, "rb") as fh:
        head = fh.read(n)
        fh.seek(max(0, path.stat().st_size - n))
        return head, fh.read(n)


def _check_glb(st: Staged) -> None:
    head, _ = _head_tail(st.path, 12)
    size = st.path.stat().st_size
    if head[:4] != GLB_MAGIC or int.from_bytes(head[8:12], "little") != size:
        raise OutputError("the written .glb is not whole (its header does not give its length)")


def _gltf_json(path: Path) -> dict:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise OutputError(f"the written .gltf is not whole JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise OutputError("the written .gltf is not a glTF document")
    return doc


def _check_gltf(st: Staged) -> None:
    doc = _gltf_json(st.path)
    for buf in doc.get("buffers", ()):
        uri = buf.get("uri")
        if isinstance(uri, str) and not uri.startswith("data:"):
            p = st.dir / uri
            if not p.is_file() or p.stat().st_size < int(buf.get("byteLength", 0)):
                raise OutputError(f"the .gltf's buffer {uri} is missing or short")
    for img in doc.get("images", ()):
        uri = img.get("uri")
        if isinstance(uri, str) and not uri.startswith("data:") and not (st.dir / uri).is_file():
            raise OutputError(f"the .gltf's image {uri} was not written")


def _check_fbx(st: Staged) -> None:
    head, tail = _head_tail(st.path, 32)
    if not (head.startswith(FBX_MAGIC) and tail.endswith(FBX_FOOTER)):
        raise OutputError("the written .fbx is not whole (no FBX header or footer)")


def _check_blend(st: Staged) -> None:
    head, _ = _head_tail(st.path, 7)
    if not head.startswith(BLEND_MAGICS):
        raise OutputError("the written .blend has no .blend header")


def _check_obj(st: Staged) -> None:
    head, tail = _head_tail(st.path, 1 << 12)
    if not tail.endswith(b"\n"):
        raise OutputError("the written .obj ends in the middle of a line")
    if b"\nmtllib " in b"\n" + head and not st.path.with_suffix(".mtl").is_file():
        raise OutputError("the .obj's .mtl was not written")


_CHECKS = {".glb": _check_glb, ".gltf": _check_gltf, ".fbx": _check_fbx, ".blend": _check_blend,
           ".obj": _check_obj}
