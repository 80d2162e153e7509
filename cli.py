# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch conversion: ``x_convert``.

Registered as a Blender command line command (``blender -c x_convert ...``) and
run from a checkout by ``scripts/x_convert.py``. ``.x`` to ``.x`` goes through
the codec's lossless tree only; every other pair goes through Blender's scene:
our importer then Blender's exporter, or Blender's importer then our exporter.

Inputs are files, folders (searched recursively), quoted globs (expanded here, as
``blender -c`` on Windows needs) and ``@LIST`` files (one path a line): :mod:`.cli_inputs`.
Outputs never replace an input, and an existing output is skipped unless ``--overwrite``;
Blender's exporters write through :mod:`.cli_outputs`, so that a failed write leaves the old
output whole, and no file written beside an output (copied images, a glTF's ``.bin``)
replaces another output or input of the run (write_policy). ``--jobs N`` hands the files to
N worker processes (:mod:`.cli_workers`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import shutil
import sys
import tempfile
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path

import bpy

# FPS Creator / GameGuru entities (FPE_EXT) are read (their model as the game shows it), not
# written; BLENDER_FORMATS are the extensions Blender itself reads and writes.
from .cli_inputs import BLENDER_FORMATS, FPE_EXT, X_EXT, expand_inputs, readable_extensions
from .file_checks import check_start, not_regular
from .write_policy import WritePolicy, path_key

FORMATS = ("txt", "bin", "tzip", "bzip")
PATH_MODES = ("auto", "absolute", "relative", "match", "strip", "copy")
__all__ = ["BLENDER_FORMATS", "FPE_EXT", "X_EXT", "expand_inputs", "main", "output_path",
           "readable_extensions"]

USAGE = """\
x_convert [--format txt|bin|tzip|bzip] [--float 32|64] [--target T] [--to EXT] [--out-dir DIR] INPUTS...
x_convert [--format ...] [--float ...] -o OUT IN

Converts each input file. INPUTS are files, folders (searched recursively for the
files to convert), globs (quoted globs are expanded, ** included) and @LIST files
holding one path a line. An output is named after its input with the --to
extension (default .x) in --out-dir (default: beside the input; a folder's
sub-folders are kept below --out-dir); -o names the output of a single input. A .x
written beside an input .x is called NAME.FORMAT.x (an encoding already in the
name is replaced, so NAME.bzip.x to txt gives NAME.txt.x). One side of every
conversion must be .x; the other may be .x, .blend, .glb, .gltf, .fbx or .obj. An
FPS Creator / GameGuru entity (.fpe) converts as the game shows it: its model
with the entity's skin, maps and clips (--entities: folders give their .fpe files).

An output never replaces an input; an existing output is skipped unless
--overwrite. Prints "ok IN -> OUT" per converted file on stdout, "FAILED IN:
REASON" and warnings on stderr, and "N of M converted" at the end; exits 1 when
any input failed."""

_handle = None


class ConversionError(Exception):
    """A file could not be converted; the message is the reason to print."""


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


def build_parser() -> argparse.ArgumentParser:
    """The x_convert argument parser."""
    p = argparse.ArgumentParser(prog="x_convert", usage=USAGE.split("\n\n")[0],
                                description=USAGE.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="*", metavar="INPUTS", help="files, folders, globs or @LIST files")
    p.add_argument("--format", choices=FORMATS, default="txt", help="encoding of written .x files")
    p.add_argument("--float", dest="float_size", choices=("32", "64"), default="32",
                   help="float size of written .x files")
    from .exporter.targets import BY_KEY, DEFAULT_TARGET

    p.add_argument("--target", choices=tuple(BY_KEY), default=DEFAULT_TARGET,
                   help="the consumer of .x files exported from a Blender scene (inputs .blend, .glb, "
                        "...), which sets the other export options (README: Export targets); "
                        ".x to .x only re-encodes")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--to", metavar="EXT",
                       help="output extension: .x (default) or " + ", ".join(BLENDER_FORMATS))
    where.add_argument("-o", "--output", metavar="OUT", help="output file (one input only)")
    p.add_argument("--out-dir", metavar="DIR", help="directory for the outputs (created if missing)")
    p.add_argument("--path-mode", choices=PATH_MODES, default="auto", type=str.lower,
                   help="texture paths in written .x files, as the exporter's Path Mode (default auto)")
    p.add_argument("--copy-images", action="store_true",
                   help="copy the textures beside written .x files (the same as --path-mode copy)")
    existing = p.add_mutually_exclusive_group()
    existing.add_argument("--overwrite", action="store_true", help="replace outputs that exist")
    existing.add_argument("--skip-existing", action="store_true",
                          help="skip inputs whose output exists (the default; resumes a batch)")
    p.add_argument("-j", "--jobs", type=int, default=1, metavar="N",
                   help="convert in N worker processes (default 1: in this process)")
    p.add_argument("--timeout", type=float, metavar="SECONDS",
                   help="stop a file that takes longer (it fails; runs the files in worker processes)")
    p.add_argument("--blender", metavar="PATH",
                   help="run the workers in this Blender binary, with the extension installed "
                        "(PATH -b -c x_convert --worker); by default the workers are the Blender "
                        "running x_convert, or this Python with bpy for a checkout")
    p.add_argument("--entities", action="store_true",
                   help="folders give their FPS Creator / GameGuru entity files (.fpe) instead of .x "
                        "files: each converts as the game shows it, its model with the entity's skin, "
                        "maps and clip ranges, named after the entity")
    p.add_argument("--shard", metavar="I/N",
                   help="convert only the I-th of N equal shares of the inputs (I from 1 to N)")
    p.add_argument("--report", metavar="FILE.json", help="write one JSON record per input to this file")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="let Blender's importers and exporters print their own log to stdout")
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    anim = p.add_argument_group("animation")
    anim.add_argument("--time-base", choices=("auto", "ticks", "frames"), default="auto",
                      help="what .x key times count when reading: auto (AnimTicksPerSecond, else frame "
                           "numbers when keys step by 1, else 4800 ticks/s), ticks (--ticks-per-second) "
                           "or frames")
    anim.add_argument("--ticks-per-second", type=float, default=0.0, metavar="N",
                      help="key time units per second with --time-base ticks (D3DX's default: 4800)")
    anim.add_argument("--key-times-are-frames", action="store_true", help="the same as --time-base frames")
    anim.add_argument("--no-frame-rate", action="store_true",
                      help="keep the scene's frame rate (by default keys on a regular grid set it)")
    anim.add_argument("--sample-every-frame", action="store_true",
                      help="write a key at every whole frame instead of the keys that exist")
    anim.add_argument("--one-timeline", action=argparse.BooleanOptionalAction, default=None,
                      help="write the animation sets one after another in frame numbers, their ranges "
                           "in NAME.clips.json (the Irrlicht target's default)")
    return p


