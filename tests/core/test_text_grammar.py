# SPDX-License-Identifier: GPL-3.0-or-later
"""Lenient where real files are sloppy (docs/format.md#real-world-quirks), exact about the values."""

from __future__ import annotations

import numpy as np
import pytest

from xfile_core import read_bytes, read_tree_bytes

HEADER = b"xof 0303txt 0032\n"


def mesh_text(body: bytes) -> bytes:
    return HEADER + b"Mesh tri {\n" + body + b"\n}\n"


def test_canonical_separators():
    scene = read_bytes(mesh_text(b"3; 0.0;0.0;0.0;, 1.0;0.0;0.0;, 0.0;1.0;0.0;; 1; 3;0,1,2;;"))
    mesh = scene.meshes[0]
    assert mesh.positions.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert mesh.faces.sizes.tolist() == [3] and mesh.faces.indices.tolist() == [0, 1, 2]


@pytest.mark.parametrize(
    "body",
    [
        b"3;;;;;, 0;0;0;;;;, 1;0;0;,, 0;1;0;; 1;; 3;0,1,2;;;",  # extra separators (native accepts ;;;;;,)
        b"3 0 0 0 1 0 0 0 1 0 1 3 0 1 2",  # missing separators
        b"3; 0.0e0;0;0;, 1.0E+00;0;0;, 0;1.0e-0;0;; 1; 3;0,1,2;;",  # exponents, ints for floats
    ],
)
def test_sloppy_separators_read_the_same(body):
    mesh = read_bytes(mesh_text(body)).meshes[0]
    assert mesh.positions.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert mesh.faces.indices.tolist() == [0, 1, 2]


def test_msvc_special_values_read_as_zero_with_a_warning():
    scene = read_bytes(mesh_text(b"3; 1.#QNAN0;0;0;, -1.#IND00;0;0;, 0;1.#INF00;2.5;; 1; 3;0,1,2;;"))
    assert scene.meshes[0].positions.tolist() == [[0, 0, 0], [0, 0, 0], [0, 0, 2.5]]
    assert any("3 MSVC special values" in w for w in scene.warnings)


def test_comments_and_cr_only_line_endings():
    text = (
        HEADER + b"// a comment\r# another\rMesh tri { // after a brace\r 3; 0;0;0;, 1;0;0;,\r"
        b" # mid-data comment\r 0;1;0;; 1; 3;0,1,2;; }\r"
    )
    mesh = read_bytes(text).meshes[0]
    assert mesh.positions[2].tolist() == [0, 1, 0]


@pytest.mark.parametrize("name", ["mesh-tail", "Cube.001", "3dsBox", "_x9"])
def test_names_real_files_use(name):
    scene = read_bytes(HEADER + f"Frame {name} {{ }}".encode())
    assert scene.frames[0].name == name


def test_stray_closing_brace_at_end_is_a_warning():
    scene = read_bytes(HEADER + b"Frame a { }\n}\n")
    assert [f.name for f in scene.frames] == ["a"]
    assert any("stray '}'" in w and ":3:1:" in w for w in scene.warnings)


def test_undeclared_objects_are_skipped_with_one_warning():
    text = HEADER + b'Frame a { FrameMeshName { 1; "x"; { b } } FrameMeshName { 2; } }\nFrame b { }\n'
    scene = read_bytes(text, "scene.x")
    assert [f.name for f in scene.frames] == ["a", "b"]
    assert scene.warnings == ["scene.x:2:11: undeclared template 'FrameMeshName': 2 objects skipped"]


