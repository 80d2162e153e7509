# SPDX-License-Identifier: GPL-3.0-or-later
"""The typed model to the generic tree, with the standard templates.

A Mesh object that appears in several places is written once and referenced by name
afterwards (``{Name}``); unnamed shared ones get a name. A Material that several material
lists (or one list twice) name is written at the top level, before the frames, and every list
references it: Irrlicht resolves a reference only to a top-level Material, so a material
written inside the first mesh that uses it would be lost (or crash the loader) in the others.
"""

from __future__ import annotations

import numpy as np

from .header import Header
from .model import (
    Animation,
    AnimationSet,
    DeclData,
    EffectInstance,
    FaceList,
    Frame,
    FVFData,
    Material,
    MaterialList,
    Mesh,
    MeshNormals,
    PatchMesh,
    Scene,
    SkinHeader,
    SkinWeights,
    VertexColors,
    VertexDuplicationIndices,
)
from .standard_templates import standard_registry
from .templates import TemplateRegistry
from .tree import DataObject, Document, Reference, Rows


def rows_from_faces(faces: FaceList, template: str = "MeshFace") -> Rows:
    """A FaceList as count-prefixed rows: ``n, i0, i1, ...`` per face."""
    sizes = np.asarray(faces.sizes, dtype=np.int64)
    n = len(sizes)
    if n and np.all(sizes == sizes[0]):  # one polygon size: a table, no scatter
        k = int(sizes[0])
        table = np.empty((n, k + 1), dtype=np.asarray(faces.indices).dtype)
        table[:, 0] = k
        table[:, 1:] = np.asarray(faces.indices).reshape(n, k)
        return Rows.of_width(template, table.reshape(-1), k + 1)
    starts = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(sizes + 1, out=starts[1:])
    flat = np.empty(int(starts[-1]), dtype=np.int64)
    heads = starts[:-1]
    flat[heads] = sizes
    mask = np.ones(len(flat), dtype=bool)
    mask[heads] = False
    flat[mask] = np.asarray(faces.indices, dtype=np.int64)
    return Rows(template, flat, starts)


def _struct(names: tuple[str, ...], values) -> dict:
    return {n: float(v) for n, v in zip(names, np.asarray(values, dtype=np.float64).ravel(), strict=False)}


_RGBA = ("red", "green", "blue", "alpha")
_RGB = ("red", "green", "blue")


def _counted_rows(template: str, count: str, array: str, element: str, table: np.ndarray) -> DataObject:
    """An object whose members are a count and an array of that many ``element`` structs."""
    return DataObject(template, members={count: len(table), array: Rows.uniform(element, table)})


def _matrix(m: np.ndarray) -> dict:
    return {"matrix": np.asarray(m, dtype=np.float64).reshape(16)}


