# SPDX-License-Identifier: GPL-3.0-or-later
"""AnimationSets as Blender actions (issues 4 and 8).

- Time: the time base (importer/timebase.py: Auto, ticks per second, frame numbers) turns
  ticks into frames; with Set Frame Rate the scene's fps is set so that keys on a regular
  grid land on whole frames. One info line says what was used and why.
- Each Animation is sampled into local frame matrices (row-vector, file space) at its key
  times: scale and position linearly, rotation by slerp (as D3DX and Irrlicht play them),
  components without keys taken from the frame's FrameTransformMatrix. Matrix keys
  (types 3 and 4) become scale/rotation/position keys first, as in D3DX. Local = S · R · T
  with R the Hamilton matrix of the stored (w, x, y, z) (docs/format.md#rotation-keys).
- A bone's basis is ``left · cv(Local) · right`` (factors from the armature pass); an
  object's is ``X · cv(Local)`` with ``X`` its import basis times ``cv(Local_rest)⁻¹``.
  Bases are split into location, quaternion (sign-continuous) and scale F-curves with
  LINEAR keys, filled in bulk; a constant channel gets one key.
- Between keys Blender lerps each channel (quaternions component-wise): where that would
  stray from the engines' motion by more than MOTION_TOLERANCE of the model's size, keys
  are added (Keyframe type GENERATED; the exporter leaves them out). For rigid bones the
  rotation arc alone decides; others are probed between keys.
- A skinned mesh's own frame is not animated: its skin follows the bones only (D3DX). A set
  that animates nothing else keeps those keys in an action on the mesh object, stashed in a
  muted NLA track, so that it is written back (Luanti's mobs_zombie.x: ``Default_Action``).
- One Action per AnimationSet, named after it, its frame range the set's; the first is
  assigned, the others stashed in muted NLA tracks; all get a fake user. With slotted
  actions (4.4+) one Action holds a slot per animated ID; in 4.2 each further ID gets its
  own action "<set>|<object>". The action keeps the file's time base, key types and
  AnimationOptions as custom properties (PROP_*), for the exporter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import bpy
import numpy as np

from ..blender import compat, keyframes
from ..common import anim_math, axes, contract, timebase
from ..common.anim_math import affine_inverse, decompose_rows, make_continuous, quat_to_matrix
from ..common.contract import target_key
from ..common.timebase import MAX_FRAME, clamp, scene_range
from ..xfile_core.model import KEY_MATRIX, KEY_MATRIX_DOC, KEY_POSITION, KEY_ROTATION, KEY_SCALE
from . import custom_data

if TYPE_CHECKING:
    from ..xfile_core.model import Animation, Frame
    from .build import ImportBuild



# --- bpy-free math (the shared part is anim_math) -------------------------------------------


def _raw_tracks(anim: Animation) -> tuple[dict[int, tuple[np.ndarray, np.ndarray]], list[str]]:
    """The Animation's keys by file key type (matrix keys not yet split), sorted by time, plus notes."""
    notes: list[str] = []
    by_type: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for key in anim.keys:
        kt = 4 if key.key_type == KEY_MATRIX_DOC else key.key_type
        times = np.asarray(key.times, dtype=np.float64).ravel()
        values = np.asarray(key.values, dtype=np.float64).reshape(len(times), -1)
        if len(times) == 0:
            continue
        width = {KEY_ROTATION: 4, KEY_SCALE: 3, KEY_POSITION: 3, KEY_MATRIX: 16}.get(kt)
        if width is None:
            notes.append(f"AnimationKey type {key.key_type} is not a known key type; skipped")
            continue
        if values.shape[1] < width:
            notes.append(f"AnimationKey type {key.key_type} has {values.shape[1]} values per key, "
                         f"needs {width}; skipped")
            continue
        values = values[:, :width]
        if kt in by_type:  # several keys of one type: merge them
            t0, v0 = by_type[kt]
            times, values = np.concatenate([t0, times]), np.concatenate([v0, values])
        if len(times) > 1 and (np.diff(times) < 0).any():
            order = np.argsort(times, kind="stable")
            times, values = times[order], values[order]
        by_type[kt] = (times, values)
    return by_type, notes


_KeyTracks = tuple[dict[int, tuple[np.ndarray, np.ndarray]], list[str]]  # keys by type, notes


