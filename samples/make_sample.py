"""Write the bundled sample: samples/sample.x and the texture it names, samples/checker.bmp.

Pure Python on purpose (no bpy, no codec), so the sample does not depend on the
code it is meant to exercise. The text follows FORMAT.md §2.4: every value is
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
"""

# Outward normal of each cube side, in the file's left-handed, y-up space.
SIDES = [(0, 0, -1), (0, 0, 1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)]
# Sides 0-3 use the textured material, top and bottom the plain red one.
SIDE_MATERIAL = [1, 1, 1, 1, 0, 0]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _f(x: float) -> str:
    return f"{x:.6f}"


def cube(half: float = 1.0):
    """24 vertices (4 per side, so UVs can differ per side), 6 quads, 6 normals, 24 UVs."""
    positions, faces, uvs = [], [], []
    for n in SIDES:
        up = (0, 0, 1) if n[1] else (0, 1, 0)
        right = _cross(n, up)
        base = len(positions)
        # Top-left, top-right, bottom-right, bottom-left seen from outside: clockwise, Direct3D's
        # front-face winding in a left-handed space.
        for sr, su, uv in ((-1, 1, (0, 0)), (1, 1, (1, 0)), (1, -1, (1, 1)), (-1, -1, (0, 1))):
            positions.append(tuple(half * (n[i] + sr * right[i] + su * up[i]) for i in range(3)))
            uvs.append(uv)
        faces.append((base, base + 1, base + 2, base + 3))
    for (a, b, c, _), n in zip(faces, SIDES, strict=True):
        e1 = [positions[b][i] - positions[a][i] for i in range(3)]
        e2 = [positions[c][i] - positions[a][i] for i in range(3)]
        assert sum(x * y for x, y in zip(_cross(e1, e2), n, strict=True)) > 0, "winding must face out"
    return positions, faces, SIDES, uvs


def _vectors(rows, indent: str) -> str:
    # Struct elements: each value ends with ';', elements are separated by ',', the list ends with ';'.
    items = [indent + ";".join(_f(x) for x in row) + ";" for row in rows]
    return ",\n".join(items) + ";\n"


def _faces(faces, indent: str) -> str:
    items = [f"{indent}{len(f)};" + ",".join(str(i) for i in f) + ";" for f in faces]
    return ",\n".join(items) + ";\n"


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


def sample_text() -> str:
    """The whole sample file as text."""
    positions, faces, normals, uvs = cube()
    a = math.radians(30.0)
    c, s = math.cos(a), math.sin(a)
    # Row-vector matrices (v' = v M), translation in the last row, as in every .x file.
    root = [(1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)]
    cube_m = [(c, 0, -s, 0), (0, 1, 0, 0), (s, 0, c, 0), (0, 1, 0, 1)]

    out = ["xof 0303txt 0032\n", "// io_scene_x sample: written by samples/make_sample.py\n\n",
           TEMPLATES, "\n"]
    out.append("Frame Root {\n FrameTransformMatrix {\n" + _matrix(root, "  ") + " }\n\n")
    out.append(" Frame Cube {\n  FrameTransformMatrix {\n" + _matrix(cube_m, "   ") + "  }\n\n")
    out.append("  Mesh CubeMesh {\n")
    out.append(f"   {len(positions)};\n" + _vectors(positions, "   "))
    out.append(f"   {len(faces)};\n" + _faces(faces, "   "))
    out.append("\n   MeshNormals {\n")
    out.append(f"    {len(normals)};\n" + _vectors(normals, "    "))
    out.append(f"    {len(faces)};\n" + _faces([(i,) * 4 for i in range(len(faces))], "    "))
    out.append("   }\n\n   MeshTextureCoords {\n")
    out.append(f"    {len(uvs)};\n" + _vectors(uvs, "    "))
    out.append("   }\n\n   MeshMaterialList {\n")
    out.append(f"    2;\n    {len(faces)};\n    " + ",".join(map(str, SIDE_MATERIAL)) + ";\n")
    body = _material("Red", (0.8, 0.1, 0.1, 1.0), 20.0, (0.5, 0.5, 0.5), (0.0, 0.0, 0.0), None)
    body += _material("Checker", (1.0, 1.0, 1.0, 1.0), 8.0, (0.2, 0.2, 0.2), (0.0, 0.0, 0.0), "checker.bmp")
    out.append("\n".join("  " + line if line else line for line in body.split("\n")))
    out.append("   }\n  }\n }\n}\n")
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