class Encoder:
    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.written: dict[int, str] = {}  # id(model object) -> name it was written under
        self.used_names: set[str] = set()
        self.counter = 0
        self.shared = self._shared_objects()

    def _shared_objects(self) -> set[int]:
        """ids of meshes and materials that occur more than once (they need a name to be referenced)."""
        count: dict[int, int] = {}
        for mat in self.scene.materials:
            count[id(mat)] = count.get(id(mat), 0) + 2  # top-level materials are always referenced
        meshes = list(self.scene.meshes)
        for frame, _ in self.scene.all_frames():
            meshes.extend(frame.meshes)
        for mesh in meshes:
            count[id(mesh)] = count.get(id(mesh), 0) + 1
        for mesh in {id(m): m for m in meshes}.values():
            if mesh.material_list:
                for mat in mesh.material_list.materials:
                    count[id(mat)] = count.get(id(mat), 0) + 1
        return {k for k, v in count.items() if v > 1}

    def _shared_list_materials(self) -> list[Material]:
        """The materials named by material lists more than once, in order of first use, that are
        not top-level materials already."""
        out: dict[int, Material] = {}
        top = {id(m) for m in self.scene.materials}
        for mesh in self.scene.all_meshes():
            for mat in mesh.material_list.materials if mesh.material_list else ():
                if id(mat) in self.shared and id(mat) not in top:
                    out.setdefault(id(mat), mat)
        return list(out.values())

    def _name_for(self, obj, prefix: str) -> str | None:
        name = getattr(obj, "name", None)
        if name or id(obj) not in self.shared:
            if name:
                self.used_names.add(name)
            return name
        while True:
            self.counter += 1
            candidate = f"{prefix}_{self.counter}"
            if candidate not in self.used_names:
                self.used_names.add(candidate)
                return candidate

    def encode(self) -> Document:
        scene = self.scene
        for frame, _ in scene.all_frames():
            if frame.name:
                self.used_names.add(frame.name)
        for mesh in scene.all_meshes():
            if mesh.name:
                self.used_names.add(mesh.name)
        objects: list[DataObject] = []
        if scene.ticks_per_second is not None:
            objects.append(
                DataObject("AnimTicksPerSecond", members={"AnimTicksPerSecond": int(scene.ticks_per_second)})
            )
        for mat in scene.materials:
            objects.append(self.material(mat))
        for mat in self._shared_list_materials():
            objects.append(self.material(mat))
        for mesh in scene.meshes:
            objects.append(self.mesh_or_ref(mesh))
        for frame in scene.frames:
            objects.append(self.frame(frame))
        for patch in scene.patch_meshes:
            objects.append(self.patch_mesh(patch))
        for aset in scene.animation_sets:
            objects.append(self.animation_set(aset))
        # Top-level objects of other templates where the file had them: before the rest, or after.
        lead = max(0, min(scene.leading_extras, len(scene.extras)))
        objects[:0] = scene.extras[:lead]
        objects.extend(scene.extras[lead:])
        registry: TemplateRegistry = standard_registry()
        for template in scene.templates:
            if template.name not in registry or template.name.lower() not in _STANDARD_NAMES:
                registry.add(template)
        custom = [t for t in scene.templates if t.name.lower() not in _STANDARD_NAMES]
        return Document(
            header=Header(version=scene.version), templates=custom, objects=objects, registry=registry
        )

    # -- frames ----------------------------------------------------------------------------
    def frame(self, top: Frame) -> DataObject:
        root = DataObject("Frame", name=top.name)
        # Pre-order, as the file will be written: a shared mesh is defined where it first appears.
        stack = [(top, root)]
        while stack:
            frame, obj = stack.pop()
            if frame.matrix is not None:
                obj.children.append(
                    DataObject("FrameTransformMatrix", members={"frameMatrix": _matrix(frame.matrix)})
                )
            for mesh in frame.meshes:
                obj.children.append(self.mesh_or_ref(mesh))
            for patch in frame.patch_meshes:
                obj.children.append(self.patch_mesh(patch))
            obj.children.extend(frame.extras)
            subs = []
            for child in frame.children:
                sub = DataObject("Frame", name=child.name)
                obj.children.append(sub)
                subs.append((child, sub))
            stack.extend(reversed(subs))
        return root

    # -- meshes ----------------------------------------------------------------------------
    def mesh_or_ref(self, mesh: Mesh) -> DataObject | Reference:
        if id(mesh) in self.written:
            return Reference(name=self.written[id(mesh)])
        name = self._name_for(mesh, "Mesh")
        if name:
            self.written[id(mesh)] = name
        return self.mesh(mesh, name)

    def mesh(self, mesh: Mesh, name: str | None) -> DataObject:
        """The Mesh object and its children, in the order D3DX's own writer puts them."""
        positions = np.asarray(mesh.positions, dtype=np.float64).reshape(-1, 3)
        members = {"nVertices": len(positions), "vertices": Rows.uniform("Vector", positions),
                   "nFaces": len(mesh.faces), "faces": rows_from_faces(mesh.faces)}
        optional = (
            (mesh.normals, _mesh_normals),
            (mesh.uvs, _texture_coords),
            (mesh.vertex_colors, _vertex_colors),
            (mesh.material_list, self.material_list),
            (mesh.face_wraps, _face_wraps),
            (mesh.duplication_indices, _duplication_indices),
            (mesh.decl_data, _decl_data),
            (mesh.fvf_data, _fvf_data),
            (mesh.skin_header, _skin_header),
        )
        children = [child(value) for value, child in optional if value is not None]
        children += [_skin_weights(sw) for sw in mesh.skin_weights]
        return DataObject("Mesh", name=name, members=members, children=[*children, *mesh.extras])

    def material_list(self, mlist: MaterialList) -> DataObject:
        obj = DataObject(
            "MeshMaterialList",
            members={
                "nMaterials": int(max(mlist.n_materials, len(mlist.materials))),
                "nFaceIndexes": len(mlist.face_indexes),
                "faceIndexes": np.asarray(mlist.face_indexes, dtype=np.int64),
            },
        )
        for mat in mlist.materials:
            if id(mat) in self.written:
                obj.children.append(Reference(name=self.written[id(mat)]))
            else:
                obj.children.append(self.material(mat))
        return obj

    def material(self, mat: Material) -> DataObject:
        name = self._name_for(mat, "Material")
        if name:
            self.written[id(mat)] = name
        obj = DataObject(
            "Material",
            name=name,
            members={
                "faceColor": _struct(_RGBA, mat.face_color),
                "power": float(mat.power),
                "specularColor": _struct(_RGB, mat.specular_color),
                "emissiveColor": _struct(_RGB, mat.emissive_color),
            },
        )
        if mat.texture_filename is not None:
            obj.children.append(DataObject("TextureFilename", members={"filename": mat.texture_filename}))
        if mat.effect is not None:
            obj.children.append(self.effect(mat.effect))
        obj.children.extend(mat.extras)
        return obj

    def effect(self, effect: EffectInstance) -> DataObject:
        obj = DataObject("EffectInstance", members={"EffectFilename": effect.filename})
        for p in effect.params:
            if p.kind == "floats":
                values = np.asarray(p.value, dtype=np.float64).ravel()
                obj.children.append(
                    DataObject(
                        "EffectParamFloats",
                        members={"ParamName": p.name, "nFloats": len(values), "Floats": values},
                    )
                )
            elif p.kind == "string":
                obj.children.append(
                    DataObject("EffectParamString", members={"ParamName": p.name, "Value": p.value})
                )
            else:
                obj.children.append(
                    DataObject("EffectParamDWord", members={"ParamName": p.name, "Value": int(p.value)})
                )
        obj.children.extend(effect.extras)
        return obj

    def patch_mesh(self, patch: PatchMesh) -> DataObject:
        vertices = np.asarray(patch.vertices, dtype=np.float64).reshape(-1, 3)
        members: dict = {}
        template = "PatchMesh"
        if patch.type is not None:
            template = "PatchMesh9"
            members = {
                "Type": int(patch.type),
                "Degree": int(patch.degree or 0),
                "Basis": int(patch.basis or 0),
            }
        members.update(
            {
                "nVertices": len(vertices),
                "vertices": Rows.uniform("Vector", vertices),
                "nPatches": len(patch.patches),
                "patches": rows_from_faces(patch.patches, "Patch"),
            }
        )
        return DataObject(template, name=patch.name, members=members, children=list(patch.extras))

    # -- animation -------------------------------------------------------------------------
    def animation_set(self, aset: AnimationSet) -> DataObject:
        obj = DataObject("AnimationSet", name=aset.name)
        obj.children.extend(self.animation(a) for a in aset.animations)
        obj.children.extend(aset.extras)
        return obj

    def animation(self, anim: Animation) -> DataObject:
        obj = DataObject("Animation", name=anim.name)
        if anim.target:
            obj.children.append(Reference(name=anim.target))
        for key in anim.keys:
            values = np.asarray(key.values, dtype=np.float64)
            n = len(values)
            values = values.reshape(n, -1)
            table = np.column_stack(
                [np.asarray(key.times, dtype=np.float64), np.full(n, values.shape[1]), values]
            )
            obj.children.append(
                DataObject(
                    "AnimationKey",
                    members={
                        "keyType": int(key.key_type),
                        "nKeys": n,
                        "keys": Rows.uniform("TimedFloatKeys", table),
                    },
                )
            )
        if anim.open_closed is not None or anim.position_quality is not None:
            obj.children.append(
                DataObject(
                    "AnimationOptions",
                    members={
                        "openclosed": int(anim.open_closed if anim.open_closed is not None else 1),
                        "positionquality": int(
                            anim.position_quality if anim.position_quality is not None else 0
                        ),
                    },
                )
            )
        obj.children.extend(anim.extras)
        return obj


