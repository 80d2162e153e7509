# SPDX-License-Identifier: GPL-3.0-or-later
"""What key times count, both ways, and the frames Blender can hold. No bpy here.

Reading: which unit a file's key times are in (:func:`choose_key_unit`), and the frame rate
that puts its keys on whole frames (:func:`frame_grid`); the animation pass says in one info
line what they chose and why. Writing: the :class:`TimeBase` of a set, the one its imported
actions kept or a new one (:func:`export_time_base`). Blender's frame limits, and file values
fitted into them.

- Auto: AnimTicksPerSecond when the file has it; frame numbers when every key time is an
  integer and the smallest step between keys is 1 (59 of 88 real files: FPS Creator, Dark
  Basic, Blitz3D; no exporter writes 4800 keys a second); else the DirectX default of 4800
  ticks per second.
- A regular grid (:func:`frame_grid`): the coarsest of the key times' greatest common divisor
  and their most common steps that Blender can play (1..240 fps) and that holds at least 3/4
  of the keys; off-grid keys keep their fractional frames. Nothing is rounded.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from . import contract

DEFAULT_TICKS_PER_SECOND = 4800  # the DirectX SDK convention when AnimTicksPerSecond is absent
_WHOLE = 1e-6  # a tick or frame this close to an integer is that integer
MIN_FPS, MAX_FPS = 1.0, 240.0


@dataclass(frozen=True)
class KeyTimeUnit:
    """What a file's key times count: ``ticks_per_second`` None: frame numbers. ``reason`` is for
    the info line."""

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


def choose_key_unit(file_tps: int | None, times: list[np.ndarray], mode: str = "AUTO",
                    value: float = 0.0) -> KeyTimeUnit:
    """The unit of key times for ``mode`` ("AUTO", "TICKS" with ``value``, "FRAMES"), with the reason."""
    if mode == "FRAMES":
        return KeyTimeUnit(None, "chosen in the import options")
    if mode == "TICKS" and value > 0:
        return KeyTimeUnit(float(value), "chosen in the import options")
    if file_tps is not None:
        if file_tps > 0:
            return KeyTimeUnit(float(file_tps), "the file's AnimTicksPerSecond")
        return KeyTimeUnit(float(DEFAULT_TICKS_PER_SECOND),
                        f"the file's AnimTicksPerSecond is {file_tps}, so the DirectX default")
    step = smallest_step(times)
    integral = all(np.all(np.asarray(t) == np.round(np.asarray(t, dtype=np.float64))) for t in times)
    if step == 1 and integral:
        return KeyTimeUnit(None, "no AnimTicksPerSecond, and the key times step by 1")
    why = "no AnimTicksPerSecond" + (f", keys {step:g} ticks apart" if step is not None else "")
    return KeyTimeUnit(float(DEFAULT_TICKS_PER_SECOND), why + ": the DirectX default")


def frame_grid(times: list[np.ndarray], ticks_per_second: float) -> tuple[float, str] | None:
    """(step in ticks, what it holds, for the info line) of the regular grid the keys sit on whose
    frame rate ``ticks_per_second / step`` Blender can play, or None when there is none.

    A key one tick before another is the exporter's partner of a constant step (it holds the
    old value up to the change): it is not counted, unless such keys are most of them (a file
    keyed at every tick, as Luanti's exporters write at AnimTicksPerSecond = the frame rate,
    is on its 1-tick grid). The candidates are the greatest common
    divisor of the other key times and the three most common steps between keys; the coarsest
    playable one that holds at least 3/4 of them wins, so a few keys between frames (one
    half-frame key among 24-fps keys) keep fractional frames instead of doubling the rate,
    while keys that are all on a finer grid (a true 48-fps file) keep it."""
    ints = [np.asarray(t, dtype=np.int64) for t in times
            if len(t) and np.all(np.asarray(t) == np.round(np.asarray(t, dtype=np.float64)))]
    if not ints or len(ints) != len(times):
        return None
    allt = np.unique(np.concatenate(ints))
    partner = np.isin(allt + 1, allt)
    considered = allt[~partner] if np.count_nonzero(partner) * 2 < len(allt) else allt
    if not len(considered):
        return None
    steps: Counter = Counter()
    for t in ints:
        d = np.diff(t[np.isin(t, considered)])
        steps.update(d[d > 0].tolist())
    common = [int(s) for s, _ in steps.most_common(3)]
    g = int(np.gcd.reduce(considered))
    candidates = sorted({s for s in [g, *common] if s > 0 and MIN_FPS <= ticks_per_second / s <= MAX_FPS},
                        reverse=True)
    n = len(considered)
    for step in candidates:
        on = int(np.count_nonzero(considered % step == 0))
        if on * 4 >= n * 3:
            return float(step), _grid_note(step, on, n)
    # No grid holds 3/4 of the keys: the most common step still sets the rate when it holds half.
    for step in common:
        if MIN_FPS <= ticks_per_second / step <= MAX_FPS:
            on = int(np.count_nonzero(considered % step == 0))
            if on * 2 >= n:
                return float(step), _grid_note(step, on, n)
    return None


def _grid_note(step: int, on: int, n: int) -> str:
    if on == n:
        return f"every key time is on its {step:g}-tick grid of whole frames"
    off = n - on
    return (f"{on} of {n} key times are on its {step:g}-tick grid of whole frames; "
            f"{off} keep{'s' if off == 1 else ''} a fractional frame")


def on_whole_frames(times: list[np.ndarray], frames_per_tick: float) -> bool:
    """Whether every key time lands on a whole frame at ``frames_per_tick``."""
    for t in times:
        f = np.asarray(t, dtype=np.float64) * frames_per_tick
        if np.abs(f - np.round(f)).max(initial=0.0) > 1e-6:
            return False
    return True


def grid_rate(ticks_per_second: float, step: float) -> float:
    """The scene's frame rate for keys on a ``step``-tick grid: one frame a tick when every tick
    is a key's (Luanti's and Irrlicht's files count frames in ticks, and their mods name frame
    ranges by those numbers: mobs_sand_monster.x keys every tick at 23 per second), else
    :func:`playable_rate` of the grid."""
    if step == 1 and MIN_FPS <= ticks_per_second <= MAX_FPS:
        return float(ticks_per_second)
    return playable_rate(ticks_per_second / step)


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


# -- writing ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TimeBase:
    """Ticks per Blender frame, and the AnimTicksPerSecond to write (None: leave it out)."""

    ticks_per_frame: float
    file_tps: int | None


def stored_time_base(act, fps: float) -> TimeBase | None:
    """The time base an imported action keeps in its custom properties (``act`` is the action,
    or any mapping of them); None for an action made in Blender."""
    if act is None or contract.TICKS_PER_FRAME not in act:
        return None
    tpf = float(act[contract.TICKS_PER_FRAME])
    tps = float(act.get(contract.TICKS_PER_SECOND, 0.0))
    file_tps = int(act.get(contract.FILE_TICKS_PER_SECOND, -1))
    if tps > 0 and file_tps < 0:
        # Ticks read at the 4800 default stay without AnimTicksPerSecond; another rate needs it.
        file_tps = None if tps == DEFAULT_TICKS_PER_SECOND else round(tps)
    return TimeBase(tpf, None if file_tps is None or file_tps < 0 else file_tps)


def is_whole(x: np.ndarray) -> bool:
    """Whether every value of ``x`` is an integer (within rounding)."""
    return bool(np.all(np.abs(x - np.round(x)) <= _WHOLE * np.maximum(1.0, np.abs(x))))


def new_time_base(frames: np.ndarray, fps: float) -> TimeBase:
    """4800 ticks per second, or the first finer rate at which every key is a whole tick."""
    for mult in range(1, 65):
        tps = DEFAULT_TICKS_PER_SECOND * mult
        if is_whole(frames * (tps / fps)):
            return TimeBase(tps / fps, tps)
    return TimeBase(DEFAULT_TICKS_PER_SECOND / fps, DEFAULT_TICKS_PER_SECOND)


def export_time_base(actions: list, frames: np.ndarray, fps: float, mode: str = "AUTO") -> TimeBase:
    """The set's base: its imported actions' when every key is a whole tick in it, else a new one;
    with ``mode`` "FRAMES" frame numbers (AnimTicksPerSecond = fps) where every key is on a frame."""
    if mode == "FRAMES" and is_whole(frames) and abs(fps - round(fps)) < 1e-9:
        return TimeBase(1.0, round(fps))
    for act in actions:
        base = stored_time_base(act, fps)
        if base is not None and is_whole(frames * base.ticks_per_frame):
            return base
    return new_time_base(frames, fps)


# -- Blender's frame limits --------------------------------------------------------------------
# Blender's scene frame range runs from 0 to MAXFRAME, an action's from -MAXFRAME to MAXFRAME;
# setting a property beyond them is clamped silently, and beyond a C int it raises. A legal .x
# or .fpe value can be far larger (DWORD key times, ``anim0 = 0,99999999999``): the importer
# clamps with these functions, once, and says so. The exporter compares an entity's clip ranges
# with :func:`clip_range` of the originals, so a clamped clip is not taken for one the user moved.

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
