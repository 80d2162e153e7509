"""x_convert from a checkout: batch conversion between .x encodings and Blender's formats.

    python scripts/x_convert.py [--format txt|bin|tzip|bzip] [--float 32|64] [--to EXT] [--out-dir DIR] FILES
    python scripts/x_convert.py [--format ...] [--float ...] -o OUT IN
    blender -b --python scripts/x_convert.py -- ARGS...

Loads this checkout as the extension (as the tests do) and runs its ``cli.main``;
in a Blender with the extension installed, ``blender -c x_convert ARGS...`` is the same.
"""

from __future__ import annotations

import os
import sys

import dev_extension

# Before the first `import bpy`: module-mode Blender must not touch the user's preferences.
dev_extension.isolate_user_resources()


def main(argv: list[str]) -> int:
    """Enable the extension, convert, disable it again (bpy 4.2 segfaults at exit otherwise)."""
    ext = dev_extension.enable()
    try:
        return ext.module.cli.main(argv)
    finally:
        dev_extension.disable(ext)


def leave(rc: int) -> None:
    """Exit with ``rc``, working around bpy 4.2's crash at interpreter exit after a glTF export."""
    import bpy

    if dev_extension.running_as_module() and bpy.app.version < (5, 0, 0):
        # bpy 4.2 (module) segfaults at exit after any export_scene.gltf, even of an empty scene;
        # every output is closed by now, so skip the interpreter teardown.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)
    sys.exit(rc)


if __name__ == "__main__":
    leave(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]))
