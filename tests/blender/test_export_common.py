# SPDX-License-Identifier: GPL-3.0-or-later
"""Helpers the exporter tests share: small scenes built with bpy, and order-free mesh dumps.

No tests live here; the module is named ``test_export_*`` so it sits with the tests it serves.
"""

from __future__ import annotations

import importlib
import math

import bmesh
import bpy
import numpy as np


def mod(addon, name: str):
    """A submodule of the enabled add-on, e.g. ``mod(addon, "exporter")``."""
    return importlib.import_module(f"{addon.__name__}.{name}")


def options(addon, **kw):
    """ExportOptions with ``kw`` overriding the defaults."""
    return mod(addon, "exporter.options").ExportOptions(**kw)


def export(addon, path, **kw):
    """Export the current scene to ``path`` with ExportOptions(**kw); returns the result."""
    return mod(addon, "exporter").export_file(bpy.context, str(path), options(addon, **kw))


def link(ob: bpy.types.Object) -> bpy.types.Object:
    bpy.context.scene.collection.objects.link(ob)
    return ob


def mesh_object(name: str, verts, faces, data_name: str | None = None) -> bpy.types.Object:
    """A linked mesh object built with from_pydata (small test meshes only)."""
    me = bpy.data.meshes.new(data_name or name)
    me.from_pydata([tuple(v) for v in verts], [], [tuple(f) for f in faces])
    me.update()
    return link(bpy.data.objects.new(name, me))


def cone_object(name: str, segments: int = 6) -> bpy.types.Object:
    """A closed cone: two n-gon... one n-gon cap and triangles, smooth sides, flat cap."""
    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cone(bm, cap_ends=True, cap_tris=False, segments=segments, radius1=1.0,
                          radius2=0.5, depth=2.0)
    bm.to_mesh(me)
    bm.free()
    return link(bpy.data.objects.new(name, me))


def cube_object(name: str, size: float = 2.0, data_name: str | None = None) -> bpy.types.Object:
    me = bpy.data.meshes.new(data_name or name)
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=size)
    bm.to_mesh(me)
    bm.free()
    return link(bpy.data.objects.new(name, me))


def set_uvs(me: bpy.types.Mesh, name: str = "UVMap", seed: int = 0) -> np.ndarray:
    """A UV layer with distinct per-corner values (so every corner is a seam)."""
    rng = np.random.default_rng(seed)
    uv = rng.random((len(me.loops), 2)).astype(np.float32)
    layer = me.uv_layers.new(name=name)
    layer.data.foreach_set("uv", uv.ravel())
    return uv