def animation_options(args: argparse.Namespace) -> tuple[dict, dict]:
    """(ImportOptions, ExportOptions) keyword arguments of the animation flags."""
    mode = "FRAMES" if args.key_times_are_frames else args.time_base.upper()
    if mode == "TICKS" and args.ticks_per_second <= 0:
        mode = "AUTO"
    return ({"time_base": mode, "ticks_per_second": args.ticks_per_second,
             "set_frame_rate": not args.no_frame_rate},
            {"sample_every_frame": args.sample_every_frame,
             **({} if args.one_timeline is None else {"one_timeline": args.one_timeline})})


# --- outputs ------------------------------------------------------------------------------------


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


def parse_shard(text: str) -> tuple[int, int]:
    """``"2/4"`` -> (2, 4); ValueError when it is not I/N with 1 <= I <= N."""
    i, _, n = text.partition("/")
    shard, count = int(i), int(n)
    if not 1 <= shard <= count:
        raise ValueError(text)
    return shard, count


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
        path_mode = "COPY" if args.copy_images else args.path_mode.upper()
        import_kw, export_kw = animation_options(args)
        planned[k] = len(items)
        items.append(Task(str(src), str(dst), args.format, int(args.float_size), path_mode, args.target,
                          import_kw, export_kw, overwrite=bool(args.overwrite)))
    return items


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


# --- running -------------------------------------------------------------------------------------


