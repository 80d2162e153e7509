# SPDX-License-Identifier: GPL-3.0-or-later
"""One conversion: ``.x`` to ``.x`` through the codec's lossless tree, every other pair through
Blender's scene (our importer then Blender's exporter, or Blender's importer then our
exporter). Blender's exporters write through :mod:`.outputs`, so that a failed write leaves
the old output whole.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import time
import traceback
from pathlib import Path

import bpy

from ..common.file_checks import check_start, not_regular
from ..common.write_policy import WritePolicy
from . import interrupt
from .inputs import BLENDER_FORMATS, FPE_EXT, X_EXT
from .plan import Record, Task, _key, task_policy


class ConversionError(Exception):
    """A file could not be converted; the message is the reason to print."""


@contextlib.contextmanager
def quiet_stdout(enabled: bool = True):
    """Send whatever is printed to stdout meanwhile (glTF's log, Blender's C code) to nowhere.

    Redirected at the file-descriptor level, so C code and subprocess output are caught too.
    """
    if not enabled:
        yield
        return
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no fd 1 at all
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink):
            yield
    finally:
        with contextlib.suppress(Exception):
            sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


@contextlib.contextmanager
def _captured_stderr():
    """Standard error into a temporary file meanwhile, file descriptor 2 and ``sys.stderr``
    alike (Blender prints an operator's traceback through either); yields a function that
    gives what was written."""
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no fd 2 at all
        yield lambda: b""
        return
    with tempfile.TemporaryFile() as cap:
        text_cap = open(cap.fileno(), "w", encoding="utf-8", errors="replace", closefd=False)  # noqa: SIM115
        os.dup2(cap.fileno(), 2)
        try:
            with contextlib.redirect_stderr(text_cap):
                def written() -> bytes:
                    text_cap.flush()
                    cap.seek(0)
                    return cap.read()
                yield written
        finally:
            with contextlib.suppress(Exception):
                text_cap.flush()
                text_cap.close()
            os.dup2(saved, 2)
            os.close(saved)


def _operator(fn, **kw):
    """Call a Blender operator. An operator turns a KeyboardInterrupt raised in its Python code
    into a printed traceback and a RuntimeError: after a Ctrl-C that output is dropped and the
    interruption raised again; otherwise what it printed goes to stderr as usual."""
    error = None
    with _captured_stderr() as printed:
        try:
            result = fn(**kw)
        except RuntimeError as exc:
            error = exc
        output = printed()
    if interrupt.interrupted() or (error is not None and _ends_in_interrupt(str(error))):
        raise KeyboardInterrupt
    if output:
        sys.stderr.write(output.decode("utf-8", "replace"))
        sys.stderr.flush()
    if error is not None:
        raise error
    return result


def _ends_in_interrupt(report: str) -> bool:
    lines = [ln.strip() for ln in report.strip().splitlines() if ln.strip()]
    return bool(lines) and lines[-1].startswith("KeyboardInterrupt")


def convert_task(task: Task, verbose: bool = False) -> Record:
    """Run one conversion; never raises for a bad file (the record says why). A Ctrl-C
    (KeyboardInterrupt) goes through, once the staged output is discarded."""
    start = time.monotonic()
    rec = Record(task.src, task.dst, "ok")
    try:
        with quiet_stdout(not verbose):
            rec.warnings, rec.infos, rec.counts = convert(
                Path(task.src), Path(task.dst), task.fmt, task.float_size, task.import_kw, task.export_kw,
                task.target, task.path_mode, task_policy(task))
    except ConversionError as e:
        rec.status, rec.reason = "failed", str(e)
    except MemoryError:
        rec.status, rec.reason = "failed", "not enough memory for this file"
    except Exception as e:  # one broken file must not stop the batch; the traceback says where
        traceback.print_exc(file=sys.stderr)
        rec.status, rec.reason = "failed", f"{type(e).__name__}: {e}"
    # Some handlers (Cycles' version_update) swallow a KeyboardInterrupt: the run still stops.
    interrupt.check()
    rec.seconds = round(time.monotonic() - start, 3)
    return rec


def convert(src: Path, dst: Path, fmt: str = "txt", float_size: int = 32, import_kw: dict | None = None,
            export_kw: dict | None = None, target: str = "D3DX", path_mode: str = "AUTO",
            policy: WritePolicy | None = None) -> tuple[list[str], list[str], dict[str, int]]:
    """Convert one file; returns (warnings, info lines, counts), raises ConversionError with the
    reason to print.

    ``policy``: what files written beside the output (copied images, a glTF's ``.bin``) may
    replace (write_policy; by default nothing but identical copies)."""
    s_ext, d_ext = src.suffix.lower(), dst.suffix.lower()
    if not os.path.lexists(src) or not src.exists():
        raise ConversionError("no such file")
    odd = not_regular(src)
    if odd:
        raise ConversionError(odd)
    if d_ext == FPE_EXT:
        raise ConversionError("entities (.fpe) are read, not written: export the model, --to .x")
    if X_EXT not in (s_ext, d_ext) and s_ext != FPE_EXT:
        raise ConversionError(f"one side must be .x, not {s_ext or src.name} -> {d_ext or dst.name}")
    for ext in (s_ext, d_ext):
        if ext not in (X_EXT, FPE_EXT, *BLENDER_FORMATS):
            raise ConversionError(f"unsupported extension {ext or '(none)'}")
    if _key(src) == _key(dst):
        raise ConversionError("the output would replace the input")
    if s_ext == FPE_EXT and _key(dst) == _entity_model_key(src):
        raise ConversionError(f"the output would replace the entity's model {dst}")
    from ..xfile_core import XFileError
    from .outputs import OutputError

    policy = policy or WritePolicy()
    try:
        check_start(src, s_ext == X_EXT)  # before any Blender work: empty or foreign files fail at once
        dst.parent.mkdir(parents=True, exist_ok=True)
        if s_ext == d_ext == X_EXT:
            return _x_to_x(src, dst, fmt, float_size, path_mode, policy)
        _operator(bpy.ops.wm.read_homefile, use_empty=True)
        warnings, infos, counts = _load(src, import_kw or {})
        more, more_infos, written = _save(dst, fmt, float_size, export_kw or {}, target, path_mode, policy)
        return warnings + more, infos + more_infos, written or counts
    except (XFileError, OSError, OutputError) as e:
        raise ConversionError(str(e)) from e
    except RuntimeError as e:  # a Blender operator failed; its report is the message
        raise ConversionError(operator_error(str(e))) from e


def operator_error(report: str) -> str:
    """A failed Blender operator's report in one line; a Python traceback in it (glTF and FBX
    report their exceptions so) becomes its exception line."""
    lines = [ln.strip() for ln in report.strip().splitlines() if ln.strip()]
    if not any(ln.startswith("Error: Python: Traceback") or ln.startswith("Traceback (") for ln in lines):
        return " ".join(lines)
    raised = [ln for ln in lines if re.match(r"[A-Za-z_][\w.]*(Error|Exception)\b[^:]*:", ln)]
    return "Blender's exporter or importer failed: " + (raised[-1] if raised else lines[-1])


def _entity_model_key(src: Path) -> str | None:
    """The file key of the model an entity names, when it can be found."""
    from ..fpe.build import find_model, read_entity
    from ..xfile_core import XFileError

    try:
        name = read_entity(str(src)).get("model")
        return _key(Path(find_model(str(src), name))) if name else None
    except (OSError, XFileError):
        return None


def tree_counts(objects) -> dict[str, int]:
    """Frames, meshes and animation sets in a lossless tree's objects (references not counted)."""
    counts = {"frames": 0, "meshes": 0, "animation_sets": 0}
    kinds = {"frame": "frames", "mesh": "meshes", "animationset": "animation_sets"}
    stack = list(objects)
    while stack:
        ob = stack.pop()
        kind = kinds.get(getattr(ob, "template", "").lower())
        if kind:
            counts[kind] += 1
        stack.extend(getattr(ob, "children", ()))
    return counts


def _x_to_x(src: Path, dst: Path, fmt: str, float_size: int, path_mode: str = "AUTO",
            policy: WritePolicy | None = None) -> tuple[list[str], list[str], dict[str, int]]:
    from ..xfile_core import read_tree, write_tree
    from .textures import rewrite_textures

    # The tree keeps every object, even those the model does not type, so nothing is lost; only
    # a Path Mode other than auto rewrites (and with copy, copies) the textures it names.
    tree = read_tree(str(src))
    notes = rewrite_textures(tree, src, dst, path_mode, policy or WritePolicy())
    write_tree(str(dst), tree, format=fmt, float_size=float_size)
    return list(getattr(tree, "warnings", [])) + notes, [], tree_counts(tree.objects)


def _load(src: Path, import_kw: dict) -> tuple[list[str], list[str], dict[str, int]]:
    ext = src.suffix.lower()
    if ext in (X_EXT, FPE_EXT):
        from ..fpe.build import import_fpe
        from ..importer import import_file
        from ..importer.options import ImportOptions

        load = import_fpe if ext == FPE_EXT else import_file
        result = load(bpy.context, str(src), ImportOptions(**import_kw))
        obs = result.objects
        counts = {"objects": len(obs), "meshes": sum(o.type == "MESH" for o in obs),
                  "armatures": sum(o.type == "ARMATURE" for o in obs)}
        return list(result.warnings), list(result.infos), counts
    if ext == ".blend":
        _operator(bpy.ops.wm.open_mainfile, filepath=str(src))
    elif ext in (".glb", ".gltf"):
        _operator(bpy.ops.import_scene.gltf, filepath=str(src))
    elif ext == ".fbx":
        _operator(bpy.ops.import_scene.fbx, filepath=str(src))
    elif ext == ".obj":
        _operator(bpy.ops.wm.obj_import, filepath=str(src))
    return [], [], {}


def _save(dst: Path, fmt: str, float_size: int, export_kw: dict, target: str = "D3DX",
          path_mode: str = "AUTO",
          policy: WritePolicy | None = None) -> tuple[list[str], list[str], dict[str, int]]:
    ext = dst.suffix.lower()
    policy = policy or WritePolicy()
    if ext == X_EXT:
        from ..exporter import export_file
        from ..exporter.targets import imported_scale, options_for

        # The target's options, with the encoding, texture paths and animation flags asked for.
        # A .x input is written back at its own size.
        options = options_for(target, imported_scale(bpy.context.scene), format=fmt, float_size=float_size,
                              path_mode=path_mode, **export_kw)
        result = export_file(bpy.context, str(dst), options, policy)
        counts = {k: getattr(result, k) for k in ("frames", "meshes", "vertices", "faces", "materials")}
        return list(result.warnings), list(result.infos), counts
    from .outputs import Staged

    # Blender's exporters write in place: to a temporary name here, checked, then renamed.
    staged = Staged(dst, policy)
    try:
        path = str(staged.path)
        if ext == ".blend":
            _operator(bpy.ops.wm.save_as_mainfile, filepath=path, copy=True)
        elif ext in (".glb", ".gltf"):
            gltf_format = 'GLB' if ext == ".glb" else 'GLTF_SEPARATE'
            _operator(bpy.ops.export_scene.gltf, filepath=path, export_format=gltf_format)
        elif ext == ".fbx":
            _operator(bpy.ops.export_scene.fbx, filepath=path)
        elif ext == ".obj":
            _operator(bpy.ops.wm.obj_export, filepath=path)
        staged.commit()
    finally:
        staged.discard()
    return [], [], {}
