# SPDX-License-Identifier: GPL-3.0-or-later
"""Stands in for a Blender binary's command line in ``x_convert --blender`` tests.

No Blender binary can be installed on the test machines (only the bpy module), so this
takes the arguments a worker is started with, ``--background --command x_convert ARGS``,
refuses any other, prints start-up lines on stdout as Blender does, and runs ``x_convert
ARGS`` from the checkout with the real bpy module. The arguments it got and the user
resources it saw go to the file named by ``STAND_IN_LOG``.

It also plays a Blender that fails: handed a task for a file named ``STAND_IN_CRASH_ON``, the
worker kills itself (as a crash inside Blender would); for ``STAND_IN_HANG_ON`` it hangs (as a
converter stuck in a loop would); for ``STAND_IN_MUTE_ON`` it converts the file, then hangs
before its record reaches x_convert (as a worker stopped between the two would). The extension
itself carries no such hooks.
"""

from __future__ import annotations

import json
import os
import runpy
import signal
import sys
import threading
import time
from pathlib import Path


def _faults_on_stdin(crash_on: str | None, hang_on: str | None) -> None:
    """Pass the worker's tasks on through a pipe, dying or hanging at the named file."""
    original = os.fdopen(os.dup(0), "r", encoding="utf-8")
    read_end, write_end = os.pipe()
    os.dup2(read_end, 0)
    os.close(read_end)
    sys.stdin = os.fdopen(0, "r", encoding="utf-8")
    tasks = os.fdopen(write_end, "w", buffering=1, encoding="utf-8")

    def pump() -> None:
        for line in original:
            if line.strip():
                name = os.path.basename(json.loads(line)["src"])
                if name == crash_on:
                    os.kill(os.getpid(), signal.SIGKILL)
                if name == hang_on:
                    time.sleep(3600)
            tasks.write(line)
        tasks.close()

    threading.Thread(target=pump, daemon=True).start()


def _mute_result(mute_on: str) -> None:
    """Pass the worker's stdout on, but hold back the record of the file named ``mute_on`` and
    everything after it."""
    original = os.fdopen(os.dup(1), "w", buffering=1, encoding="utf-8")
    read_end, write_end = os.pipe()
    os.dup2(write_end, 1)
    os.close(write_end)

    def pump() -> None:
        for line in os.fdopen(read_end, "r", encoding="utf-8"):
            if line.startswith("@@x_convert result ") and \
                    os.path.basename(json.loads(line.split(" ", 2)[2])["input"]) == mute_on:
                time.sleep(3600)
            original.write(line)

    threading.Thread(target=pump, daemon=True).start()


args = sys.argv[1:]
with open(os.environ["STAND_IN_LOG"], "a", encoding="utf-8") as log:
    log.write(json.dumps({"args": args, "resources": os.environ.get("BLENDER_USER_RESOURCES")}) + "\n")
if args[:3] != ["--background", "--command", "x_convert"]:
    print(f"stand-in: not a worker command line: {args}", file=sys.stderr)
    sys.exit(2)
print("Blender 9.9.9 (stand-in)")  # what a binary prints before the command runs
print("Read prefs: \"userpref.blend\"")
if os.environ.get("STAND_IN_CRASH_ON") or os.environ.get("STAND_IN_HANG_ON"):
    _faults_on_stdin(os.environ.get("STAND_IN_CRASH_ON"), os.environ.get("STAND_IN_HANG_ON"))
if os.environ.get("STAND_IN_MUTE_ON"):
    _mute_result(os.environ["STAND_IN_MUTE_ON"])
script = Path(__file__).resolve().parents[2] / "scripts" / "x_convert.py"
sys.argv = [str(script), *args[3:]]
sys.path.insert(0, str(script.parent))
runpy.run_path(str(script), run_name="__main__")
