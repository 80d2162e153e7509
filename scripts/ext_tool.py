# SPDX-License-Identifier: GPL-3.0-or-later
"""Run Blender's extension tool (``blender -c extension ...``) from the bpy module.

    python scripts/ext_tool.py validate .
    python scripts/ext_tool.py build --source-dir . --output-dir build

Neither bpy 4.2 nor 5.0 has a build/validate operator; the tool is the script
``bl_pkg/cli/blender_ext.py`` that ships with them (docs/development.md#extensions-and-their-tool).
"""

from __future__ import annotations

import subprocess
import sys

import dev_extension

dev_extension.isolate_user_resources()


def main(argv: list[str]) -> int:
    """Run blender_ext.py with ``argv``; its exit code."""
    return subprocess.run([sys.executable, dev_extension.blender_ext_tool(), *argv], check=False).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
