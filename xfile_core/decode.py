# SPDX-License-Identifier: GPL-3.0-or-later
"""The generic tree to the typed model.

References (``{Name}``, ``{<GUID>}``) are resolved against the objects that came
before them. Data that would come out wrong (indices out of range, broken
counts) is an XFileError; oddities real files carry are warnings.
"""

from __future__ import annotations

import bisect

import numpy as np

from .errors import XFileError
from .model import (
    Animation,
    AnimationKey,
    AnimationSet,
    DeclData,
    EffectInstance,
    EffectParam,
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
    VertexElement,
)
from .standard_templates import standard_registry
from .tree import DataObject, Document, Reference, Rows

_KEY_WIDTHS = {0: 4, 1: 3, 2: 3, 3: 16, 4: 16}


def member(obj: DataObject, name: str):
    """A member by its standard name; by position when the file declared other member names."""
    try:
        return obj.members[name]
    except KeyError:
        pass
    standard = standard_registry().get(obj.template)
    names = [m.name for m in standard.members] if standard else []
    values = list(obj.members.values())
    if name in names and names.index(name) < len(values):
        return values[names.index(name)]
    raise XFileError(
        f"{obj.template} has no member {name!r}: its template declares "
        f"{', '.join(obj.members) or 'no members'}"
    )


def faces_from_rows(rows: Rows) -> FaceList:
    """Count-prefixed MeshFace/Patch rows to a FaceList."""
    flat = np.asarray(rows.flat)
    if flat.dtype == np.uint32:  # binary lists: 2**31 and above turn negative and fail the range check
        flat = flat.view(np.int32)
    elif flat.dtype.kind != "i":
        flat = flat.astype(np.int64)
    width = rows.width
    if width:  # every face has the same size: no gather needed
        table = flat.reshape(len(rows), width)
        return FaceList(table[:, 0].copy(), table[:, 1:].reshape(-1))
    heads = rows.starts[:-1]
    sizes = flat[heads] if len(heads) else np.zeros(0, np.int64)
    keep = np.ones(len(flat), dtype=bool)
    keep[heads] = False
    return FaceList(sizes, flat[keep])


def faces_from_value(value) -> FaceList:
    """MeshFace/Patch arrays as the parser gives them (numeric rows, or dicts) to a FaceList."""
    if isinstance(value, Rows):
        return faces_from_rows(value)
    rows = [_struct_numbers(p) for p in value]  # positional: count, then indices
    sizes = [int(r[0]) for r in rows]
    idx = [int(i) for r in rows for i in r[1:]]
    return FaceList(np.asarray(sizes, dtype=np.int64), np.asarray(idx, dtype=np.int64))


def _table(value, width: int) -> np.ndarray:
    if isinstance(value, Rows):
        if len(value) == 0:
            return np.zeros((0, width))
        return np.asarray(value.table(), dtype=np.float64).reshape(len(value), width)
    if isinstance(value, dict):  # a single struct where a variant template has no array
        return np.asarray([_struct_numbers(value)], dtype=np.float64).reshape(1, width)
    return np.asarray([_struct_numbers(v) for v in value], dtype=np.float64).reshape(-1, width)


def _struct_numbers(value) -> list[float]:
    if isinstance(value, dict):
        out: list[float] = []
        for v in value.values():
            out.extend(_struct_numbers(v))
        return out
    if isinstance(value, np.ndarray):
        return value.ravel().tolist()
    return [value]


def _color(value, n: int) -> np.ndarray:
    if isinstance(value, dict):  # a struct of numbers (ColorRGBA): one call, not one per member
        try:
            flat = np.array(list(value.values()), dtype=np.float64)
        except (TypeError, ValueError, OverflowError):  # not all scalars: the long way, its errors
            pass
        else:
            if flat.ndim == 1:
                return flat[:n]
    return np.asarray(_struct_numbers(value)[:n], dtype=np.float64)


