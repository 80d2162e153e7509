# SPDX-License-Identifier: GPL-3.0-or-later
"""Which AnimationSets an export writes, and making each the only thing that plays while it is
sampled.

Sets (:func:`plan_sets`): what plays now (named after the first active action by object name);
then one per action in an NLA track (the importer stashes every further set there); then, with
Animation Sets "All Actions" (the default, what a character file needs), every other action that
belongs to an exported object: Run and Jump kept by a fake user. Each is sampled by making it the
only thing playing on its objects for the moment (action and slot assigned, NLA off: :class:`Playing`)
from the rest pose (:class:`PoseKeeper`), and the user's assignment and pose come back afterwards.
Sets that all came from one file are written in that file's order (``x_set_index``). One info
line says which sets were written and which actions were left out, and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import bpy

from ..blender import compat
from ..common import contract


def is_animated(ob: bpy.types.Object) -> bool:
    ad = ob.animation_data
    return ad is not None and (ad.action is not None or len(ad.nla_tracks) > 0 or len(ad.drivers) > 0)


def frame_range(obs: list[bpy.types.Object], scene: bpy.types.Scene) -> tuple[int, int]:
    """Whole frames covering what plays on the animated objects (the scene range without any):
    their actions, and the NLA strips that are not muted, where they sit in the scene.

    Muted tracks do not play: the importer stashes every further AnimationSet in one, and
    counting them stretched the first set to the longest set's length."""
    lo, hi = math.inf, -math.inf
    for ob in obs:
        ad = ob.animation_data
        if ad is None:
            continue
        spans = [tuple(ad.action.frame_range)] if ad.action is not None else []
        if ad.use_nla:
            spans += [(s.frame_start, s.frame_end) for t in ad.nla_tracks if not t.mute
                      for s in t.strips if not s.mute]
        for a, b in spans:
            lo, hi = min(lo, a), max(hi, b)
    if lo is math.inf:
        return scene.frame_start, scene.frame_end
    return math.floor(lo), math.ceil(hi)


@dataclass
class SetPlan:
    """One AnimationSet to sample: ``entries`` maps an object to the (action, slot) it plays;
    ``None`` means what plays now, untouched. ``origin``: "playing", "nla" (an action in an NLA
    track) or "unlisted" (an action of an exported object in no NLA track, kept by a fake user)."""

    name: str
    entries: dict[int, tuple] | None = None
    origin: str = "playing"


# ExportOptions.animation_sets: which actions become sets (FBX offers "All Actions" and "NLA Strips").
SET_CHOICES = ("ACTIONS", "NLA", "ACTIVE")
_ORIGINS = {"playing": "what plays now", "nla": "in an NLA track", "unlisted": "in no NLA track"}
_HOW = {"nla": "Animation Sets 'NLA Tracks' or 'All Actions' writes it",
        "unlisted": "Animation Sets 'All Actions' writes it"}


