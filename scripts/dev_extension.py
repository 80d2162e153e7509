# SPDX-License-Identifier: GPL-3.0-or-later
"""Load this checkout as an extension, exactly as Blender loads an installed one.

Used by the test harness, ``samples/main_job.py`` and ``scripts/x_convert.py``.
The checkout folder may have any name, so a temporary folder gets a symlink
``io_scene_x`` -> the repository root and is registered as an extensions
repository with module ``dev``; the add-on is then ``bl_ext.dev.io_scene_x``.

Call :func:`isolate_user_resources` before the first ``import bpy``: it keeps
module-mode Blender away from the user's preferences (docs/development.md#module-mode).
"""

from __future__ import annotations

import atexit
import importlib
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

REPO_ROOT = Path(__file__).resolve().parents[1]
EXTENSION_ID = "io_scene_x"
REPO_MODULE = "dev"
PACKAGE = f"bl_ext.{REPO_MODULE}.{EXTENSION_ID}"


ISOLATED = "IO_SCENE_X_ISOLATED_RESOURCES"  # cli_workers.py knows this name too


def isolate_user_resources() -> str:
    """Point BLENDER_USER_RESOURCES at a fresh temp dir unless it is already set; return it."""
    if "BLENDER_USER_RESOURCES" not in os.environ:
        path = tempfile.mkdtemp(prefix="io_scene_x-user-")
        os.environ["BLENDER_USER_RESOURCES"] = path
        # So that x_convert --blender does not hand this empty folder to a real Blender.
        os.environ[ISOLATED] = path
        atexit.register(shutil.rmtree, path, ignore_errors=True)
    return os.environ["BLENDER_USER_RESOURCES"]


def running_as_module() -> bool:
    """True in the PyPI ``bpy`` module, False inside a Blender binary."""
    import bpy

    return bool(getattr(bpy.app, "module", not bpy.app.binary_path))


@dataclass
class DevExtension:
    """An enabled development extension; pass it to :func:`disable`."""

    module: ModuleType
    repo_dir: str
    repo_name: str

    @property
    def package(self) -> str:
        return self.module.__name__


def raise_error(ex: Exception) -> None:
    """An addon_utils handle_error that raises."""
    # addon_utils' default handler prints the traceback and carries on; a dev harness must stop.
    raise ex


def enable(repo_root: Path = REPO_ROOT) -> DevExtension:
    """Register a temp extensions repo holding ``io_scene_x`` -> repo_root and enable the add-on."""
    import bpy

    # isort: split
    import addon_utils  # on sys.path only once bpy is imported

    repo_dir = tempfile.mkdtemp(prefix="io_scene_x-repo-")
    os.symlink(Path(repo_root).resolve(), os.path.join(repo_dir, EXTENSION_ID), target_is_directory=True)
    repos = bpy.context.preferences.extensions.repos
    stale = [r for r in repos if r.module == REPO_MODULE]
    for r in stale:
        repos.remove(r)
    repo = repos.new(name="io_scene_x dev", module=REPO_MODULE, custom_directory=repo_dir)
    mod = addon_utils.enable(PACKAGE, default_set=True, handle_error=raise_error)
    if mod is None:
        raise RuntimeError(f"could not enable {PACKAGE} from {repo_root}")
    return DevExtension(importlib.import_module(PACKAGE), repo_dir, repo.name)


def disable(ext: DevExtension) -> None:
    """Disable the add-on and drop its repo; 4.2 segfaults at exit if its operators stay registered."""
    import bpy

    # isort: split
    import addon_utils  # on sys.path only once bpy is imported

    # Removing the repository disables its extensions (and disabling first would make it print
    # "not enabled"); the explicit disable covers a repo that is already gone.
    repos = bpy.context.preferences.extensions.repos
    for r in [r for r in repos if r.module == REPO_MODULE]:
        repos.remove(r)
    if getattr(sys.modules.get(PACKAGE), "__addon_enabled__", False):
        addon_utils.disable(PACKAGE, default_set=True, handle_error=raise_error)
    shutil.rmtree(ext.repo_dir, ignore_errors=True)


def blender_ext_tool() -> str:
    """Path of Blender's own extension tool, ``bl_pkg/cli/blender_ext.py``."""
    import bpy  # noqa: F401  (puts addons_core, which holds bl_pkg, on sys.path)

    # isort: split
    import bl_pkg

    return os.path.join(os.path.dirname(bl_pkg.__file__), "cli", "blender_ext.py")


def leave(rc: int) -> None:
    """Exit with ``rc``; under bpy 4.x skip the interpreter teardown, which can crash.

    bpy 4.2 as a module frees its space types in a C exit handler that calls into the finalized
    interpreter (rc 139 after any glTF export, and at times after a clean run); 5.0 is fine.
    """
    import bpy

    if running_as_module() and bpy.app.version < (5, 0, 0):
        atexit._run_exitfuncs()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)
    sys.exit(rc)