def main(argv: list[str]) -> int:
    """Convert the inputs named in ``argv``; 0 when none failed, 1 when any failed, 2 on usage errors."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse exits on --help and on usage errors; a command must return
        return int(e.code or 0)
    if args.worker:
        from . import cli_workers

        return cli_workers.worker_main(args.verbose)
    usage = _usage_error(args)
    if usage:
        print(f"x_convert: {usage}", file=sys.stderr)
        return 2
    if args.out_dir:
        Path(args.out_dir).mkdir(parents=True, exist_ok=True)
    # Files changed since (this run's, or someone else's meanwhile) are never replaced by files
    # written beside an output; the margin covers the file system's coarser clock.
    since = time.time_ns() - 50_000_000
    items = plan(args)
    tasks = [t for t in items if isinstance(t, Task)]
    with tempfile.TemporaryDirectory(prefix="x_convert-") as scratch:
        reserved = os.path.join(scratch, "reserved.json")
        with open(reserved, "w", encoding="utf-8") as fh:
            json.dump(reserved_paths(items, args), fh)
        for t in tasks:
            t.reserved_file, t.since_ns = reserved, since
        try:
            return _run(args, items, tasks)
        finally:
            _RESERVED.pop(reserved, None)


def _run(args: argparse.Namespace, items: list[Task | Record], tasks: list[Task]) -> int:
    """Convert the planned tasks, print a line each and the summary; the exit code."""
    total = len(items)
    progress = Progress(total)
    records: list[Record] = []

    def done(rec: Record) -> None:
        records.append(rec)
        progress.clear()
        _print_record(rec, args.verbose)
        progress.step(rec)

    if tasks and ((args.jobs > 1 and len(tasks) > 1) or args.timeout or args.blender):
        from . import cli_workers

        for rec in items:
            if isinstance(rec, Record):
                done(rec)
        for rec in cli_workers.run_pool(tasks, args.jobs, args.verbose, args.timeout, args.blender):
            done(rec)
    else:
        for item in items:
            done(item if isinstance(item, Record) else convert_task(item, args.verbose))
    progress.close()
    failed = sum(r.status == "failed" for r in records)
    skipped = sum(r.status == "skipped" for r in records)
    converted = sum(r.status == "ok" for r in records)
    tail = ", ".join(f"{n} {what}" for n, what in ((skipped, "skipped"), (failed, "failed")) if n)
    print(f"{converted} of {total} converted" + (f" ({tail})" if tail else ""))
    if args.report:
        # In input order, whatever order the workers finished in.
        where = {id(item): i for i, item in enumerate(items)}
        where.update({t.src: i for i, t in enumerate(items) if isinstance(t, Task)})
        records.sort(key=lambda r: where.get(id(r), where.get(r.input, total)))
        _write_report(Path(args.report), records)
    return 1 if failed else 0


def _usage_error(args: argparse.Namespace) -> str:
    if not args.files:
        return "no input given"
    if args.output and len(args.files) != 1:
        return "-o/--output takes exactly one input"
    if args.jobs < 1:
        return "--jobs takes a number from 1 up"
    if args.timeout is not None and args.timeout <= 0:
        return "--timeout takes a number of seconds above 0"
    if args.blender and shutil.which(args.blender) is None:
        return f"--blender: '{args.blender}' is not a program that can be run"
    if args.shard:
        try:
            parse_shard(args.shard)
        except ValueError:
            return f"--shard takes I/N with 1 <= I <= N, not '{args.shard}'"
    return ""


MAX_WARNINGS = 3  # per file on stderr, unless --verbose; --report keeps all of them


def _print_record(rec: Record, verbose: bool = False) -> None:
    shown = rec.warnings if verbose or len(rec.warnings) <= MAX_WARNINGS else rec.warnings[:MAX_WARNINGS - 1]
    for w in shown:
        print(f"warning {rec.input}: {w}", file=sys.stderr)
    if len(shown) < len(rec.warnings):
        print(f"warning {rec.input}: {len(rec.warnings) - len(shown)} more warnings "
              "(--report or --verbose lists them all)", file=sys.stderr)
    if rec.status == "ok":
        print(f"ok {rec.input} -> {rec.output}", flush=True)
    elif rec.status == "skipped":
        print(f"skipped {rec.input}: {rec.reason}", file=sys.stderr)
    else:
        print(f"FAILED {rec.input}: {rec.reason}", file=sys.stderr, flush=True)


def _write_report(path: Path, records: list[Record]) -> None:
    """The JSON report: one record per input, in input order where the inputs were given."""
    from .xfile_core.atomic import write_atomically

    data = {"version": 1, "records": [asdict(r) for r in records]}
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, [(json.dumps(data, indent=1) + "\n").encode("utf-8")])


class Progress:
    """A progress line on stderr: rewritten in place on a terminal, every few seconds otherwise."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.done = self.failed = 0
        self.start = self.last = time.monotonic()
        self.tty = sys.stderr.isatty()

    def step(self, rec: Record) -> None:
        self.done += 1
        self.failed += rec.status == "failed"
        now = time.monotonic()
        if self.tty or now - self.last >= 5.0:
            self.last = now
            self._show(end="\r" if self.tty else "\n")

    def _show(self, end: str) -> None:
        elapsed = time.monotonic() - self.start
        sys.stderr.write(f"progress: {self.done}/{self.total} ({self.failed} failed, {elapsed:.1f} s){end}")
        sys.stderr.flush()

    def clear(self) -> None:
        """On a terminal, wipe the progress line before another line is printed over it."""
        if self.tty and self.done:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()

    def close(self) -> None:
        if self.total:
            self._show(end="\n")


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


def convert_task(task: Task, verbose: bool = False) -> Record:
    """Run one conversion; never raises for a bad file (the record says why)."""
    start = time.monotonic()
    rec = Record(task.src, task.dst, "ok")
    try:
        with quiet_stdout(not verbose):
            rec.warnings, rec.counts = convert(Path(task.src), Path(task.dst), task.fmt, task.float_size,
                                               task.import_kw, task.export_kw, task.target, task.path_mode,
                                               task_policy(task))
    except ConversionError as e:
        rec.status, rec.reason = "failed", str(e)
    except Exception as e:  # one broken file must not stop the batch; the traceback says where
        traceback.print_exc(file=sys.stderr)
        rec.status, rec.reason = "failed", f"{type(e).__name__}: {e}"
    rec.seconds = round(time.monotonic() - start, 3)
    return rec


