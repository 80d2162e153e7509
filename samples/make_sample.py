# SPDX-License-Identifier: GPL-3.0-or-later
"""Write the bundled sample: samples/sample.x and the texture it names, samples/checker.bmp.

The sample is a small skinned, animated character: a torso, a head and two arms (boxes), a
hexagonal badge (an n-gon), three materials (one textured), a skeleton of five bones with
smooth weights at the neck, and two AnimationSets ("Wave" and "Bob").

Pure Python on purpose (no bpy, no codec), so the sample does not depend on the
code it is meant to exercise. The text follows docs/format.md#text-separators: every value is
followed by ``;`` or ``,``, array elements are separated by ``,`` and a struct
element gets the extra ``;`` that real exporters write.

    python samples/make_sample.py [OUT_DIR]
"""

from __future__ import annotations

import math
import struct
import sys
from pathlib import Path

TEMPLATES = """\
template Vector {
 <3D82AB5E-62DA-11CF-AB39-0020AF71E433>
 FLOAT x;
 FLOAT y;
 FLOAT z;
}

template Coords2d {
 <F6F23F44-7686-11CF-8F52-0040333594A3>
 FLOAT u;
 FLOAT v;
}

template Matrix4x4 {
 <F6F23F45-7686-11CF-8F52-0040333594A3>
 array FLOAT matrix[16];
}

template ColorRGBA {
 <35FF44E0-6C7C-11CF-8F52-0040333594A3>
 FLOAT red;
 FLOAT green;
 FLOAT blue;
 FLOAT alpha;
}

template ColorRGB {
 <D3E16E81-7835-11CF-8F52-0040333594A3>
 FLOAT red;
 FLOAT green;
 FLOAT blue;
}

template TextureFilename {
 <A42790E1-7810-11CF-8F52-0040333594A3>
 STRING filename;
}

template Material {
 <3D82AB4D-62DA-11CF-AB39-0020AF71E433>
 ColorRGBA faceColor;
 FLOAT power;
 ColorRGB specularColor;
 ColorRGB emissiveColor;
 [...]
}

template MeshFace {
 <3D82AB5F-62DA-11CF-AB39-0020AF71E433>
 DWORD nFaceVertexIndices;
 array DWORD faceVertexIndices[nFaceVertexIndices];
}

template MeshTextureCoords {
 <F6F23F40-7686-11CF-8F52-0040333594A3>
 DWORD nTextureCoords;
 array Coords2d textureCoords[nTextureCoords];
}

template MeshMaterialList {
 <F6F23F42-7686-11CF-8F52-0040333594A3>
 DWORD nMaterials;
 DWORD nFaceIndexes;
 array DWORD faceIndexes[nFaceIndexes];
 [Material <3D82AB4D-62DA-11CF-AB39-0020AF71E433>]
}

template MeshNormals {
 <F6F23F43-7686-11CF-8F52-0040333594A3>
 DWORD nNormals;
 array Vector normals[nNormals];
 DWORD nFaceNormals;
 array MeshFace faceNormals[nFaceNormals];
}

template Mesh {
 <3D82AB44-62DA-11CF-AB39-0020AF71E433>
 DWORD nVertices;
 array Vector vertices[nVertices];
 DWORD nFaces;
 array MeshFace faces[nFaces];
 [...]
}

template FrameTransformMatrix {
 <F6F23F41-7686-11CF-8F52-0040333594A3>
 Matrix4x4 frameMatrix;
}

template Frame {
 <3D82AB46-62DA-11CF-AB39-0020AF71E433>
 [...]
}

template XSkinMeshHeader {
 <3CF169CE-FF7C-44AB-93C0-F78F62D172E2>
 WORD nMaxSkinWeightsPerVertex;
 WORD nMaxSkinWeightsPerFace;
 WORD nBones;
}

template SkinWeights {
 <6F0D123B-BAD2-4167-A0D0-80224F25FABB>
 STRING transformNodeName;
 DWORD nWeights;
 array DWORD vertexIndices[nWeights];
 array FLOAT weights[nWeights];
 Matrix4x4 matrixOffset;
}

template AnimTicksPerSecond {
 <9E415A43-7BA6-4A73-8743-B73D47E88476>
 DWORD AnimTicksPerSecond;
}

template FloatKeys {
 <10DD46A9-775B-11CF-8F52-0040333594A3>
 DWORD nValues;
 array FLOAT values[nValues];
}

template TimedFloatKeys {
 <F406B180-7B3B-11CF-8F52-0040333594A3>
 DWORD time;
 FloatKeys tfkeys;
}

template AnimationKey {
 <10DD46A8-775B-11CF-8F52-0040333594A3>
 DWORD keyType;
 DWORD nKeys;
 array TimedFloatKeys keys[nKeys];
}

template AnimationOptions {
 <E2BF56C0-840F-11CF-8F52-0040333594A3>
 DWORD openclosed;
 DWORD positionquality;
}

template Animation {
 <3D82AB4F-62DA-11CF-AB39-0020AF71E433>
 [...]
}

template AnimationSet {
 <3D82AB50-62DA-11CF-AB39-0020AF71E433>
 [Animation <3D82AB4F-62DA-11CF-AB39-0020AF71E433>]
}
"""

