# SPDX-License-Identifier: GPL-3.0-or-later
"""The differences between Blender 4.2 LTS and 5.x, in one place.

Several engineers add functions here; each function says which version does what.
"""

from __future__ import annotations

from collections.abc import Callable

import bpy
import numpy as np

# --- custom normals (importer) ---------------------------------------------------------------

# 5.0 stores custom normals as a generic "custom_normal" CORNER attribute that
# foreach_set fills in milliseconds; 4.2 ignores such an attribute and needs
# normals_split_custom_set (seconds for millions of corners). 4.3-4.5 are not verified,
# so they take the slow path that works everywhere.
HAS_CUSTOM_NORMAL_ATTRIBUTE = bpy.app.version >= (5, 0, 0)


def set_custom_normals(me: bpy.types.Mesh, corner_normals: np.ndarray, deformed: bool = False) -> None:
    """Give every corner of ``me`` its custom normal; ``corner_normals`` is (corners, 3), unit length.

    ``deformed``: the mesh will be deformed (an Armature modifier). 5.0's fast "free" normals
    (a FLOAT_VECTOR custom_normal attribute) do not turn with the deformation, so such meshes
    take the slower fan-space normals that do, as in 4.2.
    """
    normals = np.ascontiguousarray(corner_normals, dtype=np.float32).reshape(-1, 3)
    if len(normals) != len(me.loops):
        raise ValueError(f"{len(normals)} normals for {len(me.loops)} corners")
    if HAS_CUSTOM_NORMAL_ATTRIBUTE and not deformed:
        _set_free_normals(me, normals, "CORNER")
        return
    _split_fans_at_zero_area_faces(me)
    # 4.2 wants a (corners, 3) sequence; a flat array raises TypeError.
    me.normals_split_custom_set(normals)


def uses_fan_space_normals(deformed: bool) -> bool:
    """True when :func:`set_custom_normals` and :func:`set_custom_vertex_normals` take the
    fan-space path (``normals_split_custom_set``), which reuses cached face/vertex normals."""
    return not (HAS_CUSTOM_NORMAL_ATTRIBUTE and not deformed)


def _set_free_normals(me: bpy.types.Mesh, normals: np.ndarray, domain: str) -> None:
    """5.0's fast path: the normals as a FLOAT_VECTOR ``custom_normal`` attribute on ``domain``."""
    attr = me.attributes.get("custom_normal")
    if attr is not None:
        me.attributes.remove(attr)
    attr = me.attributes.new("custom_normal", "FLOAT_VECTOR", domain)
    attr.data.foreach_set("vector", normals.ravel())


def _split_fans_at_zero_area_faces(me: bpy.types.Mesh) -> None:
    # 4.2 stores a custom normal relative to the "fan" of smooth corners around a vertex;
    # a zero-area face in the fan (3ds Max cone tips) leaves that frame undefined and the
    # normals of the real faces beside it come out near zero. Marking the zero-area faces'
    # edges sharp gives those corners fans of their own. 5.0 stores normals directly.
    n_faces = len(me.polygons)
    if not n_faces:
        return
    area = np.empty(n_faces, dtype=np.float32)
    me.polygons.foreach_get("area", area)
    flat = area <= 1e-12 * max(float(area.max()), 1e-30)
    if not flat.any():
        return
    sizes = np.empty(n_faces, dtype=np.int32)
    me.polygons.foreach_get("loop_total", sizes)
    corner_edge = np.empty(len(me.loops), dtype=np.int32)
    me.attributes[".corner_edge"].data.foreach_get("value", corner_edge)
    sharp_attr = me.attributes.get("sharp_edge") or me.attributes.new("sharp_edge", "BOOLEAN", "EDGE")
    sharp = np.zeros(len(me.edges), dtype=bool)
    sharp_attr.data.foreach_get("value", sharp)
    sharp[corner_edge[np.repeat(flat, sizes)]] = True
    sharp_attr.data.foreach_set("value", sharp)


def set_custom_vertex_normals(me: bpy.types.Mesh, vertex_normals: np.ndarray, deformed: bool = False) -> None:
    """Custom normals given per vertex (every corner of a vertex shares it); (vertices, 3), unit.

    ``deformed`` as in :func:`set_custom_normals`.
    """
    normals = np.ascontiguousarray(vertex_normals, dtype=np.float32).reshape(-1, 3)
    if len(normals) != len(me.vertices):
        raise ValueError(f"{len(normals)} normals for {len(me.vertices)} vertices")
    if HAS_CUSTOM_NORMAL_ATTRIBUTE and not deformed:
        _set_free_normals(me, normals, "POINT")
        return
    _split_fans_at_zero_area_faces(me)
    me.normals_split_custom_set_from_vertices(normals)


def has_custom_normals(me: bpy.types.Mesh) -> bool:
    """True when ``me`` carries custom normals (both versions)."""
    return bool(me.has_custom_normals)


# --- Grease Pencil (exporter) ----------------------------------------------------------------

# 4.2 has the legacy Grease Pencil object (type 'GPENCIL', GPv2); 4.3 replaced it with GPv3
# (type 'GREASEPENCIL'), the only one in 5.x. Neither has faces: the exporter writes none of
# their strokes and says so.
GREASE_PENCIL_TYPES = frozenset(t for t in ("GPENCIL", "GREASEPENCIL")
                                if t in bpy.types.Object.bl_rna.properties["type"].enum_items)


def is_grease_pencil(ob: bpy.types.Object) -> bool:
    """True for a Grease Pencil object of either kind (GPv2 in 4.2, GPv3 in 4.3+)."""
    return ob.type in GREASE_PENCIL_TYPES


