# SPDX-License-Identifier: GPL-3.0-or-later
"""Decide which frames become bones, and of which armature (bpy-free).

Rules:
- Frames named by any mesh's SkinWeights are bones. So are their ancestors up to the
  first common frame of the skeleton, and every frame on those paths, and the animated
  frames above that root below a frame that holds one of its skinned meshes. Other frames
  (including the skinned mesh's own frame, unless it lies on such a path) stay objects.
- Meshes that share a bone name belong to the same skeleton; skeletons whose bone sets
  overlap, or whose root hangs below another skeleton's bone, are merged (with the frames
  between them), so each connected skeleton gives exactly one armature.
- SkinWeights naming a frame that does not exist: the bone is reported in
  ``SkeletonPlan.missing`` (the importer warns and still creates the vertex group, so
  the weights survive, e.g. anim_test.x names 4 bones of which 2 exist).
- When several frames share a name, SkinWeights refer to the first one in file order
  (depth first), as the D3DX frame search does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..xfile_core.model import Frame, Mesh, Scene


@dataclass
class SkeletonPlan:
    """One armature: its bones in parent-before-child order and the meshes it deforms."""

    bones: list[Frame] = field(default_factory=list)
    parents: list[int] = field(default_factory=list)  # index into ``bones``, -1 for a root
    root_parent: Frame | None = None  # the non-bone frame above the root bone, if any
    meshes: list[Mesh] = field(default_factory=list)
    named: set[str] = field(default_factory=set)  # bone names SkinWeights refer to
    missing: list[str] = field(default_factory=list)  # names SkinWeights use with no frame

    @property
    def name(self) -> str:
        """A name for the armature: its root bone's name."""
        return (self.bones[0].name if self.bones and self.bones[0].name else None) or "Armature"


def _frame_tables(scene: Scene) -> tuple[dict[str, Frame], dict[int, Frame | None], list[Frame]]:
    by_name: dict[str, Frame] = {}
    parent: dict[int, Frame | None] = {}
    order: list[Frame] = []
    for frame, par in scene.all_frames():
        parent[id(frame)] = par
        order.append(frame)
        if frame.name is not None:
            by_name.setdefault(frame.name, frame)
    return by_name, parent, order


def _ancestry(frame: Frame, parent: dict[int, Frame | None]) -> list[Frame]:
    """The frame and its ancestors, root last."""
    chain = [frame]
    while (p := parent[id(chain[-1])]) is not None:
        chain.append(p)
    return chain


def _bone_set(named: list[Frame], parent: dict[int, Frame | None]) -> tuple[set[int], Frame | None]:
    """Ids of the named frames plus every frame up to their first common ancestor."""
    chains = [_ancestry(f, parent) for f in named]
    # The first common frame: the deepest frame present in every ancestry.
    common = set(map(id, chains[0]))
    for ch in chains[1:]:
        common &= set(map(id, ch))
    lca = next((f for f in chains[0] if id(f) in common), None)
    ids: set[int] = set()
    for ch in chains:
        for f in ch:
            ids.add(id(f))
            if f is lca:
                break
    return ids, lca


def _hangs_below(plan: SkeletonPlan, other_ids: set[int], parent: dict[int, Frame | None]) -> bool:
    """True when an ancestor of ``plan``'s root frame is a bone of the other plan."""
    if not plan.bones:
        return False
    return any(id(f) in other_ids for f in _ancestry(plan.bones[0], parent)[1:])


