# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert, batch conversion between `.x` encodings and the formats Blender reads and writes.

Blender's modules are imported when the command runs, so the bpy-free parts (the arguments,
the plan of a run, inputs, outputs and the report) load in a Python without Blender.
"""

from __future__ import annotations

_handle = None


def main(argv: list[str]) -> int:
    """Run ``x_convert`` with ``argv``; the exit status (0, 1 when a file failed, 2 on usage errors)."""
    from .batch import main as run

    return run(argv)


def register() -> None:
    import bpy  # noqa: TID251 (registering needs Blender; importing this package does not)

    global _handle
    _handle = bpy.utils.register_cli_command("x_convert", main)


def unregister() -> None:
    import bpy  # noqa: TID251 (registering needs Blender; importing this package does not)

    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
