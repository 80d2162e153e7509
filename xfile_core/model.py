# SPDX-License-Identifier: GPL-3.0-or-later
"""The typed `.x` scene model.

It follows the file's conventions, never Blender's: left-handed coordinates,
row-vector matrices (``v' = v @ M``, translation in row 3), texture v growing
downwards, normals with their own per-face index lists, rotation keys stored as
(w, x, y, z) exactly as written. Bulk data is held in numpy arrays.

Objects the decoder does not turn into typed fields are kept as
:class:`~xfile_core.tree.DataObject` instances in ``extras`` so that a writer
can put them back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .templates import Template
    from .tree import DataObject


def _f64(shape: tuple[int, ...] = (0,)) -> np.ndarray:
    return np.zeros(shape, dtype=np.float64)


def _i64(shape: tuple[int, ...] = (0,)) -> np.ndarray:
    return np.zeros(shape, dtype=np.int64)


@dataclass
class FaceList:
    """Polygons as a ragged array: ``sizes[f]`` corners each, corners in ``indices``.

    Arrays are of an integer dtype (int32 or int64: the reader keeps what the file gives).
    """

    sizes: np.ndarray = field(default_factory=_i64)
    indices: np.ndarray = field(default_factory=_i64)

    @classmethod
    def triangles(cls, tris: np.ndarray) -> FaceList:
        tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
        return cls(np.full(len(tris), 3, dtype=np.int64), tris.ravel().copy())

    def __len__(self) -> int:
        return len(self.sizes)

    @property
    def starts(self) -> np.ndarray:
        """Index into ``indices`` of each face's first corner."""
        starts = np.zeros(len(self.sizes), dtype=np.int64)
        if len(self.sizes) > 1:
            np.cumsum(self.sizes[:-1], out=starts[1:])
        return starts


@dataclass
class Material:
    name: str | None = None
    face_color: np.ndarray = field(default_factory=lambda: np.array([1.0, 1.0, 1.0, 1.0]))
    power: float = 0.0
    specular_color: np.ndarray = field(default_factory=lambda: _f64((3,)))
    emissive_color: np.ndarray = field(default_factory=lambda: _f64((3,)))
    texture_filename: str | None = None
    effect: EffectInstance | None = None
    extras: list[DataObject] = field(default_factory=list)


@dataclass
class EffectParam:
    """One EffectParamFloats / EffectParamString / EffectParamDWord."""

    kind: str  # "floats", "string" or "dword"
    name: str
    value: np.ndarray | str | int


@dataclass
class EffectInstance:
    filename: str = ""
    params: list[EffectParam] = field(default_factory=list)
    extras: list[DataObject] = field(default_factory=list)


@dataclass
class MeshNormals:
    vectors: np.ndarray = field(default_factory=lambda: _f64((0, 3)))
    faces: FaceList = field(default_factory=FaceList)


@dataclass
class VertexColors:
    """MeshVertexColors: ``colors[k]`` (RGBA) belongs to vertex ``indices[k]``."""

    indices: np.ndarray = field(default_factory=_i64)
    colors: np.ndarray = field(default_factory=lambda: _f64((0, 4)))


@dataclass
class MaterialList:
    """MeshMaterialList. ``face_indexes`` may be shorter than the face count
    (docs/format.md#material-lists)."""

    n_materials: int = 0
    face_indexes: np.ndarray = field(default_factory=_i64)
    materials: list[Material] = field(default_factory=list)

    def per_face(self, n_faces: int) -> np.ndarray:
        """Material index of every face; a short list repeats its last index."""
        idx = np.asarray(self.face_indexes, dtype=np.int64)
        if len(idx) >= n_faces:
            return idx[:n_faces].copy()
        fill = idx[-1] if len(idx) else 0
        out = np.full(n_faces, fill, dtype=np.int64)
        out[: len(idx)] = idx
        return out


@dataclass
class SkinWeights:
    bone: str = ""
    indices: np.ndarray = field(default_factory=_i64)
    weights: np.ndarray = field(default_factory=_f64)
    offset: np.ndarray = field(default_factory=lambda: np.eye(4))


@dataclass
class SkinHeader:
    max_weights_per_vertex: int = 0
    max_weights_per_face: int = 0
    n_bones: int = 0


@dataclass
class VertexDuplicationIndices:
    n_original: int = 0
    indices: np.ndarray = field(default_factory=_i64)


@dataclass
class VertexElement:
    type: int
    method: int
    usage: int
    usage_index: int


@dataclass
class DeclData:
    """Interleaved per-vertex data; ``data`` keeps the raw DWORDs (float bits, not values)."""

    elements: list[VertexElement] = field(default_factory=list)
    data: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.uint32))


@dataclass
class FVFData:
    fvf: int = 0
    data: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.uint32))