# Outward normal of each box side, in the file's left-handed, y-up space.
SIDES = [(0, 0, -1), (0, 0, 1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)]
TICKS_PER_SECOND = 4800

# The skeleton: bone -> (parent, translation from the parent), file units, y up.
BONES = {
    "Hips": (None, (0.0, 1.0, 0.0)),
    "Spine": ("Hips", (0.0, 0.2, 0.0)),
    "Head": ("Spine", (0.0, 0.8, 0.0)),
    "ArmL": ("Spine", (0.4, 0.7, 0.0)),
    "ArmR": ("Spine", (-0.4, 0.7, 0.0)),
}
# The parts: (bone, material index, centre, half extents). Materials: 0 Cloth, 1 Skin, 2 Metal.
PARTS = [
    ("Spine", 0, (0.0, 1.6, 0.0), (0.4, 0.4, 0.2)),
    ("Head", 1, (0.0, 2.3, 0.0), (0.25, 0.25, 0.25)),
    ("ArmL", 1, (0.75, 1.9, 0.0), (0.35, 0.1, 0.1)),
    ("ArmR", 1, (-0.75, 1.9, 0.0), (0.35, 0.1, 0.1)),
]
BADGE = ("Spine", 2, (0.0, 1.6, -0.21), 0.15)  # a hexagon on the chest, facing -z (the viewer)
NECK_WEIGHT = 0.6  # the head's lowest vertices: 0.6 Head, 0.4 Spine


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _f(x: float) -> str:
    return f"{x:.6f}"


def _faces_out(positions, face, normal) -> bool:
    a, b, c = (positions[i] for i in face[:3])
    e1 = [b[i] - a[i] for i in range(3)]
    e2 = [c[i] - a[i] for i in range(3)]
    return sum(x * y for x, y in zip(_cross(e1, e2), normal, strict=True)) > 0


class Geometry:
    """Vertices, faces (with their normal and material), UVs and bone weights, built part by part."""

    def __init__(self):
        self.positions, self.uvs, self.faces, self.normals, self.materials = [], [], [], [], []
        self.weights: dict[str, dict[int, float]] = {name: {} for name in BONES}

    def box(self, bone: str, material: int, centre, half) -> None:
        """24 vertices (4 per side, so UVs can differ per side) and 6 quads."""
        lowest = centre[1] - half[1]
        for n in SIDES:
            up = (0, 0, 1) if n[1] else (0, 1, 0)
            right = _cross(n, up)
            base = len(self.positions)
            # Top-left, top-right, bottom-right, bottom-left seen from outside: clockwise,
            # Direct3D's front-face winding in a left-handed space.
            for sr, su, uv in ((-1, 1, (0, 0)), (1, 1, (1, 0)), (1, -1, (1, 1)), (-1, -1, (0, 1))):
                p = tuple(centre[i] + half[i] * (n[i] + sr * right[i] + su * up[i]) for i in range(3))
                self._vertex(bone, p, uv, neck=bone == "Head" and p[1] == lowest)
            self._face(tuple(range(base, base + 4)), n, material)

    def hexagon(self, bone: str, material: int, centre, radius: float) -> None:
        """One six-sided face facing -z, clockwise seen from the front."""
        base = len(self.positions)
        for k in range(6):
            a = math.pi / 2 - k * math.pi / 3  # decreasing angle: clockwise from the viewer at -z
            x, y = math.cos(a), math.sin(a)
            # The same (right, up) frame as the box's front side: right is +x.
            p = (centre[0] + radius * x, centre[1] + radius * y, centre[2])
            self._vertex(bone, p, (0.5 + 0.5 * x, 0.5 - 0.5 * y), neck=False)
        self._face(tuple(range(base, base + 6)), (0, 0, -1), material)

    def _vertex(self, bone: str, p, uv, neck: bool) -> None:
        index = len(self.positions)
        self.positions.append(p)
        self.uvs.append(uv)
        if neck:
            self.weights["Head"][index] = NECK_WEIGHT
            self.weights["Spine"][index] = 1.0 - NECK_WEIGHT
        else:
            self.weights[bone][index] = 1.0

    def _face(self, face, normal, material: int) -> None:
        assert _faces_out(self.positions, face, normal), "winding must face out"
        self.faces.append(face)
        self.normals.append(normal)
        self.materials.append(material)


