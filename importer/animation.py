# SPDX-License-Identifier: GPL-3.0-or-later
"""AnimationSets as Blender actions (issues 4 and 8).

- Time: the time base (importer/timebase.py: Auto, ticks per second, frame numbers) turns
  ticks into frames; with Set Frame Rate the scene's fps is set so that keys on a regular
  grid land on whole frames. One info line says what was used and why.
- Each Animation is sampled into local frame matrices (row-vector, file space) at its key
  times: scale and position linearly, rotation by slerp (as D3DX and Irrlicht play them),
  components without keys taken from the frame's FrameTransformMatrix. Matrix keys
  (types 3 and 4) become scale/rotation/position keys first, as in D3DX. Local = S · R · T
  with R the Hamilton matrix of the stored (w, x, y, z) (FORMAT.md §6).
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


def _key_tracks(anim: Animation) -> tuple[dict[int, tuple[np.ndarray, np.ndarray]], list[str]]:
    """The Animation's keys by type (scale, rotation, position), sorted by time, plus notes."""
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
    if KEY_MATRIX in by_type:
        if len(by_type) > 1:
            notes.append("an Animation mixes matrix keys with other keys; the matrix keys win")
        # D3DX turns matrix keys into scale/rotation/position keys too; so do we.
        mtimes, mvalues = by_type[KEY_MATRIX]
        s, q, t = decompose_rows(mvalues.reshape(-1, 4, 4))
        by_type = {KEY_SCALE: (mtimes, s), KEY_ROTATION: (mtimes, q), KEY_POSITION: (mtimes, t)}
    if KEY_ROTATION in by_type:
        t, q = by_type[KEY_ROTATION]
        norm = np.linalg.norm(q, axis=1, keepdims=True)
        zero = ~(norm[:, 0] > 1e-12)  # also catches NaN
        if zero.any():
            notes.append(f"{int(zero.sum())} rotation keys are zero quaternions; read as no rotation")
            q = np.where(zero[:, None], np.array([1.0, 0.0, 0.0, 0.0]), q)
            norm = np.where(zero[:, None], 1.0, norm)
        by_type[KEY_ROTATION] = (t, q / norm)
    return by_type, notes


def _interp(tracks: list[tuple[np.ndarray, np.ndarray]], times: np.ndarray, rotation: bool) -> np.ndarray:
    """Key tracks (times (k_i,), values (k_i, w)) of m animations, each sampled at ``times``
    (held before the first and after the last key): (m, n, w). One searchsorted for all: the
    tracks are laid end to end, each shifted past the one before."""
    m = len(tracks)
    lens = np.array([len(t) for t, _ in tracks])
    ends = np.cumsum(lens) - 1
    starts = ends - lens + 1
    lo = min(float(t[0]) for t, _ in tracks)
    hi = max(float(t[-1]) for t, _ in tracks)
    shift = (max(hi, float(times.max(initial=hi))) - min(lo, float(times.min(initial=lo))) + 1.0) * 2.0
    offsets = np.arange(m) * shift
    flat_t = np.concatenate([t + offsets[k] for k, (t, _) in enumerate(tracks)])
    flat_v = np.concatenate([v for _, v in tracks])
    q = times[None, :] + offsets[:, None]
    i = np.clip(np.searchsorted(flat_t, q, side="right") - 1, starts[:, None], ends[:, None])
    j = np.minimum(i + 1, ends[:, None])
    span = flat_t[j] - flat_t[i]
    f = np.clip(np.where(span > 0, (q - flat_t[i]) / np.where(span > 0, span, 1.0), 0.0), 0.0, 1.0)
    a, b = flat_v[i], flat_v[j]
    if rotation:
        return anim_math.slerp(a, b, f)
    return a * (1 - f)[..., None] + b * f[..., None]


