# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender mesh -> model Mesh, with numpy only on the bulk data.

Two steps, so the splitting can be reasoned about without bpy:

1. :func:`read_arrays` pulls flat arrays out of a ``bpy.types.Mesh`` with
   ``foreach_get`` (generic attributes where they exist: they are 10-30x faster than
   ``uv_layers[i].data`` or ``loops``).
2. :func:`gather_mesh` turns them into a file mesh. `.x` keeps one normal, UV and colour
   per vertex, so a vertex is split only where its corners disagree. Every corner's
   normal (within 1e-5), UVs and corner colour (bit for bit) are compared with those of
   one representative corner of its vertex; only the corners that differ go through
   ``np.unique`` on their (vertex, quantized normal, UV bits, colour bits) keys, which
   keeps the usual smooth, seam-light mesh at a few array passes. When Blender keeps the
   normals per vertex (``normals_domain == 'POINT'``) they cannot split anything and are
   not even read per corner. The original vertices keep their indices 0..V-1 and split
   copies are appended, so VertexDuplicationIndices is ``[0..V-1, original of each copy]``
   (written only when something was split).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..common import axes
from ..xfile_core.model import (
    DeclData,
    FaceList,
    Mesh,
    MeshNormals,
    VertexColors,
    VertexDuplicationIndices,
    VertexElement,
)

# D3DDECLTYPE_FLOAT2, D3DDECLUSAGE_TEXCOORD (docs/format.md#decldata-and-fvfdata).
_DECL_FLOAT2 = 1
_DECL_FLOAT_N = {1: 0, 2: 1, 3: 2, 4: 3}  # D3DDECLTYPE_FLOAT1..FLOAT4
_USAGE_TEXCOORD = 5
_USAGE_COLOR = 10  # D3DDECLUSAGE_COLOR: colour sets beyond the first go to DeclData as FLOAT4
# Corner normals closer than this per component are one normal: custom normals carry float noise.
_NORMAL_STEP = 1e-5


@dataclass
class CornerArrays:
    """What one Blender mesh holds, as flat numpy arrays in Blender space."""

    positions: np.ndarray  # (V, 3) float32
    corner_vert: np.ndarray  # (C,) int32: vertex of every Blender corner
    face_sizes: np.ndarray  # (F,) int64: corners of every output face
    face_corners: np.ndarray  # (sum sizes,) int64: Blender corner of every output face corner
    face_source: np.ndarray  # (F,) int64: Blender polygon of every output face
    normals: np.ndarray | None = None  # (C, 3) float32 corner normals
    vertex_normals: np.ndarray | None = None  # (V, 3) float32, for vertices no face uses
    uv_layers: list[tuple[str, np.ndarray]] = field(default_factory=list)  # (C, 2) float32, v up
    colors: np.ndarray | None = None  # (V or C, 4) float32 linear
    colors_per_corner: bool = False
    material_index: np.ndarray | None = None  # (P,) int32 per Blender polygon
    corners_in_order: bool = False  # face_corners is 0..C-1: the output faces are the polygons
    normals_per_vertex: bool = False  # the normals are vertex_normals (normals_domain POINT)
    point_texcoords: list[tuple[int, np.ndarray]] = field(default_factory=list)  # (set, (V, k))
    # Colour attributes after the render one: (name, (V or C, 4) float32 linear, per corner).
    extra_colors: list[tuple[str, np.ndarray, bool]] = field(default_factory=list)
    repaired_normals: int = 0  # normals Blender gave as NaN or infinity, replaced (see below)


def _get(collection, attr: str, n: int, dtype, width: int = 1) -> np.ndarray:
    out = np.empty(n * width, dtype=dtype)
    if n:
        collection.foreach_get(attr, out)
    return out.reshape(-1, width) if width > 1 else out