def plan_sets(obs: list[bpy.types.Object], exported: list[bpy.types.Object] | None = None,
              choice: str = "ACTIONS") -> tuple[list[SetPlan], list[tuple[str, str]]]:
    """(the sets to write, [(action name, why it is not written)]).

    What plays now comes first; then every action in an NLA track (muted or not: the importer
    stashes every further set there), one set per action (in 4.2, where an action animates one
    ID, actions named ``<set>|<object>`` join set ``<set>``); then, by name, every other action
    that belongs to one of the ``exported`` objects (:func:`action_owners`). ``choice``
    (SET_CHOICES) stops after what plays now ("ACTIVE") or after the NLA tracks ("NLA"); the
    actions it leaves out are named with the reason, as are the actions that cannot be written."""
    exported = obs if exported is None else exported
    ordered = sorted(obs, key=lambda o: o.name)
    active = next((o.animation_data.action for o in ordered
                   if o.animation_data is not None and o.animation_data.action is not None), None)
    plans = [SetPlan(set_name(active) if active else "Animation")]
    planned = {o.animation_data.action.as_pointer() for o in ordered
               if o.animation_data is not None and o.animation_data.action is not None}
    stashed: dict[str, SetPlan] = {}
    left_out: list[tuple[str, str]] = []
    for ob in ordered:
        ad = ob.animation_data
        if ad is None:
            continue
        for track in ad.nla_tracks:
            for strip in track.strips:
                act = strip.action
                if act is None or act == ad.action:
                    continue
                planned.add(act.as_pointer())
                name = set_name(act)
                if name == plans[0].name:
                    continue
                plan = stashed.setdefault(name, SetPlan(name, {}, "nla"))
                plan.entries.setdefault(ob.as_pointer(), (act, getattr(strip, "action_slot", None)))
    unlisted: dict[str, SetPlan] = {}
    for act in sorted(bpy.data.actions, key=lambda a: a.name):
        if act.as_pointer() in planned:
            continue
        entries, why = action_owners(act, exported)
        if why:
            if why != _OTHERS:  # the actions of objects not exported are not this export's to name
                left_out.append((act.name, why))
            continue
        name = set_name(act)
        if name == plans[0].name or name in stashed:
            left_out.append((act.name, f"its set name '{name}' is another set's"))
            continue
        plan = unlisted.setdefault(name, SetPlan(name, {}, "unlisted"))
        for ptr, pair in entries.items():
            plan.entries.setdefault(ptr, pair)
    keep = {"ACTIVE": ("playing",), "NLA": ("playing", "nla")}.get(choice, ("playing", "nla", "unlisted"))
    out = []
    for plan in [*plans, *stashed.values(), *unlisted.values()]:
        if plan.origin in keep:
            out.append(plan)
        else:
            left_out += [(act.name, f"{_ORIGINS[plan.origin]}; {_HOW[plan.origin]}")
                         for act, _ in plan.entries.values()]
    return out, left_out


_NOT_OURS = "animates no exported object"
_OTHERS = "plays on objects that are not exported"


def set_name(action: bpy.types.Action) -> str:
    """The AnimationSet an action belongs to: its name, without the importer's ``|<object>``
    suffix in 4.2 (where one action animates one ID, so a set is one action per object)."""
    return action.name if compat.HAS_SLOTTED_ACTIONS else action.name.split("|")[0]


def action_owners(act: bpy.types.Action, exported: list[bpy.types.Object]) -> tuple[dict[int, tuple], str]:
    """({object pointer: (action, slot)} of the exported objects an unassigned action belongs
    to, "") or ({}, why it belongs to none).

    4.4+: a slot belongs to the object that uses it, else to the object its identifier names
    (``OB<name>``: the slot made for it), else to the one exported object on which every
    F-curve path of the slot resolves (``pose.bones["X"]...`` only on an armature with bone
    X). 4.2 (one ID per action): the object the importer's ``<set>|<object>`` suffix names, else
    the one on which every path resolves. FBX's "every path resolves" alone would give an
    empty's rotation action to every object."""
    if act.asset_data is not None:
        return {}, "a pose asset"
    if act.users == 0 and not act.use_fake_user:
        return {}, "no user and no fake user (Blender discards it on save)"
    by_name = {o.name: o for o in exported}
    pairs = []  # (slot, F-curves of the slot)
    if compat.HAS_SLOTTED_ACTIONS:
        pairs = [(slot, compat.slot_fcurves(act, slot)) for slot in act.slots
                 if slot.target_id_type in ("OBJECT", "UNSPECIFIED")]
    elif getattr(act, "id_root", "OBJECT") in ("OBJECT", "NONE"):
        pairs = [(None, list(act.fcurves))]
    pairs = [(slot, fcs) for slot, fcs in pairs if fcs]
    if not pairs:
        return {}, "keys no object's transforms" if len(_all_fcurves(act)) else "keys nothing"
    entries: dict[int, tuple] = {}
    whys = []
    for slot, fcs in pairs:
        ob, why_not = _slot_owner(act, slot, fcs, exported, by_name)
        if ob is not None:
            entries.setdefault(ob.as_pointer(), (act, slot))
        else:
            whys.append(why_not)
    if entries:
        return entries, ""
    if not compat.HAS_SLOTTED_ACTIONS and act.users > int(act.use_fake_user):
        return {}, _OTHERS  # 4.2: assigned to (or in an NLA track of) an object that is not exported
    special = [w for w in whys if w not in (_NOT_OURS, _OTHERS)]  # several objects fit
    if special:
        return {}, special[0]
    return {}, _OTHERS if _OTHERS in whys else _NOT_OURS


