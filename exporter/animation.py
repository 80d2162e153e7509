# SPDX-License-Identifier: GPL-3.0-or-later
"""Animation -> AnimationSets with the keys that exist.

Which times: key_times.py. Which sets, and how each is made the only thing that plays:
action_sets.py.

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

Sets on one timeline (``ExportOptions.one_timeline``, the Irrlicht / Luanti target): Irrlicht
and Luanti append every set's keys to one timeline per joint and ignore AnimTicksPerSecond,
so the sets are written in frame numbers one after another (the first at its own frames,
from 0 at the earliest; each next one frame after the previous one's last key), every node
of a set's objects keyed in it (see :func:`_keyed_at_ends`); exporter/clips.py reports the
ranges. Key Times *Frame Numbers* writes whole frames too (a node keyed between frames is
sampled at every frame, with a warning), never ticks in their place.

A constant step (key_times.py) gets a key one tick before it once the set's time base is
known; in frame numbers there is none, and the warning counts the steps that ramp over a frame.
"""

from __future__ import annotations

import math

import bpy
import numpy as np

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
from .action_sets import (
    Playing,
    PoseKeeper,
    in_file_order,
    is_animated,
    plan_actions,
    plan_sets,
    set_range,
    sets_line,
)
from .armature import skinning_armatures
from .fcurve_pose import FCurvePoser
from .hierarchy import FramePoser, constraint_drivers, is_bone
from .key_times import key_frames, step_partners
from .names import NameTable, unnumbered


def tree_owners(tree) -> list[bpy.types.Object]:
    """The exported objects that own frames of the tree (armatures through their bones)."""
    out: dict[int, bpy.types.Object] = {}
    for key in tree.parent:
        if isinstance(key, tuple) and not is_bone(key):
            continue  # objects inside collection instances: not animated (not done)
        ob = tree.obs[key[1]] if is_bone(key) else tree.obs[key]
        out.setdefault(ob.as_pointer(), ob)
    return list(out.values())


def animated_keys(tree, planned: set[int] = frozenset(), followed: dict | None = None) -> list:
    """Nodes of the frame tree whose local matrix is animated (``planned``: pointers of objects
    a planned set animates, which may have no animation data of their own; ``followed``: what
    else moves a node, key_times.key_frames)."""
    keys = []
    moves: dict[int, bool] = {}  # per object: animated, or moved by constraints (IK to an animated target)

    def moving(ob) -> bool:
        ptr = ob.as_pointer()
        if ptr not in moves:
            moves[ptr] = is_animated(ob) or ptr in planned or bool(constraint_drivers(ob, is_animated))
        return moves[ptr]

    for key in tree.parent:
        if isinstance(key, tuple) and not is_bone(key):
            continue  # objects inside collection instances: not animated (not done)
        ob = tree.obs[key[1]] if is_bone(key) else tree.obs[key]
        if moving(ob) or any(moving(o) for o, _ in (followed or {}).get(key, ())):
            keys.append(key)
    return keys