def _repair_normals(me, arrays: CornerArrays, corner_vert: np.ndarray) -> int:
    """Replace normals that are not finite numbers by their faces' normals; return how many.

    .x readers cannot read NaN, and the writer refuses it. bpy 4.4.0 was seen, once in a long
    test session, to hand back NaN normals for a mesh whose normals are finite in a fresh one.
    """
    bad_corner = (~np.isfinite(arrays.normals).all(axis=1) if arrays.normals is not None
                  else np.zeros(0, dtype=bool))
    bad_vertex = ~np.isfinite(arrays.vertex_normals).all(axis=1)
    if not bad_corner.any() and not bad_vertex.any():
        return 0
    n_polys = len(me.polygons)
    face_normals = _get(me.polygons, "normal", n_polys, np.float32, 3)
    sizes = _get(me.polygons, "loop_total", n_polys, np.int32)
    corner_face_normal = np.repeat(np.nan_to_num(face_normals), sizes, axis=0)
    if bad_corner.any():
        arrays.normals[bad_corner] = corner_face_normal[bad_corner]
    if bad_vertex.any():
        summed = np.zeros_like(arrays.vertex_normals)
        np.add.at(summed, corner_vert, corner_face_normal)
        length = np.linalg.norm(summed, axis=1, keepdims=True)
        unit = np.where(length > 0, summed / np.where(length > 0, length, 1), np.array([0, 0, 1], np.float32))
        arrays.vertex_normals[bad_vertex] = unit[bad_vertex]
    return int(bad_corner.sum() + bad_vertex.sum())


def _uv_layer_order(me) -> list:
    layers = list(me.uv_layers)
    active = next((uv for uv in layers if uv.active_render), None)
    if active is not None:
        layers.remove(active)
        layers.insert(0, active)  # the render UV map becomes MeshTextureCoords, the one engines use
    return layers


def read_arrays(me, triangulate: bool, normals: bool, uvs: bool, colors: bool) -> CornerArrays:
    """Flat arrays of ``me``; ``triangulate`` uses Blender's own loop triangles."""
    n_verts, n_corners, n_polys = len(me.vertices), len(me.loops), len(me.polygons)
    attrs = me.attributes
    # A mesh in edit mode lists only its BMesh layers in `attributes` (no "position"):
    # the slower classic accessors read the same data there.
    pos_attr, cv_attr = attrs.get("position"), attrs.get(".corner_vert")
    positions = (_get(pos_attr.data, "vector", n_verts, np.float32, 3) if pos_attr is not None
                 else _get(me.vertices, "co", n_verts, np.float32, 3))
    corner_vert = (_get(cv_attr.data, "value", n_corners, np.int32) if cv_attr is not None
                   else _get(me.loops, "vertex_index", n_corners, np.int32))
    if triangulate:
        me.calc_loop_triangles()
        n_tris = len(me.loop_triangles)
        face_corners = _get(me.loop_triangles, "loops", n_tris * 3, np.int32).astype(np.int64)
        face_source = _get(me.loop_triangles, "polygon_index", n_tris, np.int32).astype(np.int64)
        face_sizes = np.full(n_tris, 3, dtype=np.int64)
    else:
        # Blender stores a polygon's corners contiguously, in order (face offsets), so the
        # corners of the output faces are simply 0..C-1.
        face_sizes = _get(me.polygons, "loop_total", n_polys, np.int32).astype(np.int64)
        face_corners = np.arange(n_corners, dtype=np.int64)
        face_source = np.arange(n_polys, dtype=np.int64)
    arrays = CornerArrays(positions, corner_vert, face_sizes, face_corners, face_source,
                          corners_in_order=not triangulate)
    if normals and n_corners:
        arrays.vertex_normals = _get(me.vertex_normals, "vector", n_verts, np.float32, 3)
        # normals_domain POINT: every corner has its vertex's normal (smooth, no sharp edges, no
        # custom normals), so normals split nothing and the corner array is not needed at all.
        arrays.normals_per_vertex = me.normals_domain == "POINT"
        if not arrays.normals_per_vertex:
            arrays.normals = _get(me.corner_normals, "vector", n_corners, np.float32, 3)
        arrays.repaired_normals = _repair_normals(me, arrays, corner_vert)
    if uvs:
        for layer in _uv_layer_order(me):
            attr = attrs.get(layer.name)
            if attr is not None and attr.data_type == "FLOAT2" and attr.domain == "CORNER":
                uv = _get(attr.data, "vector", n_corners, np.float32, 2)
            else:
                uv = _get(layer.data, "uv", n_corners, np.float32, 2)
            arrays.uv_layers.append((layer.name, uv))
    if colors and len(me.color_attributes):
        ca = me.color_attributes
        idx = ca.render_color_index if 0 <= ca.render_color_index < len(ca) else 0
        col = ca[idx]
        n = n_corners if col.domain == "CORNER" else n_verts
        # "color" is linear, as the importer stores the file's values.
        arrays.colors = _get(col.data, "color", n, np.float32, 4)
        arrays.colors_per_corner = col.domain == "CORNER"
        for k, other in enumerate(ca):
            if k == idx or _TEXCOORD_NAME.match(other.name) or other.domain not in ("POINT", "CORNER"):
                continue  # TEXCOORD<n> colour attributes are texture sets (below)
            n = n_corners if other.domain == "CORNER" else n_verts
            arrays.extra_colors.append((other.name, _get(other.data, "color", n, np.float32, 4),
                                        other.domain == "CORNER"))
    if uvs:
        arrays.point_texcoords = _point_texcoords(me, n_verts)
    mat = attrs.get("material_index")
    if mat is not None and mat.domain == "FACE" and n_polys:
        arrays.material_index = _get(mat.data, "value", n_polys, np.int32)
    elif pos_attr is None and n_polys:
        arrays.material_index = _get(me.polygons, "material_index", n_polys, np.int32)
    return arrays


