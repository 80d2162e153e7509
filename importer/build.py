# SPDX-License-Identifier: GPL-3.0-or-later
"""ImportBuild: the state the import passes share.

The file's conventions (left-handed, row-vector matrices) stay in the model; a pass
turns them into Blender's through :meth:`ImportBuild.blender_matrix` and ``conv``,
so the axis change and the global scale are applied in exactly one way:

- ``conv`` is the 3x3 from :func:`axes.conversion` (rotation times the z mirror, no scale),
  for directions (normals).
- ``conv_scaled = global_scale * conv`` for points (vertex positions) and, through
  :meth:`blender_matrix`, for frame matrices: the scale goes into the data and the
  translations, never into object scale, so every object keeps scale 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import bpy
import numpy as np

from ..common import axes
from ..common.reports import Lines
from ..xfile_core.model import Frame, Mesh, Scene
from .options import ImportOptions


@dataclass
class ArmatureResult:
    """What the animation pass needs to key one armature's bones."""

    object: bpy.types.Object
    bone_names: dict[int, str] = field(default_factory=dict)  # id(frame) -> bone name
    # id(frame) -> (left, right) with matrix_basis = left · cv(Local) · right
    basis_factors: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    skinned_objects: list[bpy.types.Object] = field(default_factory=list)  # meshes it deforms


@dataclass
class ImportBuild:
    """Everything one import creates and needs, shared by the passes."""

    context: Any
    scene: Scene
    options: ImportOptions
    filepath: str = ""
    conv: np.ndarray = field(default_factory=lambda: np.eye(3))
    collection: Any = None
    frame_objects: dict[int, bpy.types.Object] = field(default_factory=dict)  # id(frame) -> object
    frame_parent: dict[int, Frame | None] = field(default_factory=dict)  # id(frame) -> parent frame
    mesh_objects: list[tuple[Mesh, bpy.types.Object, Frame | None]] = field(default_factory=list)
    pending_bone_parents: list[tuple[bpy.types.Object, Frame]] = field(default_factory=list)
    # One per armature the armature pass made (empty until it runs, or with import_skin off);
    # the animation pass keys their bones and skips the meshes they deform.
    armatures: list[ArmatureResult] = field(default_factory=list)
    # id(model mesh) -> Blender vertex index of every file vertex (differs when vertices are merged)
    vertex_maps: dict[int, np.ndarray] = field(default_factory=dict)
    mesh_data: dict[int, bpy.types.Mesh] = field(default_factory=dict)  # id(model mesh) -> datablock
    materials: dict[int, bpy.types.Material] = field(default_factory=dict)  # id(model material) -> mat
    zero_alpha_materials: list[str] = field(default_factory=list)  # names, for one warning
    # The first Blender material of each distinct content (materials.content_key), copied for the others.
    material_contents: dict[tuple, bpy.types.Material] = field(default_factory=dict)
    unused_materials: list[bpy.types.Material] = field(default_factory=list)  # top-level, in no list
    warnings: Lines = field(default_factory=Lines)
    infos: Lines = field(default_factory=Lines)  # what the import chose, for INFO reports
    created: list[bpy.types.ID] = field(default_factory=list)
    objects: list[bpy.types.Object] = field(default_factory=list)
    _world: dict[int, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.conv = axes.conversion(self.options.axis_forward, self.options.axis_up)
        self.conv_scaled = self.conv * float(self.options.global_scale)
        if self.collection is None:
            self.collection = self.context.view_layer.active_layer_collection.collection
        for frame, parent in self.scene.all_frames():
            self.frame_parent[id(frame)] = parent

    @property
    def flips_winding(self) -> bool:
        """True when the conversion mirrors, so polygons reverse their corners."""
        return axes.flips_winding(self.conv)

    def warn(self, msg: str) -> None:
        """Record a warning once, however often it is raised."""
        self.warnings(msg)

    def info(self, msg: str) -> None:
        """Record a line saying what the import chose (an INFO report, not a warning)."""
        self.infos(msg)

    def track(self, idblock):
        """Remember a datablock this import created, so a failed import can remove it."""
        self.created.append(idblock)
        return idblock

    def file_world_matrix(self, frame: Frame | None) -> np.ndarray:
        """The frame's world matrix in file space, row-vector: World = Local · ParentWorld."""
        if frame is None:
            return np.eye(4)
        cached = self._world.get(id(frame))
        if cached is not None:
            return cached
        chain = []
        f: Frame | None = frame
        while f is not None and id(f) not in self._world:
            chain.append(f)
            f = self.frame_parent.get(id(f))
        world = np.eye(4) if f is None else self._world[id(f)]
        for f in reversed(chain):
            local = np.eye(4) if f.matrix is None else np.asarray(f.matrix, dtype=np.float64)
            world = local @ world
            self._world[id(f)] = world
        return world

    def blender_matrix(self, file_matrix: np.ndarray) -> np.ndarray:
        """File (row-vector) transforms, (4, 4) or (..., 4, 4), as Blender column-vector 4x4s,
        with the global scale (:func:`axes.matrix_to_blender`)."""
        return axes.matrix_to_blender(file_matrix, self.conv_scaled)

    def blender_points(self, points: np.ndarray) -> np.ndarray:
        """File points (n, 3) in Blender space with the global scale, as float32."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return axes.apply_linear(pts, self.conv_scaled).astype(np.float32)

    def blender_directions(self, vectors: np.ndarray) -> np.ndarray:
        """File directions (n, 3) in Blender space, normalized (zero stays zero), as float32."""
        v = axes.apply_linear(np.asarray(vectors, dtype=np.float64).reshape(-1, 3), self.conv)
        length = np.sqrt(np.einsum("ij,ij->i", v, v))
        np.divide(v, length[:, None], out=v, where=length[:, None] > 0)
        return v.astype(np.float32)
