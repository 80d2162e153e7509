# SPDX-License-Identifier: GPL-3.0-or-later
"""Animated frame matrices read from the F-curves, without evaluating the scene per frame.

``scene.frame_set`` re-evaluates the whole depsgraph, Armature-deformed meshes included:
a 1M-vertex skinned mesh made animation export ~10x slower than the export itself. The
animation only needs the transforms, so :class:`FCurvePoser` evaluates the transform
F-curves (``FCurve.evaluate``) and composes them as Blender does
(``BKE_object_to_mat4``, ``BKE_pchan_to_mat4``, ``BKE_pose_where_is_bone``), with numpy.

It answers None for a node whose matrix F-curves alone do not give, and the caller samples
that object with ``frame_set`` as before: drivers and constraints (they depend on other
data, at every frame), NLA strips that play, actions blended or weakened, bones with other
than the default inheritance, armatures shown in rest position or with animated data,
objects parented to bones, vertices or through objects that are not given.
"""

from __future__ import annotations

import bpy
import numpy as np

from ..blender import compat, keyframes
from ..common import anim_math
from .hierarchy import is_bone, solve

_CHANNELS = {"location": 3, "rotation_quaternion": 4, "rotation_euler": 3, "rotation_axis_angle": 4,
             "scale": 3}
_DELTAS = {"delta_location": 3, "delta_rotation_quaternion": 4, "delta_rotation_euler": 3, "delta_scale": 3}


def playing_fcurves(ob: bpy.types.ID) -> dict | None:
    """{(data path, index): F-curve} of what plays on ``ob`` now, or None when F-curves alone
    do not say what plays (drivers, playing NLA strips, a blended or weakened action)."""
    ad = ob.animation_data
    if ad is None:
        return {}
    if len(ad.drivers) or ad.use_tweak_mode:
        return None
    if ad.use_nla and len(ad.nla_tracks):
        # With tracks the action goes through the NLA system: only its plain use is the F-curves.
        if any((not t.mute or t.is_solo) and len(t.strips) for t in ad.nla_tracks):
            return None
        if ad.action_blend_type != "REPLACE" or ad.action_influence != 1.0 \
                or ad.action_extrapolation != "HOLD":
            return None
    if ad.action is None:
        return {}
    out = {}
    for fc in compat.slot_fcurves(ad.action, getattr(ad, "action_slot", None)):
        if fc.mute or (fc.group is not None and fc.group.mute):
            continue  # Blender skips them: the property keeps its value
        out[(fc.data_path, fc.array_index)] = fc
    return out


def _linear_values(fc: bpy.types.FCurve, frames: np.ndarray) -> np.ndarray | None:
    """``fc.evaluate`` at ``frames`` in one numpy call, for a plain linear F-curve (linear keys,
    constant extrapolation, no modifiers: what the importer makes); None for any other."""
    kp = fc.keyframe_points
    n = len(kp)
    if n == 0 or len(fc.modifiers) or fc.extrapolation != "CONSTANT":
        return None
    interp = np.empty(n, dtype=np.int32)
    kp.foreach_get("interpolation", interp)
    if n > 1 and (interp[:-1] != keyframes.LINEAR).any():
        return None
    co = np.empty(2 * n, dtype=np.float32)
    kp.foreach_get("co", co)
    x, y = co[0::2].astype(np.float64), co[1::2].astype(np.float64)
    if n > 1 and (np.diff(x) <= 0).any():
        return None
    return np.interp(frames, x, y)


def _rotation(mode: str, quat: np.ndarray, euler: np.ndarray, axis_angle: np.ndarray) -> np.ndarray:
    if mode == "QUATERNION":
        return anim_math.blender_quat_matrix(quat)
    if mode == "AXIS_ANGLE":
        return anim_math.axis_angle_matrix(axis_angle)
    return anim_math.euler_matrix(euler, mode)