def _key_tracks_all(anims: list[Animation]) -> list[_KeyTracks]:
    """Each Animation's keys by type (scale, rotation, position), sorted by time, plus notes; the
    numpy work done once for all of a set's Animations:
    matrix keys are split (as D3DX does) and rotation keys normalized in one call each, where a
    call per Animation cost more than the arithmetic on files of many short tracks."""
    tracks = [_raw_tracks(anim) for anim in anims]
    matrices = [(by_type, notes) for by_type, notes in tracks if KEY_MATRIX in by_type]
    if matrices:
        lens = [len(by_type[KEY_MATRIX][0]) for by_type, _ in matrices]
        stacked = np.concatenate([by_type[KEY_MATRIX][1] for by_type, _ in matrices]).reshape(-1, 4, 4)
        s_all, q_all, t_all = decompose_rows(stacked)
        at = 0
        for (by_type, notes), n in zip(matrices, lens, strict=True):
            if len(by_type) > 1:
                notes.append("an Animation mixes matrix keys with other keys; the matrix keys win")
            mtimes = by_type[KEY_MATRIX][0]
            by_type.clear()
            by_type.update({KEY_SCALE: (mtimes, s_all[at:at + n]), KEY_ROTATION: (mtimes, q_all[at:at + n]),
                            KEY_POSITION: (mtimes, t_all[at:at + n])})
            at += n
    rotations = [(by_type, notes) for by_type, notes in tracks if KEY_ROTATION in by_type]
    if rotations:
        lens = [len(by_type[KEY_ROTATION][0]) for by_type, _ in rotations]
        q_all = np.concatenate([by_type[KEY_ROTATION][1] for by_type, _ in rotations])
        norm = np.linalg.norm(q_all, axis=1, keepdims=True)
        zero = ~(norm[:, 0] > 1e-12)  # also catches NaN
        if zero.any():
            q_all = np.where(zero[:, None], np.array([1.0, 0.0, 0.0, 0.0]), q_all)
            norm = np.where(zero[:, None], 1.0, norm)
        q_all = q_all / norm
        ends = np.cumsum(lens)
        zeros = (np.add.reduceat(zero.astype(np.int64), ends - np.asarray(lens)) if zero.any()
                 else np.zeros(len(lens), np.int64))
        for (by_type, notes), end, n, z in zip(rotations, ends.tolist(), lens, zeros.tolist(), strict=True):
            if z:
                notes.append(f"{int(z)} rotation keys are zero quaternions; read as no rotation")
            by_type[KEY_ROTATION] = (by_type[KEY_ROTATION][0], q_all[end - n:end])
    return tracks


@dataclass
class _Stack:
    """The key tracks (times (k_i,), values (k_i, w)) of m animations of one key type, laid end
    to end once per batch: every sampling of the batch reuses them."""

    times: np.ndarray  # (sum k_i,) each track's own times, not yet shifted apart
    values: np.ndarray  # (sum k_i, w)
    lens: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    lo: float
    hi: float


def _stack(tracks: list[tuple[np.ndarray, np.ndarray]]) -> _Stack:
    lens = np.array([len(t) for t, _ in tracks])
    ends = np.cumsum(lens) - 1
    return _Stack(np.concatenate([t for t, _ in tracks]), np.concatenate([v for _, v in tracks]), lens,
                  ends - lens + 1, ends, min(float(t[0]) for t, _ in tracks),
                  max(float(t[-1]) for t, _ in tracks))


def _interp(stack: _Stack, times: np.ndarray, rotation: bool) -> np.ndarray:
    """The m tracks of ``stack`` each sampled at ``times`` (held before the first and after the
    last key): (m, n, w). One searchsorted for all: each track is shifted past the one before."""
    m = len(stack.lens)
    lo, hi = stack.lo, stack.hi
    shift = (max(hi, float(times.max(initial=hi))) - min(lo, float(times.min(initial=lo))) + 1.0) * 2.0
    offsets = np.arange(m) * shift
    flat_t = stack.times + np.repeat(offsets, stack.lens)
    flat_v = stack.values
    starts, ends = stack.starts, stack.ends
    q = times[None, :] + offsets[:, None]
    i = np.clip(np.searchsorted(flat_t, q, side="right") - 1, starts[:, None], ends[:, None])
    j = np.minimum(i + 1, ends[:, None])
    span = flat_t[j] - flat_t[i]
    f = np.clip(np.where(span > 0, (q - flat_t[i]) / np.where(span > 0, span, 1.0), 0.0), 0.0, 1.0)
    a, b = flat_v[i], flat_v[j]
    if rotation:
        return anim_math.slerp(a, b, f)
    return a * (1 - f)[..., None] + b * f[..., None]


class _Locals:
    """Local row-vector matrices of m animations with the key types of ``rep`` (each its own key
    times): scale and position linear, rotation by slerp (D3DX, Irrlicht), components without
    keys taken from the rest matrices (m, 4, 4). The tracks are stacked once, at creation."""

    def __init__(self, rep: dict, tracks: list[dict], rests: np.ndarray) -> None:
        self.m = len(tracks)
        rs, rq, rt = decompose_rows(rests)
        self.parts: list[tuple[_Stack | None, np.ndarray, bool]] = []
        for kt, rest_part, rot in ((KEY_SCALE, rs, False), (KEY_ROTATION, rq, True),
                                   (KEY_POSITION, rt, False)):
            self.parts.append((_stack([tr[kt] for tr in tracks]) if kt in rep else None, rest_part, rot))

    def at(self, times: np.ndarray) -> np.ndarray:
        """(m, n, 4, 4) at ``times`` (ticks)."""
        m, n = self.m, len(times)
        scale, quat, pos = (
            _interp(stack, times, rot) if stack is not None
            else np.broadcast_to(rest_part[:, None, :], (m, n, rest_part.shape[1]))
            for stack, rest_part, rot in self.parts)
        mats = np.zeros((m, n, 4, 4))
        rot = quat_to_matrix(quat.reshape(-1, 4)).reshape(m, n, 3, 3)
        mats[:, :, :3, :3] = scale[..., :, None] * rot
        mats[:, :, 3, :3] = pos
        mats[:, :, 3, 3] = 1.0
        return mats


def _rest(matrix: np.ndarray | None) -> np.ndarray:
    return np.eye(4) if matrix is None else np.asarray(matrix, dtype=np.float64)