def _all_fcurves(act: bpy.types.Action) -> list:
    if not compat.HAS_SLOTTED_ACTIONS:
        return list(act.fcurves)
    return [fc for slot in act.slots for fc in compat.slot_fcurves(act, slot)]


def _slot_owner(act, slot, fcs: list, exported: list, by_name: dict) -> tuple[bpy.types.Object | None, str]:
    if slot is not None:
        users = list(slot.users())
        if users:
            return next((o for o in exported if o in users), None), _OTHERS
        ob = by_name.get(slot.identifier[2:]) if slot.identifier.startswith("OB") else None
        if ob is not None:
            return ob, ""
    elif "|" in act.name:
        ob = by_name.get(act.name.split("|", 1)[1])
        if ob is not None:
            return ob, ""
    paths = {fc.data_path for fc in fcs}
    fits = [o for o in exported if all(_resolves(o, p) for p in paths)]
    if len(fits) == 1:
        return fits[0], ""
    if len(fits) > 1:
        names = ", ".join(f"'{o.name}'" for o in fits[:3])
        return None, (f"its channels fit {len(fits)} objects ({names}); assign it to its object once, "
                      "or put it in an NLA track, to say whose it is")
    return None, _NOT_OURS


def _resolves(ob: bpy.types.Object, path: str) -> bool:
    try:
        ob.path_resolve(path)
    except ValueError:
        return False
    return True


def sets_line(plans: list[SetPlan], left_out: list[tuple[str, str]], written: list[str]) -> str:
    """The info line: which sets were written, with where their actions came from, and which
    actions were left out and why."""
    parts = []
    for origin in ("playing", "nla", "unlisted"):
        names = [w for plan, w in zip(plans, written, strict=True) if plan.origin == origin]
        if names:
            parts.append(", ".join(f"'{n}'" for n in names) + f" ({_ORIGINS[origin]})")
    n = len(written)
    line = f"{n} animation set{'s' if n != 1 else ''} written: " + ", ".join(parts)
    if left_out:
        line += "; left out: " + ", ".join(f"'{name}' ({why})" for name, why in left_out)
    return line


class Playing:
    """Make ``entries`` the only thing playing on their objects, and put everything back after
    (also "no action", and no animation data where the object had none)."""

    def __init__(self, obs: dict[int, bpy.types.Object], entries: dict[int, tuple] | None) -> None:
        self.obs = obs
        self.entries = entries or {}
        self.saved: list[tuple] = []

    def __enter__(self):
        for ptr, (act, slot) in self.entries.items():
            ob = self.obs[ptr]
            ad = ob.animation_data
            if ad is None:
                self.saved.append((ob, None, None, None))
            else:
                self.saved.append((ob, ad.action, getattr(ad, "action_slot", None), ad.use_nla))
            compat.assign_action(ob, act, slot)
            ob.animation_data.use_nla = False
        return self

    def __exit__(self, *exc) -> None:
        for ob, act, slot, use_nla in reversed(self.saved):
            if use_nla is None:
                ob.animation_data_clear()
                continue
            compat.assign_action(ob, act, slot)
            ob.animation_data.use_nla = use_nla


# What a pose bone shows with no action on it; objects have no rest, they keep what they had.
_BONE_REST = {"location": (0.0, 0.0, 0.0), "rotation_quaternion": (1.0, 0.0, 0.0, 0.0),
              "rotation_euler": (0.0, 0.0, 0.0), "rotation_axis_angle": (0.0, 0.0, 1.0, 0.0),
              "scale": (1.0, 1.0, 1.0)}
_OBJECT_CHANNELS = (*_BONE_REST, "delta_location", "delta_rotation_euler", "delta_rotation_quaternion",
                    "delta_scale")


