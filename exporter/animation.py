# SPDX-License-Identifier: GPL-3.0-or-later
"""Animation -> AnimationSets with the keys that exist (issue 8).

Which times: per bone (or object), the union of its own transform F-curves' key times
(keys the importer added between the file's keys, type GENERATED, left out), and the whole
frames inside segments that are not linear (Bezier and the like: the file can only
interpolate linearly), except segments that hold one value throughout (equal keys, and level
handles where Bezier): their end keys say it all, however far apart. *Sample every frame*
(``ExportOptions.sample_every_frame``) writes every whole frame of the set's range instead,
for rigs that constraints, IK or drivers move; objects whose F-curves do not say what plays
(playing NLA strips, drivers) are sampled at every frame anyway. :func:`key_frames` is the
one place that decides.

What is written is what plays at those times: the transform F-curves are evaluated and
composed as Blender does (fcurve_pose.py), with no depsgraph evaluation per frame; objects
the F-curves do not give are sampled with ``frame_set``, and the first and last times are
checked against the evaluated scene; the current frame is put back. Each sample is the
frame's local matrix in file space, split into the importer's ``Local = S · R · T`` (row
vectors, anim_math), or written as a matrix key where the file had matrix keys.

Time base: an action that came from a file carries the importer's time base (custom
properties, importer/animation.py): frame numbers stay frame numbers, ticks keep their rate
and the file's AnimTicksPerSecond comes back (or stays absent). A new action is written at
4800 ticks per second with AnimTicksPerSecond; times are integers in the chosen base, which
is refined (more ticks per second) rather than moving a key.
Sets: the first is what plays now (named after the first active action by object name);
then one per action stashed in an NLA track (the importer stashes every further set
there), sampled by making it the only thing playing on its objects for the moment
(action and slot assigned, NLA off) and putting the user's assignment back afterwards.
Sets that all came from one file are written in that file's order (``x_set_index``).

Sets on one timeline (``ExportOptions.one_timeline``, the Irrlicht / Luanti target): Irrlicht
and Luanti append every set's keys to one timeline per joint and ignore AnimTicksPerSecond,
so the sets are written in frame numbers one after another (the first at its own frames,
from 0 at the earliest; each next one frame after the previous one's last key), every node
of a set's objects keyed in it (see :func:`_on_one_timeline`); exporter/clips.py reports the
ranges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import bpy
import numpy as np

from ..blender import compat, keyframes
from ..common import anim_math, contract, timebase
from ..common.contract import target_key
from ..xfile_core.model import (
    KEY_MATRIX,
    KEY_MATRIX_DOC,
    KEY_POSITION,
    KEY_ROTATION,
    KEY_SCALE,
    Animation,
    AnimationKey,
    AnimationSet,
    Frame,
    Scene,
)
from .fcurve_pose import FCurvePoser, playing_fcurves
from .hierarchy import FramePoser, constraint_drivers, is_bone
from .names import NameTable, unnumbered


def _is_animated(ob: bpy.types.Object) -> bool:
    ad = ob.animation_data
    return ad is not None and (ad.action is not None or len(ad.nla_tracks) > 0 or len(ad.drivers) > 0)


def animated_keys(tree) -> list:
    """Nodes of the frame tree whose local matrix is animated."""
    keys = []
    moves: dict[int, bool] = {}  # per object: animated, or moved by constraints (IK to an animated target)
    for key in tree.parent:
        if isinstance(key, tuple) and not is_bone(key):
            continue  # objects inside collection instances: not animated (not done)
        ob = tree.obs[key[1]] if is_bone(key) else tree.obs[key]
        if ob.as_pointer() not in moves:
            moves[ob.as_pointer()] = _is_animated(ob) or bool(constraint_drivers(ob, _is_animated))
        if moves[ob.as_pointer()]:
            keys.append(key)
    return keys


def frame_range(obs: list[bpy.types.Object], scene: bpy.types.Scene) -> tuple[int, int]:
    """Whole frames covering what plays on the animated objects (the scene range without any):
    their actions, and the NLA strips that are not muted, where they sit in the scene.

    Muted tracks do not play: the importer stashes every further AnimationSet in one, and
    counting them stretched the first set to the longest set's length."""
    lo, hi = math.inf, -math.inf
    for ob in obs:
        ad = ob.animation_data
        spans = [tuple(ad.action.frame_range)] if ad.action is not None else []
        if ad.use_nla:
            spans += [(s.frame_start, s.frame_end) for t in ad.nla_tracks if not t.mute
                      for s in t.strips if not s.mute]
        for a, b in spans:
            lo, hi = min(lo, a), max(hi, b)
    if lo is math.inf:
        return scene.frame_start, scene.frame_end
    return math.floor(lo), math.ceil(hi)