@dataclass
class Mesh:
    name: str | None = None
    positions: np.ndarray = field(default_factory=lambda: _f64((0, 3)))
    faces: FaceList = field(default_factory=FaceList)
    normals: MeshNormals | None = None
    uvs: np.ndarray | None = None  # (nVertices, 2), v downwards as in the file
    vertex_colors: VertexColors | None = None
    material_list: MaterialList | None = None
    skin_header: SkinHeader | None = None
    skin_weights: list[SkinWeights] = field(default_factory=list)
    duplication_indices: VertexDuplicationIndices | None = None
    decl_data: DeclData | None = None
    fvf_data: FVFData | None = None
    face_wraps: np.ndarray | None = None  # (n, 2) of u, v booleans
    extras: list[DataObject] = field(default_factory=list)


@dataclass
class Patch:
    control_indices: np.ndarray = field(default_factory=_i64)


@dataclass
class PatchMesh:
    """PatchMesh, or PatchMesh9 when ``type``/``degree``/``basis`` are set."""

    name: str | None = None
    vertices: np.ndarray = field(default_factory=lambda: _f64((0, 3)))
    patches: FaceList = field(default_factory=FaceList)
    type: int | None = None
    degree: int | None = None
    basis: int | None = None
    extras: list[DataObject] = field(default_factory=list)  # every child, MeshMaterialList included
    material_list: MaterialList | None = None  # its MeshMaterialList decoded (faceIndexes per patch)


@dataclass
class Frame:
    name: str | None = None
    matrix: np.ndarray | None = None  # FrameTransformMatrix (4, 4) row-vector, or None (identity)
    meshes: list[Mesh] = field(default_factory=list)  # the same Mesh object may appear in several frames
    children: list[Frame] = field(default_factory=list)
    patch_meshes: list[PatchMesh] = field(default_factory=list)
    extras: list[DataObject] = field(default_factory=list)

    def walk(self):
        """Yield (frame, parent) for this frame and every descendant, depth first."""
        stack: list[tuple[Frame, Frame | None]] = [(self, None)]
        while stack:
            frame, parent = stack.pop()
            yield frame, parent
            stack.extend((c, frame) for c in reversed(frame.children))


# AnimationKey types (docs/format.md#animation-keys). 3 is the documented matrix type, 4 the one files use.
KEY_ROTATION, KEY_SCALE, KEY_POSITION, KEY_MATRIX_DOC, KEY_MATRIX = 0, 1, 2, 3, 4


@dataclass
class AnimationKey:
    key_type: int = KEY_POSITION
    times: np.ndarray = field(default_factory=_i64)  # ticks
    values: np.ndarray = field(default_factory=lambda: _f64((0, 3)))  # (nKeys, nValues)


@dataclass
class Animation:
    name: str | None = None
    target: str | None = None  # name of the animated Frame
    keys: list[AnimationKey] = field(default_factory=list)
    open_closed: int | None = None  # AnimationOptions.openclosed: 0 closed (cyclic), 1 open
    position_quality: int | None = None  # 0 spline, 1 linear
    extras: list[DataObject] = field(default_factory=list)


@dataclass
class AnimationSet:
    name: str | None = None
    animations: list[Animation] = field(default_factory=list)
    extras: list[DataObject] = field(default_factory=list)


@dataclass
class Scene:
    """Everything a file holds, in file order per kind."""

    version: str = "0303"
    frames: list[Frame] = field(default_factory=list)  # top-level frames
    meshes: list[Mesh] = field(default_factory=list)  # top-level meshes outside any frame
    materials: list[Material] = field(default_factory=list)  # top-level materials
    patch_meshes: list[PatchMesh] = field(default_factory=list)
    animation_sets: list[AnimationSet] = field(default_factory=list)
    ticks_per_second: int | None = None  # AnimTicksPerSecond, None when absent
    templates: list[Template] = field(default_factory=list)  # declared in the file
    extras: list[DataObject] = field(default_factory=list)  # other top-level objects
    leading_extras: int = 0  # how many of ``extras`` came before the first typed top-level object
    warnings: list[str] = field(default_factory=list)
    encoding: str = ""  # names and strings were decoded with this (xfile_core.strings); "" all ASCII

    def all_frames(self):
        """Yield (frame, parent) for every frame in the scene."""
        for top in self.frames:
            yield from top.walk()

    def all_meshes(self) -> list[Mesh]:
        """Every distinct mesh: top-level ones and those in frames, each once."""
        seen: dict[int, Mesh] = {}
        for mesh in self.meshes:
            seen.setdefault(id(mesh), mesh)
        for frame, _ in self.all_frames():
            for mesh in frame.meshes:
                seen.setdefault(id(mesh), mesh)
        return list(seen.values())