def group_animations(items: list[tuple[Animation, np.ndarray | None]]):
    """([(member indices, group times, each member's own key times)], [(keys by type, notes)]
    per item). Animations with the same key types over the same span form one batch, sampled
    at the union of their key times (the times a member lacks become added keys): one batch
    per set for most files, where per-animation key times made 25 batches of miko.X."""
    tracks = _key_tracks_all([anim for anim, _ in items])
    groups: dict[tuple, list[int]] = {}
    own: list[np.ndarray | None] = [None] * len(items)
    for idx, (by_type, _notes) in enumerate(tracks):
        if by_type:
            own[idx] = np.unique(np.concatenate([t for t, _ in by_type.values()]))
            sig = (tuple(sorted(by_type)), float(own[idx][0]), float(own[idx][-1]))
            groups.setdefault(sig, []).append(idx)
    out = []
    for members in groups.values():
        times = np.unique(np.concatenate([own[k] for k in members]))
        out.append((members, times, [own[k] for k in members]))
    return out, tracks


# Where Blender's linear, component-wise interpolation is compared with the engines' between
# two keys: nlerp strays most near 0.21 and 0.79 of the way, lerp of composed parts at 0.5.
_PROBES = np.array([0.2113, 0.5, 0.7887])
_MAX_SPLIT = 64  # at most this many pieces per file interval
# Quaternion arc per piece that keeps nlerp within ~1e-4 rad of slerp (error ~0.032 phi^3).
_ARC_PER_PIECE = 0.14


def _channels_error(loc, quat, scale, target, size):
    """Largest distance (per interval, (m, k)) between Blender's interpolation of the channels
    and ``target`` (m, k, p, 4, 4) basis matrices at the probe fractions, for points within
    ``size`` of the bone: Blender lerps location and scale and normalizes the lerped quaternion."""
    f = _PROBES[None, None, :, None]

    def lerp(a):
        return a[:, :-1, None, :] * (1 - f) + a[:, 1:, None, :] * f
    q = lerp(quat)
    rot = quat_to_matrix(q.reshape(-1, 4)).reshape(*q.shape[:3], 3, 3)
    lin = rot * lerp(scale)[..., None, :]
    d_lin = np.linalg.norm(lin - target[..., :3, :3], axis=(-2, -1))
    d_loc = np.linalg.norm(lerp(loc) - target[..., :3, 3], axis=-1)
    return (d_lin * size + d_loc).max(axis=2)


