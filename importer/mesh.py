# SPDX-License-Identifier: GPL-3.0-or-later
"""The meshes pass: one Blender mesh datablock per distinct model Mesh.

Bulk data goes straight into attribute arrays (docs/development.md#meshes-in-bulk): ``position`` and
``.corner_vert`` instead of ``vertices.co``/``loops.vertex_index``, the ``material_index``
attribute instead of ``polygons.material_index``, UV maps as FLOAT2 corner attributes,
the file's normals as flat faces and sharp edges where Blender computes the same
(``normals.py``: they follow deformation), else as custom normals through ``compat``.
``validate()`` is not called: :func:`geometry.prepare` has already removed what would
break Blender, and it costs as much as building the mesh. On the corpus the only thing it
would still change is faces that reuse another face's vertices, mostly double-sided sheets
(the same corners in reverse order, since Direct3D culls back faces); validate() would
delete one side, so they are kept.

Vertex colours are stored as they are written (a FLOAT_COLOR point attribute filled
through ``color``), so that an export writes back the same numbers.
"""

from __future__ import annotations

import bpy
import numpy as np

from ..blender import compat
from ..common import contract
from . import geometry, names, normals
from .build import ImportBuild

MAX_UV_LAYERS = 8  # Blender's limit


def mesh_labels(build: ImportBuild) -> dict[int, str]:
    """A readable name for every distinct mesh: its own, else its first frame's, else "Mesh"."""
    labels: dict[int, str] = {}
    for frame, _ in build.scene.all_frames():
        for mesh in frame.meshes:
            if id(mesh) not in labels and not mesh.name and frame.name:
                labels[id(mesh)] = frame.name
    for mesh in build.scene.all_meshes():
        if mesh.name:
            labels[id(mesh)] = mesh.name
        labels.setdefault(id(mesh), "Mesh")
    return labels


def mirrored_meshes(build: ImportBuild) -> set[int]:
    """ids of the meshes shown through a mirroring world matrix (negative determinant).

    Direct3D culls by the winding on screen, after the world matrix: under a mirror the
    file's mesh-space winding is the reverse of its outward side (Maya exports under a
    z-flipping root frame, as in the SDK's Dwarf.x). Blender keeps an object's mesh-space
    front side under negative scale, so these meshes get their winding reversed once more;
    their normals already point outward. An instanced mesh follows its first frame.
    """
    first_world: dict[int, bool] = {}
    for frame, _ in build.scene.all_frames():
        for mesh in frame.meshes:
            if id(mesh) not in first_world:
                first_world[id(mesh)] = bool(np.linalg.det(build.file_world_matrix(frame)[:3, :3]) < 0)
    return {k for k, mirrored in first_world.items() if mirrored}


def build_meshes(build: ImportBuild, progress=None) -> None:
    """Create the datablock of every distinct mesh in the scene (shared by instancing frames)."""
    labels = mesh_labels(build)
    mirrored = mirrored_meshes(build)
    for i, mesh in enumerate(build.scene.all_meshes()):
        label = labels[id(mesh)]
        flip = build.flips_winding != (id(mesh) in mirrored)
        arrays = geometry.prepare(
            mesh, label, build.blender_points, build.blender_directions, flip,
            build.options.use_file_normals, build.options.merge_duplicates, build.warn)
        # Skinned meshes get an Armature modifier: their custom normals must follow it.
        deformed = bool(build.options.import_skin and mesh.skin_weights)
        me = create_mesh(build, names.fit(label, build.warn), arrays, deformed)
        if len(label.encode("utf-8")) > names.MAX_NAME_BYTES:
            me[contract.NAME] = label  # the full name, for the exporter (Blender cut it)
        build.mesh_data[id(mesh)] = me
        build.vertex_maps[id(mesh)] = (arrays.vertex_map if arrays.vertex_map is not None
                                       else np.arange(len(mesh.positions), dtype=np.int64))
        if progress is not None:
            progress(i + 1)


def create_mesh(build: ImportBuild, name: str, a: geometry.MeshArrays,
                deformed: bool = False) -> bpy.types.Mesh:
    """A new mesh datablock holding the prepared arrays."""
    me = build.track(bpy.data.meshes.new(name))
    n_verts, n_corners, n_faces = len(a.positions), len(a.corner_vert), len(a.loop_start)
    me.vertices.add(n_verts)
    me.loops.add(n_corners)
    me.polygons.add(n_faces)
    if n_verts:
        me.attributes["position"].data.foreach_set("vector", np.ascontiguousarray(a.positions).ravel())
    if n_corners:
        me.attributes[".corner_vert"].data.foreach_set("value", a.corner_vert)
    if n_faces:
        me.polygons.foreach_set("loop_start", a.loop_start)
    me.update(calc_edges=True)

    for k, (uv_name, uv) in enumerate(a.uv_layers):
        if k >= MAX_UV_LAYERS:
            build.warn(f"mesh {name}: more than {MAX_UV_LAYERS} UV sets; the others are not imported")
            break
        # A FLOAT2 corner attribute is a UV map, and 5-10x faster to fill than uv_layers.new.
        attr = me.attributes.new(uv_name, "FLOAT2", "CORNER")
        attr.data.foreach_set("vector", np.ascontiguousarray(uv).ravel())
    if a.colors is not None:
        attr = me.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
        attr.data.foreach_set("color", np.ascontiguousarray(a.colors, dtype=np.float32).ravel())
    for attr_name, values in a.point_attributes:
        _point_attribute(me, attr_name, values)
    if a.material_index is not None and n_faces and a.material_index.any():
        attr = me.attributes.get("material_index") or me.attributes.new("material_index", "INT", "FACE")
        attr.data.foreach_set("value", a.material_index)
    if (a.vertex_normals is not None or a.normals is not None) and n_corners and \
            normals.use_shading_flags(me, a.corner_vert, a.loop_start, a.normals, a.vertex_normals,
                                        keep_cache=compat.uses_fan_space_normals(deformed)):
        pass  # Blender's own normals with flat faces / sharp edges are the file's (normals.py)
    elif a.vertex_normals is not None and n_corners:
        compat.set_custom_vertex_normals(me, a.vertex_normals, deformed)
    elif a.normals is not None and n_corners:
        compat.set_custom_normals(me, a.normals, deformed)
    return me


def _point_attribute(me: bpy.types.Mesh, name: str, values: np.ndarray) -> None:
    k = values.shape[1]
    if k == 1:
        me.attributes.new(name, "FLOAT", "POINT").data.foreach_set("value", values[:, 0].copy())
        return
    padded = np.zeros((len(values), 3 if k <= 3 else 4), dtype=np.float32)
    padded[:, :k] = values
    if k <= 3:
        me.attributes.new(name, "FLOAT_VECTOR", "POINT").data.foreach_set("vector", padded.ravel())
    else:
        me.attributes.new(name, "FLOAT_COLOR", "POINT").data.foreach_set("color", padded.ravel())

