# SPDX-License-Identifier: GPL-3.0-or-later
"""File normals that Blender would compute anyway: said with smooth/flat faces and sharp edges.

Custom normals are stored relative to the mesh's shape: 5.0's fast "free" normals do not
turn under an Armature modifier at all, and the fan-space ones that do (the slow
``normals_split_custom_set``) still drift from what the posed shape's shading should be.
Most files' normals are simply Blender's own: flat faces (one normal per face), smooth
vertices (the angle-weighted vertex normal) or smooth with hard edges. For those
:func:`use_shading_flags` sets ``sharp_face`` and ``sharp_edge`` instead, which Blender
recomputes under any deformation, and which costs a few array passes instead of the
custom-normal path. The flags are kept only when Blender's corner normals, computed from
them, equal every file normal (within ``COS_TOLERANCE``); otherwise the mesh is left as it
was and the caller stores custom normals.
"""

from __future__ import annotations

import bpy
import numpy as np

COS_TOLERANCE = 0.99999  # 0.26°: float32 and 6-decimal text files round well below this


def _read(collection, attr: str, n: int, dtype, width: int = 1) -> np.ndarray:
    out = np.empty(n * width, dtype=dtype)
    if n:
        collection.foreach_get(attr, out)
    return out.reshape(-1, width) if width > 1 else out


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # Column by column: 3-5x faster than einsum or norm on millions of float32 rows here.
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=np.float32)
    length = np.sqrt(_dot(v, v))
    return v / np.where(length > 0, length, 1.0)[:, None]