def plan_skeletons(scene: Scene) -> list[SkeletonPlan]:
    """Group the skinned meshes into skeletons and list each skeleton's bones."""
    by_name, parent, order = _frame_tables(scene)
    meshes = [m for m in scene.all_meshes() if m.skin_weights]
    if not meshes:
        return []

    # Union meshes that name a common bone; then merge groups whose bone sets overlap.
    groups: list[tuple[list[Mesh], set[str]]] = []
    for mesh in meshes:
        names = {sw.bone for sw in mesh.skin_weights}
        groups.append(([mesh], names))
    merged = True
    while merged:
        merged = False
        for i in range(len(groups)):
            for j in range(i + 1, len(groups)):
                if groups[i][1] & groups[j][1]:
                    groups[i] = (groups[i][0] + groups[j][0], groups[i][1] | groups[j][1])
                    del groups[j]
                    merged = True
                    break
            if merged:
                break

    plans: list[SkeletonPlan] = []
    for group_meshes, names in groups:
        found = [by_name[n] for n in sorted(names) if n in by_name]
        missing = sorted(n for n in names if n not in by_name)
        plan = SkeletonPlan(meshes=group_meshes, named=set(names), missing=missing)
        if found:
            ids, _ = _bone_set(found, parent)
            plan_ids = ids
            plan.bones = [f for f in order if id(f) in plan_ids]  # file order: parents first
            plans.append(plan)
        else:
            plans.append(plan)  # no bone exists: vertex groups only

    # Groups whose bone sets overlap, or where one skeleton hangs below a bone of another
    # (kW Xport's head skeleton below the torso's spine), are one connected skeleton.
    merged = True
    while merged:
        merged = False
        for i in range(len(plans)):
            for j in range(i + 1, len(plans)):
                a, b = plans[i], plans[j]
                ia, ib = set(map(id, a.bones)), set(map(id, b.bones))
                if ia & ib or _hangs_below(a, ib, parent) or _hangs_below(b, ia, parent):
                    named_frames = [f for f in a.bones + b.bones if f.name in (a.named | b.named)]
                    ids, _ = _bone_set(named_frames, parent)
                    a.bones = [f for f in order if id(f) in ids]
                    a.meshes += b.meshes
                    a.named |= b.named
                    a.missing = sorted(set(a.missing) | set(b.missing))
                    del plans[j]
                    merged = True
                    break
            if merged:
                break

    animated = {a.target for s in scene.animation_sets for a in s.animations if a.target and a.keys}
    for plan in plans:
        if plan.bones and animated:
            _reach_animated_ancestors(plan, parent, order, animated)
    for plan in plans:
        index = {id(f): k for k, f in enumerate(plan.bones)}
        plan.parents = [index.get(id(parent[id(f)]), -1) if parent[id(f)] is not None else -1
                        for f in plan.bones]
        if plan.bones:
            plan.root_parent = parent[id(plan.bones[0])]
    return plans


def _reach_animated_ancestors(plan: SkeletonPlan, parent: dict[int, Frame | None], order: list[Frame],
                              animated: set[str]) -> None:
    """Make the animated frames between a skinned mesh's frame and the skeleton's root below it
    bones too. Every .x reader moves skinned vertices by the bones' world matrices, which
    include those frames' motion. A skinned mesh is parented to its armature, so frames above
    both move it with the armature; but a mesh whose own frame is above the skeleton cannot be
    the armature's child, and the armature object's motion, which Blender's Armature modifier
    ignores, would not reach it."""
    mesh_frames = {id(f) for f in order if any(m is pm for m in f.meshes for pm in plan.meshes)}
    above_meshes: set[int] = set()  # the mesh frames and their ancestors
    for frame in order:
        if id(frame) in mesh_frames:
            above_meshes.update(map(id, _ancestry(frame, parent)))
    ids = {id(f) for f in plan.bones}
    root = plan.bones[0]
    while ((up := parent[id(root)]) is not None and up.name in animated and id(up) not in above_meshes
           and any(id(f) in mesh_frames for f in _ancestry(up, parent)[1:])):
        ids.add(id(up))
        root = up
    if root is not plan.bones[0]:
        plan.bones = [f for f in order if id(f) in ids]


def bone_frame_ids(plans: list[SkeletonPlan]) -> set[int]:
    """``id(frame)`` of every frame that becomes a bone (the hierarchy pass skips them)."""
    return {id(f) for plan in plans for f in plan.bones}


# --- bind-pose geometry (armature space, column vectors) ----------------------------------


def orthonormalize(m: np.ndarray) -> np.ndarray:
    """The rigid part of a 4x4 column-vector matrix: its axes without scale (Gram-Schmidt, x first)."""
    out = np.eye(4)
    x = m[:3, 0] / np.linalg.norm(m[:3, 0])
    y = m[:3, 1] - np.dot(m[:3, 1], x) * x
    y /= np.linalg.norm(y)
    out[:3, 0], out[:3, 1], out[:3, 2] = x, y, np.cross(x, y)  # a mirrored bind becomes a rotation
    out[:3, 3] = m[:3, 3]
    return out


