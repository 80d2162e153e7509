"""Blender's 63-byte name limit, applied once with one warning per shortened name."""

from __future__ import annotations

from collections.abc import Callable

MAX_NAME_BYTES = 63


def fit(name: str, warn: Callable[[str], None]) -> str:
    """``name`` cut to Blender's 63 UTF-8 bytes (never inside a character), warning when cut."""
    raw = name.encode("utf-8")
    if len(raw) <= MAX_NAME_BYTES:
        return name
    short = raw[:MAX_NAME_BYTES].decode("utf-8", errors="ignore")
    warn(f"name '{name}' is longer than Blender's {MAX_NAME_BYTES} bytes; shortened to '{short}'")
    return short
