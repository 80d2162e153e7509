# SPDX-License-Identifier: GPL-3.0-or-later
"""Add a folder to the user's asset libraries (Preferences > File Paths > Asset Libraries).

In a Blender binary the preferences were read at start-up: the library is added and the
preferences saved, unless Blender runs with ``--factory-startup`` (saving would then replace
the user's preferences with the factory ones). The ``bpy`` module starts with factory
preferences and never reads ``userpref.blend`` on its own, so saving there would replace the
user's preferences too: on 5.x a separate process (this file, run as a script, which never
loads the extension) reads them first with ``read_userpref`` and adds the library; in bpy
4.x ``read_userpref`` crashes the process, so registering is refused with the steps to do it
by hand. A folder already registered is not added twice. The library's import method is
Append, so a drop gives the model's own objects, not links to the library.

No relative imports here: the file also runs as a script.
"""

from __future__ import annotations

import os
import subprocess
import sys

import bpy

ISOLATED = "IO_SCENE_X_ISOLATED_RESOURCES"  # scripts/dev_extension.py's mark on its temporary resources
RESULT = "@@asset_prefs "
BY_HAND = ("add it by hand: Edit > Preferences > File Paths > Asset Libraries, '+', pick the folder, "
           "then Save Preferences")


def running_as_module() -> bool:
    return bool(getattr(bpy.app, "module", not bpy.app.binary_path))


def refusal() -> str:
    """Why a library cannot be registered from this Blender ("" when it can)."""
    if running_as_module() and bpy.app.version < (5, 0, 0):
        return (f"--register: the bpy {bpy.app.version_string} module cannot read the saved preferences "
                f"(it crashes), and saving without them would replace them; {BY_HAND}")
    if not running_as_module() and getattr(bpy.app, "factory_startup", False):
        return ("--register: Blender runs with --factory-startup, and saving would reset the preferences; "
                + BY_HAND)
    return ""


def add_library(name: str, directory: str) -> str:
    """Add ``directory`` as asset library ``name`` to the preferences of this Blender (once) and
    save them; a line saying what was done."""
    want = os.path.normpath(os.path.abspath(directory))
    libs = bpy.context.preferences.filepaths.asset_libraries
    lib = next((lb for lb in libs if os.path.normpath(bpy.path.abspath(lb.path)) == want), None)
    if lib is None:
        lib = libs.new(name=name, directory=want)
        lib.import_method = "APPEND"
        said = f"added {want} to the asset libraries as '{lib.name}'"
    else:
        said = f"{want} is already the asset library '{lib.name}'"
    bpy.ops.wm.save_userpref()
    return f"{said} in {os.path.join(bpy.utils.user_resource('CONFIG'), 'userpref.blend')}"


def user_environment() -> dict[str, str]:
    """The environment of the user's own preferences: without the temporary user resources a
    checkout gives itself (scripts/dev_extension.py), with any the user chose."""
    env = dict(os.environ)
    if env.get("BLENDER_USER_RESOURCES") and env.get("BLENDER_USER_RESOURCES") == env.get(ISOLATED):
        del env["BLENDER_USER_RESOURCES"], env[ISOLATED]
    return env


def register(name: str, directory: str) -> str:
    """Register ``directory`` as asset library ``name`` in the user's preferences; a line saying
    what was done. RuntimeError with the reason when it cannot be done."""
    why = refusal()
    if why:
        raise RuntimeError(why)
    if not running_as_module():
        return add_library(name, directory)
    proc = subprocess.run([sys.executable, os.path.abspath(__file__), name, directory],
                          env=user_environment(), capture_output=True, text=True, timeout=600, check=False)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith(RESULT)), None)
    if proc.returncode != 0 or line is None:
        tail = (proc.stderr.strip().splitlines() or [f"exit code {proc.returncode}"])[-1]
        raise RuntimeError(f"--register: the preferences could not be saved ({tail}); {BY_HAND}")
    return line[len(RESULT):]


def _main(argv: list[str]) -> int:
    """As a script (a fresh bpy process): read the user's preferences, add the library, save."""
    bpy.ops.wm.read_userpref()
    print(RESULT + add_library(argv[0], argv[1]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