def matrices_to_srt(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(quaternions w,x,y,z, scales, positions) of (n, 4, 4) row-vector file matrices S · R · T;
    the quaternions sign-continuous (neighbours on the same side, so slerp takes the short way)."""
    scale, q, pos = anim_math.decompose_rows(m)
    return anim_math.make_continuous(q), scale, pos


@dataclass
class SetPlan:
    """One AnimationSet to sample: ``entries`` maps an object to the (action, slot) it plays;
    ``None`` means what plays now, untouched."""

    name: str
    entries: dict[int, tuple] | None = None


def plan_sets(obs: list[bpy.types.Object]) -> list[SetPlan]:
    """What plays now, then every action stashed in an NLA track (one set per action; in 4.2,
    where an action animates one ID, actions named ``<set>|<object>`` join set ``<set>``)."""
    ordered = sorted(obs, key=lambda o: o.name)
    active = next((o.animation_data.action for o in ordered if o.animation_data.action is not None), None)
    plans = [SetPlan(set_name(active) if active else "Animation")]
    stashed: dict[str, SetPlan] = {}
    for ob in ordered:
        ad = ob.animation_data
        for track in ad.nla_tracks:
            for strip in track.strips:
                act = strip.action
                if act is None or act == ad.action:
                    continue
                name = set_name(act)
                if name == plans[0].name:
                    continue
                plan = stashed.setdefault(name, SetPlan(name, {}))
                plan.entries.setdefault(ob.as_pointer(), (act, getattr(strip, "action_slot", None)))
    return plans + list(stashed.values())


def set_name(action: bpy.types.Action) -> str:
    """The AnimationSet an action belongs to: its name, without the importer's ``|<object>``
    suffix in 4.2 (where one action animates one ID, so a set is one action per object)."""
    return action.name if compat.HAS_SLOTTED_ACTIONS else action.name.split("|")[0]


class _Playing:
    """Make ``entries`` the only thing playing on their objects, and put everything back after."""

    def __init__(self, obs: dict[int, bpy.types.Object], entries: dict[int, tuple] | None) -> None:
        self.obs = obs
        self.entries = entries or {}
        self.saved: list[tuple] = []

    def __enter__(self):
        for ptr, (act, slot) in self.entries.items():
            ad = self.obs[ptr].animation_data
            self.saved.append((self.obs[ptr], ad.action, getattr(ad, "action_slot", None), ad.use_nla))
            ad.use_nla = False
            compat.assign_action(self.obs[ptr], act, slot)
        return self

    def __exit__(self, *exc) -> None:
        for ob, act, slot, use_nla in reversed(self.saved):
            compat.assign_action(ob, act, slot)
            ob.animation_data.use_nla = use_nla


def _set_range(plan: SetPlan, obs: list[bpy.types.Object], scene) -> tuple[int, int]:
    if plan.entries is None:
        return frame_range(obs, scene)
    lo = min(act.frame_range[0] for act, _ in plan.entries.values())
    hi = max(act.frame_range[1] for act, _ in plan.entries.values())
    return math.floor(lo), math.ceil(hi)


def _file_matrices(build, local: np.ndarray) -> np.ndarray:
    """``build.file_matrix`` of (n, 4, 4) Blender local matrices at once."""
    m = np.array(local, dtype=np.float64)
    m[:, :3, 3] *= build.scale
    c4 = np.eye(4)
    c4[:3, :3] = build.conv
    return np.swapaxes(np.linalg.inv(c4) @ m @ c4, 1, 2)


# Frame matrices from F-curves and from the evaluated scene agree to float32 rounding.
_CHECK_RTOL, _CHECK_ATOL = 1e-4, 1e-4


def _frame_set(scene, f: float) -> None:
    whole = math.floor(f)
    scene.frame_set(int(whole), subframe=float(f - whole))


def sample_locals(build, scene, tree, dg, corrections, set_keys: list, owner, sampled: np.ndarray) -> dict:
    """File matrices (n, 4, 4) of every key at the sampled frames of what plays now.

    From the F-curves where they give the matrices (fcurve_pose.py: no depsgraph evaluation
    per frame, so a skinned mesh is not deformed 500 times); checked against the evaluated
    scene at the first and last frame (where extrapolation would show). The objects they do
    not give (drivers, constraints, playing NLA strips...) or that disagree are sampled with
    ``frame_set`` at every frame, as the whole scene used to be."""
    context = build.context
    fposer = FCurvePoser(tree, dg, corrections, sampled)
    mats: dict = {}
    slow: set[int] = set()
    for k in set_keys:
        local = fposer.local(k)
        if local is None:
            slow.add(owner(k).as_pointer())
        else:
            mats[k] = _file_matrices(build, local)
    checked: dict = {}
    for i in sorted({0, len(sampled) - 1}):
        _frame_set(scene, sampled[i])
        poser = FramePoser(tree, context.evaluated_depsgraph_get(), corrections)
        for k in set_keys:
            m = build.file_matrix(poser.local(k))
            checked[(k, i)] = m
            if k in mats and not np.allclose(mats[k][i], m, rtol=_CHECK_RTOL, atol=_CHECK_ATOL):
                slow.add(owner(k).as_pointer())
    slow_keys = [k for k in set_keys if owner(k).as_pointer() in slow]
    for k in slow_keys:
        mats[k] = np.empty((len(sampled), 4, 4))
    if slow_keys:
        for i, f in enumerate(sampled):
            if (slow_keys[0], i) in checked:
                for k in slow_keys:
                    mats[k][i] = checked[(k, i)]
                continue
            _frame_set(scene, f)
            poser = FramePoser(tree, context.evaluated_depsgraph_get(), corrections)
            for k in slow_keys:
                mats[k][i] = build.file_matrix(poser.local(k))
    return mats


# --- which times: the keys that exist ---------------------------------------------------------


def _node_fcurves(k, owner, fcurves: dict) -> list:
    """The transform F-curves of node ``k`` among its owner's playing ``fcurves``."""
    if is_bone(k):
        prefix = f'pose.bones["{bpy.utils.escape_identifier(k[2])}"].'
        return [fc for (path, _), fc in fcurves.items() if path.startswith(prefix)]
    return [fc for (path, _), fc in fcurves.items() if not path.startswith("pose.")]


def fcurve_key_frames(fcs: list) -> np.ndarray:
    """Key frames of F-curves: their keys (not the importer's GENERATED ones), plus every whole
    frame inside a segment that is not linear, since the file interpolates linearly."""
    out = []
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
        for i in np.flatnonzero((interp[:-1] != keyframes.LINEAR) & ~_flat_segments(kp, co[1::2], interp)):
            a, b = frames[i], frames[i + 1]
            inside = np.arange(math.floor(a) + 1, math.ceil(b))
            out.append(inside[(inside > a) & (inside < b)].astype(np.float64))
    return np.unique(np.concatenate(out)) if out else np.zeros(0)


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


def key_frames(set_keys: list, owner, frame_span: tuple[int, int], every_frame: bool) -> dict:
    """{node: the frames to write for it}: every whole frame of ``frame_span`` with
    ``every_frame`` or where F-curves do not say what plays, else the node's own keys (see the
    module docstring). Nodes that get no frames are not written (they do not move by keys)."""
    every = np.arange(frame_span[0], frame_span[1] + 1, dtype=np.float64)
    cache: dict[int, dict | None] = {}
    out = {}
    for k in set_keys:
        ob = owner(k)
        if every_frame:
            out[k] = every
            continue
        ptr = ob.as_pointer()
        if ptr not in cache:
            # Constraints (IK towards an animated target...) move what no key of its own says:
            # such an object or armature is sampled at every frame.
            cache[ptr] = None if _has_constraints(ob) else playing_fcurves(ob)
        fcurves = cache[ptr]
        out[k] = every if fcurves is None else fcurve_key_frames(_node_fcurves(k, owner, fcurves))
    return out


def _has_constraints(ob: bpy.types.Object) -> bool:
    """True when an enabled constraint acts on ``ob`` or on one of its pose bones."""
    if any(c.enabled for c in ob.constraints):
        return True
    return ob.pose is not None and any(c.enabled for pb in ob.pose.bones for c in pb.constraints)


# --- time base ----------------------------------------------------------------------------


def in_file_order(plans: list[SetPlan], obs: list) -> list[SetPlan]:
    """The sets in the order of the file they came from, when each is one of its sets (an
    action the importer made, with its place); else as planned (what plays first)."""
    places = []
    for plan in plans:
        found = {a.get(contract.SET_INDEX) for a in _plan_actions(plan, obs)}
        if len(found) != 1 or not isinstance(next(iter(found)), int):
            return plans
        places.append(next(iter(found)))
    if len(set(places)) != len(places):
        return plans  # sets of several files: no one order
    return [p for _, p in sorted(zip(places, plans, strict=True), key=lambda x: x[0])]


def _plan_actions(plan, obs: list) -> list:
    if plan.entries is not None:
        return [act for act, _ in plan.entries.values()]
    return [o.animation_data.action for o in sorted(obs, key=lambda o: o.name)
            if o.animation_data is not None and o.animation_data.action is not None]


def _prop_dict(actions: list, prop: str) -> dict:
    out: dict = {}
    for act in actions:
        kept = act.get(prop)
        if hasattr(kept, "items"):  # a user may have put anything there
            for k, v in kept.items():
                out.setdefault(k, v)
    return out


def _kept_names(k, written: str, ob: bpy.types.Object) -> list[str]:
    """The frame names the importer may have keyed a node's kept entries by: the name written
    now, the file's full name (``x_name``), and the Blender name without the ``.001`` Blender
    adds when the same file is imported twice."""
    names = [str(written)]
    if is_bone(k):
        names.append(str(k[2]))
    else:
        kept = ob.get(contract.NAME)
        if isinstance(kept, str) and kept:
            names.append(kept)
        names += [ob.name, unnumbered(ob.name)]
    return list(dict.fromkeys(names))


def _kept(entries: dict, names: list[str]):
    """The entry of the first of ``names`` that has one (keys as ``prop_keys.target_key``)."""
    for name in names:
        value = entries.get(target_key(name))
        if value is not None:
            return value
    return None


def _animation(target: str, ticks: np.ndarray, m: np.ndarray, kinds: str | None,
               options: list | None) -> Animation:
    """One Animation of file matrices ``m`` (n, 4, 4) at ``ticks``: matrix keys where the file
    had them, else its rotation, scale and position keys (a kind the file did not have is
    left out while it stays constant)."""
    opts = [None if options is None or int(v) < 0 else int(v) for v in (options or (-1, -1))]
    anim = Animation(target=target, open_closed=opts[0], position_quality=opts[1])
    if kinds in (str(KEY_MATRIX), str(KEY_MATRIX_DOC)):
        anim.keys = [AnimationKey(int(kinds), ticks.copy(), m.reshape(len(m), 16).copy())]
        return anim
    q, s, t = matrices_to_srt(m)
    have = None if not kinds else {int(x) for x in kinds.split(",") if x.strip().isdigit()}
    for kt, values in ((KEY_ROTATION, q), (KEY_SCALE, s), (KEY_POSITION, t)):
        if have is not None and kt not in have and np.ptp(values, axis=0).max(initial=0.0) <= 1e-6:
            continue
        anim.keys.append(AnimationKey(kt, ticks.copy(), values))
    return anim


def gather_animation(build, model: Scene, tree, frames: dict[object, Frame],
                  corrections: dict[object, np.ndarray]) -> None:
    """Sample what plays, and every stashed action, into ``model.animation_sets``."""

    keys = animated_keys(tree)
    if not keys:
        return
    context = build.context
    scene = context.scene
    every_frame = bool(getattr(build.options, "sample_every_frame", False))

    def owner(k) -> bpy.types.Object:
        return tree.obs[k[1]] if is_bone(k) else tree.obs[k]

    owners = {o.as_pointer(): o for o in map(owner, keys)}
    # What plays: the animated owners, and the animated objects that move the others through
    # constraints (an IK target), which give the frame range.
    playing = {p: o for p, o in owners.items() if _is_animated(o)}
    for o in owners.values():
        playing.update((d.as_pointer(), d) for d in constraint_drivers(o, _is_animated))
    obs = list(playing.values())
    by_ptr = {o.as_pointer(): o for o in obs}
    fps = scene.render.fps / scene.render.fps_base
    names = NameTable("animation", build.warn, build.encoding, build.name_rule)
    before, sub = scene.frame_current, scene.frame_subframe
    dg = context.evaluated_depsgraph_get()
    file_tps: list[int | None] = []
    one_timeline = bool(getattr(build.options, "one_timeline", False))
    next_start, between = None, []  # one timeline: where the next set starts; sets with keys between frames
    try:
        for plan in in_file_order(plan_sets(obs), obs):
            set_keys = keys if plan.entries is None else [k for k in keys
                                                          if owner(k).as_pointer() in plan.entries]
            actions = _plan_actions(plan, obs)
            with _Playing(by_ptr, plan.entries):
                span = _set_range(plan, obs, scene)
                wanted = key_frames(set_keys, owner, span, every_frame)
                if one_timeline:
                    wanted = _on_one_timeline(wanted, span, plan.name, between)
                set_keys = [k for k in set_keys if len(wanted[k])]
                if not set_keys:
                    continue
                sampled = np.unique(np.concatenate([wanted[k] for k in set_keys]))
                mats = sample_locals(build, scene, tree, dg, corrections, set_keys, owner, sampled)
            offset = 0.0
            if one_timeline:
                # Frame numbers, this set starting one frame after the previous one ends (the
                # first keeps its own frames, from 0 at the earliest).
                base = timebase.TimeBase(1.0, round(fps))
                offset = max(-sampled[0], 0.0) if next_start is None else next_start - sampled[0]
                next_start = sampled[-1] + offset + 1
            else:
                mode = getattr(build.options, "time_base", "AUTO")
                base = timebase.export_time_base(actions, sampled, fps, mode)
            file_tps.append(base.file_tps)
            kinds = _prop_dict(actions, contract.KEYS)
            options = _prop_dict(actions, contract.ANIMATION_OPTIONS)
            stored = next((a[contract.SET] for a in actions if a.get(contract.SET)), None)
            name = stored or plan.name
            aset = AnimationSet(name=names.name_for(name, name))
            aset.extras, kept = build.custom.animation_objects(actions)
            for k in set_keys:
                rows = np.searchsorted(sampled, wanted[k])
                ticks = np.round((wanted[k] + offset) * base.ticks_per_frame).astype(np.int64)
                target = frames[k].name
                looks = _kept_names(k, target, owner(k))
                anim = _animation(target, ticks, mats[k][rows], _kept(kinds, looks), _kept(options, looks))
                anim.extras = _kept(kept, looks) or []
                aset.animations.append(anim)
            model.animation_sets.append(aset)
    finally:
        scene.frame_set(before, subframe=sub)  # the user's frame, as it was
    if model.animation_sets:
        # One AnimTicksPerSecond for the file: the first set's (sets of one file share it).
        model.ticks_per_second = file_tps[0]
    if between:
        build.warn(f"{len(between)} animation set{'s' if len(between) > 1 else ''} with keys between "
                   f"frames (e.g. '{between[0]}') sampled at every whole frame: the sets on one "
                   "timeline are written in frame numbers")
    if one_timeline and model.animation_sets:
        from .clips import clip_ranges, clips_line

        build.info(clips_line(clip_ranges(model), fps))


def _on_one_timeline(wanted: dict, span: tuple[int, int], name: str, between: list) -> dict:
    """The frames to write for one set on one timeline: whole frames only (a node with keys
    between frames gets every whole frame of ``span``, and ``name`` goes to ``between``), and
    every node of the set written, unmoved ones at the set's first and last frame: Irrlicht
    holds a joint's keys from the other sets where this one has none."""
    every = np.arange(span[0], span[1] + 1, dtype=np.float64)
    out = {}
    for k, frames in wanted.items():
        if len(frames) and not timebase.is_whole(frames):
            frames = every
            if name not in between:
                between.append(name)
        out[k] = np.round(frames)
    moved = [f for f in out.values() if len(f)]
    if not moved:
        return out
    ends = np.unique([min(f[0] for f in moved), max(f[-1] for f in moved)])
    return {k: (f if len(f) else ends) for k, f in out.items()}
