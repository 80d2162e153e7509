# SPDX-License-Identifier: GPL-3.0-or-later
"""The frames Blender can hold, and file values fitted into them. No bpy here.

Blender's scene frame range runs from 0 to MAXFRAME (1048574), an action's from -MAXFRAME to
MAXFRAME; setting a property beyond them is clamped silently, and beyond a C int it raises.
A legal `.x` or `.fpe` value can be far larger (DWORD key times, ``anim0 = 0,99999999999``):
the importer clamps with these functions, once, and says so. The exporter compares the
entity's clip ranges with :func:`clip_range` of the originals, so that a clamped clip is not
taken for one the user moved.
"""

from __future__ import annotations

import math

MAX_FRAME = 1048574  # Blender's MAXFRAME (DNA_scene_types.h)


def clamp(frame: float, low: float = -MAX_FRAME, high: float = MAX_FRAME) -> float:
    """``frame`` within [low, high] (NaN gives ``low``)."""
    if not frame >= low:
        return low
    return min(frame, high)


def scene_range(start: float, end: float) -> tuple[int, int]:
    """The scene's (frame_start, frame_end) covering ``start``..``end``, at least one frame long."""
    first = int(clamp(math.floor(start) if math.isfinite(start) else 0, 0, MAX_FRAME - 1))
    last = int(clamp(math.ceil(end) if math.isfinite(end) else first + 1, first + 1, MAX_FRAME))
    return first, last


def clip_range(start: int, end: int) -> tuple[int, int]:
    """An entity clip ``start,end`` as an NLA strip can play it: at least one frame long (a
    reversed or empty range becomes ``start,start+1``) and within Blender's frame limits."""
    first = int(clamp(start, -MAX_FRAME, MAX_FRAME - 1))
    last = int(clamp(max(end, first + 1), first + 1, MAX_FRAME))
    return first, last