def convert(src: Path, dst: Path, fmt: str = "txt", float_size: int = 32, import_kw: dict | None = None,
            export_kw: dict | None = None, target: str = "D3DX", path_mode: str = "AUTO",
            policy: WritePolicy | None = None) -> tuple[list[str], dict[str, int]]:
    """Convert one file; returns (warnings, counts), raises ConversionError with the reason to print.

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
    from .cli_outputs import OutputError
    from .xfile_core import XFileError

    policy = policy or WritePolicy()
    try:
        check_start(src, s_ext == X_EXT)  # before any Blender work: empty or foreign files fail at once
        dst.parent.mkdir(parents=True, exist_ok=True)
        if s_ext == d_ext == X_EXT:
            return _x_to_x(src, dst, fmt, float_size, path_mode, policy)
        bpy.ops.wm.read_homefile(use_empty=True)
        warnings, counts = _load(src, import_kw or {})
        more, written = _save(dst, fmt, float_size, export_kw or {}, target, path_mode, policy)
        return warnings + more, written or counts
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
    from .importer.fpe import find_model, read_entity
    from .xfile_core import XFileError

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
            policy: WritePolicy | None = None) -> tuple[list[str], dict[str, int]]:
    from .cli_textures import rewrite_textures
    from .xfile_core import read_tree, write_tree

    # The tree keeps every object, even those the model does not type, so nothing is lost; only
    # a Path Mode other than auto rewrites (and with copy, copies) the textures it names.
    tree = read_tree(str(src))
    notes = rewrite_textures(tree, src, dst, path_mode, policy or WritePolicy())
    write_tree(str(dst), tree, format=fmt, float_size=float_size)
    return list(getattr(tree, "warnings", [])) + notes, tree_counts(tree.objects)


def _load(src: Path, import_kw: dict) -> tuple[list[str], dict[str, int]]:
    ext = src.suffix.lower()
    if ext in (X_EXT, FPE_EXT):
        from .importer import import_file
        from .importer.fpe import import_fpe
        from .importer.options import ImportOptions

        load = import_fpe if ext == FPE_EXT else import_file
        result = load(bpy.context, str(src), ImportOptions(**import_kw))
        obs = result.objects
        counts = {"objects": len(obs), "meshes": sum(o.type == "MESH" for o in obs),
                  "armatures": sum(o.type == "ARMATURE" for o in obs)}
        return list(result.warnings), counts
    if ext == ".blend":
        bpy.ops.wm.open_mainfile(filepath=str(src))
    elif ext in (".glb", ".gltf"):
        bpy.ops.import_scene.gltf(filepath=str(src))
    elif ext == ".fbx":
        bpy.ops.import_scene.fbx(filepath=str(src))
    elif ext == ".obj":
        bpy.ops.wm.obj_import(filepath=str(src))
    return [], {}


def _save(dst: Path, fmt: str, float_size: int, export_kw: dict, target: str = "D3DX",
          path_mode: str = "AUTO", policy: WritePolicy | None = None) -> tuple[list[str], dict[str, int]]:
    ext = dst.suffix.lower()
    policy = policy or WritePolicy()
    if ext == X_EXT:
        from .exporter import export_file
        from .exporter.targets import options_for

        # The target's options, with the encoding, texture paths and animation flags asked for.
        options = options_for(target, format=fmt, float_size=float_size, path_mode=path_mode, **export_kw)
        result = export_file(bpy.context, str(dst), options, policy)
        counts = {k: getattr(result, k) for k in ("frames", "meshes", "vertices", "faces", "materials")}
        return list(result.warnings), counts
    from .cli_outputs import Staged

    # Blender's exporters write in place: to a temporary name here, checked, then renamed.
    staged = Staged(dst, policy)
    try:
        path = str(staged.path)
        if ext == ".blend":
            bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
        elif ext in (".glb", ".gltf"):
            gltf_format = 'GLB' if ext == ".glb" else 'GLTF_SEPARATE'
            bpy.ops.export_scene.gltf(filepath=path, export_format=gltf_format)
        elif ext == ".fbx":
            bpy.ops.export_scene.fbx(filepath=path)
        elif ext == ".obj":
            bpy.ops.wm.obj_export(filepath=path)
        staged.commit()
    finally:
        staged.discard()
    return [], {}


def register() -> None:
    global _handle
    _handle = bpy.utils.register_cli_command("x_convert", main)


def unregister() -> None:
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