def _dense_times(times: np.ndarray, pieces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times with each interval i cut into ``pieces[i]`` equal parts; which are added (not
    file keys); and the file interval each dense interval lies in."""
    if len(times) < 2:
        return times, np.zeros(len(times), bool), np.zeros(0, np.int64)
    parts = [np.asarray(times[:1])]
    for i in np.flatnonzero(pieces > 1):
        parts.append(times[i] + (times[i + 1] - times[i]) * np.arange(1, pieces[i]) / pieces[i])
    dense = np.concatenate([times, *parts[1:]])
    order = np.argsort(dense, kind="stable")
    added = np.zeros(len(dense), bool)
    added[len(times):] = True
    dense, added = dense[order], added[order]
    owner = np.repeat(np.arange(len(times) - 1), pieces)
    return dense, added, owner


def _similarity(lin: np.ndarray) -> np.ndarray:
    """Per (m, 3, 3): whether it is a rotation (or mirror) times a uniform scale."""
    g = lin @ np.swapaxes(lin, -1, -2)
    c = np.trace(g, axis1=-2, axis2=-1) / 3
    return np.abs(g - c[:, None, None] * np.eye(3)).max(axis=(-2, -1)) <= 1e-6 * np.maximum(c, 1e-30)


def arcs_decide(lefts: np.ndarray, rights: np.ndarray, rep: dict, tracks: list[dict], size: float,
                tol: float) -> list[float | None]:
    """Per member (row of ``lefts``/``rights``, entry of ``tracks``): the largest quaternion arc
    per piece when its bases ``left · M(t) · right`` can only stray through nlerp (left a
    similarity, right a rotation without translation, scale constant or uniform: then Blender's
    lerped location and scale are the engines' exactly, and its rotation differs by ~0.045 phi^3
    (Frobenius, per unit) for an arc phi); None otherwise, when probes between keys decide.
    Decided for all members at once (a few numpy calls, not a few per member)."""
    ok = _similarity(lefts[:, :3, :3]) & _similarity(rights[:, :3, :3])
    ok &= ~(np.abs(rights[:, :3, 3]).max(axis=1, initial=0.0) * 2 > tol * 1e-2)
    scale = np.ones(len(lefts))
    if KEY_SCALE in rep:
        values = [tr[KEY_SCALE][1] for tr in tracks]  # (k_i, 3) each
        starts = np.cumsum([0] + [len(v) for v in values[:-1]])
        flat = np.concatenate(values)
        # Float32 files (and matrix keys split into scales) leave ~1e-7 of noise: far below tol.
        big = np.maximum(1.0, np.maximum.reduceat(np.abs(flat).max(axis=1), starts))
        spread = (np.maximum.reduceat(flat, starts) - np.minimum.reduceat(flat, starts)).max(axis=1)
        constant = spread <= 1e-5 * big
        uniform = np.maximum.reduceat(np.ptp(flat, axis=1), starts) <= 1e-5 * big
        ok &= constant | uniform
        scale = big
    lin = (np.linalg.norm(lefts[:, :3, :3], axis=-1).max(axis=1)
           * np.linalg.norm(rights[:, :3, :3], axis=-1).max(axis=1))
    return [float((tol / (0.0453 * float(sc) * float(li) * size)) ** (1 / 3)) if good else None
            for good, sc, li in zip(ok.tolist(), scale.tolist(), lin.tolist(), strict=True)]


class _Sampled:
    """Location, raw quaternion and scale channels of m bases at the times evaluated so far, so
    that adding keys between them evaluates only the new times."""

    def __init__(self, basis_at) -> None:
        self.basis_at = basis_at
        self.times = np.zeros(0)
        self.parts: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def at(self, dense: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(loc, quat, scale) at ``dense`` (sorted), each (m, n, w); quaternions sign-continuous."""
        pos = np.minimum(np.searchsorted(self.times, dense), max(len(self.times) - 1, 0))
        known = (self.times[pos] == dense) if len(self.times) else np.zeros(len(dense), bool)
        new_t = dense[~known]
        if len(new_t):
            basis = self.basis_at(new_t)
            m, k = basis.shape[:2]
            new = [a.reshape(m, k, -1) for a in anim_math.split_columns(basis.reshape(-1, 4, 4))]
            times = np.concatenate([self.times, new_t])
            order = np.argsort(times, kind="stable")
            self.times = times[order]
            self.parts = tuple(new_p if self.parts is None else np.concatenate([old, new_p], axis=1)[:, order]
                               for old, new_p in zip(self.parts or new, new, strict=True))
        idx = np.searchsorted(self.times, dense)
        loc, quat, scale = (p[:, idx] for p in self.parts)
        m, n = quat.shape[:2]
        quat = make_continuous(quat.reshape(-1, 4), np.arange(0, m * n, n)).reshape(m, n, 4)
        return loc, quat, scale


def densified_channels(basis_at, times: np.ndarray, size: float, tol: float, arc_max: float | None = None):
    """Location, quaternion (sign-continuous), scale keys of m bases at ``times`` and at added
    times where Blender's channel interpolation would stray more than ``tol`` from the engines'
    (``basis_at(t)`` gives the target (m, n, 4, 4) bases at ticks t). ``arc_max``
    (:func:`arcs_decide`): the pieces follow from the rotation arcs alone. Returns
    (dense times, added mask, loc, quat, scale)."""
    pieces = np.ones(max(len(times) - 1, 0), dtype=np.int64)
    seeded = False
    sampled = _Sampled(basis_at)
    while True:
        dense, added, owner = _dense_times(times, pieces)
        loc, quat, scale = sampled.at(dense)
        m, n = quat.shape[:2]
        if n < 2:
            return dense, added, loc, quat, scale
        if not seeded:
            seeded = True
            arc = np.arccos(np.clip(np.abs(np.einsum("mni,mni->mn", quat[:, 1:], quat[:, :-1])), 0, 1))
            per_piece = _ARC_PER_PIECE if arc_max is None else arc_max
            want = np.minimum(np.ceil(arc.max(axis=0) / per_piece), _MAX_SPLIT).astype(np.int64)
            if (want > 1).any():
                pieces = np.maximum(pieces, want)
                continue
        if arc_max is not None:
            return dense, added, loc, quat, scale
        probes = (dense[:-1, None] + (dense[1:] - dense[:-1])[:, None] * _PROBES[None, :]).ravel()
        target = basis_at(probes).reshape(m, n - 1, len(_PROBES), 4, 4)
        err = _channels_error(loc, quat, scale, target, size).max(axis=0)
        bad = np.unique(owner[err > tol])
        bad = bad[pieces[bad] < _MAX_SPLIT]
        if not len(bad):
            return dense, added, loc, quat, scale
        pieces[bad] = np.minimum(pieces[bad] * 2, _MAX_SPLIT)


# --- Blender ---------------------------------------------------------------------------------

# Bone motion between keys is kept within this fraction of the model's size (the goal is
# 1e-3; a fifth of it leaves room for errors adding up along a chain of bones).
MOTION_TOLERANCE = 2e-4


@dataclass
class _Channel:
    """The keys of one animated bone or object: frames, which were added, loc/quat/scale."""

    prefix: str
    group: str
    frames: np.ndarray
    added: np.ndarray
    loc: np.ndarray
    quat: np.ndarray
    scale: np.ndarray
    cyclic: bool


@dataclass
class _Track:
    """The keyed transforms of one ID (an armature's bones, or one object) in one set."""

    idb: bpy.types.Object
    channels: list[_Channel] = field(default_factory=list)
    keys: dict[str, str] = field(default_factory=dict)  # target frame name -> key types as read
    options: dict[str, list[int]] = field(default_factory=dict)  # target -> AnimationOptions
    extras: dict[str, list] = field(default_factory=dict)  # target -> the Animation's custom objects


def resolve_time_base(build: ImportBuild) -> timebase.KeyTimeUnit:
    """The options' time base (a ticks per second given with an Auto time base means ticks)."""
    opts = build.options
    mode = opts.time_base
    if mode == "AUTO" and opts.ticks_per_second > 0:
        mode = "TICKS"
    return timebase.choose_key_unit(build.scene.ticks_per_second, timebase.key_time_arrays(build.scene),
                                     mode, opts.ticks_per_second)


def _frames_by_name(build: ImportBuild) -> dict[str, Frame]:
    out: dict[str, Frame] = {}
    for frame, _ in build.scene.all_frames():
        if frame.name is not None:
            out.setdefault(frame.name, frame)
    return out


def model_size(build: ImportBuild) -> float:
    """The diagonal of the meshes' bounding box in Blender units (1 without meshes)."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for mesh in build.scene.all_meshes():
        p = np.asarray(mesh.positions, dtype=np.float64).reshape(-1, 3)
        if len(p):
            lo, hi = np.minimum(lo, p.min(axis=0)), np.maximum(hi, p.max(axis=0))
    size = float(np.linalg.norm(hi - lo)) if np.isfinite(lo).all() else 0.0
    return (size if size > 0 else 1.0) * float(build.options.global_scale)


_CHANNEL_PATHS = [("location", i) for i in range(3)] + [("rotation_quaternion", i) for i in range(4)] \
    + [("scale", i) for i in range(3)]


def _write_channel(new_fcurve: compat.NewFCurve, ch: _Channel) -> None:
    """The ten F-curves of one bone or object: what is decided per key (constant columns, the
    keys' co, interpolation and type arrays) is computed once for all ten, leaving Blender's
    calls per F-curve."""
    values = np.concatenate([ch.loc, ch.quat, ch.scale], axis=1)  # (n, 10)
    n = len(values)
    big = np.maximum(1.0, np.abs(values).max(axis=0)) if n else np.ones(10)
    # A channel that never changes (most scales, many locations) needs one key, not hundreds.
    constant = (np.ptp(values, axis=0) <= 1e-7 * big) if n else np.ones(10, bool)
    # A bone whose every channel is constant keeps the file's key times in one channel,
    # so that the export writes them again.
    keep_first = bool(constant.all())
    co = np.empty((10, n, 2), dtype=np.float32)
    co[:, :, 0] = ch.frames
    co[:, :, 1] = values.T
    linear = np.full(n, keyframes.LINEAR, dtype=np.int8)
    kinds = np.where(ch.added, keyframes.GENERATED, 0).astype(np.int8)
    any_added = bool(ch.added.any())
    for k, (path, index) in enumerate(_CHANNEL_PATHS):
        fc = new_fcurve(ch.prefix + path, index, ch.group)
        count = 1 if n > 1 and constant[k] and not (keep_first and k == 0) else n
        kp = fc.keyframe_points
        kp.add(count)
        kp.foreach_set("co", co[k, :count].ravel())
        # Linear keys need no handles (fc.update computes them: a third of this pass); Blender
        # recomputes them when a key is edited or switched to Bezier.
        kp.foreach_set("interpolation", linear[:count])
        if any_added and (count == n or bool(ch.added[0])):
            kp.foreach_set("type", kinds[:count])
        if ch.cyclic:
            fc.modifiers.new("CYCLES")


def _write_track(new_fcurve: compat.NewFCurve, track: _Track) -> None:
    for ch in track.channels:
        _write_channel(new_fcurve, ch)


def _set_scene_rate(build: ImportBuild, base: timebase.KeyTimeUnit) -> tuple[float, str]:
    """Frames per tick of this import, and the frame-rate part of the info line."""
    render = build.context.scene.render
    fps = render.fps / render.fps_base
    if base.ticks_per_second is None:
        return 1.0, f"key time = frame number (scene at {fps:g} fps)"
    tps = base.ticks_per_second
    times = timebase.key_time_arrays(build.scene)
    if not build.options.set_frame_rate:
        return fps / tps, f"scene kept at {fps:g} fps (Set Frame Rate is off)"
    if timebase.on_whole_frames(times, fps / tps):
        return fps / tps, f"every key on a whole frame at the scene's {fps:g} fps"
    grid = timebase.frame_grid(times, tps)
    if grid is None:
        return fps / tps, f"scene kept at {fps:g} fps (the keys sit on no regular grid)"
    step, how = grid
    rate = timebase.grid_rate(tps, step)
    render.fps, render.fps_base = timebase.scene_rate(rate)
    return rate / tps, f"scene set to {rate:g} fps: {how}"


def build_actions(build: ImportBuild) -> list[bpy.types.Action]:
    """Turn every AnimationSet into an Action on the armatures and frame objects it moves."""
    scene = build.scene
    if not build.options.import_animation or not scene.animation_sets:
        return []
    render = build.context.scene.render
    before = (render.fps, render.fps_base)
    try:
        return _build_actions(build)
    except BaseException:
        render.fps, render.fps_base = before
        raise


@dataclass
class _Pass:
    """What every AnimationSet of one import shares: the time base, the conversion's factors,
    the tolerance, and which frames are bones, objects or skinned meshes."""

    build: ImportBuild
    base: timebase.KeyTimeUnit
    rate: float  # frames per tick
    size: float  # the model's size (Blender units)
    tol: float  # the motion tolerance between keys, in Blender units
    c4: np.ndarray
    c4_inv: np.ndarray
    frames_by_name: dict[str, Frame]
    bones: dict[int, tuple] = field(default_factory=dict)  # id(frame) -> (armature result, bone name)
    skinned_obs: set[int] = field(default_factory=set)
    object_factor: dict[int, np.ndarray] = field(default_factory=dict)  # id(object) -> its left factor


@dataclass
class _Target:
    """One Animation and what it moves: a bone (``prefix`` its pose path) or an object (``prefix``
    empty), with the factors of ``basis = left · cv(Local) · right``."""

    anim: Animation
    frame: Frame
    idb: bpy.types.Object
    prefix: str
    group: str
    left: np.ndarray
    right: np.ndarray
    key: str  # the name kept entries go by: a bone's Blender name, else the frame's name
    label: str  # "AnimationSet '…', animation of '…'", for warnings


@dataclass
class _Batch:
    """Animations sampled together: the same key types over the same span, all rigid (added keys
    follow from the rotation arcs, ``arc_max``) or all probed between keys (``arc_max`` None)."""

    members: list[int]  # indices into the set's targets
    times: np.ndarray  # the union of the members' key times
    owns: list[np.ndarray]  # each member's own key times
    rep: dict  # the key types (one member's tracks)
    lefts: np.ndarray  # (m, 4, 4), C folded in
    rights: np.ndarray  # (m, 4, 4), C⁻¹ folded in
    arc_max: float | None


def _start_pass(build: ImportBuild) -> _Pass:
    """The time base (with its info line), the frame rate, and the frames that animate."""
    scene = build.scene
    base = resolve_time_base(build)
    if scene.ticks_per_second is not None and scene.ticks_per_second <= 0:
        build.warn(f"AnimTicksPerSecond is {scene.ticks_per_second}; "
                   f"{timebase.DEFAULT_TICKS_PER_SECOND} ticks per second used instead")
    rate, rate_note = _set_scene_rate(build, base)
    build.info(f"Animation time base: {base.describe()} ({base.reason}); {rate_note}")
    c4 = axes.embed(build.conv_scaled)
    size = model_size(build)
    p = _Pass(build, base, rate, size, MOTION_TOLERANCE * size, c4, affine_inverse(c4),
              _frames_by_name(build))
    for res in build.armatures:
        for fid, name in res.bone_names.items():
            p.bones[fid] = (res, name)
    p.skinned_obs = {id(ob) for res in build.armatures for ob in res.skinned_objects}
    return p


def _set_times(p: _Pass, aset, set_name: str) -> np.ndarray:
    """Every key time of the set, sorted; warns when keys lie closer than Blender keeps apart."""
    set_times = np.unique(np.concatenate(
        [np.asarray(k.times, dtype=np.float64).ravel() for a in aset.animations for k in a.keys] or
        [np.zeros(0)]))
    gaps = np.diff(set_times) * p.rate
    if len(gaps) and gaps.min() < 0.1:
        # Blender merges keys closer than 0.01 frame; such files usually store frame numbers.
        p.build.warn(f"AnimationSet '{set_name}': keys only {gaps.min():.3g} frames apart at "
                     f"{p.base.describe()}; if its key times are frame numbers, import with "
                     "Time Base 'Frame Numbers'")
    return set_times


def _target(p: _Pass, set_name: str, anim: Animation) -> tuple[_Target, bool] | None:
    """What ``anim`` moves, and whether that is a skinned mesh's frame; None (with a warning)
    when it moves nothing that was imported."""
    build = p.build
    frame = p.frames_by_name.get(anim.target) if anim.target is not None else None
    if frame is None:
        build.warn(f"AnimationSet '{set_name}', animation of '{anim.target}': no frame has that "
                   "name; skipped")
        return None
    label = f"AnimationSet '{set_name}', animation of '{anim.target}'"
    if id(frame) in p.bones:
        res, name = p.bones[id(frame)]
        left, right = res.basis_factors[id(frame)]
        idb, prefix, group = res.object, f'pose.bones["{bpy.utils.escape_identifier(name)}"].', name
    elif id(frame) in build.frame_objects:
        idb = build.frame_objects[id(frame)]
        left = p.object_factor.get(id(idb))
        if left is None:
            rest = build.blender_matrix(_rest(frame.matrix))
            left = np.array(idb.matrix_basis) @ affine_inverse(rest)
            p.object_factor[id(idb)] = left
        right = np.eye(4)
        prefix, group = "", "Object Transforms"
    else:
        build.warn(f"{label}: the frame has no object (frames without meshes are not kept); skipped")
        return None
    # Kept entries (key types, options, custom data) go by the name the exporter finds
    # again: a bone's Blender name (cut at 63 bytes), else the frame's name.
    key = group if prefix else str(anim.target)
    # A skinned mesh follows its bones only (D3DX): its frame's own keys do not play.
    skinned = not prefix and id(idb) in p.skinned_obs
    return _Target(anim, frame, idb, prefix, group, left, right, key, label), skinned


def _set_targets(p: _Pass, aset, set_name: str) -> tuple[list[_Target], bool]:
    """The set's targets, and whether they are only skinned meshes' frames (kept, not played)."""
    targets: list[_Target] = []
    held: list[_Target] = []
    for anim in aset.animations:
        found = _target(p, set_name, anim)
        if found is not None:
            (held if found[1] else targets).append(found[0])
    kept_only = not targets and bool(held)
    if kept_only:
        # Nothing else moves in this set: its keys are kept where they cannot play, in a
        # muted NLA track of the mesh object, so that the set is written back.
        targets = held
        names = ", ".join(dict.fromkeys(f"'{t.idb.name}'" for t in held))
        p.build.warn(f"AnimationSet '{set_name}' animates only the frame of skinned mesh {names}, which "
                     "follows its bones: its keys are kept in a muted NLA track (not played) and exported")
    for t in [] if kept_only else held:
        p.build.warn(f"{t.label}: the frame holds a skinned mesh, which follows its bones only; "
                     "the frame's own keys are not imported")
    for t in targets:
        if not t.prefix:
            t.idb.rotation_mode = "QUATERNION"  # objects are keyed as quaternions
    return targets, kept_only


def _plan_batches(p: _Pass, targets: list[_Target]) -> tuple[list[_Batch], list[_KeyTracks]]:
    """The set's batches and each target's (keys by type, notes), the notes reported."""
    groups, key_tracks = group_animations([(t.anim, t.frame.matrix) for t in targets])
    for target, (by_type, notes) in zip(targets, key_tracks, strict=True):
        for note in notes:
            p.build.warn(f"{target.label}: {note}")
        if not by_type and target.anim.extras:
            p.build.warn(f"{target.label}: it has no keys, so its custom data objects are not kept")
    batches = []
    for members, times, owns in groups:
        rep = key_tracks[members[0]][0]
        # basis = left · cv(Local) · right with cv(L) = C · Lᵀ · C⁻¹: C and C⁻¹ folded into
        # the per-animation factors, so the per-key work is two batched products.
        lefts = np.array([targets[k].left for k in members]) @ p.c4
        rights = p.c4_inv @ np.array([targets[k].right for k in members])
        arcs = arcs_decide(lefts, rights, rep, [key_tracks[k][0] for k in members], p.size, p.tol)
        # Rigid members decide added keys from arcs alone; the others need probes: two batches.
        for rigid in (True, False):
            rows = [r for r, arc in enumerate(arcs) if (arc is not None) == rigid]
            if rows:
                arc_max = min(arcs[r] for r in rows) if rigid else None
                batches.append(_Batch([members[r] for r in rows], times, [owns[r] for r in rows], rep,
                                      lefts[rows], rights[rows], arc_max))
    return batches, key_tracks


def _sample_batches(p: _Pass, targets: list[_Target], batches: list[_Batch],
                    key_tracks: list[_KeyTracks]) -> dict[int, _Track]:
    """Sample every batch (keys added where Blender would stray) into one track per ID."""
    tracks: dict[int, _Track] = {}
    for batch in batches:
        rests = np.array([_rest(targets[k].frame.matrix) for k in batch.members])
        local = _Locals(batch.rep, [key_tracks[k][0] for k in batch.members], rests)

        def basis_at(t, local=local, lefts=batch.lefts, rights=batch.rights):
            return lefts[:, None] @ np.swapaxes(local.at(t), -1, -2) @ rights[:, None]

        dense, added, loc, quat, scale = densified_channels(basis_at, batch.times, p.size, p.tol,
                                                            batch.arc_max)
        for row, k in enumerate(batch.members):
            t = targets[k]
            anim = t.anim
            tr = tracks.setdefault(id(t.idb), _Track(t.idb))
            # Keys at times this animation lacks are the engines' motion too, but not the file's.
            mine = added | ~np.isin(dense, batch.owns[row])
            tr.channels.append(_Channel(t.prefix, t.group, dense * p.rate, mine, loc[row], quat[row],
                                        scale[row], anim.open_closed == 0))
            tr.keys[target_key(t.key)] = key_types_read(anim)
            if anim.extras:
                tr.extras[t.key] = anim.extras
            if anim.open_closed is not None or anim.position_quality is not None:
                tr.options[target_key(t.key)] = [-1 if v is None else int(v)
                                                 for v in (anim.open_closed, anim.position_quality)]
    return tracks


def _write_set(p: _Pass, aset, set_index: int, tracks: dict[int, _Track], playing: bool,
               first: list, actions: list[bpy.types.Action]) -> int:
    """The set's action(s) with their F-curves; the set that plays is queued in ``first``, the
    others stashed in muted NLA tracks. Returns how many actions it made."""
    build = p.build
    set_name = aset.name or "Action"
    made = 0
    shared = None
    held: dict[int, tuple[bpy.types.Action, list[_Track]]] = {}  # each action's tracks
    for k, track in enumerate(tracks.values()):
        if compat.HAS_SLOTTED_ACTIONS and shared is not None:
            act = shared
        else:
            name = set_name if k == 0 else f"{set_name}|{track.idb.name}"
            act = build.track(bpy.data.actions.new(name))
            act.use_fake_user = True
            actions.append(act)
            made += 1
            shared = act
            remember_time_base(act, aset, p.base, 1.0 / p.rate, build.scene.ticks_per_second, set_index)
            if k == 0:  # one action per set holds the set's own objects
                custom_data.keep_set_data(build, act, aset.extras, set_name)
        held.setdefault(act.as_pointer(), (act, []))[1].append(track)
        custom_data.keep_animation_data(build, act, track.extras, set_name)
        new_fcurve, slot = compat.action_fcurves(act, track.idb)
        _write_track(new_fcurve, track)
        if playing:
            first.append((track.idb, act, slot))
        else:
            compat.stash_in_nla(track.idb, act, slot, mute=True)
            compat.assign_action(track.idb, None)
    for act, act_tracks in held.values():
        remember_keys(act, act_tracks)
    return made


def _set_range(p: _Pass, set_name: str, set_times: np.ndarray, acts: list[bpy.types.Action]) -> None:
    """The set's frame range on its actions, with a warning where it passes Blender's limit."""
    rate = p.rate
    if len(set_times) and max(-set_times[0] * rate, set_times[-1] * rate) > MAX_FRAME:
        p.build.warn(f"AnimationSet '{set_name}': its keys reach frame {set_times[-1] * rate:.0f} "
                     f"(from {set_times[0] * rate:.0f}), past Blender's frame limit {MAX_FRAME}; the keys "
                     "are kept, but the action's and the scene's frame ranges stop at the limit")
    if len(set_times) > 1:
        for act in acts:
            set_action_range(act, float(set_times[0] * rate), float(set_times[-1] * rate))


def _build_actions(build: ImportBuild) -> list[bpy.types.Action]:
    p = _start_pass(build)
    actions: list[bpy.types.Action] = []
    first: list[tuple[bpy.types.ID, bpy.types.Action, object]] = []
    for set_index, aset in enumerate(build.scene.animation_sets):
        set_name = aset.name or "Action"
        set_times = _set_times(p, aset, set_name)
        targets, kept_only = _set_targets(p, aset, set_name)
        batches, key_tracks = _plan_batches(p, targets)
        tracks = _sample_batches(p, targets, batches, key_tracks)
        if not tracks:
            lost = " (its custom data objects are not kept)" if aset.extras else ""
            build.warn(f"AnimationSet '{set_name}' animates nothing; no action made{lost}")
            continue
        playing = not first and not kept_only  # the first set that plays anything is the one that plays
        made = _write_set(p, aset, set_index, tracks, playing, first, actions)
        _set_range(p, set_name, set_times, actions[len(actions) - made:])
    # The first set is the one that plays; the others wait in muted NLA tracks.
    for idb, act, slot in first:
        compat.assign_action(idb, act, slot)
    if actions:
        sc = build.context.scene
        sc.frame_start, sc.frame_end = scene_range(*actions[0].frame_range)
    return actions


# --- what the exporter reads back (custom properties on the action) --------------------------



def key_types_read(anim: Animation) -> str:
    """The key types an Animation has, as read: "4" or "3" for matrix keys, else e.g. "0,1,2"."""
    kinds = sorted({k.key_type for k in anim.keys if len(k.times)})
    return ",".join(str(k) for k in kinds)


def remember_time_base(act: bpy.types.Action, aset, base: timebase.KeyTimeUnit, ticks_per_frame: float,
                       file_tps: int | None, index: int = 0) -> None:
    """Keep the file's time base (and the set's name and place) on the action, for the exporter."""
    act[contract.SET] = aset.name or ""
    act[contract.SET_INDEX] = int(index)
    act[contract.TICKS_PER_FRAME] = float(ticks_per_frame)
    act[contract.TICKS_PER_SECOND] = float(base.ticks_per_second or 0.0)
    # An ID property int holds 32 bits; AnimTicksPerSecond is a DWORD: larger ones are kept as floats.
    act[contract.FILE_TICKS_PER_SECOND] = (-1 if file_tps is None else int(file_tps) if file_tps < 2**31
                                          else float(file_tps))


def remember_keys(act: bpy.types.Action, tracks: list[_Track]) -> None:
    """Keep the key types and AnimationOptions of the action's tracks (one action may hold
    several IDs' slots), written once: rewriting the property per track grew quadratically."""
    keys: dict[str, str] = {}
    options: dict[str, list[int]] = {}
    for track in tracks:
        keys.update(track.keys)
        options.update(track.options)
    act[contract.KEYS] = keys
    if options:
        act[contract.ANIMATION_OPTIONS] = options


def set_action_range(act: bpy.types.Action, start: float, end: float) -> None:
    """Give the action the set's own frame range (first to last key), so clips cut from it
    (one muted NLA strip each, :func:`add_clip_strip`) and the exporter see the set's length."""
    act.use_frame_range = True
    start = clamp(start, -MAX_FRAME, MAX_FRAME - 1)
    act.frame_start = start
    act.frame_end = clamp(max(end, start + 1e-3), start + 1e-3, MAX_FRAME)


def add_clip_strip(idb: bpy.types.ID, act: bpy.types.Action, name: str, start: float, end: float,
                   slot=None, mute: bool = True) -> bpy.types.NlaStrip:
    """One NLA track holding a strip that plays ``act`` from frame ``start`` to ``end`` (a
    clip of a longer set, such as an FPS Creator ``.fpe`` entry), muted by default."""
    ad = idb.animation_data or idb.animation_data_create()
    track = ad.nla_tracks.new()
    track.name = name
    strip = compat.new_nla_strip(track, name, math.floor(start), act)
    if slot is not None and hasattr(strip, "action_slot"):
        strip.action_slot = slot
    strip.action_frame_start = start
    strip.action_frame_end = end
    strip.frame_start = start
    strip.frame_end = start + (end - start)
    track.mute = mute
    return strip
