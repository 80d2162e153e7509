# SPDX-License-Identifier: GPL-3.0-or-later
"""The end of `make demo`: a small asset library of the sample and a few variants, with its sheet.

    python samples/library_demo.py [--out DIR]                         (the PyPI bpy module)
    blender -b --python samples/library_demo.py -- [--out DIR]         (a Blender binary)

Writes the variants into DIR/input (default samples/library_input): the sample as it is
(characters/), in compressed binary, without its animation and with its materials
recoloured (variants/), and an FPS Creator entity over it with two clip ranges. Then runs
``x_convert --asset-library DIR/library --entities --overwrite`` over them (default
samples/library) and prints where the contact sheet is. The extension is loaded from this
checkout as Blender loads an installed one.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "scripts"))

import dev_extension

# Before the first `import bpy`: module-mode Blender must not touch the user's preferences.
dev_extension.isolate_user_resources()

import bpy  # noqa: F401 (dev_extension.enable needs Blender loaded)
import numpy as np

ENTITY = """;header
desc          = Sample (waving)
;orientation
model         = sample.x
scale         = 100
;animationinfo
animmax       = 2
anim0         = 0,4800
anim1         = 4800,9600
"""
RECOLOUR = np.array([[0.85, 0.25, 0.2, 1.0], [0.25, 0.7, 0.35, 1.0], [0.95, 0.8, 0.2, 1.0]])


def write_variants(core, folder: Path) -> None:
    """The sample, its variants and an entity, in two folders (two catalogs)."""
    chars, variants = folder / "characters", folder / "variants"
    for sub in (chars, variants):
        sub.mkdir(parents=True, exist_ok=True)
    for name in ("sample.x", "checker.bmp"):
        shutil.copy(HERE / name, chars / name)
    shutil.copy(HERE / "checker.bmp", variants / "checker.bmp")
    (chars / "sample_waving.fpe").write_text(ENTITY, encoding="ascii")
    scene = core.read_file(str(HERE / "sample.x"))
    core.write_file(variants / "sample_bzip.x", scene, "bzip", 32)
    still = core.read_file(str(HERE / "sample.x"))
    still.animation_sets = []
    core.write_file(variants / "sample_still.x", still, "txt", 32)
    red = core.read_file(str(HERE / "sample.x"))
    for mesh in red.all_meshes():
        for i, mat in enumerate(mesh.material_list.materials if mesh.material_list else []):
            mat.face_color = RECOLOUR[i % len(RECOLOUR)]
            mat.texture_filename = None
    core.write_file(variants / "sample_painted.x", red, "bin", 32)


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="library_demo", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, help="folder for input/ and library/ (default: samples/)")
    args = p.parse_args(argv)
    inputs = args.out / "input" if args.out else HERE / "library_input"
    library = args.out / "library" if args.out else HERE / "library"
    ext = dev_extension.enable()
    try:
        write_variants(ext.module.xfile_core, inputs)
        rc = ext.module.cli.main(["--asset-library", str(library), "--entities", "--overwrite", str(inputs)])
        if (library / "index.png").is_file():
            print(f"library_demo: the library is {library}, its contact sheet {library / 'index.png'}")
        return rc
    finally:
        dev_extension.disable(ext)  # bpy 4.2 segfaults at exit while the extension is registered


if __name__ == "__main__":
    dev_extension.leave(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]))