def _group_locals(rep: dict, tracks: list[dict], rests: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Local row-vector matrices (m, n, 4, 4) at ``times`` (ticks) of m animations with the
    key types of ``rep`` (each its own key times): scale and position linear, rotation by
    slerp (D3DX, Irrlicht), components without keys taken from the rest matrices (m, 4, 4)."""
    m, n = len(tracks), len(times)
    rs, rq, rt = decompose_rows(rests)
    parts = {}
    for kt, rest_part, rot in ((KEY_SCALE, rs, False), (KEY_ROTATION, rq, True),
                               (KEY_POSITION, rt, False)):
        if kt in rep:
            parts[kt] = _interp([tr[kt] for tr in tracks], times, rot)
        else:
            parts[kt] = np.broadcast_to(rest_part[:, None, :], (m, n, rest_part.shape[1]))
    mats = np.zeros((m, n, 4, 4))
    rot = quat_to_matrix(parts[KEY_ROTATION].reshape(-1, 4)).reshape(m, n, 3, 3)
    mats[:, :, :3, :3] = parts[KEY_SCALE][..., :, None] * rot
    mats[:, :, 3, :3] = parts[KEY_POSITION]
    mats[:, :, 3, 3] = 1.0
    return mats


def _rest(matrix: np.ndarray | None) -> np.ndarray:
    return np.eye(4) if matrix is None else np.asarray(matrix, dtype=np.float64)


def group_animations(items: list[tuple[Animation, np.ndarray | None]]):
    """([(member indices, group times, each member's own key times)], [(keys by type, notes)]
    per item). Animations with the same key types over the same span form one batch, sampled
    at the union of their key times (the times a member lacks become added keys): one batch
    per set for most files, where per-animation key times made 25 batches of miko.X."""
    tracks = [_key_tracks(anim) for anim, _ in items]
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
                tol: float) -> float | None:
    """The largest quaternion arc per piece when the bases ``left · M(t) · right`` of a group can
    only stray through nlerp (left a similarity, right a rotation without translation, scale
    constant or uniform: then Blender's lerped location and scale are the engines' exactly, and
    its rotation differs by ~0.045 phi^3 (Frobenius, per unit) for an arc phi); None otherwise,
    when probes between keys decide."""
    if not (_similarity(lefts[:, :3, :3]).all() and _similarity(rights[:, :3, :3]).all()):
        return None
    if np.abs(rights[:, :3, 3]).max(initial=0.0) * 2 > tol * 1e-2:
        return None
    scale = 1.0
    if KEY_SCALE in rep:
        for tr in tracks:
            values = tr[KEY_SCALE][1]  # (k, 3)
            # Float32 files (and matrix keys split into scales) leave ~1e-7 of noise: far below tol.
            big = max(1.0, float(np.abs(values).max()))
            constant = np.ptp(values, axis=0).max(initial=0.0) <= 1e-5 * big
            uniform = np.ptp(values, axis=1).max(initial=0.0) <= 1e-5 * big
            if not (constant or uniform):
                return None
            scale = max(scale, big)
    lin = np.linalg.norm(lefts[:, :3, :3], axis=-1).max() * np.linalg.norm(rights[:, :3, :3], axis=-1).max()
    return float((tol / (0.0453 * scale * lin * size)) ** (1 / 3))


def densified_channels(basis_at, times: np.ndarray, size: float, tol: float, arc_max: float | None = None):
    """Location, quaternion (sign-continuous), scale keys of m bases at ``times`` and at added
    times where Blender's channel interpolation would stray more than ``tol`` from the engines'
    (``basis_at(t)`` gives the target (m, n, 4, 4) bases at ticks t). ``arc_max``
    (:func:`arcs_decide`): the pieces follow from the rotation arcs alone. Returns
    (dense times, added mask, loc, quat, scale)."""
    pieces = np.ones(max(len(times) - 1, 0), dtype=np.int64)
    seeded = False
    while True:
        dense, added, owner = _dense_times(times, pieces)
        basis = basis_at(dense)
        m, n = basis.shape[:2]
        loc, quat, scale = split_basis(basis.reshape(-1, 4, 4), np.arange(0, m * n, n))
        loc, quat, scale = (a.reshape(m, n, -1) for a in (loc, quat, scale))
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


def split_basis(m: np.ndarray, starts: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blender column-vector matrices (n, 4, 4) = T · R · S as location, quaternion, scale."""
    loc, quat, scale = anim_math.split_columns(m)
    return loc, make_continuous(quat, starts), scale


# --- Blender ---------------------------------------------------------------------------------

# Bone motion between keys is kept within this fraction of the model's size (issue 8 asks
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


def _fill_fcurve(new_fcurve: compat.NewFCurve, path: str, index: int, group: str, ch: _Channel,
                 values: np.ndarray, keep_all: bool = False) -> None:
    fc = new_fcurve(path, index, group)
    frames, added = ch.frames, ch.added
    if not keep_all and len(values) > 1 and np.ptp(values) <= 1e-7 * max(1.0, float(np.abs(values).max())):
        # A channel that never changes (most scales, many locations) needs one key, not hundreds.
        frames, values, added = frames[:1], values[:1], added[:1]
    n = len(frames)
    co = np.empty(2 * n, dtype=np.float32)
    co[0::2] = frames
    co[1::2] = values
    kp = fc.keyframe_points
    kp.add(n)
    kp.foreach_set("co", co)
    # Linear keys need no handles (fc.update computes them: a third of this pass); Blender
    # recomputes them when a key is edited or switched to Bezier.
    kp.foreach_set("interpolation", np.full(n, keyframes.LINEAR, dtype=np.int8))
    if added.any():
        kp.foreach_set("type", np.where(added, keyframes.GENERATED, 0).astype(np.int8))
    if ch.cyclic:
        fc.modifiers.new("CYCLES")


def _write_track(new_fcurve: compat.NewFCurve, track: _Track) -> None:
    for ch in track.channels:
        values = [(ch.prefix + "location", i, ch.loc[:, i]) for i in range(3)]
        values += [(ch.prefix + "rotation_quaternion", i, ch.quat[:, i]) for i in range(4)]
        values += [(ch.prefix + "scale", i, ch.scale[:, i]) for i in range(3)]
        # A bone whose every channel is constant keeps the file's key times in one channel,
        # so that the export writes them again.
        constant = all(np.ptp(v) <= 1e-7 * max(1.0, float(np.abs(v).max())) for _, _, v in values)
        for k, (path, i, v) in enumerate(values):
            _fill_fcurve(new_fcurve, path, i, ch.group, ch, v, keep_all=constant and k == 0)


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
    rate = timebase.playable_rate(tps / step)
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


def _build_actions(build: ImportBuild) -> list[bpy.types.Action]:
    scene = build.scene
    base = resolve_time_base(build)
    if scene.ticks_per_second is not None and scene.ticks_per_second <= 0:
        build.warn(f"AnimTicksPerSecond is {scene.ticks_per_second}; "
                   f"{timebase.DEFAULT_TICKS_PER_SECOND} ticks per second used instead")
    rate, rate_note = _set_scene_rate(build, base)
    build.info(f"Animation time base: {base.describe()} ({base.reason}); {rate_note}")
    ticks_per_frame = 1.0 / rate
    frames_by_name = _frames_by_name(build)
    cv = build.blender_matrix
    c4 = axes.embed(build.conv_scaled)
    c4_inv = affine_inverse(c4)
    size = model_size(build)
    tol = MOTION_TOLERANCE * size
    bones: dict[int, tuple] = {}
    for res in build.armatures:
        for fid, name in res.bone_names.items():
            bones[fid] = (res, name)
    skinned_obs = {id(ob) for res in build.armatures for ob in res.skinned_objects}
    object_factor: dict[int, np.ndarray] = {}

    actions: list[bpy.types.Action] = []
    first: list[tuple[bpy.types.ID, bpy.types.Action, object]] = []
    for set_index, aset in enumerate(scene.animation_sets):
        set_name = aset.name or "Action"
        tracks: dict[int, _Track] = {}
        set_times = np.unique(np.concatenate(
            [np.asarray(k.times, dtype=np.float64).ravel() for a in aset.animations for k in a.keys] or
            [np.zeros(0)]))
        gaps = np.diff(set_times) * rate
        if len(gaps) and gaps.min() < 0.1:
            # Blender merges keys closer than 0.01 frame; such files usually store frame numbers.
            build.warn(f"AnimationSet '{set_name}': keys only {gaps.min():.3g} frames apart at "
                       f"{base.describe()}; if its key times are frame numbers, import with "
                       "Time Base 'Frame Numbers'")
        targets, held = [], []
        for anim in aset.animations:
            frame = frames_by_name.get(anim.target) if anim.target is not None else None
            if frame is None:
                build.warn(f"AnimationSet '{set_name}', animation of '{anim.target}': no frame has that "
                           "name; skipped")
                continue
            label = f"AnimationSet '{set_name}', animation of '{anim.target}'"
            if id(frame) in bones:
                res, name = bones[id(frame)]
                left, right = res.basis_factors[id(frame)]
                idb, prefix, group = res.object, f'pose.bones["{bpy.utils.escape_identifier(name)}"].', name
            elif id(frame) in build.frame_objects:
                idb = build.frame_objects[id(frame)]
                left = object_factor.get(id(idb))
                if left is None:
                    rest = cv(_rest(frame.matrix))
                    left = np.array(idb.matrix_basis) @ affine_inverse(rest)
                    object_factor[id(idb)] = left
                right = np.eye(4)
                prefix, group = "", "Object Transforms"
            else:
                build.warn(f"{label}: the frame has no object (frames without meshes are not kept); skipped")
                continue
            # Kept entries (key types, options, custom data) go by the name the exporter finds
            # again: a bone's Blender name (cut at 63 bytes), else the frame's name.
            key = group if prefix else str(anim.target)
            # A skinned mesh follows its bones only (D3DX): its frame's own keys do not play.
            skinned = not prefix and id(idb) in skinned_obs
            (held if skinned else targets).append((anim, frame, idb, prefix, group, left, right, key, label))
        kept_only = not targets and bool(held)
        if kept_only:
            # Nothing else moves in this set: its keys are kept where they cannot play, in a
            # muted NLA track of the mesh object, so that the set is written back.
            targets = held
            names = ", ".join(dict.fromkeys(f"'{t[2].name}'" for t in held))
            build.warn(f"AnimationSet '{set_name}' animates only the frame of skinned mesh {names}, which "
                       "follows its bones: its keys are kept in a muted NLA track (not played) and exported")
        for t in [] if kept_only else held:
            build.warn(f"{t[-1]}: the frame holds a skinned mesh, which follows its bones only; "
                       "the frame's own keys are not imported")
        for t in targets:
            if not t[3]:
                t[2].rotation_mode = "QUATERNION"  # objects are keyed as quaternions
        groups, key_tracks = group_animations([(t[0], t[1].matrix) for t in targets])
        for target, (by_type, notes) in zip(targets, key_tracks, strict=True):
            for note in notes:
                build.warn(f"{target[-1]}: {note}")
            if not by_type and target[0].extras:
                build.warn(f"{target[-1]}: it has no keys, so its custom data objects are not kept")
        batches = []
        for members, times, owns in groups:
            rep = key_tracks[members[0]][0]
            # basis = left · cv(Local) · right with cv(L) = C · Lᵀ · C⁻¹: C and C⁻¹ folded into
            # the per-animation factors, so the per-key work is two batched products.
            lefts = np.array([targets[k][5] for k in members]) @ c4
            rights = c4_inv @ np.array([targets[k][6] for k in members])
            arcs = [arcs_decide(lefts[r:r + 1], rights[r:r + 1], rep, [key_tracks[k][0]], size, tol)
                    for r, k in enumerate(members)]
            # Rigid members decide added keys from arcs alone; the others need probes: two batches.
            for rigid in (True, False):
                rows = [r for r, arc in enumerate(arcs) if (arc is not None) == rigid]
                if rows:
                    arc_max = min(arcs[r] for r in rows) if rigid else None
                    batches.append(([members[r] for r in rows], times, [owns[r] for r in rows], rep,
                                    lefts[rows], rights[rows], arc_max))
        for members, times, owns, rep, lefts, rights, arc_max in batches:
            member_tracks = [key_tracks[k][0] for k in members]
            rests = np.array([_rest(targets[k][1].matrix) for k in members])

            def basis_at(t, rep=rep, member_tracks=member_tracks, rests=rests, lefts=lefts, rights=rights):
                local = _group_locals(rep, member_tracks, rests, t)
                return lefts[:, None] @ np.swapaxes(local, -1, -2) @ rights[:, None]

            dense, added, loc, quat, scale = densified_channels(basis_at, times, size, tol, arc_max)
            for row, k in enumerate(members):
                anim, _frame, idb, prefix, group = targets[k][:5]
                key = targets[k][7]
                tr = tracks.setdefault(id(idb), _Track(idb))
                # Keys at times this animation lacks are the engines' motion too, but not the file's.
                mine = added | ~np.isin(dense, owns[row])
                tr.channels.append(_Channel(prefix, group, dense * rate, mine, loc[row], quat[row],
                                            scale[row], anim.open_closed == 0))
                tr.keys[target_key(key)] = key_types_read(anim)
                if anim.extras:
                    tr.extras[key] = anim.extras
                if anim.open_closed is not None or anim.position_quality is not None:
                    tr.options[target_key(key)] = [-1 if v is None else int(v)
                                               for v in (anim.open_closed, anim.position_quality)]
        if not tracks:
            lost = " (its custom data objects are not kept)" if aset.extras else ""
            build.warn(f"AnimationSet '{set_name}' animates nothing; no action made{lost}")
            continue
        shared = None
        playing = not first and not kept_only  # the first set that plays anything is the one that plays
        for k, track in enumerate(tracks.values()):
            if compat.HAS_SLOTTED_ACTIONS and shared is not None:
                act = shared
            else:
                name = set_name if k == 0 else f"{set_name}|{track.idb.name}"
                act = build.track(bpy.data.actions.new(name))
                act.use_fake_user = True
                actions.append(act)
                shared = act
                remember_time_base(act, aset, base, ticks_per_frame, scene.ticks_per_second, set_index)
                if k == 0:  # one action per set holds the set's own objects
                    custom_data.keep_set_data(build, act, aset.extras, set_name)
            remember_keys(act, track)
            custom_data.keep_animation_data(build, act, track.extras, set_name)
            new_fcurve, slot = compat.action_fcurves(act, track.idb)
            _write_track(new_fcurve, track)
            if playing:
                first.append((track.idb, act, slot))
            else:
                compat.stash_in_nla(track.idb, act, slot, mute=True)
                compat.assign_action(track.idb, None)
        if len(set_times) and max(-set_times[0] * rate, set_times[-1] * rate) > MAX_FRAME:
            build.warn(f"AnimationSet '{set_name}': its keys reach frame {set_times[-1] * rate:.0f} "
                       f"(from {set_times[0] * rate:.0f}), past Blender's frame limit {MAX_FRAME}; the keys "
                       "are kept, but the action's and the scene's frame ranges stop at the limit")
        if len(set_times) > 1:
            for act in actions[len(actions) - (1 if compat.HAS_SLOTTED_ACTIONS else len(tracks)):]:
                set_action_range(act, float(set_times[0] * rate), float(set_times[-1] * rate))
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


def remember_keys(act: bpy.types.Action, track: _Track) -> None:
    """Add the track's key types and AnimationOptions to the action's (one action may hold
    several IDs' slots)."""
    keys = dict(act.get(contract.KEYS, {}))
    keys.update(track.keys)
    act[contract.KEYS] = keys
    if track.options:
        opts = {k: list(v) for k, v in act.get(contract.ANIMATION_OPTIONS, {}).items()}
        opts.update(track.options)
        act[contract.ANIMATION_OPTIONS] = opts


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
