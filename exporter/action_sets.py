# SPDX-License-Identifier: GPL-3.0-or-later
"""Which AnimationSets an export writes, and making each the only thing that plays while it is
sampled.

Sets: the first is what plays now (named after the first active action by object name); then
one per action stashed in an NLA track (the importer stashes every further set there),
sampled by making it the only thing playing on its objects for the moment (action and slot
assigned, NLA off) and putting the user's assignment back afterwards. Sets that all came from
one file are written in that file's order (``x_set_index``).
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


class Playing:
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
            if ob.pose is None:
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