def loose_edge_count(me) -> int:
    """Edges that no face uses (wires): the file's meshes hold only faces."""
    n_edges, n_corners = len(me.edges), len(me.loops)
    if n_edges == 0:
        return 0
    attr = me.attributes.get(".corner_edge")
    corner_edge = (_get(attr.data, "value", n_corners, np.int32) if attr is not None
                   else _get(me.loops, "edge_index", n_corners, np.int32))
    return int(n_edges - np.count_nonzero(np.bincount(corner_edge, minlength=n_edges)))


# Per-vertex texture-coordinate sets of 1, 3 or 4 floats (cube maps), as the importer keeps
# them: point attributes named TEXCOORD<n>. Written back as DeclData elements of usage index n.
_TEXCOORD_NAME = re.compile(r"TEXCOORD(\d+)\Z")
_POINT_SET_WIDTH = {"FLOAT": ("value", 1), "FLOAT_VECTOR": ("vector", 3), "FLOAT_COLOR": ("color", 4)}


def _point_texcoords(me, n_verts: int) -> list[tuple[int, np.ndarray]]:
    out = []
    for attr in me.attributes:
        m = _TEXCOORD_NAME.match(attr.name)
        spec = _POINT_SET_WIDTH.get(attr.data_type)
        if m is None or spec is None or attr.domain != "POINT" or attr.name in me.uv_layers:
            continue
        # (V, k) for every k: _get gives a flat array for one float per vertex.
        values = _get(attr.data, spec[0], n_verts, np.float32, spec[1])
        out.append((int(m.group(1)), values.reshape(n_verts, -1)))
    return out


def reversed_corner_order(sizes: np.ndarray) -> np.ndarray:
    """Permutation that reverses the corners of every polygon in a flat corner array."""
    sizes = np.asarray(sizes, dtype=np.int64)
    if len(sizes) and (sizes == 3).all():  # the common all-triangle case, without the ragged maths
        return np.arange(3 * len(sizes), dtype=np.int64).reshape(-1, 3)[:, ::-1].ravel()
    starts = np.zeros(len(sizes), dtype=np.int64)
    if len(sizes) > 1:
        np.cumsum(sizes[:-1], out=starts[1:])
    fid = np.repeat(np.arange(len(sizes), dtype=np.int64), sizes)
    pos = np.arange(int(sizes.sum()), dtype=np.int64) - starts[fid]
    return starts[fid] + (sizes[fid] - 1 - pos)