def _matrix(value) -> np.ndarray:
    if isinstance(value, dict) and len(value) == 1:  # Matrix4x4: its one array
        (only,) = value.values()
        if isinstance(only, np.ndarray) and only.size == 16:
            return np.array(only, dtype=np.float64).reshape(4, 4)
    return np.asarray(_struct_numbers(value), dtype=np.float64).reshape(4, 4)


class Decoder:
    def __init__(self, doc: Document) -> None:
        self.doc = doc
        self.scene = Scene(
            version=doc.header.version,
            templates=list(doc.templates),
            warnings=list(doc.warnings),
            encoding=doc.encoding,
        )
        # Every object of the file at any depth, by name and by GUID, in file order: references
        # resolve file-wide, as D3DX does for earlier objects (and we also do for later ones).
        self.index_name: dict[str, list[DataObject]] = {}
        self.index_guid: dict[str, list[DataObject]] = {}
        self._index(doc.objects)
        self._pools: dict[tuple, tuple[list[int], list[DataObject]]] = {}
        self._frame_meshes: dict[int, set[int]] = {}  # id(Frame) -> ids of the meshes it holds
        self.decoded: dict[int, object] = {}  # id(DataObject) -> its typed model object
        self._warned: set[str] = set()
        self.current: DataObject | None = None  # the object being decoded, for messages

    def _index(self, objects: list[DataObject]) -> None:
        stack: list = list(reversed(objects))
        while stack:
            obj = stack.pop()
            if not isinstance(obj, DataObject):
                continue
            if obj.name:
                self.index_name.setdefault(obj.name, []).append(obj)
            if obj.guid:
                self.index_guid.setdefault(obj.guid, []).append(obj)
            stack.extend(reversed(obj.children))

    def warn(self, message: str) -> None:
        if message not in self._warned:
            self._warned.add(message)
            self.scene.warnings.append(message)

    def error(self, obj: DataObject, message: str):
        label = f"{obj.template} {obj.name!r}" if obj.name else obj.template
        return self.doc.error(f"{label}: {message}", obj.offset)

    def remember(self, obj: DataObject, value: object) -> None:
        self.decoded[id(obj)] = value

    def resolve(self, ref: Reference, kind: type, context: DataObject):
        value = self.lookup(ref, kind)
        if value is None:
            label = ref.name or f"<{ref.guid}>"
            raise self.error(context, f"reference {{{label}}} does not name any {kind.__name__} in the file")
        return value

    def find(self, ref: Reference, template: str) -> DataObject | None:
        """The object of ``template`` that ``ref`` names: by GUID first, then by name; the
        latest one before the reference, else the first one after it."""
        for index, key in ((self.index_guid, ref.guid), (self.index_name, ref.name)):
            if not key or key not in index:
                continue
            offsets, objects = self._of_template(index, key, template.lower())
            if objects:
                before = bisect.bisect_left(offsets, ref.offset)
                return objects[before - 1] if before else objects[0]
        return None

    def _of_template(self, index: dict, key: str, template: str) -> tuple[list[int], list[DataObject]]:
        """The objects of ``index[key]`` of one template, with their offsets, found once: a file
        of many same-name objects referring to each other must not filter the pool each time."""
        cache_key = (id(index), key, template)
        found = self._pools.get(cache_key)
        if found is None:
            objects = [o for o in index[key] if o.template.lower() == template]
            objects.sort(key=lambda o: o.offset)
            found = self._pools[cache_key] = ([o.offset for o in objects], objects)
        return found

    def lookup(self, ref: Reference, kind: type):
        """The typed object of ``kind`` that ``ref`` names anywhere in the file, or None.

        An object not decoded yet (it comes later, or sits where nothing decodes it, like a
        Material inside a Frame) is decoded here; the warning says what D3DX would not read.
        """
        template = {Material: "Material", Mesh: "Mesh", Frame: "Frame"}[kind]
        target = self.find(ref, template)
        if target is None:
            return None
        label = "{" + " ".join(x for x in (ref.name, f"<{ref.guid}>" if ref.guid else None) if x) + "}"
        if ref.name is None or ref.guid is not None:
            self.warn(f"reference {label} has a GUID: D3DX (d3dxof) reads only {{Name}} references")
        if target.offset > ref.offset:
            self.warn(
                f"reference {label} names a {template} that comes later in the file: "
                "D3DX (d3dxof) reads only references to earlier objects"
            )
        if kind is Frame:
            return self.decoded.get(id(target)) or Frame(name=target.name)
        if kind is Mesh:
            return self.mesh(target)
        return self.material(target)

    # -- top level -------------------------------------------------------------------------
    def decode(self) -> Scene:
        scene = self.scene
        for obj in self.doc.objects:
            if obj.is_a("Frame"):
                scene.frames.append(self.frame(obj))
            elif obj.is_a("Mesh"):
                scene.meshes.append(self.mesh(obj))
            elif obj.is_a("Material"):
                scene.materials.append(self.material(obj))
            elif obj.is_a("AnimationSet"):
                scene.animation_sets.append(self.animation_set(obj))
            elif obj.is_a("AnimTicksPerSecond"):
                scene.ticks_per_second = int(member(obj, "AnimTicksPerSecond"))
            elif obj.is_a("PatchMesh") or obj.is_a("PatchMesh9"):
                scene.patch_meshes.append(self.patch_mesh(obj))
            elif obj.is_a("Header"):
                continue
            elif obj.is_a("Animation"):  # an Animation outside any set: give it one
                scene.animation_sets.append(AnimationSet(name=None, animations=[self.animation(obj)]))
            else:
                if len(scene.extras) == scene.leading_extras and not self._typed_top_level():
                    scene.leading_extras += 1
                scene.extras.append(obj)
        self._check_animation_targets()
        self._drop_decoded_extras()
        return scene

    def _typed_top_level(self) -> bool:
        s = self.scene
        return bool(s.frames or s.meshes or s.materials or s.animation_sets or s.patch_meshes
                    or s.ticks_per_second is not None)

    def _drop_decoded_extras(self) -> None:
        """A Material that sits where nothing decodes it (inside a Frame) but that a reference
        decoded is typed data now, not an extra: the writer puts it back in the material list."""
        decoded = self.decoded
        owners: list = [self.scene, *(f for f, _ in self.scene.all_frames()), *self.scene.all_meshes()]
        for owner in owners:
            if any(id(e) in decoded for e in owner.extras):
                owner.extras = [e for e in owner.extras if id(e) not in decoded]

    def _check_animation_targets(self) -> None:
        names = {f.name for f, _ in self.scene.all_frames() if f.name}
        for aset in self.scene.animation_sets:
            for anim in aset.animations:
                if anim.target and anim.target not in names:
                    self.warn(
                        f"animation {aset.name or ''}/{anim.name or ''} targets frame {anim.target!r}, "
                        "which the file does not have"
                    )

    # -- frames ----------------------------------------------------------------------------
    def frame(self, root: DataObject) -> Frame:
        top = Frame(name=root.name)
        self.remember(root, top)
        # An explicit stack of child iterators keeps file order (references point backwards).
        stack = [(top, iter(root.children))]
        while stack:
            frame, children = stack[-1]
            child = next(children, None)
            if child is None:
                stack.pop()
                continue
            if isinstance(child, Reference):
                target = self.lookup(child, Mesh)
                if target is not None:
                    self._add_mesh(frame, target)
                else:
                    self.warn(
                        f"frame {frame.name!r}: reference {{{child.name or child.guid}}} "
                        "names no mesh in the file; ignored"
                    )
            elif child.is_a("FrameTransformMatrix"):
                self.current = child
                frame.matrix = _matrix(member(child, "frameMatrix"))
            elif child.is_a("Frame"):
                sub = Frame(name=child.name)
                frame.children.append(sub)
                self.remember(child, sub)
                stack.append((sub, iter(child.children)))
            elif child.is_a("Mesh"):
                self._add_mesh(frame, self.mesh(child))  # once, if a reference came first
            elif child.is_a("PatchMesh") or child.is_a("PatchMesh9"):
                frame.patch_meshes.append(self.patch_mesh(child))
            else:
                frame.extras.append(child)
        return top

    def _add_mesh(self, frame: Frame, mesh: Mesh) -> None:
        """``mesh`` into ``frame`` once (a reference and the object itself may both name it)."""
        held = self._frame_meshes.setdefault(id(frame), set())
        if id(mesh) not in held:
            held.add(id(mesh))
            frame.meshes.append(mesh)

    # -- meshes ----------------------------------------------------------------------------
    def mesh(self, obj: DataObject) -> Mesh:
        if id(obj) in self.decoded:  # decoded already through a (forward) reference
            return self.decoded[id(obj)]
        self.current = obj
        mesh = Mesh(
            name=obj.name,
            positions=_table(member(obj, "vertices"), 3),
            faces=faces_from_value(member(obj, "faces")),
        )
        n_vertices, n_faces = len(mesh.positions), len(mesh.faces)
        self._check_indices(obj, mesh.faces.indices, n_vertices, "face", "vertices")
        for child in obj.children:
            if isinstance(child, Reference):
                self.warn(f"mesh {obj.name!r}: reference {{{child.name or child.guid}}} ignored")
                continue
            self.current = child
            if child.is_a("MeshNormals"):
                normals = MeshNormals(
                    _table(member(child, "normals"), 3), faces_from_value(member(child, "faceNormals"))
                )
                self._check_indices(
                    child, normals.faces.indices, len(normals.vectors), "normal face", "normals"
                )
                if len(normals.faces) != n_faces or not (normals.faces.sizes == mesh.faces.sizes).all():
                    self.warn(
                        f"mesh {obj.name!r}: MeshNormals faces do not match the mesh faces; "
                        "the normals are kept but an importer should not use them"
                    )
                mesh.normals = normals
            elif child.is_a("MeshTextureCoords"):
                mesh.uvs = _table(member(child, "textureCoords"), 2)
                if len(mesh.uvs) != n_vertices:
                    self.warn(
                        f"mesh {obj.name!r}: {len(mesh.uvs)} texture coordinates for {n_vertices} vertices"
                    )
            elif child.is_a("MeshVertexColors"):
                table = _table(member(child, "vertexColors"), 5)
                colors = VertexColors(table[:, 0].astype(np.int64), table[:, 1:5].copy())
                self._check_indices(child, colors.indices, n_vertices, "vertex color", "vertices")
                mesh.vertex_colors = colors
            elif child.is_a("MeshMaterialList"):
                mesh.material_list = self.material_list(child, n_faces, obj.name)
            elif child.is_a("XSkinMeshHeader"):
                mesh.skin_header = SkinHeader(
                    int(member(child, "nMaxSkinWeightsPerVertex")),
                    int(member(child, "nMaxSkinWeightsPerFace")),
                    int(member(child, "nBones")),
                )
            elif child.is_a("SkinWeights"):
                weights = SkinWeights(
                    bone=member(child, "transformNodeName"),
                    indices=np.asarray(member(child, "vertexIndices"), dtype=np.int64).ravel(),
                    weights=np.asarray(member(child, "weights"), dtype=np.float64).ravel(),
                    offset=_matrix(member(child, "matrixOffset")),
                )
                self._check_indices(child, weights.indices, n_vertices, "skin weight", "vertices")
                mesh.skin_weights.append(weights)
            elif child.is_a("VertexDuplicationIndices"):
                dup = VertexDuplicationIndices(
                    int(member(child, "nOriginalVertices")),
                    np.asarray(member(child, "indices"), dtype=np.int64).ravel(),
                )
                self._check_indices(
                    child, dup.indices, max(n_vertices, dup.n_original), "duplication", "vertices"
                )
                mesh.duplication_indices = dup
            elif child.is_a("DeclData"):
                elements = [
                    VertexElement(*(int(x) for x in row)) for row in _table(member(child, "Elements"), 4)
                ]
                mesh.decl_data = DeclData(elements, _dwords(member(child, "data")))
            elif child.is_a("FVFData"):
                mesh.fvf_data = FVFData(int(member(child, "dwFVF")), _dwords(member(child, "data")))
            elif child.is_a("MeshFaceWraps"):
                mesh.face_wraps = _table(member(child, "faceWrapValues"), 2).astype(np.int64)
            else:
                mesh.extras.append(child)
        if mesh.skin_header and mesh.skin_header.n_bones != len(mesh.skin_weights):
            self.warn(
                f"mesh {obj.name!r}: XSkinMeshHeader says {mesh.skin_header.n_bones} bones, "
                f"the mesh has {len(mesh.skin_weights)} SkinWeights"
            )
        self.remember(obj, mesh)
        return mesh

    def _check_indices(self, obj: DataObject, indices: np.ndarray, limit: int, what: str, of: str) -> None:
        if not len(indices):
            return
        if indices.dtype.kind in "iu":  # one pass: a negative index seen as unsigned is huge
            inside = int(indices.view(f"u{indices.dtype.itemsize}").max()) < limit
        else:
            inside = not (indices.min() < 0 or indices.max() >= limit)
        if not inside:
            bad = int(indices[(indices < 0) | (indices >= limit)][0])
            raise self.error(obj, f"{what} index {bad} is out of range: there are {limit} {of}")

    def material_list(self, obj: DataObject, n_faces: int, mesh_name: str | None = None) -> MaterialList:
        self.current = obj
        mlist = MaterialList(
            int(member(obj, "nMaterials")), np.asarray(member(obj, "faceIndexes"), dtype=np.int64).ravel()
        )
        for child in obj.children:
            if isinstance(child, Reference):
                mlist.materials.append(self.resolve(child, Material, obj))
            elif child.is_a("Material"):
                mlist.materials.append(self.material(child))
        label = f"mesh {mesh_name!r}" if mesh_name else "an unnamed mesh"
        if len(mlist.face_indexes) > n_faces:
            self.warn(
                f"the material list of {label} has {len(mlist.face_indexes)} face indexes for {n_faces} faces"
            )
        if len(mlist.materials) != mlist.n_materials:
            self.warn(
                f"the material list of {label} declares {mlist.n_materials} materials "
                f"and holds {len(mlist.materials)}"
            )
        limit = len(mlist.materials) if mlist.materials else mlist.n_materials
        if len(mlist.face_indexes) and limit and mlist.face_indexes.max() >= limit:
            raise self.error(
                obj,
                f"material index {int(mlist.face_indexes.max())} is out of range: "
                f"there are {limit} materials",
            )
        return mlist

    def material(self, obj: DataObject) -> Material:
        if id(obj) in self.decoded:
            return self.decoded[id(obj)]
        self.current = obj
        mat = Material(
            name=obj.name,
            face_color=_color(member(obj, "faceColor"), 4),
            power=float(member(obj, "power")),
            specular_color=_color(member(obj, "specularColor"), 3),
            emissive_color=_color(member(obj, "emissiveColor"), 3),
        )
        for child in obj.children:
            if isinstance(child, Reference):
                continue
            if child.is_a("TextureFilename"):
                mat.texture_filename = member(child, "filename")
            elif child.is_a("EffectInstance"):
                mat.effect = self.effect(child)
            else:
                mat.extras.append(child)
        self.remember(obj, mat)
        return mat

    def effect(self, obj: DataObject) -> EffectInstance:
        self.current = obj
        eff = EffectInstance(filename=member(obj, "EffectFilename"))
        for child in obj.child_objects():
            if child.is_a("EffectParamFloats"):
                eff.params.append(
                    EffectParam(
                        "floats",
                        member(child, "ParamName"),
                        np.asarray(member(child, "Floats"), dtype=np.float64),
                    )
                )
            elif child.is_a("EffectParamString"):
                eff.params.append(EffectParam("string", member(child, "ParamName"), member(child, "Value")))
            elif child.is_a("EffectParamDWord"):
                eff.params.append(
                    EffectParam("dword", member(child, "ParamName"), int(member(child, "Value")))
                )
            else:
                eff.extras.append(child)
        return eff

    def patch_mesh(self, obj: DataObject) -> PatchMesh:
        self.current = obj
        patch = PatchMesh(
            name=obj.name,
            vertices=_table(member(obj, "vertices"), 3),
            patches=faces_from_value(member(obj, "patches")),
        )
        if obj.is_a("PatchMesh9"):
            patch.type, patch.degree, patch.basis = (
                int(member(obj, "Type")),
                int(member(obj, "Degree")),
                int(member(obj, "Basis")),
            )
        self._check_indices(obj, patch.patches.indices, len(patch.vertices), "patch control", "vertices")
        patch.extras = obj.child_objects()
        lists = obj.child_objects("MeshMaterialList")
        if lists:
            patch.material_list = self.material_list(lists[0], len(patch.patches), obj.name)
        self.remember(obj, patch)
        return patch

    # -- animation -------------------------------------------------------------------------
    def animation_set(self, obj: DataObject) -> AnimationSet:
        aset = AnimationSet(name=obj.name)
        for child in obj.child_objects():
            if child.is_a("Animation"):
                aset.animations.append(self.animation(child))
            else:
                aset.extras.append(child)
        return aset

    def animation(self, obj: DataObject) -> Animation:
        anim = Animation(name=obj.name)
        for child in obj.children:
            if isinstance(child, Reference):
                anim.target = child.name
                if anim.target is None:
                    anim.target = getattr(self.lookup(child, Frame), "name", None)
            elif child.is_a("AnimationKey"):
                anim.keys.append(self.animation_key(child))
            elif child.is_a("AnimationOptions"):
                anim.open_closed = int(member(child, "openclosed"))
                anim.position_quality = int(member(child, "positionquality"))
            elif child.is_a("Frame") and anim.target is None:
                anim.target = child.name  # some writers nest the frame instead of referencing it
                anim.extras.append(child)
            else:
                anim.extras.append(child)
        return anim

    def animation_key(self, obj: DataObject) -> AnimationKey:
        self.current = obj
        key_type = int(member(obj, "keyType"))
        keys = member(obj, "keys")
        n = len(keys)
        if isinstance(keys, Rows) and n:
            width = keys.width
            if width is None:
                raise self.error(obj, "keys hold different numbers of values")
            table = keys.table()
        else:
            table = (
                np.asarray([_struct_numbers(k) for k in keys], dtype=np.float64).reshape(n, -1)
                if n
                else np.zeros((0, 2))
            )
        if n and not np.abs(table[:, 0]).max() < 2.0**53:  # False for NaN and infinities too
            raise self.error(obj, "key times must be whole tick counts, found a non-finite or huge one")
        times = table[:, 0].astype(np.int64)
        values = np.asarray(table[:, 2:], dtype=np.float64)
        expected = _KEY_WIDTHS.get(key_type)
        if expected is None:
            raise self.error(
                obj, f"unknown keyType {key_type} (expected 0 rotation, 1 scale, 2 position, 3 or 4 matrix)"
            )
        if n and values.shape[1] != expected:
            raise self.error(obj, f"keyType {key_type} keys need {expected} values, found {values.shape[1]}")
        return AnimationKey(key_type, times, values.reshape(n, expected))


def _dwords(value) -> np.ndarray:
    """DWORDs kept as their raw 32 bits (DeclData/FVFData store float bits)."""
    arr = np.asarray(value).ravel()
    return (arr.astype(np.int64) & 0xFFFFFFFF).astype(np.uint32)


def decode_document(doc: Document) -> Scene:
    """Resolve references and build the typed model from a tree."""
    decoder = Decoder(doc)
    try:
        return decoder.decode()
    except (ValueError, TypeError, IndexError, KeyError, AttributeError, OverflowError) as exc:
        # A file that redeclares a standard template with another layout lands here.
        where = decoder.current
        label = (
            f"{where.template} {where.name!r}"
            if where is not None and where.name
            else (where.template if where is not None else "data")
        )
        raise doc.error(
            f"{label} does not have the layout its template needs ({exc})",
            where.offset if where is not None else 0,
        ) from None