_STANDARD_NAMES = frozenset(t.lower() for t in standard_registry().names())


def encode_scene(scene: Scene) -> Document:
    """Build the tree the writer serializes from a typed scene."""
    return Encoder(scene).encode()


# -- a Mesh's children, one template each ------------------------------------------------------
def _mesh_normals(normals: MeshNormals) -> DataObject:
    vectors = np.asarray(normals.vectors, dtype=np.float64).reshape(-1, 3)
    return DataObject("MeshNormals", members={
        "nNormals": len(vectors), "normals": Rows.uniform("Vector", vectors),
        "nFaceNormals": len(normals.faces), "faceNormals": rows_from_faces(normals.faces)})


def _texture_coords(uvs: np.ndarray) -> DataObject:
    table = np.asarray(uvs, dtype=np.float64).reshape(-1, 2)
    return _counted_rows("MeshTextureCoords", "nTextureCoords", "textureCoords", "Coords2d", table)


def _vertex_colors(vc: VertexColors) -> DataObject:
    table = np.column_stack([np.asarray(vc.indices, dtype=np.float64),
                             np.asarray(vc.colors, dtype=np.float64).reshape(-1, 4)])
    return _counted_rows("MeshVertexColors", "nVertexColors", "vertexColors", "IndexedColor", table)