def matrices_to_srt(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(quaternions w,x,y,z, scales, positions) of (n, 4, 4) row-vector file matrices S · R · T;
    the quaternions sign-continuous (neighbours on the same side, so slerp takes the short way)."""
    scale, q, pos = anim_math.decompose_rows(m)
    return anim_math.make_continuous(q), scale, pos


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
    """Sample what plays, and every other planned action (action_sets.py), into
    ``model.animation_sets``."""
    exported = tree_owners(tree)
    followed = _followed(tree)
    candidates = {o.as_pointer(): o for o in exported}
    for o in exported:  # animated objects that move exported ones through constraints (an IK target)
        candidates.update((d.as_pointer(), d) for d in constraint_drivers(o, is_animated))
    for sources in followed.values():  # and what moves them without being written
        candidates.update((o.as_pointer(), o) for o, _ in sources)
    choice = getattr(build.options, "animation_sets", "ACTIONS")
    plans, left_out = plan_sets(list(candidates.values()), exported, choice)
    planned = {ptr for plan in plans for ptr in (plan.entries or {})}
    keys = animated_keys(tree, planned, followed)
    if not keys:
        if left_out:
            build.info(sets_line([], left_out, []))
        return
    context = build.context
    scene = context.scene
    every_frame = bool(getattr(build.options, "sample_every_frame", False))

    def owner(k) -> bpy.types.Object:
        return tree.obs[k[1]] if is_bone(k) else tree.obs[k]

    owners = {o.as_pointer(): o for o in map(owner, keys)}
    # What plays: the animated owners, and the animated objects that move the others through
    # constraints (an IK target), which give the frame range; and the objects of planned sets.
    playing = {p: o for p, o in owners.items() if is_animated(o)}
    for o in owners.values():
        playing.update((d.as_pointer(), d) for d in constraint_drivers(o, is_animated))
    for k in keys:
        playing.update((o.as_pointer(), o) for o, _ in followed.get(k, ()) if is_animated(o))
    obs = list(playing.values())
    by_ptr = {**{p: candidates[p] for p in planned}, **playing}
    fps = scene.render.fps / scene.render.fps_base
    names = NameTable("animation", build.warn, build.encoding, build.name_rule)
    before, sub = scene.frame_current, scene.frame_subframe
    dg = context.evaluated_depsgraph_get()
    file_tps: list[int | None] = []
    one_timeline = bool(getattr(build.options, "one_timeline", False))
    mode = "FRAMES" if one_timeline else getattr(build.options, "time_base", "AUTO")
    next_start, between = None, []  # one timeline: where the next set starts; sets with keys between frames
    ramps = 0  # constant steps that frame numbers can only write as a one-frame ramp
    plans = in_file_order(plans, obs)
    for plan in plans:  # valid set names are held, so that a name made safe takes none of them
        names.reserve(_stored_set_name(plan_actions(plan, obs)) or plan.name)
    keeper = PoseKeeper(list(by_ptr.values()), plans)
    written: list[tuple] = []  # (plan, set name as written)
    sheared: list[tuple[str, str, str]] = []  # (set, target, why) of the Animations with matrix keys
    try:
        for plan in plans:
            set_keys = keys if plan.entries is None else [
                k for k in keys if owner(k).as_pointer() in plan.entries
                or any(o.as_pointer() in plan.entries for o, _ in followed.get(k, ()))]
            actions = plan_actions(plan, obs)
            keeper.restore()
            with Playing(by_ptr, plan.entries):
                keeper.from_rest(by_ptr, plan.entries)
                span = set_range(plan, obs, scene)
                times = key_frames(set_keys, owner, span, every_frame, followed)
                wanted = times.frames
                if mode == "FRAMES":
                    wanted = _whole_frames(wanted, span, plan.name, between)
                if one_timeline:
                    wanted = _keyed_at_ends(wanted)
                set_keys = [k for k in set_keys if len(wanted[k])]
                if not set_keys:
                    continue
                sampled = np.unique(np.concatenate([wanted[k] for k in set_keys]))
                offset = 0.0
                if one_timeline:
                    # Frame numbers, this set starting one frame after the previous one ends (the
                    # first keeps its own frames, from 0 at the earliest).
                    base = timebase.TimeBase(1.0, round(fps))
                    offset = max(-sampled[0], 0.0) if next_start is None else next_start - sampled[0]
                    next_start = sampled[-1] + offset + 1
                else:
                    base = timebase.export_time_base(actions, sampled, fps, mode)
                    if mode == "FRAMES" and base.ticks_per_frame != 1.0:
                        build.warn(f"Key Times is Frame Numbers, but the scene's {fps:g} fps is not a whole "
                                   "number, which AnimTicksPerSecond cannot hold: key times are written in "
                                   "ticks")
                ramps += _add_step_partners(wanted, times.steps, set_keys, base.ticks_per_frame)
                sampled = np.unique(np.concatenate([wanted[k] for k in set_keys]))
                mats = sample_locals(build, scene, tree, dg, corrections, set_keys, owner, sampled)
            file_tps.append(base.file_tps)
            kinds = _prop_dict(actions, contract.KEYS)
            options = _prop_dict(actions, contract.ANIMATION_OPTIONS)
            name = _stored_set_name(actions) or plan.name
            aset = AnimationSet(name=names.name_for(name, name))
            aset.extras, kept = build.custom.animation_objects(actions)
            for k in set_keys:
                rows = np.searchsorted(sampled, wanted[k])
                ticks = np.round((wanted[k] + offset) * base.ticks_per_frame).astype(np.int64)
                target = frames[k].name
                looks = _kept_names(k, target, owner(k))
                kept_kinds = _kept(kinds, looks)
                matrix = kept_kinds in (str(KEY_MATRIX), str(KEY_MATRIX_DOC))
                if not matrix and anim_math.has_shear(mats[k][rows]):
                    # Only matrix keys hold a sheared local matrix: for this Animation only.
                    kept_kinds = str(KEY_MATRIX)
                    sheared.append((aset.name, target, _why_shear(k, owner)))
                anim = _animation(target, ticks, mats[k][rows], kept_kinds, _kept(options, looks))
                anim.extras = _kept(kept, looks) or []
                aset.animations.append(anim)
            model.animation_sets.append(aset)
            written.append((plan, aset.name))
    finally:
        keeper.restore()  # the user's pose (channels no action keys) and frame, as they were
        scene.frame_set(before, subframe=sub)
    if model.animation_sets:
        # One AnimTicksPerSecond for the file: the first set's (sets of one file share it).
        model.ticks_per_second = file_tps[0]
    why = "the sets on one timeline are" if one_timeline else "Key Times is Frame Numbers, so they are"
    if between:
        build.warn(f"{len(between)} animation set{'s' if len(between) > 1 else ''} with keys between "
                   f"frames (e.g. '{between[0]}') sampled at every whole frame: {why} written in frame "
                   "numbers")
    if ramps:
        build.warn(f"{ramps} constant-interpolation step{'s' if ramps > 1 else ''} play as a one-frame "
                   f"ramp: {why} written in frame numbers, which have no time just before a frame")
    build.info(sets_line([p for p, _ in written], left_out, [n for _, n in written]))
    if sheared:
        build.info(matrix_keys_line(sheared))
    if one_timeline and model.animation_sets:
        from .clips import clip_ranges, clips_line

        build.info(clips_line(clip_ranges(model), fps))


def _stored_set_name(actions: list) -> str | None:
    """The file's own set name the importer kept on the set's actions (``x_set``), if any."""
    return next((a[contract.SET] for a in actions if a.get(contract.SET)), None)


def _followed(tree) -> dict:
    """{node: [(object, bone name or None)]} of what else moves each node's frame matrix
    (key_times.key_frames): the parents and bones left out between an object and its frame
    parent (FrameTree.movers), and the ancestors of a bone that does not inherit fully."""
    out = {}
    exported = set(tree.obs)
    for key in tree.parent:
        if is_bone(key):
            arm_ob = tree.obs[key[1]]
            bone = arm_ob.data.bones[key[2]]
            if partial_inheritance(bone):
                out[key] = [(arm_ob, b.name) for b in bone.parent_recursive]
            continue
        ob = tree.obs.get(key) if not isinstance(key, tuple) else None
        if ob is not None and tree.skin and skinning_armatures(ob, exported):
            continue  # a skinned mesh follows its bones; readers do not play its frame's motion
        movers = tree.movers(key)
        if movers:
            out[key] = movers
    return out


def partial_inheritance(bone: bpy.types.Bone) -> bool:
    """True when a bone's pose relative to its parent's depends on the parent's channels: it
    does not inherit rotation, takes its location in the parent's space, or inherits scale
    other than fully (Fix Shear differs from Full only below a bone that does not)."""
    if bone.parent is None:
        return False
    if not bone.use_inherit_rotation or not bone.use_local_location:
        return True
    if bone.inherit_scale == "FIX_SHEAR":
        return any(b.inherit_scale != "FULL" or not b.use_inherit_rotation for b in bone.parent_recursive)
    return bone.inherit_scale != "FULL"


def _why_shear(k, owner) -> str:
    if is_bone(k):
        bone = owner(k).data.bones[k[2]]
        if bone.inherit_scale not in ("FULL", "FIX_SHEAR"):
            return f"Inherit Scale {bone.inherit_scale.title()} under a non-uniformly scaled parent"
        if not bone.use_inherit_rotation:
            return "Inherit Rotation off under a non-uniformly scaled parent"
    return "a non-uniformly scaled parent"


def matrix_keys_line(sheared: list[tuple[str, str, str]]) -> str:
    """The info line for the Animations written as matrix keys: (set, target, why) each."""
    n = len(sheared)
    names = ", ".join(f"'{t}' in '{s}'" for s, t, _ in sheared[:3]) + (", ..." if n > 3 else "")
    whys = "; ".join(dict.fromkeys(w for _, _, w in sheared))
    return (f"matrix keys written for {n} animation{'s' if n > 1 else ''} ({names}): the local matrix has "
            f"shear ({whys}), which rotation, scale and position keys cannot hold; readers that split "
            "matrix keys into those (D3DX, Irrlicht, Assimp and this add-on's importer) lose the shear")


def _add_step_partners(wanted: dict, steps: dict, set_keys: list, ticks_per_frame: float) -> int:
    """Add to ``wanted`` a key one tick before every constant step of the set's nodes; the
    number of steps that ramp instead: in frame numbers there is no tick between two frames,
    so the key goes on the frame before (the value held up to it, then a one-frame ramp)."""
    missed = 0
    for k in set_keys:
        at = steps.get(k)
        if at is None or not len(at):
            continue
        if ticks_per_frame < 2:
            missed += len(at)
            wanted[k] = np.union1d(wanted[k], np.round(at) - 1.0)
            continue
        wanted[k] = np.union1d(wanted[k], step_partners(at, ticks_per_frame))
    return missed


def _whole_frames(wanted: dict, span: tuple[int, int], name: str, between: list) -> dict:
    """The frames to write for one set in frame numbers: whole frames only (a node with keys
    between frames gets every whole frame of ``span``, and ``name`` goes to ``between``)."""
    every = np.arange(span[0], span[1] + 1, dtype=np.float64)
    out = {}
    for k, frames in wanted.items():
        if len(frames) and not timebase.is_whole(frames):
            frames = every
            if name not in between:
                between.append(name)
        out[k] = np.round(frames)
    return out


def _keyed_at_ends(wanted: dict) -> dict:
    """Every node of a set on one timeline written, unmoved ones at the set's first and last
    frame: Irrlicht holds a joint's keys from the other sets where this one has none."""
    moved = [f for f in wanted.values() if len(f)]
    if not moved:
        return wanted
    ends = np.unique([min(f[0] for f in moved), max(f[-1] for f in moved)])
    return {k: (f if len(f) else ends) for k, f in wanted.items()}