def character() -> Geometry:
    geo = Geometry()
    for part in PARTS:
        geo.box(*part)
    geo.hexagon(*BADGE)
    return geo


def bone_origin(name: str):
    """Where a bone's frame sits in the file's world (the bind pose is the frames' rest pose)."""
    x = y = z = 0.0
    while name is not None:
        parent, (dx, dy, dz) = BONES[name]
        x, y, z = x + dx, y + dy, z + dz
        name = parent
    return x, y, z


def _vectors(rows, indent: str) -> str:
    # Struct elements: each value ends with ';', elements are separated by ',', the list ends with ';'.
    items = [indent + ";".join(_f(x) for x in row) + ";" for row in rows]
    return ",\n".join(items) + ";\n"


def _faces(faces, indent: str) -> str:
    items = [f"{indent}{len(f)};" + ",".join(str(i) for i in f) + ";" for f in faces]
    return ",\n".join(items) + ";\n"


def _translation(t) -> list[tuple[float, ...]]:
    """A row-vector matrix (v' = v M) that moves by ``t``: the translation is the last row."""
    return [(1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (t[0], t[1], t[2], 1)]


def _matrix(m, indent: str) -> str:
    return indent + ",".join(_f(x) for row in m for x in row) + ";;\n"


def _material(name: str, rgba, power: float, specular, emissive, texture: str | None) -> str:
    out = f"  Material {name} {{\n"
    out += "   " + ";".join(_f(x) for x in rgba) + ";;\n"
    out += f"   {_f(power)};\n"
    out += "   " + ";".join(_f(x) for x in specular) + ";;\n"
    out += "   " + ";".join(_f(x) for x in emissive) + ";;\n"
    if texture:
        out += f'   TextureFilename {{\n    "{texture}";\n   }}\n'
    return out + "  }\n"


def _skin_weights(geo: Geometry, indent: str) -> str:
    out = ""
    skinned = [b for b in BONES if geo.weights[b]]
    for bone in skinned:
        w = geo.weights[bone]
        ox, oy, oz = bone_origin(bone)
        out += f'{indent}SkinWeights {{\n{indent} "{bone}";\n{indent} {len(w)};\n'
        out += f"{indent} " + ",".join(str(i) for i in w) + ";\n"
        out += f"{indent} " + ",".join(_f(x) for x in w.values()) + ";\n"
        # matrixOffset takes the mesh to the bone's space: the inverse of its bind-pose frame.
        out += _matrix(_translation((-ox, -oy, -oz)), indent + " ") + f"{indent}}}\n"
    return out


def _frames(name: str, indent: str) -> str:
    out = f"{indent}Frame {name} {{\n{indent} FrameTransformMatrix {{\n"
    out += _matrix(_translation(BONES[name][1]), indent + "  ") + f"{indent} }}\n"
    for child in (b for b, (parent, _) in BONES.items() if parent == name):
        out += _frames(child, indent + " ")
    return out + f"{indent}}}\n"


def _quat_about(axis: str, degrees: float) -> tuple[float, float, float, float]:
    """The stored (w, x, y, z) of a turn about one file axis."""
    h = math.radians(degrees) / 2
    return (math.cos(h), *(math.sin(h) if a == axis else 0.0 for a in "xyz"))


def _animation(bone: str, rotations, offsets) -> str:
    """Scale, rotation and position keys for ``bone`` at 0, 1 and 2 seconds, as exporters write them."""
    ticks = [k * TICKS_PER_SECOND for k in range(len(rotations))]
    rest = BONES[bone][1]
    keys = {
        1: [(1.0, 1.0, 1.0)] * len(ticks),
        0: rotations,
        2: [tuple(r + d for r, d in zip(rest, off, strict=True)) for off in offsets],
    }
    out = f"  Animation {{\n   {{ {bone} }}\n"
    for key_type in (0, 1, 2):
        values = keys[key_type]
        rows = [f"    {t};{len(v)};" + ",".join(_f(x) for x in v) + ";;" for t, v in zip(ticks, values,
                                                                                           strict=True)]
        out += f"   AnimationKey {{\n    {key_type};\n    {len(rows)};\n" + ",\n".join(rows) + ";\n   }\n"
    return out + "   AnimationOptions {\n    1;\n    1;\n   }\n  }\n"


def _animation_sets() -> str:
    still = [(0.0, 0.0, 0.0)] * 3
    wave = _animation("ArmR", [_quat_about("z", 0), _quat_about("z", -70), _quat_about("z", 0)], still)
    wave += _animation("ArmL", [_quat_about("z", 0), _quat_about("z", 20), _quat_about("z", 0)], still)
    bob = _animation("Hips", [_quat_about("y", 0), _quat_about("y", 25), _quat_about("y", 0)],
                     [(0.0, 0.0, 0.0), (0.0, 0.15, 0.0), (0.0, 0.0, 0.0)])
    bob += _animation("Head", [_quat_about("x", 0), _quat_about("x", 20), _quat_about("x", 0)], still)
    return f"AnimationSet Wave {{\n{wave}}}\n\nAnimationSet Bob {{\n{bob}}}\n"


def sample_text() -> str:
    """The whole sample file as text."""
    geo = character()
    n_faces = len(geo.faces)
    out = ["xof 0303txt 0032\n", "// io_scene_x sample: written by samples/make_sample.py\n\n",
           TEMPLATES, "\n", f"AnimTicksPerSecond {{\n {TICKS_PER_SECOND};\n}}\n\n"]
    out.append("Frame Character {\n FrameTransformMatrix {\n" + _matrix(_translation((0, 0, 0)), "  ")
               + " }\n\n")
    out.append("  Mesh Body {\n")
    out.append(f"   {len(geo.positions)};\n" + _vectors(geo.positions, "   "))
    out.append(f"   {n_faces};\n" + _faces(geo.faces, "   "))
    out.append("\n   MeshNormals {\n")
    out.append(f"    {n_faces};\n" + _vectors(geo.normals, "    "))
    out.append(f"    {n_faces};\n" + _faces([(i,) * len(f) for i, f in enumerate(geo.faces)], "    "))
    out.append("   }\n\n   MeshTextureCoords {\n")
    out.append(f"    {len(geo.uvs)};\n" + _vectors(geo.uvs, "    "))
    out.append("   }\n\n   MeshMaterialList {\n")
    out.append(f"    3;\n    {n_faces};\n    " + ",".join(map(str, geo.materials)) + ";\n")
    body = _material("Cloth", (0.15, 0.3, 0.8, 1.0), 10.0, (0.3, 0.3, 0.3), (0.0, 0.0, 0.0), None)
    body += _material("Skin", (1.0, 1.0, 1.0, 1.0), 8.0, (0.2, 0.2, 0.2), (0.0, 0.0, 0.0), "checker.bmp")
    body += _material("Metal", (0.7, 0.7, 0.75, 1.0), 60.0, (0.9, 0.9, 0.9), (0.05, 0.05, 0.05), None)
    out.append("\n".join("  " + line if line else line for line in body.split("\n")))
    out.append("   }\n\n")
    skinned = sum(1 for b in BONES if geo.weights[b])
    out.append(f"   XSkinMeshHeader {{\n    2;\n    2;\n    {skinned};\n   }}\n\n")
    out.append(_skin_weights(geo, "   "))
    out.append("  }\n\n")
    out.append(_frames("Hips", " "))
    out.append("}\n\n")
    out.append(_animation_sets())
    return "".join(out)


def checker_bmp(size: int = 64, cells: int = 8) -> bytes:
    """A 24-bit BMP checkerboard, blue and yellow, for the sample's texture."""
    row_bytes = size * 3
    pad = (-row_bytes) % 4
    pixels = bytearray()
    for y in range(size):
        for x in range(size):
            on = ((x * cells // size) + (y * cells // size)) % 2
            pixels += bytes((40, 200, 230) if on else (160, 60, 20))  # BGR
        pixels += b"\0" * pad
    header = struct.pack("<2sIHHI", b"BM", 54 + len(pixels), 0, 0, 54)
    info = struct.pack("<IiiHHIIiiII", 40, size, size, 1, 24, 0, len(pixels), 2835, 2835, 0, 0)
    return header + info + bytes(pixels)


def main(argv: list[str]) -> int:
    out_dir = Path(argv[0]) if argv else Path(__file__).resolve().parent
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "sample.x").write_bytes(sample_text().encode("ascii"))
    (out_dir / "checker.bmp").write_bytes(checker_bmp())
    print(f"wrote {out_dir / 'sample.x'} and {out_dir / 'checker.bmp'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
