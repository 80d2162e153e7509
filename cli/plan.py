# SPDX-License-Identifier: GPL-3.0-or-later
"""Which input goes where: the tasks of a run, planned before any conversion (no bpy).

Outputs never replace an input, and an existing output is skipped unless ``--overwrite``; no
file written beside an output (copied images, a glTF's ``.bin``) replaces another output or
input of the run (:mod:`..common.write_policy`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..common.file_checks import not_regular
from ..common.write_policy import WritePolicy, path_key
from ..xfile_core.header import FORMATS
from .arguments import animation_options, parse_shard
from .inputs import FPE_EXT, X_EXT, expand_inputs


@dataclass
class Task:
    """One input, where it goes and how."""

    src: str
    dst: str
    fmt: str = "txt"
    float_size: int = 32
    path_mode: str = "AUTO"  # texture paths in written .x files (the export operator's Path Mode)
    target: str = "D3DX"  # the consumer of .x files exported from a Blender scene (exporter/targets.py)
    import_kw: dict = field(default_factory=dict)  # ImportOptions of the animation flags
    export_kw: dict = field(default_factory=dict)  # ExportOptions of the animation flags
    # What files written beside the output may replace (write_policy): others only with
    # --overwrite, never the run's inputs and outputs (listed in reserved_file) nor files
    # written since the run began (since_ns).
    overwrite: bool = False
    reserved_file: str = ""
    since_ns: int = 0
    # x_convert --asset-library: the input becomes an asset .blend (cli/library/plan.py says what
    # is in here); empty for a conversion.
    asset: dict = field(default_factory=dict)


@dataclass
class Record:
    """What happened to one input: the line of ``--report``."""

    input: str
    output: str | None
    status: str  # "ok", "failed" or "skipped"
    reason: str = ""
    warnings: list[str] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    asset: dict = field(default_factory=dict)  # --asset-library: name, catalog, tags, preview time...
    infos: list[str] = field(default_factory=list)  # what the importer and exporter chose (--verbose)


def strip_encoding(stem: str) -> str:
    """``Cube.bzip`` -> ``Cube``: a stem without the encoding infix x_convert adds."""
    base, dot, infix = stem.rpartition(".")
    return base if dot and base and infix.lower() in FORMATS else stem


def output_path(src: Path, to: str, out_dir: Path | None, fmt: str, root: Path | None = None) -> Path:
    """Where ``src`` goes for target extension ``to``.

    The stem keeps its case and the extension is lower case. A ``.x`` beside an input
    ``.x`` (any case) or entity ``.fpe`` is called ``STEM.FORMAT.x``; an encoding already in a ``.x`` stem is
    replaced rather than repeated. ``root``: the folder argument ``src`` was found under,
    whose sub-folders are kept below ``out_dir``.
    """
    ext = (to if to.startswith(".") else "." + to).lower()
    stem = src.stem
    if ext == X_EXT and src.suffix.lower() == X_EXT:
        stem = strip_encoding(stem)
    folder = src.parent
    if out_dir is not None:
        folder = out_dir
        if root is not None:
            with contextlib.suppress(ValueError):
                folder = out_dir / src.parent.relative_to(root)
    # Beside its input, a .x is NAME.FORMAT.x: never the input itself, nor an entity's model.
    if ext == X_EXT and src.suffix.lower() in (X_EXT, FPE_EXT) and _same_dir(folder, src.parent):
        return folder / f"{stem}.{fmt}{X_EXT}"
    return folder / (stem + ext)


def _same_dir(a: Path, b: Path) -> bool:
    return os.path.normcase(os.path.abspath(a)) == os.path.normcase(os.path.abspath(b))


_key = path_key  # a path as the file system compares it


def _has_encoding(src: Path) -> bool:
    """True for ``NAME.bzip.x`` and the like: a name x_convert gives its outputs."""
    return src.suffix.lower() == X_EXT and strip_encoding(src.stem) != src.stem


def plan(args: argparse.Namespace) -> list[Task | Record]:
    """One entry per input, in input order: a Task to run, or the Record of an input already
    settled (failed before it started: missing, or its output would replace an input; skipped)."""
    to = (args.to or X_EXT) if not args.output else Path(args.output).suffix or X_EXT
    out_dir = Path(args.out_dir) if args.out_dir else None
    found, problems = expand_inputs(args.files, to.lower() if to.startswith(".") else "." + to.lower(),
                                    out_dir, args.entities)
    if args.shard:
        shard, count = parse_shard(args.shard)
        found = found[shard - 1::count]
    inputs = {_key(src): src for src, _ in found}
    items: list[Task | Record] = [Record(arg, None, "failed", why) for arg, why in problems]
    outputs: dict[str, Path] = {}  # output -> the input that produced it
    planned: dict[str, int] = {}  # output -> index of its Task in items
    for src, root in found:
        dst = Path(args.output) if args.output else output_path(src, args.to or X_EXT, out_dir,
                                                                  args.format, root)
        odd = not_regular(src)  # a named pipe or a device: never opened, no worker started for it
        if odd:
            items.append(Record(str(src), str(dst), "failed", odd))
            continue
        k = _key(dst)
        if not args.output and k == _key(src):  # NAME.bzip.x again to bzip: it is its own output
            items.append(Record(str(src), str(dst), "skipped", f"its name already says {args.format}"))
            continue
        if k in inputs and (args.overwrite or args.output):
            what = "itself" if _key(inputs[k]) == _key(src) else f"the input {inputs[k]}"
            items.append(Record(str(src), str(dst), "failed", f"the output {dst} would replace {what}"))
            continue
        earlier = outputs.setdefault(k, src)
        if earlier is not src:
            # NAME.bzip.x beside NAME.x (an earlier run's output): NAME.x is the one to convert.
            if _has_encoding(src):
                items.append(Record(str(src), str(dst), "skipped", f"{earlier} gives the same output"))
                continue
            if not _has_encoding(earlier):
                why = f"{dst} is already the output of {earlier}"
                items.append(Record(str(src), str(dst), "failed", why))
                continue
            if k in planned:
                why = f"{src} gives the same output"
                items[planned.pop(k)] = Record(str(earlier), str(dst), "skipped", why)
            outputs[k] = src
        if dst.exists() and not args.overwrite and src.is_file():
            items.append(Record(str(src), str(dst), "skipped", f"{dst} exists (--overwrite replaces it)"))
            continue
        path_mode = args.path_mode.upper()
        import_kw, export_kw = animation_options(args)
        planned[k] = len(items)
        items.append(Task(str(src), str(dst), args.format, int(args.float_size), path_mode, args.target,
                          import_kw, export_kw, overwrite=bool(args.overwrite)))
    return items


def prepare_outputs(args: argparse.Namespace) -> str:
    """Make ``--out-dir`` (or ``--asset-library``) and ``--report``'s folder before any
    conversion; "" when they are usable, else the one line that says why not (x_convert then
    stops with exit code 2: a batch must not convert everything to fail at the end, nor end in
    a traceback)."""
    library = getattr(args, "asset_library", None)
    for flag, value in (("--out-dir", args.out_dir), ("--asset-library", library)):
        if value:
            why = _folder_problem(Path(value))
            if why:
                return f"{flag} {value}{why}"
    if args.report:
        report = Path(args.report)
        if report.is_dir():
            return f"--report {report} is a folder, not a file"
        why = _folder_problem(report.parent if str(report.parent) else Path("."))
        if why:
            return f"--report {report}: its folder{why}"
    return ""


def _folder_problem(folder: Path) -> str:
    """Make ``folder`` (and its parents); "" when it is a writable folder, else the tail of a line."""
    if folder.exists() and not folder.is_dir():
        return " is a file, not a folder"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        return " is a file, not a folder"
    except OSError as exc:
        return f": cannot be made ({exc.strerror or exc})"
    if not os.access(folder, os.W_OK | os.X_OK):
        return " is not writable"
    return ""


def reserved_paths(items: list[Task | Record], args: argparse.Namespace) -> list[str]:
    """The path keys of the run's inputs and outputs (and its report): nothing written beside an
    output may replace them."""
    paths = [p for it in items for p in ((it.src, it.dst) if isinstance(it, Task) else (it.input, it.output))
             if p]
    if args.report:
        paths.append(args.report)
    return sorted({_key(Path(p)) for p in paths})


_RESERVED: dict[str, frozenset[str]] = {}  # reserved_file -> its paths, read once per process


def task_policy(task: Task) -> WritePolicy:
    """The write policy of a task: what the files written beside its output may replace."""
    reserved = frozenset()
    if task.reserved_file:
        reserved = _RESERVED.get(task.reserved_file)
        if reserved is None:
            with open(task.reserved_file, encoding="utf-8") as fh:
                reserved = _RESERVED[task.reserved_file] = frozenset(json.load(fh))
    return WritePolicy(task.overwrite, reserved, task.since_ns or None)
