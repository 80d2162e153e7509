# SPDX-License-Identifier: GPL-3.0-or-later
"""Clips on one timeline: each AnimationSet's frame range, for engines that play by range.

Irrlicht 1.8 and Luanti read every AnimationSet of a file onto one timeline (keys appended
per joint) and play clips by frame range (Luanti: ``object:set_animation({x = first, y =
last}, fps)``). With ``ExportOptions.one_timeline`` the exporter writes the sets one after
another in frame numbers (exporter/animation.py); this module says where each one landed:
one report line, and ``NAME.clips.json`` beside the file, which ``minetest.parse_json`` reads.
No bpy here.
"""

from __future__ import annotations

import json
import os

from ..xfile_core.model import Scene


def clip_ranges(model: Scene) -> list[tuple[str, int, int]]:
    """(set name, first key time, last key time) of every AnimationSet with keys, in file order."""
    out = []
    for aset in model.animation_sets:
        times = [t for a in aset.animations for k in a.keys if len(k.times)
                 for t in (k.times[0], k.times[-1])]
        if times:
            out.append((aset.name, int(min(times)), int(max(times))))
    return out


def clips_line(ranges: list[tuple[str, int, int]], fps: float) -> str:
    """The export report's line: every clip's frame range."""
    clips = ", ".join(f"{name} {a}-{b}" for name, a, b in ranges)
    return f"{len(ranges)} animation set{'s' if len(ranges) != 1 else ''} on one timeline " \
           f"(frames at {_fps(fps)} fps): {clips}"


def sidecar_path(x_path: str) -> str:
    """``NAME.clips.json`` beside ``NAME.x``."""
    root, ext = os.path.splitext(x_path)
    return (root if ext.lower() == ".x" else x_path) + ".clips.json"


def write_sidecar(x_path: str, ranges: list[tuple[str, int, int]], fps: float) -> str:
    """Write ``{"fps": F, "clips": {name: {"x": first, "y": last}}}`` beside the file, atomically."""
    from ..xfile_core.writer import write_atomically

    path = sidecar_path(x_path)
    doc = {"fps": _fps(fps), "clips": {name: {"x": a, "y": b} for name, a, b in ranges}}
    text = json.dumps(doc, indent=1, ensure_ascii=False) + "\n"
    write_atomically(path, [text.encode("utf-8")])
    return path


def _fps(fps: float) -> int | float:
    return round(fps) if abs(fps - round(fps)) < 1e-9 else round(float(fps), 6)
