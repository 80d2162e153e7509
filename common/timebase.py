# SPDX-License-Identifier: GPL-3.0-or-later
"""Which unit a file's key times are in, and the frame rate that puts its keys on whole frames.

No bpy here: the animation pass asks :func:`choose_time_base` and :func:`frame_grid`, and
says in one info line what they chose and why (issue 8).

- Auto: AnimTicksPerSecond when the file has it; frame numbers when every key time is an
  integer and the smallest step between keys is 1 (59 of 88 real files: FPS Creator, Dark
  Basic, Blitz3D; no exporter writes 4800 keys a second); else the DirectX default of 4800
  ticks per second.
- A regular grid: the greatest common divisor of the key times, when it gives a frame rate
  Blender can play (1..240 fps); else the most common step between keys, whose off-grid keys
  keep their fractional frames. Nothing is rounded.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

DEFAULT_TICKS_PER_SECOND = 4800  # the DirectX SDK convention when AnimTicksPerSecond is absent
MIN_FPS, MAX_FPS = 1.0, 240.0


@dataclass(frozen=True)
class TimeBase:
    """``ticks_per_second`` None: key times are frame numbers. ``reason`` is for the info line."""

    ticks_per_second: float | None
    reason: str

    def describe(self) -> str:
        if self.ticks_per_second is None:
            return "frame numbers"
        return f"{self.ticks_per_second:g} ticks per second"


def key_time_arrays(scene) -> list[np.ndarray]:
    """The key times (ticks as stored) of each AnimationSet that has keys: one sorted array
    per set, every animation's keys together."""
    out = []
    for aset in scene.animation_sets:
        parts = [np.asarray(k.times).ravel() for a in aset.animations for k in a.keys if len(k.times)]
        if parts:
            out.append(np.unique(np.concatenate(parts)))
    return out


def smallest_step(times: list[np.ndarray]) -> float | None:
    """The smallest gap between two different key times of one set (None: no gaps)."""
    best = None
    for t in times:
        if len(t) < 2:
            continue
        d = np.diff(np.unique(t.astype(np.float64)))
        if len(d):
            m = float(d.min())
            best = m if best is None else min(best, m)
    return best


def choose_time_base(file_tps: int | None, times: list[np.ndarray], mode: str = "AUTO",
                     value: float = 0.0) -> TimeBase:
    """The time base for ``mode`` ("AUTO", "TICKS" with ``value``, "FRAMES"), with the reason."""
    if mode == "FRAMES":
        return TimeBase(None, "chosen in the import options")
    if mode == "TICKS" and value > 0:
        return TimeBase(float(value), "chosen in the import options")
    if file_tps is not None:
        if file_tps > 0:
            return TimeBase(float(file_tps), "the file's AnimTicksPerSecond")
        return TimeBase(float(DEFAULT_TICKS_PER_SECOND),
                        f"the file's AnimTicksPerSecond is {file_tps}, so the DirectX default")
    step = smallest_step(times)
    integral = all(np.all(np.asarray(t) == np.round(np.asarray(t, dtype=np.float64))) for t in times)
    if step == 1 and integral:
        return TimeBase(None, "no AnimTicksPerSecond, and the key times step by 1")
    why = "no AnimTicksPerSecond" + (f", keys {step:g} ticks apart" if step is not None else "")
    return TimeBase(float(DEFAULT_TICKS_PER_SECOND), why + ": the DirectX default")


def frame_grid(times: list[np.ndarray], ticks_per_second: float) -> tuple[float, str] | None:
    """(step in ticks, how found) of a regular grid the keys sit on whose frame rate
    ``ticks_per_second / step`` Blender can play, or None when there is none."""
    ints = [np.asarray(t, dtype=np.int64) for t in times
            if len(t) and np.all(np.asarray(t) == np.round(np.asarray(t, dtype=np.float64)))]
    if not ints or len(ints) != len(times):
        return None
    allt = np.unique(np.concatenate(ints))
    g = int(np.gcd.reduce(allt)) if len(allt) else 0
    if g > 0 and MIN_FPS <= ticks_per_second / g <= MAX_FPS:
        return float(g), "every key"
    steps: Counter = Counter()
    for t in ints:
        d = np.diff(np.unique(t))
        steps.update(d[d > 0].tolist())
    for step, _ in steps.most_common(3):
        if MIN_FPS <= ticks_per_second / step <= MAX_FPS:
            on = np.count_nonzero(allt % step == 0)
            if on * 2 >= len(allt):
                return float(step), f"{on} of {len(allt)} key times"
    return None


def on_whole_frames(times: list[np.ndarray], frames_per_tick: float) -> bool:
    """Whether every key time lands on a whole frame at ``frames_per_tick``."""
    for t in times:
        f = np.asarray(t, dtype=np.float64) * frames_per_tick
        if np.abs(f - np.round(f)).max(initial=0.0) > 1e-6:
            return False
    return True


def playable_rate(grid_fps: float) -> float:
    """The grid's rate, or its smallest multiple of at least 24 fps (keys two seconds apart
    need no 0.5 fps scene): keys land on whole frames either way."""
    if grid_fps >= 24:
        return grid_fps
    return grid_fps * math.ceil(24 / grid_fps - 1e-9)


def scene_rate(fps: float) -> tuple[int, float]:
    """Blender's (render.fps, render.fps_base) for a frame rate ``fps`` (fps / fps_base == fps)."""
    whole = max(1, round(fps))
    if abs(whole - fps) < 1e-9:
        return whole, 1.0
    return whole, whole / fps