def _corner_columns(a: CornerArrays) -> list[np.ndarray]:
    """The per-corner attributes that must agree for two corners to share a file vertex."""
    cols = []
    if a.normals is not None:
        cols.append(a.normals)
    cols.extend(uv for _, uv in a.uv_layers)
    if a.colors is not None and a.colors_per_corner:
        cols.append(a.colors)
    cols.extend(c for _, c, per_corner in a.extra_colors if per_corner)
    return cols


def _differs_from(col: np.ndarray, repc: np.ndarray, tolerance: float) -> np.ndarray:
    """Corners whose value differs from their vertex's representative corner."""
    col = np.ascontiguousarray(col, dtype=np.float32)
    # Whole rows compared as raw bytes: one comparison per corner, and np.take gathers
    # faster than fancy indexing.
    rows = col.view(np.dtype((np.void, col.itemsize * col.shape[1]))).ravel()
    diff = rows != np.take(rows, repc)
    if tolerance > 0 and diff.any():
        # Smooth normals are bit-identical; the tolerance only looks at the few that are not.
        idx = np.flatnonzero(diff)
        diff[idx] = np.abs(col[idx] - col[repc[idx]]).max(axis=1) > tolerance
    return diff


def _subset_keys(a: CornerArrays, corners: np.ndarray) -> np.ndarray:
    """(n, k) int32 keys of some corners: vertex, quantized normal, UV and colour bits."""
    keys = [a.corner_vert[corners].astype(np.int32).reshape(-1, 1)]
    if a.normals is not None:
        keys.append(np.round(a.normals[corners] / _NORMAL_STEP).astype(np.int32))
    for _, uv in a.uv_layers:
        keys.append(np.ascontiguousarray(uv[corners], dtype=np.float32).view(np.int32))
    if a.colors is not None and a.colors_per_corner:
        keys.append(np.ascontiguousarray(a.colors[corners], dtype=np.float32).view(np.int32))
    for _, c, per_corner in a.extra_colors:
        if per_corner:
            keys.append(np.ascontiguousarray(c[corners], dtype=np.float32).view(np.int32))
    return np.ascontiguousarray(np.hstack(keys))