# --- material transparency (importer) -------------------------------------------------------


def set_alpha_blend(mat: bpy.types.Material) -> None:
    """Make EEVEE show the material's alpha as transparency (Cycles needs nothing)."""
    # 4.2 (EEVEE Next) and 5.0 both read surface_render_method; blend_method is the legacy
    # EEVEE property, kept in 4.2 and 5.0 but removed in later versions, so set it if present.
    if hasattr(mat, "surface_render_method"):
        mat.surface_render_method = "BLENDED"
    if hasattr(mat, "blend_method"):
        mat.blend_method = "BLEND"


# --- actions and slots (importer animation) ------------------------------------------

# 4.4 introduced slotted actions and 5.0 removed Action.fcurves/groups/id_root: F-curves then
# live in a channelbag per (layer strip, slot). 4.2 and 4.3 have one flat F-curve list per
# action, and an action animates one ID at a time. 4.4 and 4.5 are slotted, but their
# channelbag's ``fcurves.new`` takes no group (5.0 added ``group_name``): there the group is
# made on the channelbag and assigned. Each path is chosen by what the running Blender offers
# (its RNA), not by its version number; verified on 4.2.23, 4.4.0, 4.5.18, 5.0.1 and 5.3.1.
HAS_SLOTTED_ACTIONS = "slots" in bpy.types.Action.bl_rna.properties
_CHANNELBAG_FCURVES = getattr(bpy.types, "ActionChannelbagFCurves", None)
FCURVES_NEW_TAKES_GROUP = (_CHANNELBAG_FCURVES is not None
                           and "group_name" in _CHANNELBAG_FCURVES.bl_rna.functions["new"].parameters)

NewFCurve = Callable[[str, int, str], "bpy.types.FCurve"]


def action_fcurves(action: bpy.types.Action, idb: bpy.types.ID) -> tuple[NewFCurve, object]:
    """Assign ``action`` to ``idb`` (with its own slot where slots exist) and return
    ``(new_fcurve, slot)``: ``new_fcurve(data_path, index, group_name)`` adds one F-curve in
    the named group, the way this Blender allows."""
    ad = idb.animation_data or idb.animation_data_create()
    if not HAS_SLOTTED_ACTIONS:
        ad.action = action
        fcurves = action.fcurves
        return (lambda path, index, group: fcurves.new(path, index=index, action_group=group)), None
    slot = next((s for s in action.slots if s.target_id_type == idb.id_type
                 and s.name_display == idb.name), None)
    if slot is None:
        slot = action.slots.new(id_type=idb.id_type, name=idb.name)
    layer = action.layers[0] if action.layers else action.layers.new("Layer")
    strip = layer.strips[0] if layer.strips else layer.strips.new(type="KEYFRAME")
    bag = strip.channelbag(slot, ensure=True)
    ad.action = action
    ad.action_slot = slot
    if FCURVES_NEW_TAKES_GROUP:
        fcurves = bag.fcurves
        return (lambda path, index, group: fcurves.new(path, index=index, group_name=group)), slot
    return _grouping_fcurve_maker(bag), slot


def _grouping_fcurve_maker(bag) -> NewFCurve:
    """4.4/4.5: make the F-curve, then put it in the channelbag's group of that name."""
    groups: dict[str, bpy.types.ActionGroup] = {}

    def new_fcurve(path: str, index: int, group: str) -> bpy.types.FCurve:
        fc = bag.fcurves.new(path, index=index)
        grp = groups.get(group)
        if grp is None:
            grp = groups[group] = bag.groups.get(group) or bag.groups.new(group)
        fc.group = grp
        return fc

    return new_fcurve


def assign_action(idb: bpy.types.ID, action: bpy.types.Action | None, slot=None) -> None:
    """Make ``action`` (and, in 4.4+, its ``slot``) the active animation of ``idb``."""
    ad = idb.animation_data or idb.animation_data_create()
    ad.action = action
    if action is not None and slot is not None and HAS_SLOTTED_ACTIONS:
        ad.action_slot = slot


def new_nla_strip(track: bpy.types.NlaTrack, name: str, start: float, action: bpy.types.Action):
    """A strip of ``action`` on ``track`` at ``start``, named ``name`` on every Blender: 4.4's
    ``strips.new`` names the strip after the action whatever name it is given."""
    strip = track.strips.new(name, int(start), action)
    strip.name = name
    return strip


def stash_in_nla(idb: bpy.types.ID, action: bpy.types.Action, slot=None, mute: bool = True) -> None:
    """Keep ``action`` in an NLA track of its own on ``idb`` (muted unless told otherwise)."""
    ad = idb.animation_data or idb.animation_data_create()
    track = ad.nla_tracks.new()
    track.name = action.name
    start = int(action.frame_range[0])
    strip = new_nla_strip(track, action.name, start, action)
    if slot is not None and hasattr(strip, "action_slot"):
        strip.action_slot = slot
    track.mute = mute


def slot_fcurves(action: bpy.types.Action, slot=None) -> list:
    """The F-curves ``action`` plays through ``slot`` (4.4+; ignored in 4.2), read only."""
    if not HAS_SLOTTED_ACTIONS:
        return list(action.fcurves)
    if slot is None:
        return []  # an action with no slot assigned animates nothing
    out = []
    for layer in action.layers:
        for strip in layer.strips:
            bag = strip.channelbag(slot)
            if bag is not None:
                out.extend(bag.fcurves)
    return out
