# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert's command line: the argument parser and what its flags mean (no bpy)."""

from __future__ import annotations

import argparse
import os
import shutil

from ..xfile_core.header import FORMATS
from .inputs import BLENDER_FORMATS

PATH_MODES = ("auto", "absolute", "relative", "match", "strip", "copy")
PREVIEW_SIZE = 256  # an asset preview's width and height
PREVIEW_SAMPLES = 8  # Cycles samples: enough without a denoiser (docs/asset-library.md)
PREVIEW_SIZES = (16, 1024)

USAGE = """\
x_convert [--format txt|bin|tzip|bzip] [--float 32|64] [--target T] [--to EXT] [--out-dir DIR] INPUTS...
x_convert [--format ...] [--float ...] -o OUT IN
x_convert --asset-library OUT [--entities] [--no-previews] [--register NAME] INPUTS...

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

--asset-library OUT makes every model found (and with --entities every entity
too) a collection asset in OUT/FOLDER/NAME.blend, with a preview, tags, a
description and a catalog per folder, its images copied beside it, and a contact
sheet OUT/index.png; --register NAME adds OUT to Blender's asset libraries.

An output never replaces an input; an existing output is skipped unless
--overwrite. Prints "ok IN -> OUT" per converted file on stdout, "FAILED IN:
REASON" and warnings on stderr, and "N of M converted" at the end; exits 1 when
any input failed."""


def build_parser() -> argparse.ArgumentParser:
    """The x_convert argument parser."""
    p = argparse.ArgumentParser(prog="x_convert", usage=USAGE.split("\n\n")[0],
                                description=USAGE.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="*", metavar="INPUTS", help="files, folders, globs or @LIST files")
    p.add_argument("--format", choices=FORMATS, default="txt", help="encoding of written .x files")
    p.add_argument("--float", dest="float_size", choices=("32", "64"), default="32",
                   help="float size of written .x files")
    from ..exporter.targets import BY_KEY, DEFAULT_TARGET

    p.add_argument("--target", choices=tuple(BY_KEY), default=DEFAULT_TARGET,
                   help="the consumer of .x files exported from a Blender scene (inputs .blend, .glb, "
                        "...), which sets the other export options (docs/targets.md); "
                        ".x to .x only re-encodes")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--to", metavar="EXT",
                       help="output extension: .x (default) or " + ", ".join(BLENDER_FORMATS))
    where.add_argument("-o", "--output", metavar="OUT", help="output file (one input only)")
    p.add_argument("--out-dir", metavar="DIR", help="directory for the outputs (created if missing)")
    p.add_argument("--path-mode", choices=PATH_MODES, default="auto", type=str.lower,
                   help="texture paths in written .x files, as the exporter's Path Mode (default auto)")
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
    lib = p.add_argument_group("asset library")
    lib.add_argument("--asset-library", metavar="OUT",
                     help="make each model (with --entities, each model and entity) a collection asset in "
                          "OUT/FOLDER/NAME.blend, with catalogs from the folders and a contact sheet "
                          "OUT/index.png")
    lib.add_argument("--no-previews", action="store_true", help="do not render the assets' previews")
    lib.add_argument("--preview-size", type=int, default=PREVIEW_SIZE, metavar="PX",
                     help=f"width and height of a preview (default {PREVIEW_SIZE})")
    lib.add_argument("--preview-samples", type=int, default=PREVIEW_SAMPLES, metavar="N",
                     help=f"Cycles samples of a preview (default {PREVIEW_SAMPLES})")
    lib.add_argument("--register", metavar="NAME",
                     help="add OUT to Blender's asset libraries (Preferences > File Paths) as NAME")
    anim = p.add_argument_group("animation")
    anim.add_argument("--time-base", choices=("auto", "ticks", "frames"), default="auto",
                      help="what .x key times count when reading: auto (AnimTicksPerSecond, else frame "
                           "numbers when keys step by 1, else 4800 ticks/s), ticks (--ticks-per-second) "
                           "or frames")
    anim.add_argument("--ticks-per-second", type=float, default=0.0, metavar="N",
                      help="key time units per second with --time-base ticks (D3DX's default: 4800)")
    anim.add_argument("--no-frame-rate", action="store_true",
                      help="keep the scene's frame rate (by default keys on a regular grid set it)")
    anim.add_argument("--animation-sets", choices=("actions", "nla", "active"), type=str.lower,
                      default="actions",
                      help="which actions become AnimationSets when a scene is exported: actions (what "
                           "plays now, the NLA tracks' actions and every other action of an exported "
                           "object, such as those kept by a fake user; the default), nla (what plays "
                           "now and the NLA tracks') or active (what plays now)")
    anim.add_argument("--sample-every-frame", action="store_true",
                      help="write a key at every whole frame instead of the keys that exist")
    anim.add_argument("--one-timeline", action=argparse.BooleanOptionalAction, default=None,
                      help="write the animation sets one after another in frame numbers, their ranges "
                           "in NAME.clips.json (the Irrlicht target's default)")
    return p


def animation_options(args: argparse.Namespace) -> tuple[dict, dict]:
    """(ImportOptions, ExportOptions) keyword arguments of the animation flags."""
    mode = args.time_base.upper()
    if mode == "TICKS" and args.ticks_per_second <= 0:
        mode = "AUTO"
    return ({"time_base": mode, "ticks_per_second": args.ticks_per_second,
             "set_frame_rate": not args.no_frame_rate},
            {"sample_every_frame": args.sample_every_frame, "animation_sets": args.animation_sets.upper(),
             **({} if args.one_timeline is None else {"one_timeline": args.one_timeline})})


def parse_shard(text: str) -> tuple[int, int]:
    """``"2/4"`` -> (2, 4); ValueError when it is not I/N with 1 <= I <= N."""
    i, _, n = text.partition("/")
    shard, count = int(i), int(n)
    if not 1 <= shard <= count:
        raise ValueError(text)
    return shard, count


def usage_error(args: argparse.Namespace) -> str:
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
    return library_usage_error(args)


def library_usage_error(args: argparse.Namespace) -> str:
    """What is wrong with the asset library's flags ("" when nothing is)."""
    if not args.asset_library:
        if args.register:
            return "--register takes the library --asset-library makes"
        return ""
    for given, flag in ((args.output, "-o/--output"), (args.to, "--to"), (args.out_dir, "--out-dir")):
        if given:
            return f"--asset-library writes .blend files into its own folder: {flag} does not go with it"
    if os.path.exists(args.asset_library) and not os.path.isdir(args.asset_library):
        return f"--asset-library: {args.asset_library} is a file, not a folder"
    low, high = PREVIEW_SIZES
    if not low <= args.preview_size <= high:
        return f"--preview-size takes {low} to {high} pixels"
    if args.preview_samples < 1:
        return "--preview-samples takes a number from 1 up"
    if args.register is not None and not args.register.strip():
        return "--register takes a name for the library"
    return ""