def split_vertices(a: CornerArrays) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(file vertex of every Blender corner, original vertex of every file vertex,
    source corner of every file vertex or -1 for a vertex no face uses)."""
    n_verts = len(a.positions)
    n_corners = len(a.corner_vert)
    # int32 indices while they fit: half the memory traffic of int64 on million-corner meshes.
    itype = np.int32 if n_verts + n_corners < 2**31 else np.int64
    cv = a.corner_vert.astype(itype, copy=False)
    origin = np.arange(n_verts, dtype=itype)
    # Any corner of a vertex can represent it: whichever write wins for a repeated index.
    rep = np.full(n_verts, -1, dtype=itype)
    rep[cv] = np.arange(n_corners, dtype=itype)
    cols = _corner_columns(a)
    if n_corners == 0 or not cols:
        return cv, origin, rep
    repc = np.take(rep, cv)
    differs = np.zeros(n_corners, dtype=bool)
    for k, col in enumerate(cols):
        differs |= _differs_from(col, repc, _NORMAL_STEP if k == 0 and a.normals is not None else 0.0)
    if not differs.any():
        return cv, origin, rep
    diff_idx = np.flatnonzero(differs)
    sub = _subset_keys(a, diff_idx)
    rows = sub.view(np.dtype((np.void, sub.dtype.itemsize * sub.shape[1]))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    # np.unique orders by bytes; renumber the copies by first use so the file reads in order.
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    corner_file_vertex = cv.copy()
    corner_file_vertex[diff_idx] = n_verts + rank[inverse.reshape(-1)].astype(itype)
    extra_src = diff_idx[first[order]]
    return (corner_file_vertex, np.concatenate([origin, cv[extra_src]]),
            np.concatenate([rep, extra_src.astype(itype)]))


def gather_mesh(a: CornerArrays, name: str, points: np.ndarray, flip: bool) -> Mesh:
    """The file mesh of ``a``: ``points`` is the 3x3 Blender->file matrix for positions
    (a uniform scale times a rotation or mirror); ``flip`` reverses the winding."""
    corner_fv, origin, source = split_vertices(a)
    used = source >= 0
    all_used = bool(used.all())
    src = source if all_used else np.where(used, source, 0)

    # float32 all through: Blender's data is float32, so float64 would add bytes, not precision.
    pts = np.asarray(points, dtype=np.float32)
    split = len(origin) > len(a.positions)
    positions = axes.apply_linear(np.take(a.positions, origin, axis=0) if split else a.positions, pts)
    faces = FaceList(a.face_sizes, _face_indices(a, corner_fv, flip))
    mesh = Mesh(name=name, positions=positions, faces=faces)

    if a.normals_per_vertex:
        n = np.take(a.vertex_normals, origin, axis=0) if split else a.vertex_normals
    elif a.normals is not None:
        n = np.take(a.normals, src, axis=0) if len(a.normals) else np.zeros((len(origin), 3), np.float32)
        if a.vertex_normals is not None and not all_used:
            n[~used] = a.vertex_normals[origin[~used]]
    else:
        n = None
    if n is not None:
        # `points` is a uniform scale times a rotation/mirror: without the scale it is its own
        # inverse transpose, so unit normals stay unit.
        p64 = np.asarray(points, dtype=np.float64)
        rot = p64 / np.cbrt(abs(np.linalg.det(p64)))
        n = axes.apply_linear(n, rot.astype(np.float32))
        # The normal face list is the position face list: one normal per file vertex.
        mesh.normals = MeshNormals(n, faces)

    uv_sets = []
    for _, uv in a.uv_layers:
        u = np.take(uv, src, axis=0) if len(uv) else np.zeros((len(origin), 2), np.float32)
        if not all_used:
            u[~used] = 0.0
        u[:, 1] = 1.0 - u[:, 1]  # Blender's v grows upwards, the file's downwards
        uv_sets.append(u)
    main = main_uv_set([name for name, _ in a.uv_layers])
    if main is not None:
        mesh.uvs = uv_sets[main]
    extra = [(name, u) for k, ((name, _), u) in enumerate(zip(a.uv_layers, uv_sets, strict=True))
             if k != main]
    points = [(i, np.take(v, origin, axis=0)) for i, v in a.point_texcoords]
    colors = [(name, _per_file_vertex(c, per_corner, src, origin, used, all_used))
              for name, c, per_corner in a.extra_colors]
    if extra or points or colors:
        mesh.decl_data = _decl_texcoords(extra, points, colors)

    if a.colors is not None:
        col = _per_file_vertex(a.colors, a.colors_per_corner, src, origin, used, all_used)
        mesh.vertex_colors = VertexColors(np.arange(len(col), dtype=np.int64), np.clip(col, 0.0, 1.0))

    if split:
        mesh.duplication_indices = VertexDuplicationIndices(len(a.positions), origin.copy())
    return mesh


def _per_file_vertex(values: np.ndarray, per_corner: bool, src: np.ndarray, origin: np.ndarray,
                     used: np.ndarray, all_used: bool) -> np.ndarray:
    """A corner or point colour array as one row per file vertex (white where no face uses it)."""
    if not per_corner:
        return np.take(values, origin, axis=0)
    col = np.take(values, src, axis=0)
    if not all_used:
        col[~used] = 1.0
    return col


def _face_indices(a: CornerArrays, corner_fv: np.ndarray, flip: bool) -> np.ndarray:
    """File vertex of every face corner, in file winding (cheap paths for the common layouts)."""
    if a.corners_in_order:  # face corners are the polygons' own, 0..C-1 (not triangulated)
        if not flip:
            return corner_fv
        if (a.face_sizes == 3).all():
            return corner_fv.reshape(-1, 3)[:, ::-1].ravel()
        return corner_fv[reversed_corner_order(a.face_sizes)]
    face_corners = a.face_corners
    if flip and len(a.face_sizes):
        face_corners = face_corners[reversed_corner_order(a.face_sizes)]
    return np.take(corner_fv, face_corners)


def face_materials(a: CornerArrays, n_materials: int) -> np.ndarray:
    """Material slot of every output face, clamped into the mesh's slots as Blender draws them."""
    n_faces = len(a.face_sizes)
    if a.material_index is None or n_faces == 0:
        return np.zeros(n_faces, dtype=np.int64)
    idx = a.material_index.astype(np.int64)[a.face_source]
    return np.clip(idx, 0, max(n_materials - 1, 0))