def set_point_colors(me: bpy.types.Mesh, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    col = rng.random((len(me.vertices), 4)).astype(np.float32)
    attr = me.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
    attr.data.foreach_set("color", col.ravel())
    return col


def smooth(me: bpy.types.Mesh, flags) -> None:
    """Set smooth shading per face (True = smooth)."""
    me.polygons.foreach_set("use_smooth", np.asarray(flags, dtype=bool))
    me.update()


def principled(name: str, rgba=(0.8, 0.2, 0.1, 1.0), roughness=0.5, specular=0.5,
               tint=(1.0, 1.0, 1.0), emission=(0.0, 0.0, 0.0), image=None) -> bpy.types.Material:
    from bpy_extras.node_shader_utils import PrincipledBSDFWrapper

    mat = bpy.data.materials.new(name)
    if not mat.node_tree:
        mat.use_nodes = True
    w = PrincipledBSDFWrapper(mat, is_readonly=False)
    w.base_color = rgba[:3]
    w.alpha = rgba[3]
    w.roughness = roughness
    w.specular = specular
    w.specular_tint = tint
    w.emission_color = emission
    w.emission_strength = 1.0 if any(emission) else 0.0
    if image is not None:
        w.base_color_texture.image = image
    return mat


def world_corners(ob: bpy.types.Object, uv: bool = True, colors: bool = True,
                  depsgraph=None) -> np.ndarray:
    """(C, k) rows: world position, world corner normal, UVs, colour, sorted: an order-free dump."""
    if depsgraph is not None:
        ob_eval = ob.evaluated_get(depsgraph)
        me = ob_eval.to_mesh()
    else:
        me = ob.data
    try:
        n_v, n_c = len(me.vertices), len(me.loops)
        co = np.empty(n_v * 3, np.float32)
        me.attributes["position"].data.foreach_get("vector", co)
        cv = np.empty(n_c, np.int32)
        me.attributes[".corner_vert"].data.foreach_get("value", cv)
        nrm = np.empty(n_c * 3, np.float32)
        me.corner_normals.foreach_get("vector", nrm)
        mw = np.array(ob.matrix_world)
        pos = co.reshape(-1, 3).astype(np.float64)[cv] @ mw[:3, :3].T + mw[:3, 3]
        nw = nrm.reshape(-1, 3).astype(np.float64) @ np.linalg.inv(mw[:3, :3])
        nw /= np.linalg.norm(nw, axis=1, keepdims=True)
        cols = [pos, nw]
        if uv:
            for layer in me.uv_layers:
                u = np.empty(n_c * 2, np.float32)
                layer.data.foreach_get("uv", u)
                cols.append(u.reshape(-1, 2))
        if colors and len(me.color_attributes):
            ca = me.color_attributes[0]
            c = np.empty((n_c if ca.domain == "CORNER" else n_v) * 4, np.float32)
            ca.data.foreach_get("color", c)
            c = c.reshape(-1, 4)
            cols.append(c if ca.domain == "CORNER" else c[cv])
        rows = np.hstack(cols)
    finally:
        if depsgraph is not None:
            ob_eval.to_mesh_clear()
    # Sort by position, then UVs/colours, normals last: 4.2 stores custom normals compressed,
    # so their noise (~1e-4) must not decide the order.
    key = np.round(np.hstack([rows[:, :3], rows[:, 6:], rows[:, 3:6]]), 4)
    return rows[np.lexsort(key.T[::-1])]


def face_sizes(me: bpy.types.Mesh) -> list[int]:
    """Sorted corner counts of the faces."""
    s = np.empty(len(me.polygons), np.int32)
    me.polygons.foreach_get("loop_total", s)
    return sorted(s.tolist())


def material_values(mat: bpy.types.Material) -> dict:
    from bpy_extras.node_shader_utils import PrincipledBSDFWrapper

    w = PrincipledBSDFWrapper(mat, is_readonly=True)
    img = w.base_color_texture.image if w.base_color_texture.node_image else None
    return {
        "base": tuple(round(c, 4) for c in list(w.base_color)[:3]),
        "alpha": round(w.alpha, 4),
        "roughness": round(w.roughness, 4),
        "specular": round(w.specular, 4),
        "tint": tuple(round(c, 4) for c in list(w.specular_tint)[:3]),
        "emission": tuple(round(c * w.emission_strength, 4) for c in list(w.emission_color)[:3]),
        "image": None if img is None else bpy.path.abspath(img.filepath),
    }


def objects_by_name() -> dict[str, bpy.types.Object]:
    return {o.name: o for o in bpy.data.objects}


def rot(x: float = 0.0, y: float = 0.0, z: float = 0.0):
    return (math.radians(x), math.radians(y), math.radians(z))


def world_points(ob: bpy.types.Object) -> np.ndarray:
    """World points of the evaluated (deformed) mesh, vertex order kept."""
    dg = bpy.context.evaluated_depsgraph_get()
    ob_eval = ob.evaluated_get(dg)
    me = ob_eval.to_mesh()
    try:
        co = np.empty(len(me.vertices) * 3, np.float32)
        me.vertices.foreach_get("co", co)
    finally:
        ob_eval.to_mesh_clear()
    mw = np.array(ob_eval.matrix_world)
    return co.reshape(-1, 3).astype(np.float64) @ mw[:3, :3].T + mw[:3, 3]


def deformed_world(ob: bpy.types.Object, decimals: int = 5) -> np.ndarray:
    """Distinct world points of the evaluated (deformed) mesh, rounded to ``decimals`` and
    sorted: a flat cube comes back with its corners split into 24 vertices."""
    return np.unique(np.round(world_points(ob), decimals), axis=0)