def _face_wraps(wraps: np.ndarray) -> DataObject:
    table = np.asarray(wraps, dtype=np.int64).reshape(-1, 2)
    return _counted_rows("MeshFaceWraps", "nFaceWrapValues", "faceWrapValues", "Boolean2d", table)


def _duplication_indices(dup: VertexDuplicationIndices) -> DataObject:
    return DataObject("VertexDuplicationIndices", members={
        "nIndices": len(dup.indices), "nOriginalVertices": int(dup.n_original),
        "indices": np.asarray(dup.indices, dtype=np.int64)})


def _decl_data(decl: DeclData) -> DataObject:
    elements = np.asarray([[e.type, e.method, e.usage, e.usage_index] for e in decl.elements],
                          dtype=np.int64).reshape(-1, 4)
    return DataObject("DeclData", members={
        "nElements": len(elements), "Elements": Rows.uniform("VertexElement", elements),
        "nDWords": len(decl.data), "data": np.asarray(decl.data, dtype=np.int64)})


def _fvf_data(fvf: FVFData) -> DataObject:
    return DataObject("FVFData", members={
        "dwFVF": int(fvf.fvf), "nDWords": len(fvf.data), "data": np.asarray(fvf.data, dtype=np.int64)})


def _skin_header(h: SkinHeader) -> DataObject:
    return DataObject("XSkinMeshHeader", members={
        "nMaxSkinWeightsPerVertex": int(h.max_weights_per_vertex),
        "nMaxSkinWeightsPerFace": int(h.max_weights_per_face), "nBones": int(h.n_bones)})


def _skin_weights(sw: SkinWeights) -> DataObject:
    return DataObject("SkinWeights", members={
        "transformNodeName": sw.bone, "nWeights": len(sw.indices),
        "vertexIndices": np.asarray(sw.indices, dtype=np.int64),
        "weights": np.asarray(sw.weights, dtype=np.float64), "matrixOffset": _matrix(sw.offset)})
