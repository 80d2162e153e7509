# SPDX-License-Identifier: GPL-3.0-or-later
"""Stands in for a Blender binary's command line in ``x_convert --blender`` tests.

No Blender binary can be installed on the test machines (only the bpy module), so this
takes the arguments a worker is started with, ``--background --command x_convert ARGS``,
refuses any other, prints start-up lines on stdout as Blender does, and runs ``x_convert
ARGS`` from the checkout with the real bpy module. The arguments it got and the user
resources it saw go to the file named by ``STAND_IN_LOG``.
"""

from __future__ import annotations

import json
import os
import runpy
import sys
from pathlib import Path

args = sys.argv[1:]
with open(os.environ["STAND_IN_LOG"], "a", encoding="utf-8") as log:
    log.write(json.dumps({"args": args, "resources": os.environ.get("BLENDER_USER_RESOURCES")}) + "\n")
if args[:3] != ["--background", "--command", "x_convert"]:
    print(f"stand-in: not a worker command line: {args}", file=sys.stderr)
    sys.exit(2)
print("Blender 9.9.9 (stand-in)")  # what a binary prints before the command runs
print("Read prefs: \"userpref.blend\"")
script = Path(__file__).resolve().parents[2] / "scripts" / "x_convert.py"
sys.argv = [str(script), *args[3:]]
sys.path.insert(0, str(script.parent))
runpy.run_path(str(script), run_name="__main__")