def _agree(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return _dot(a, b) >= COS_TOLERANCE


def _flat_corners(normals: np.ndarray, face_n: np.ndarray, vertex_n: np.ndarray) -> np.ndarray:
    """Corners whose normal is their face's, and no closer to the smooth vertex normal."""
    on_face = _dot(normals, face_n)
    return (on_face >= COS_TOLERANCE) & (on_face >= _dot(normals, vertex_n) - 1e-6)


_PROBE = 4096  # faces looked at first: a smooth mesh has a non-flat face among them


def _all_faces_flat(per_vertex: np.ndarray, first: np.ndarray, face_n: np.ndarray,
                    vn: np.ndarray) -> bool:
    """True when every face's first corner is flat (``_flat_corners``); a smooth mesh fails
    on the first few faces, so those are tried before the whole gather."""
    head = first[:_PROBE]
    if not _flat_corners(per_vertex[head], face_n[:_PROBE], vn[head]).all():
        return False
    return bool(_flat_corners(per_vertex[first], face_n, vn[first]).all())


def _planar(face_n: np.ndarray) -> bool:
    """Every face normal agrees with the first (asked only where it decides something)."""
    return bool(_agree(face_n, np.broadcast_to(face_n[0], face_n.shape)).all())


def _sample_needs_custom(per_vertex: np.ndarray, on_vertex_v: np.ndarray, corner_vert: np.ndarray,
                         starts: np.ndarray, sizes: np.ndarray, face_n: np.ndarray, vn: np.ndarray) -> bool:
    """True when a sample of faces already holds a corner on neither Blender's vertex normal nor
    a flat face: the whole-mesh test below then ends the same way (custom normals), and the
    sample costs a few thousand faces instead of every corner."""
    pick = np.arange(0, len(starts), max(1, len(starts) // _PROBE))
    fs = sizes[pick]
    first = np.cumsum(fs) - fs
    local = np.repeat(np.arange(len(pick), dtype=np.int64), fs)
    cv = corner_vert[np.repeat(starts[pick], fs) + (np.arange(int(fs.sum()), dtype=np.int64) - first[local])]
    on_face = _flat_corners(per_vertex[cv], face_n[pick][local], vn[cv])
    flat = np.logical_and.reduceat(on_face, first) if len(first) else np.zeros(0, dtype=bool)
    return bool((~flat[local] & ~on_vertex_v[cv]).any())


def use_shading_flags(me: bpy.types.Mesh, corner_vert: np.ndarray, loop_start: np.ndarray,
                      corner_normals: np.ndarray | None, vertex_normals: np.ndarray | None,
                      keep_cache: bool = False) -> bool:
    """Make Blender's own normals of ``me`` equal the file's, if shading flags can; True if so.

    Give ``vertex_normals`` (V, 3) when every corner of a vertex has its vertex's normal,
    else ``corner_normals`` (C, 3). ``me`` is a new mesh with no flags and no custom normals.
    ``keep_cache``: the caller stores fan-space custom normals next (``normals_split_custom_set``),
    which reuse the face and vertex normals computed here, so the mesh is not updated.
    """
    if _try_flags(me, corner_vert, loop_start, corner_normals, vertex_normals):
        return True
    if not keep_cache:
        # Reading the vertex normals cached them; 5.3 then ignores a POINT custom_normal
        # attribute set afterwards unless the mesh is updated (which drops the cache).
        me.update()
    return False


def _try_flags(me: bpy.types.Mesh, corner_vert: np.ndarray, loop_start: np.ndarray,
               corner_normals: np.ndarray | None, vertex_normals: np.ndarray | None) -> bool:
    n_corners, n_verts, n_faces = len(corner_vert), len(me.vertices), len(loop_start)
    if not n_corners or not n_faces:
        return False
    starts = loop_start.astype(np.int64)
    face_n = _read(me.polygon_normals, "vector", n_faces, np.float32, 3)
    vn = _read(me.vertex_normals, "vector", n_verts, np.float32, 3)
    # Flat and smooth can both be within the tolerance: coplanar faces sharing vertices (then
    # the shading shows only once deformed), or a finely tessellated smooth surface. A face
    # is flat when its corners are on its face normal AND at least as close to it as to the
    # smooth vertex normal; a mesh whose every face is flat is flat-shaded. A planar mesh
    # says nothing (a cloth is smooth): smooth.
    if vertex_normals is not None:
        per_vertex = _unit(vertex_normals)
        on_vertex_v = _agree(per_vertex, vn)
        if on_vertex_v.all():
            all_smooth = True
        else:
            used = np.zeros(n_verts, dtype=bool)
            used[corner_vert] = True
            all_smooth = bool(on_vertex_v[used].all())
        if all_smooth and not (_all_faces_flat(per_vertex, corner_vert[starts], face_n, vn)
                               and not _planar(face_n)):
            return True  # all smooth, no sharp edge: Blender's default, no flags at all
        sizes = np.diff(np.append(starts, n_corners))
        if _sample_needs_custom(per_vertex, on_vertex_v, corner_vert, starts, sizes, face_n, vn):
            return False
        target = per_vertex[corner_vert]
        on_vertex = on_vertex_v[corner_vert]
    else:
        target = _unit(corner_normals)
        on_vertex = _agree(target, vn[corner_vert])
        sizes = np.diff(np.append(starts, n_corners))
    face_of = np.repeat(np.arange(n_faces, dtype=np.int64), sizes)
    on_face = _flat_corners(target, face_n[face_of], vn[corner_vert])
    flat = np.logical_and.reduceat(on_face, starts)
    if flat.all() and not _planar(face_n):
        pass
    elif on_vertex.all():
        return True  # all smooth, no sharp edge: Blender's default, no flags at all
    elif vertex_normals is not None and not (flat[face_of] | on_vertex).all():
        # One normal per vertex that is neither its face's nor Blender's vertex normal:
        # no sharp edge gives it (fans would only split it). Custom normals.
        return False

    # A smooth corner's normal is the fan's: where two faces meet at an edge with different
    # normals at one of its ends, the edge is sharp.
    corner_edge = _read(me.attributes[".corner_edge"].data, "value", n_corners, np.int32).astype(np.int64)
    prev = np.arange(n_corners, dtype=np.int64) - 1
    prev[starts] = starts + sizes - 1
    corners = np.concatenate([np.arange(n_corners, dtype=np.int64), np.arange(n_corners, dtype=np.int64)])
    edges = np.concatenate([corner_edge, corner_edge[prev]])
    key = edges * max(n_verts, 1) + corner_vert.astype(np.int64)[corners]
    order = np.argsort(key, kind="stable")
    ks, cs = key[order], corners[order]
    # Neighbours in that order with one key: two corners at one end of one edge. Their normals
    # are compared only there, and only where both faces are smooth (a flat face is a fan of
    # its own and needs no sharp edge): the gathers of the normals are the cost of this test.
    pair = np.flatnonzero(ks[1:] == ks[:-1])
    smooth_corner = ~flat[face_of]
    pair = pair[smooth_corner[cs[pair]] & smooth_corner[cs[pair + 1]]]
    split = pair[~_agree(target[cs[pair + 1]], target[cs[pair]])]
    n_edges = len(me.edges)
    sharp = np.zeros(n_edges, dtype=bool)
    sharp[edges[order[split + 1]]] = True

    if not flat.any() and not sharp.any():
        return False  # no flags, and not all smooth (checked above): Blender's normals differ
    _set_flags(me, flat, sharp)
    if _agree(_read(me.corner_normals, "vector", n_corners, np.float32, 3), target).all():
        return True
    for name in ("sharp_face", "sharp_edge"):
        if name in me.attributes:
            me.attributes.remove(me.attributes[name])
    me.update()  # no cached normals from the flags just removed
    return False


def _set_flags(me: bpy.types.Mesh, flat: np.ndarray, sharp: np.ndarray) -> None:
    if flat.any():
        me.attributes.new("sharp_face", "BOOLEAN", "FACE").data.foreach_set("value", flat)
    if sharp.any():
        me.attributes.new("sharp_edge", "BOOLEAN", "EDGE").data.foreach_set("value", sharp)
    me.update()