def _played_actions(ob: bpy.types.Object) -> list[tuple]:
    """(action, slot) of what may play on ``ob``: its action and every NLA strip's."""
    ad = ob.animation_data
    if ad is None:
        return []
    out = [(ad.action, getattr(ad, "action_slot", None))] if ad.action is not None else []
    out += [(s.action, getattr(s, "action_slot", None)) for t in ad.nla_tracks for s in t.strips
            if s.action is not None]
    return out


def _keyed_paths(pairs) -> set[str]:
    return {fc.data_path for act, slot in pairs for fc in compat.slot_fcurves(act, slot)}


class PoseKeeper:
    """The transform channels of the animated objects and their pose bones as the export found
    them, so that each set is sampled from the same start and the user's pose comes back.

    A set keys some channels; the others keep whatever was evaluated last, which after another
    set is that set's last pose. So before each set the channels go back to what they were, and
    for a stashed set (:meth:`from_rest`) a pose-bone channel that another action of the export
    keys but this one does not goes to its rest value (the artist keyed the set from the rest
    pose). A channel no action keys keeps the user's value: what the armature shows."""

    def __init__(self, obs: list[bpy.types.Object], plans: list[SetPlan]) -> None:
        self.saved: list[tuple] = []
        self.keyed: dict[int, set[str]] = {}
        planned: dict[int, list[tuple]] = {}
        for plan in plans:
            for ptr, pair in (plan.entries or {}).items():
                planned.setdefault(ptr, []).append(pair)
        for ob in obs:
            if ob.library is not None:
                continue  # linked: its channels cannot be set (nor changed by sampling)
            self.saved.append((ob, {c: tuple(getattr(ob, c)) for c in _OBJECT_CHANNELS}))
            if ob.pose is not None:
                self.saved += [(pb, {c: tuple(getattr(pb, c)) for c in _BONE_REST}) for pb in ob.pose.bones]
            ptr = ob.as_pointer()
            self.keyed[ptr] = _keyed_paths(_played_actions(ob) + planned.get(ptr, []))

    def restore(self) -> None:
        """Every channel as the export found it."""
        for owner, values in self.saved:
            for name, value in values.items():
                setattr(owner, name, value)

    def from_rest(self, obs: dict[int, bpy.types.Object], entries: dict[int, tuple] | None) -> None:
        """The pose-bone channels other actions key but the set's own action does not, at rest."""
        for ptr, pair in (entries or {}).items():
            ob = obs[ptr]
            if ob.pose is None or ob.library is not None:
                continue
            own = _keyed_paths([pair])
            others = self.keyed.get(ptr, set()) - own
            if not others:
                continue
            for pb in ob.pose.bones:
                prefix = f'pose.bones["{bpy.utils.escape_identifier(pb.name)}"].'
                for name, rest in _BONE_REST.items():
                    if prefix + name in others:
                        setattr(pb, name, rest)


def set_range(plan: SetPlan, obs: list[bpy.types.Object], scene) -> tuple[int, int]:
    if plan.entries is None:
        return frame_range(obs, scene)
    lo = min(act.frame_range[0] for act, _ in plan.entries.values())
    hi = max(act.frame_range[1] for act, _ in plan.entries.values())
    return math.floor(lo), math.ceil(hi)


def in_file_order(plans: list[SetPlan], obs: list) -> list[SetPlan]:
    """The sets in the order of the file they came from, when each is one of its sets (an
    action the importer made, with its place); else as planned (what plays first)."""
    places = []
    for plan in plans:
        found = {a.get(contract.SET_INDEX) for a in plan_actions(plan, obs)}
        if len(found) != 1 or not isinstance(next(iter(found)), int):
            return plans
        places.append(next(iter(found)))
    if len(set(places)) != len(places):
        return plans  # sets of several files: no one order
    return [p for _, p in sorted(zip(places, plans, strict=True), key=lambda x: x[0])]


def plan_actions(plan, obs: list) -> list:
    if plan.entries is not None:
        return [act for act, _ in plan.entries.values()]
    return [o.animation_data.action for o in sorted(obs, key=lambda o: o.name)
            if o.animation_data is not None and o.animation_data.action is not None]
