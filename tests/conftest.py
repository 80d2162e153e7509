# SPDX-License-Identifier: GPL-3.0-or-later
"""Fixtures shared by tests/core (no bpy) and tests/blender (real bpy): paths only."""

from __future__ import annotations

import atexit
import importlib.util
import os
import sys
from pathlib import Path

import dev_extension
import pytest

# Whichever test module imports bpy first, module-mode Blender must not use the user's preferences.
dev_extension.isolate_user_resources()

REPO_ROOT = Path(__file__).resolve().parents[1]
# shared/ sits beside the checkout, both here and in CI's fresh clone.
SHARED_DIR = REPO_ROOT.parent / "shared"


def _checkout_as_package(name: str = "io_scene_x") -> None:
    """Make ``import io_scene_x.common...`` load this checkout, whatever its folder is called.

    The tests of the bpy-free packages import them so; the root ``__init__`` imports Blender's
    modules only when registering, so this works in a Python without bpy."""
    if name in sys.modules:
        return
    spec = importlib.util.spec_from_file_location(name, REPO_ROOT / "__init__.py",
                                                  submodule_search_locations=[str(REPO_ROOT)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)


_checkout_as_package()


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root, which is also the extension folder."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def corpus_dir() -> Path:
    """The shared corpus of real .x files; fails (never skips) when it is missing."""
    corpus = SHARED_DIR / "corpus"
    if not corpus.is_dir():
        pytest.fail(f"corpus not found at {corpus}: the shared/ folder must sit beside the checkout",
                    pytrace=False)
    return corpus


@pytest.fixture(scope="session")
def sample_x() -> Path:
    """The bundled sample that `make demo` uses."""
    path = REPO_ROOT / "samples" / "sample.x"
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `python samples/make_sample.py`", pytrace=False)
    return path


_EXIT_STATUS = pytest.StashKey[int]()


def pytest_sessionfinish(session, exitstatus):
    session.config.stash[_EXIT_STATUS] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Leave bpy 4.x without the C++ static destructors that crash after Python has finalized.

    bpy 4.2 as a module frees its space types (and the Python classes registered in them) in a
    C exit handler that calls into the already finalized interpreter: rc 139 after an all-green
    run, depending on GC order (seen after in-process hypothesis tests and glTF exports; gdb:
    bpy_class_free <- SpaceType::~SpaceType <- exit). 5.0 shuts down cleanly.
    """
    bpy = sys.modules.get("bpy")
    if bpy is None or not dev_extension.running_as_module() or bpy.app.version >= (5, 0, 0):
        return
    status = config.stash.get(_EXIT_STATUS, 1)
    # The crash used to be the sign of an operator left registered; keep that check explicit.
    left = [name for name in ("IMPORT_SCENE_OT_directx_x", "EXPORT_SCENE_OT_directx_x")
            if hasattr(bpy.types, name)]
    if left:
        print(f"\nio_scene_x: still registered at exit: {', '.join(left)}", file=sys.stderr)
        status = status or 1
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
