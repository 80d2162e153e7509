# SPDX-License-Identifier: GPL-3.0-or-later
"""Which times an animated node is written at: the keys that exist.

Per bone (or object), the union of its own transform F-curves' key times (keys the importer
added between the file's keys, type GENERATED, left out), and the whole frames inside segments
that are not linear (Bezier and the like: the file can only interpolate linearly), except
segments that hold one value throughout (equal keys, and level handles where Bezier): their end
keys say it all, however far apart. A CONSTANT segment whose keys differ holds its value up to
the next key and then jumps: it gets a key one tick before the jump (:func:`step_partners`),
not the whole frames inside it, so that engines, which lerp between keys, hold the step too.

*Sample every frame* writes every whole frame of the set's range instead; objects whose
F-curves do not say what plays (playing NLA strips, drivers, constraints) are sampled at every
frame anyway. :func:`key_frames` is the one place that decides.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import bpy
import numpy as np

from ..blender import keyframes
from .armature import bone_key
from .fcurve_pose import playing_fcurves
from .hierarchy import is_bone


def _node_fcurves(k, owner, fcurves: dict) -> list:
    """The transform F-curves of node ``k`` among its owner's playing ``fcurves``."""
    if is_bone(k):
        prefix = f'pose.bones["{bpy.utils.escape_identifier(k[2])}"].'
        return [fc for (path, _), fc in fcurves.items() if path.startswith(prefix)]
    return [fc for (path, _), fc in fcurves.items() if not path.startswith("pose.")]


def fcurve_key_frames(fcs: list) -> tuple[np.ndarray, np.ndarray]:
    """(key frames, step frames) of F-curves. Key frames: their keys (not the importer's
    GENERATED ones), plus every whole frame inside a segment that is neither linear nor
    constant, since the file interpolates linearly. Step frames: the ends of the CONSTANT
    segments whose two keys differ, where the value jumps: the caller writes a key one tick
    before each, so that every engine holds the old value up to the change."""
    out, steps = [], []
    for fc in fcs:
        kp = fc.keyframe_points
        n = len(kp)
        if not n:
            continue
        co = np.empty(2 * n, dtype=np.float32)
        kp.foreach_get("co", co)
        frames = co[0::2].astype(np.float64)
        kinds = np.empty(n, dtype=np.int32)
        kp.foreach_get("type", kinds)
        interp = np.empty(n, dtype=np.int32)
        kp.foreach_get("interpolation", interp)
        out.append(frames[kinds != keyframes.GENERATED])
        moving = ~_flat_segments(kp, co[1::2], interp)
        steps.append(frames[1:][(interp[:-1] == keyframes.CONSTANT) & moving])
        eased = (interp[:-1] != keyframes.LINEAR) & (interp[:-1] != keyframes.CONSTANT)
        for i in np.flatnonzero(eased & moving):
            a, b = frames[i], frames[i + 1]
            inside = np.arange(math.floor(a) + 1, math.ceil(b))
            out.append(inside[(inside > a) & (inside < b)].astype(np.float64))
    if not out:
        return np.zeros(0), np.zeros(0)
    return np.unique(np.concatenate(out)), np.unique(np.concatenate(steps))


def _flat_segments(kp, values: np.ndarray, interp: np.ndarray) -> np.ndarray:
    """Per segment between two keys: whether the curve holds one value all along it. Equal keys
    are flat for every interpolation that eases from one to the other (all but ELASTIC, which
    swings by its amplitude), and for BEZIER when both handles inside the segment are level too."""
    n = len(values)
    right = np.empty(2 * n, dtype=np.float32)
    left = np.empty(2 * n, dtype=np.float32)
    kp.foreach_get("handle_right", right)
    kp.foreach_get("handle_left", left)
    same = (values[:-1] == values[1:]) & (interp[:-1] != keyframes.ELASTIC)
    level = (right[1::2][:-1] == values[:-1]) & (left[1::2][1:] == values[1:])
    return same & ((interp[:-1] != keyframes.BEZIER) | level)