def main_uv_set(names: list[str]) -> int | None:
    """Which UV map (names render map first) is written as MeshTextureCoords, or None.

    Maps named ``TEXCOORD<n>`` are the DeclData/FVFData sets the importer made: they go back
    to DeclData with usage index n, so MeshTextureCoords is the first other map. Without
    one, a ``TEXCOORD0`` map is it (MeshTextureCoords is texture set 0, and the loaders that
    ignore DeclData read it). A mesh whose maps are all TEXCOORD1 and up writes none, as
    its file did.
    """
    for k, name in enumerate(names):
        if _TEXCOORD_NAME.match(name) is None:
            return k
    return names.index("TEXCOORD0") if "TEXCOORD0" in names else None


_COLOR_NAME = re.compile(r"COLOR(\d+)\Z")


def _decl_texcoords(uv_sets: list[tuple[str, np.ndarray]],
                    point_sets: list[tuple[int, np.ndarray]],
                    color_sets: list[tuple[str, np.ndarray]] = ()) -> DeclData:
    """DeclData with a FLOAT2 TEXCOORD element per extra UV map, a FLOAT1/3/4 one per point
    set, and a FLOAT4 COLOR element per colour attribute after the first (VertexColors).

    Colour sets keep their values beyond 0..1 (FLOAT4, not D3DCOLOR); one named
    ``COLOR<n>`` (as the importer names them) keeps usage index n, others take the smallest
    free index from 1 (COLOR0 is the diffuse colour, VertexColors).

    A UV map named ``TEXCOORD<n>`` (as the importer names DeclData sets) keeps usage index n,
    0 included (a file can have both MeshTextureCoords and a DeclData set 0); other maps take
    the smallest free index from 1 (0 is MeshTextureCoords).
    """
    uv_indices = _usage_indices([n for n, _ in uv_sets], _TEXCOORD_NAME, {i for i, _ in point_sets})
    color_indices = _usage_indices([n for n, _ in color_sets], _COLOR_NAME, set())
    columns, elements = [], []
    for (_, uv), index in zip(uv_sets, uv_indices, strict=True):
        elements.append(VertexElement(_DECL_FLOAT2, 0, _USAGE_TEXCOORD, index))
        columns.append(uv.astype(np.float32))
    for index, values in point_sets:
        elements.append(VertexElement(_DECL_FLOAT_N[values.shape[1]], 0, _USAGE_TEXCOORD, index))
        columns.append(values.astype(np.float32))
    for (_, values), index in zip(color_sets, color_indices, strict=True):
        elements.append(VertexElement(_DECL_FLOAT_N[4], 0, _USAGE_COLOR, index))
        columns.append(values.astype(np.float32))
    inter = np.hstack(columns)  # (V, dwords): element order per vertex
    return DeclData(elements, np.ascontiguousarray(inter).view(np.uint32).ravel().copy())


def _usage_indices(names: list[str], pattern: re.Pattern, used: set[int]) -> list[int]:
    """The usage index of each named set: the one its name carries (``TEXCOORD2``, ``COLOR1``)
    unless another set has it, else the smallest free index from 1. ``used`` is updated."""
    wanted = {}
    for name in names:
        m = pattern.match(name)
        if m is not None and int(m.group(1)) not in used:
            wanted[name] = int(m.group(1))
            used.add(wanted[name])
    out, free = [], 1
    for name in names:
        index = wanted.get(name)
        if index is None:
            while free in used:
                free += 1
            index = free
            used.add(index)
        out.append(index)
    return out