def align_y(rest: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``rest`` turned by the smallest rotation that points its Y axis at ``target``."""
    y = rest[:3, 1] / np.linalg.norm(rest[:3, 1])
    d = target - rest[:3, 3]
    d = d / np.linalg.norm(d)
    axis = np.cross(y, d)
    s = np.linalg.norm(axis)
    c = float(np.dot(y, d))
    if s < 1e-12:
        if c > 0:
            return rest
        # Opposite: turn half a turn around the bone's own X axis.
        rot = -np.eye(3)
        x = rest[:3, 0] / np.linalg.norm(rest[:3, 0])
        rot = 2.0 * np.outer(x, x) - np.eye(3)
    else:
        k = axis / s
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        rot = np.eye(3) + s * kx + (1 - c) * (kx @ kx)
    out = rest.copy()
    out[:3, :3] = rot @ rest[:3, :3]
    return out


def _popcount(x: np.ndarray) -> np.ndarray:
    """Set bits of every uint64 (the SWAR bit count, a few array passes)."""
    x = x - ((x >> np.uint64(1)) & np.uint64(0x5555555555555555))
    x = (x & np.uint64(0x3333333333333333)) + ((x >> np.uint64(2)) & np.uint64(0x3333333333333333))
    x = (x + (x >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return ((x * np.uint64(0x0101010101010101)) >> np.uint64(56)).astype(np.int64)


def _bones_per_vertex(mesh: Mesh, n_vertices: int) -> np.ndarray:
    """How many SkinWeights list each vertex; a vertex listed twice by one counts once."""
    lists = []
    for sw in mesh.skin_weights:
        idx = np.asarray(sw.indices, dtype=np.int64).ravel()
        lists.append(idx[(idx >= 0) & (idx < n_vertices)])
    if all(len(i) < 2 or bool((i[1:] > i[:-1]).all()) for i in lists):
        # Every list strictly increasing (the usual case): no repeats, one count of them all.
        return np.bincount(np.concatenate([*lists, np.zeros(0, np.int64)]), minlength=n_vertices)
    per_vertex = np.zeros(n_vertices, dtype=np.int64)
    touched = np.zeros(n_vertices, dtype=bool)
    for idx in lists:
        touched[:] = False
        touched[idx] = True
        per_vertex += touched
    return per_vertex


def skin_header_warnings(mesh: Mesh, n_vertices: int, label: str) -> list[str]:
    """Compare XSkinMeshHeader with what the SkinWeights really hold."""
    header = mesh.skin_header
    if header is None:
        return []
    out = []
    if header.n_bones != len(mesh.skin_weights):
        out.append(f"{label}: XSkinMeshHeader says {header.n_bones} bones, "
                   f"the mesh has {len(mesh.skin_weights)} SkinWeights")
    if not n_vertices or not mesh.skin_weights:
        return out
    faces = mesh.faces
    per_vertex = _bones_per_vertex(mesh, n_vertices)
    worst_vertex = int(per_vertex.max())
    # No face can touch more bones than its corners carry: skip the exact count when that is enough.
    need_faces = len(faces) and len(faces.indices) and \
        int(faces.sizes.max()) * worst_vertex > header.max_weights_per_face
    if need_faces:
        corners = np.asarray(faces.indices, dtype=np.int64)
        ok = (corners >= 0) & (corners < n_vertices)
        starts = faces.starts
    per_face = np.zeros(len(faces), dtype=np.int64)
    # Bones as bits, 64 at a time: a face's bones are the OR of its corners' bits.
    for first in range(0, len(mesh.skin_weights) if need_faces else 0, 64):
        bits = np.zeros(n_vertices, dtype=np.uint64)
        for b, sw in enumerate(mesh.skin_weights[first:first + 64]):
            idx = np.asarray(sw.indices, dtype=np.int64)
            idx = idx[(idx >= 0) & (idx < n_vertices)]
            bits[idx] |= np.uint64(1) << np.uint64(b)
        corner_bits = np.where(ok, bits[np.where(ok, corners, 0)], np.uint64(0))
        nonempty = faces.sizes > 0
        face_bits = np.zeros(len(faces), dtype=np.uint64)
        face_bits[nonempty] = np.bitwise_or.reduceat(corner_bits, starts[nonempty])
        per_face += _popcount(face_bits)
    if worst_vertex > header.max_weights_per_vertex:
        out.append(f"{label}: XSkinMeshHeader allows {header.max_weights_per_vertex} weights per "
                   f"vertex, a vertex has {worst_vertex}")
    worst_face = int(per_face.max()) if len(per_face) else 0
    if worst_face > header.max_weights_per_face:
        out.append(f"{label}: XSkinMeshHeader allows {header.max_weights_per_face} bones per "
                   f"face, a face has {worst_face}")
    return out


def bone_rests(raws: list[np.ndarray], parents: list[int],
                child_axes: bool) -> tuple[list[np.ndarray], list[float]]:
    """Orthonormal rest matrices (CHILD: turned towards a single child) and bone lengths."""
    heads = np.array([r[:3, 3] for r in raws])
    size = float(np.linalg.norm(heads.max(axis=0) - heads.min(axis=0))) if len(heads) > 1 else 0.0
    if size <= 0:
        size = 1.0
    default_len = 0.05 * size
    children: dict[int, list[int]] = {}
    for i, p in enumerate(parents):
        children.setdefault(p, []).append(i)
    rests, lengths = [], []
    for i, raw in enumerate(raws):
        rest = orthonormalize(raw)
        kids = children.get(i, [])
        length = default_len
        if len(kids) == 1:
            d = float(np.linalg.norm(heads[kids[0]] - heads[i]))
            if d > 1e-4 * size:
                length = d
                if child_axes:
                    rest = align_y(rest, heads[kids[0]])
        rests.append(rest)
        lengths.append(length)
    return rests, lengths