class FCurvePoser:
    """World and local matrices (n, 4, 4) of the tree's nodes at ``frames``, from the F-curves
    of what plays now; None for a node they do not give (see the module docstring)."""

    def __init__(self, tree, dg, corrections: dict[object, np.ndarray], frames: np.ndarray) -> None:
        self.tree = tree
        self.dg = dg  # for still objects only: their evaluated world now holds at every frame
        self.corrections = corrections
        self.frames = [float(f) for f in frames]
        self.frame_array = np.asarray(self.frames, dtype=np.float64)
        self.n = len(self.frames)
        self._ob_world: dict[int, np.ndarray | None] = {}
        self._basis: dict[int, np.ndarray | None] = {}
        self._poses: dict[int, dict[str, np.ndarray] | None] = {}

    # --- channels ---------------------------------------------------------------------------

    def _channel(self, fcurves: dict, path: str, width: int, now) -> np.ndarray:
        """(n, width) values of one property: its F-curves where it has them, else its value now."""
        out = np.tile(np.array(now, dtype=np.float64).reshape(1, width), (self.n, 1))
        for i in range(width):
            fc = fcurves.get((path, i))
            if fc is not None:
                fast = _linear_values(fc, self.frame_array)
                out[:, i] = [fc.evaluate(f) for f in self.frames] if fast is None else fast
        return out

    def _trs(self, owner, fcurves: dict, prefix: str, keep_location: bool = True) -> np.ndarray:
        """T · R · S of one object's or pose bone's own channels at every frame."""
        def ch(name):
            return self._channel(fcurves, prefix + name, _CHANNELS[name], getattr(owner, name))
        mode = owner.rotation_mode
        rot = _rotation(mode, ch("rotation_quaternion") if mode == "QUATERNION" else None,
                        ch("rotation_euler") if mode not in ("QUATERNION", "AXIS_ANGLE") else None,
                        ch("rotation_axis_angle") if mode == "AXIS_ANGLE" else None)
        loc = ch("location") if keep_location else np.zeros((self.n, 3))
        return loc, rot, ch("scale"), mode

    # --- objects ----------------------------------------------------------------------------

    def _moves(self, ob: bpy.types.Object) -> bool:
        """Whether the object's world may differ between frames (conservatively)."""
        while ob is not None:
            ad = ob.animation_data
            if ob.constraints or (ad is not None and (ad.action is not None or len(ad.nla_tracks)
                                                      or len(ad.drivers))):
                return True
            ob = ob.parent
        return False

    def basis(self, ob: bpy.types.Object) -> np.ndarray | None:
        """The object's matrix_basis at every frame (None: not given by F-curves alone)."""
        ptr = ob.as_pointer()
        if ptr not in self._basis:
            fcurves = playing_fcurves(ob)
            if fcurves is None:
                self._basis[ptr] = None
            else:
                loc, rot, scale, mode = self._trs(ob, fcurves, "")
                def dch(name):
                    return self._channel(fcurves, name, _DELTAS[name], getattr(ob, name))
                # BKE_object_to_mat4: loc + delta, delta rotation before (left of) the rotation,
                # scale times delta scale. Axis-angle mode has no delta rotation in RNA.
                if mode == "QUATERNION":
                    rot = anim_math.blender_quat_matrix(dch("delta_rotation_quaternion")) @ rot
                elif mode != "AXIS_ANGLE":
                    rot = anim_math.euler_matrix(dch("delta_rotation_euler"), mode) @ rot
                self._basis[ptr] = anim_math.trs_columns(loc + dch("delta_location"), rot,
                                                         scale * dch("delta_scale"))
        return self._basis[ptr]

    def object_world(self, ob: bpy.types.Object) -> np.ndarray | None:
        """The object's world at every frame."""
        ptr = ob.as_pointer()
        if ptr not in self._ob_world:
            self._ob_world[ptr] = self._compute_world(ob)
        return self._ob_world[ptr]

    def _compute_world(self, ob: bpy.types.Object) -> np.ndarray | None:
        if not self._moves(ob):
            now = np.array(ob.evaluated_get(self.dg).matrix_world, dtype=np.float64)
            return np.broadcast_to(now, (self.n, 4, 4))
        if ob.constraints:
            return None  # constraints depend on their targets at each frame: frame_set
        basis = self.basis(ob)
        if basis is None:
            return None
        if ob.parent is None:
            return basis
        if ob.parent_type not in ("OBJECT", "ARMATURE"):
            return None  # bone and vertex parents move with what they hang on: frame_set
        parent = self.object_world(ob.parent)
        if parent is None:
            return None
        return parent @ np.array(ob.matrix_parent_inverse, dtype=np.float64) @ basis

    # --- bones ------------------------------------------------------------------------------

    def poses(self, arm_ob: bpy.types.Object) -> dict[str, np.ndarray] | None:
        """{bone name: PoseBone.matrix at every frame} of an armature, or None."""
        ptr = arm_ob.as_pointer()
        if ptr not in self._poses:
            self._poses[ptr] = self._compute_poses(arm_ob)
        return self._poses[ptr]

    def _compute_poses(self, arm_ob: bpy.types.Object) -> dict[str, np.ndarray] | None:
        arm = arm_ob.data
        if arm.pose_position != "POSE" or playing_fcurves(arm) != {}:
            return None  # rest position, or animated armature data (bone properties, pose_position)
        fcurves = playing_fcurves(arm_ob)
        if fcurves is None:
            return None
        bones = sorted(arm.bones, key=lambda b: len(b.parent_recursive))  # parents first
        index = {b.name: i for i, b in enumerate(bones)}
        basis = np.empty((len(bones), self.n, 4, 4))
        for i, bone in enumerate(bones):
            pb = arm_ob.pose.bones[bone.name]
            if pb.constraints or not bone.use_inherit_rotation or bone.inherit_scale != "FULL" \
                    or not bone.use_local_location:
                return None  # constraints (IK moves other bones too), other inheritance: frame_set
            prefix = f'pose.bones["{bpy.utils.escape_identifier(bone.name)}"].'
            # BKE_pchan_to_mat4: a connected bone's location channel is ignored.
            loc, rot, scale, _ = self._trs(pb, fcurves, prefix, keep_location=not bone.use_connect)
            basis[i] = anim_math.trs_columns(loc, rot, scale)
        rest = np.array([b.matrix_local for b in bones], dtype=np.float64)
        parents = [index[b.parent.name] if b.parent is not None else -1 for b in bones]
        pose = anim_math.pose_chain(rest, parents, basis)
        return {b.name: pose[i] for i, b in enumerate(bones)}

    # --- nodes ------------------------------------------------------------------------------

    def world(self, key) -> np.ndarray | None:
        """The world written for a node's frame, at every frame (as ``FramePoser.world``)."""
        if is_bone(key):
            arm_ob = self.tree.obs[key[1]]
            arm_world, poses = self.object_world(arm_ob), self.poses(arm_ob)
            if arm_world is None or poses is None:
                return None
            w = arm_world @ poses[key[2]]
            c = self.corrections.get(key)
            return w if c is None else w @ c
        if isinstance(key, tuple):
            return None  # objects shown by collection instances are not animated (not done)
        return self.object_world(self.tree.obs[key])

    def local(self, key) -> np.ndarray | None:
        """A node's frame matrix relative to its parent frame, at every frame (``FramePoser.local``)."""
        parent_key = self.tree.parent[key]
        if not is_bone(key) and not isinstance(key, tuple):
            ob = self.tree.obs[key]
            direct = parent_key is not None and not isinstance(parent_key, tuple) and \
                self.tree.obs[parent_key] is ob.parent
            if direct and ob.parent_type == "OBJECT" and not ob.constraints:
                basis = self.basis(ob)  # as hierarchy._local_matrix: no inversion
                return None if basis is None else np.array(ob.matrix_parent_inverse, dtype=np.float64) @ basis
        world = self.world(key)
        if world is None or parent_key is None:
            return world
        parent_world = self.world(parent_key)
        if parent_world is None:
            return None
        if (np.abs(anim_math.det3(parent_world[..., :3, :3])) > 1e-12).all():
            # Cross products, not LAPACK: 386 batched solves cost 0.4 s for a 64-bone rig.
            return anim_math.affine_inverse(parent_world) @ world
        try:
            return np.linalg.solve(parent_world, world)
        except np.linalg.LinAlgError:  # a zero-scaled ancestor at some frame
            return np.array([solve(p, w) for p, w in zip(parent_world, world, strict=True)])
