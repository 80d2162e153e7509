# SPDX-License-Identifier: GPL-3.0-or-later
"""What a test needs from the machine: missing, it fails in CI and is skipped elsewhere.

CI installs every reader and tool (``.ci/run``), so there a missing one is a broken setup,
never a pass; on a developer's machine the test says what to install.
"""

from __future__ import annotations

import os
import shutil

import pytest


def in_ci() -> bool:
    """True when the CI variable is set (to anything but an explicit no)."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def require(present: bool, what: str) -> None:
    """Fail in CI, skip elsewhere, unless ``present``; ``what`` says what is missing."""
    if present:
        return
    if in_ci():
        pytest.fail(f"not installed: {what}", pytrace=False)
    pytest.skip(f"not installed: {what}")


def assimp() -> str:
    """The path of Assimp's command line (Debian assimp-utils, which `make setup` installs)."""
    path = shutil.which("assimp")
    require(path is not None, "assimp (assimp-utils; `make setup` installs it)")
    return path
