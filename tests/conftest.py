"""Fixtures shared by tests/core (no bpy) and tests/blender (real bpy): paths only."""

from __future__ import annotations

from pathlib import Path

import dev_extension
import pytest

# Whichever test module imports bpy first, module-mode Blender must not use the user's preferences.
dev_extension.isolate_user_resources()

REPO_ROOT = Path(__file__).resolve().parents[1]
# shared/ sits beside the checkout, both here and in CI's fresh clone.
SHARED_DIR = REPO_ROOT.parent / "shared"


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