def test_texture_filename_spelling_and_material_references():
    text = (
        HEADER
        + b"""
Material Shared { 1;0;0;1;; 10; 0;0;0;; 0;0;0;; TextureFileName { "misc\\\\ground.bmp"; } }
Mesh m { 3; 0;0;0;, 1;0;0;, 0;1;0;; 2; 3;0,1,2;, 3;0,2,1;;
  MeshMaterialList { 2; 1; 1;; { Shared } Material Local { 0;0;1;1;; 1; 0;0;0;; 0;0;0;; } }
}
"""
    )
    scene = read_bytes(text)
    mlist = scene.meshes[0].material_list
    assert mlist.materials[0] is scene.materials[0]
    assert scene.materials[0].texture_filename == "misc\\\\ground.bmp"  # backslashes kept as written
    assert mlist.materials[1].face_color.tolist() == [0, 0, 1, 1]
    assert mlist.per_face(2).tolist() == [1, 1]  # nFaceIndexes = 1 repeats its index


def test_references_by_guid_and_object_guids():
    text = HEADER + (
        b"Mesh m { <11111111-2222-3333-4444-555555555555> 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; }\n"
        b"Frame f { { <11111111-2222-3333-4444-555555555555> } }\n"
    )
    scene = read_bytes(text)
    assert scene.frames[0].meshes[0] is scene.meshes[0]
    assert read_tree_bytes(text).objects[0].guid == "11111111-2222-3333-4444-555555555555"


def test_file_template_declarations_extend_and_override():
    text = (
        HEADER
        + b"""
template Boolean { <4885AE61-78E8-11cf-8F52-0040333594A3> WORD truefalse; }
template KeyValuePair { <26e6b1c3-3d4d-4a1d-a437-b33668ffa1c2> STRING key; STRING value; }
template Holder { <26e6b1c3-3d4d-4a1d-a437-b33668ffa1c3> DWORD n; array KeyValuePair pairs[n]; [...] }
Holder h { 2; "a"; "1";, "b"; "2";; Boolean { 1; } }
"""
    )
    doc = read_tree_bytes(text)
    assert [t.name for t in doc.templates] == ["Boolean", "KeyValuePair", "Holder"]
    holder = doc.objects[0]
    assert holder.members["pairs"] == [{"key": "a", "value": "1"}, {"key": "b", "value": "2"}]
    assert holder.children[0].members == {"truefalse": 1}


def test_variant_member_names_read_by_position():
    # kid.x declares Mesh with a member named 'naces' instead of 'faces'.
    text = (
        HEADER
        + b"""
template Mesh { <3D82AB44-62DA-11CF-AB39-0020AF71E433> DWORD nVertices; array Vector vertices[nVertices];
  DWORD nFaces; array MeshFace naces[nFaces]; [...] }
Mesh m { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; }
"""
    )
    assert read_bytes(text).meshes[0].faces.indices.tolist() == [0, 1, 2]


def test_mixed_polygon_sizes_keep_ngons():
    body = b"5; 0;0;0;, 1;0;0;, 1;1;0;, 0;1;0;, 2;2;0;; 3; 4;0,1,2,3;, 3;1,4,2;, 5;0,1,4,2,3;;"
    faces = read_bytes(mesh_text(body)).meshes[0].faces
    assert faces.sizes.tolist() == [4, 3, 5]
    assert faces.indices.tolist() == [0, 1, 2, 3, 1, 4, 2, 0, 1, 4, 2, 3]
    assert faces.starts.tolist() == [0, 4, 7]


def test_64_bit_text_keeps_doubles():
    text = b"xof 0302txt 0064\nMesh m { 3; 0.123456789012;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;; }"
    scene = read_bytes(text)
    assert scene.version == "0302"
    assert scene.meshes[0].positions[0, 0] == pytest.approx(0.123456789012, abs=1e-15)
    assert np.isclose(scene.meshes[0].positions[1, 0], 1.0)


def test_material_list_warnings_name_the_mesh():
    text = HEADER + (
        b"Mesh Box { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;;\n"
        b" MeshMaterialList { 2; 3; 0,0,0;; Material { 1;1;1;1;; 0; 0;0;0;; 0;0;0;; } } }"
    )
    assert read_bytes(text).warnings == [
        "the material list of mesh 'Box' has 3 face indexes for 1 faces",
        "the material list of mesh 'Box' declares 2 materials and holds 1",
    ]