@dataclass
class KeyTimes:
    """The frames to write per node, and per node the frames where a constant segment steps
    (:func:`fcurve_key_frames`)."""

    frames: dict = field(default_factory=dict)
    steps: dict = field(default_factory=dict)


def key_frames(set_keys: list, owner, frame_span: tuple[int, int], every_frame: bool,
               followed: dict | None = None) -> KeyTimes:
    """The frames to write for each node: every whole frame of ``frame_span`` with
    ``every_frame`` or where F-curves do not say what plays, else the node's own keys (see the
    module docstring). Nodes that get no frames are not written (they do not move by keys).

    ``followed``: {node: [(object, bone name or None)]} of what else moves the node's frame
    matrix: the bones and objects between it and its parent frame that are not written, or the
    ancestors of a bone that does not inherit fully. Such a node also gets every whole frame
    from the first to the last key of those (and their keys): its local matrix is a non-linear
    function of their channels (an arc, a 1/scale), which keys at their key times alone would
    cut into chords."""
    every = np.arange(frame_span[0], frame_span[1] + 1, dtype=np.float64)
    cache: dict[tuple, dict | None] = {}

    def fcurves_of(ob, bones: bool = True) -> dict | None:
        key = (ob.as_pointer(), bones)
        if key not in cache:
            # Constraints (IK towards an animated target...) move what no key of its own says:
            # such an object or armature is sampled at every frame. An object's own motion
            # (``bones`` False) is not moved by its pose bones' constraints.
            constrained = _has_constraints(ob) if bones else any(c.enabled for c in ob.constraints)
            cache[key] = None if constrained else playing_fcurves(ob)
        return cache[key]

    out = KeyTimes()
    for k in set_keys:
        if every_frame:
            out.frames[k] = every
            continue
        fcurves = fcurves_of(owner(k))
        if fcurves is None:
            out.frames[k] = every
            continue
        out.frames[k], steps = fcurve_key_frames(_node_fcurves(k, owner, fcurves))
        if len(steps):
            out.steps[k] = steps
        sources = (followed or {}).get(k)
        if sources:
            extra = _followed_frames(sources, fcurves_of, every)
            if len(extra):
                out.frames[k] = np.union1d(out.frames[k], extra)
    return out


def _followed_frames(sources: list, fcurves_of, every: np.ndarray) -> np.ndarray:
    """The keys of ``sources`` ((object, bone name or None)) and every whole frame between their
    first and last; ``every`` where one's F-curves do not say what plays."""
    found = []
    for ob, bone in sources:
        fcurves = fcurves_of(ob, bone is not None)
        if fcurves is None:
            return every
        key = bone_key(ob, bone) if bone is not None else ob.as_pointer()
        frames, steps = fcurve_key_frames(_node_fcurves(key, None, fcurves))
        found += [frames, steps]
    frames = np.unique(np.concatenate(found)) if found else np.zeros(0)
    if len(frames) < 2:
        return frames
    whole = np.arange(math.ceil(frames[0]), math.floor(frames[-1]) + 1, dtype=np.float64)
    return np.union1d(frames, whole)


def step_partners(steps: np.ndarray, ticks_per_frame: float) -> np.ndarray:
    """The frames one tick before each step frame, at ``ticks_per_frame`` (at least 2: with
    frame numbers there is no time between a frame and the one before)."""
    return (np.round(steps * ticks_per_frame) - 1.0) / ticks_per_frame


def _has_constraints(ob: bpy.types.Object) -> bool:
    """True when an enabled constraint acts on ``ob`` or on one of its pose bones."""
    if any(c.enabled for c in ob.constraints):
        return True
    return ob.pose is not None and any(c.enabled for pb in ob.pose.bones for c in pb.constraints)
