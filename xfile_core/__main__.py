# SPDX-License-Identifier: GPL-3.0-or-later
"""Command line: ``python -m xfile_core info|validate|convert``."""

from __future__ import annotations

import argparse
import os
import sys

from .errors import XFileError
from .model import KEY_MATRIX, KEY_MATRIX_DOC, KEY_POSITION, KEY_ROTATION, KEY_SCALE, Scene
from .mszip import MAX_INFLATED
from .reader import read_file, read_tree
from .strings import ENCODINGS
from .writer import FORMATS, write_tree

_KEY_NAMES = {
    KEY_ROTATION: "rotation",
    KEY_SCALE: "scale",
    KEY_POSITION: "position",
    KEY_MATRIX_DOC: "matrix",
    KEY_MATRIX: "matrix",
}


def describe(scene: Scene, header: str = "") -> str:
    """A human-readable summary of a scene."""
    lines = [header] if header else []
    frames = list(scene.all_frames())
    depth: dict[int, int] = {}
    lines.append(f"frames: {len(frames)}")
    for frame, parent in frames:
        depth[id(frame)] = depth.get(id(parent), -1) + 1 if parent is not None else 0
        meshes = f"  [{', '.join(m.name or '(unnamed mesh)' for m in frame.meshes)}]" if frame.meshes else ""
        lines.append(f"  {'  ' * depth[id(frame)]}{frame.name or '(unnamed)'}{meshes}")
    meshes = scene.all_meshes()
    lines.append(f"meshes: {len(meshes)}")
    for mesh in meshes:
        parts = [f"{len(mesh.positions)} vertices", f"{len(mesh.faces)} faces"]
        if mesh.normals is not None:
            parts.append(f"{len(mesh.normals.vectors)} normals")
        if mesh.uvs is not None:
            parts.append("uv")
        if mesh.vertex_colors is not None:
            parts.append("colors")
        if mesh.material_list is not None:
            parts.append(f"{len(mesh.material_list.materials)} materials")
        if mesh.skin_weights:
            parts.append(f"skin: {len(mesh.skin_weights)} bones")
        if mesh.decl_data is not None:
            parts.append(f"DeclData {len(mesh.decl_data.elements)} elements")
        lines.append(f"  {mesh.name or '(unnamed)'}: {', '.join(parts)}")
    materials = {id(m): m for m in scene.materials}
    for mesh in meshes:
        for mat in mesh.material_list.materials if mesh.material_list else []:
            materials.setdefault(id(mat), mat)
    lines.append(f"materials: {len(materials)}")
    for mat in materials.values():
        r, g, b, a = (float(x) for x in mat.face_color)
        tex = f"  texture {mat.texture_filename!r}" if mat.texture_filename else ""
        lines.append(f"  {mat.name or '(unnamed)'}: color ({r:.3g}, {g:.3g}, {b:.3g}, {a:.3g}){tex}")
    lines.append(
        f"animation sets: {len(scene.animation_sets)}"
        + (f" (ticks per second: {scene.ticks_per_second})" if scene.ticks_per_second else "")
    )
    for aset in scene.animation_sets:
        kinds = sorted({_KEY_NAMES.get(k.key_type, str(k.key_type)) for a in aset.animations for k in a.keys})
        keys = sum(len(k.times) for a in aset.animations for k in a.keys)
        lines.append(
            f"  {aset.name or '(unnamed)'}: {len(aset.animations)} animations, {keys} keys"
            + (f" ({', '.join(kinds)})" if kinds else "")
        )
    lines.append(f"warnings: {len(scene.warnings)}")
    lines.extend(f"  {w}" for w in scene.warnings)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m xfile_core", description="Read, check and convert DirectX .x files."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    info = sub.add_parser(
        "info", help="summarize a file: frames, meshes, materials, skin, animation, warnings"
    )
    info.add_argument("file")
    validate = sub.add_parser("validate", help="exit 0 if the file reads, 1 with the error if not")
    validate.add_argument("file")
    convert = sub.add_parser("convert", help="rewrite a file in another encoding, keeping every object")
    convert.add_argument("input")
    convert.add_argument("output")
    convert.add_argument("--format", choices=FORMATS, default="txt")
    convert.add_argument("--float", dest="float_size", type=int, choices=(32, 64), default=32)
    convert.add_argument(
        "--write-encoding", choices=ENCODINGS, default="auto",
        help="for names and strings not read from the input (auto: as the input)",
    )
    for command in (info, validate, convert):
        command.add_argument(
            "--encoding", choices=ENCODINGS, default="auto",
            help="how names and strings in the input are decoded (auto: UTF-8, else Shift-JIS, "
            "else Windows-1252)",
        )
        command.add_argument(
            "--max-inflated", type=int, metavar="MIB", default=MAX_INFLATED >> 20,
            help=f"the largest compressed payload inflated, in MiB (default {MAX_INFLATED >> 20})",
        )
    args = parser.parse_args(argv)
    limit = args.max_inflated << 20
    try:
        if args.command == "info":
            scene = read_file(args.file, args.encoding, limit)
            print(describe(scene, f"{args.file}"))
        elif args.command == "validate":
            scene = read_file(args.file, args.encoding, limit)
            print(f"{args.file}: OK ({len(scene.warnings)} warnings)")
            for warning in scene.warnings:
                print(f"  {warning}")
        else:
            doc = read_tree(args.input, args.encoding, limit)
            write_tree(args.output, doc, args.format, args.float_size, args.write_encoding)
            print(f"{args.input} -> {args.output} ({args.format}, {args.float_size}-bit floats)")
        sys.stdout.flush()
    except XFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # `... | head`: the reader of the output has gone
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


if __name__ == "__main__":
    sys.exit(main())
