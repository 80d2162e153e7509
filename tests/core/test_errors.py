# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input gives one clear XFileError naming the file, the position, what was expected and found."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from xfile_core import XFileError, read_bytes, read_file

HEADER = b"xof 0303txt 0032\n"


def error_of(data: bytes, source: str = "cube.x") -> str:
    with pytest.raises(XFileError) as info:
        read_bytes(data, source)
    return str(info.value)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"xo", "cube.x: byte 0x0: expected a 16-byte 'xof ' header, found 2 bytes"),
        (
            b"xOf 0303txt 0032",
            "cube.x: byte 0x0: expected magic 'xof ', found b'xOf ': not a DirectX .x file",
        ),
        (b"xof 0304txt 0032", "cube.x: byte 0x4: expected version 0302 or 0303, found '0304'"),
        (
            b"xof 0303cmp 0032",
            "cube.x: byte 0x8: expected format 'txt ', 'bin ', 'tzip' or 'bzip', found b'cmp '",
        ),
        (b"xof 0303txt 0016", "cube.x: byte 0xC: expected float size 0032 or 0064, found b'0016'"),
    ],
)
def test_header_errors(data, message):
    assert error_of(data) == message


def test_header_only_file_is_empty():
    scene = read_bytes(b"xof 0303bin 0032")
    assert scene.frames == [] and scene.meshes == []


def test_count_larger_than_the_data_names_line_column_and_member():
    text = HEADER + b"Frame f {\n  Mesh m {\n    1000000;\n    0;0;0;;\n  }\n}\n"
    assert error_of(text) == (
        "cube.x:4:5: expected 3000000 numbers for Mesh.vertices of Mesh m, only 3 follow"
    )


def test_unclosed_object_says_where_it_opened():
    assert error_of(HEADER + b"Frame outer {\n Frame inner {\n }\n") == (
        "cube.x:5:1: expected '}' to close Frame outer opened at cube.x:2:1"
    )


def test_face_index_out_of_range():
    text = HEADER + b"\nMesh tri { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,5;; }"
    assert error_of(text) == "cube.x:3:1: Mesh 'tri': face index 5 is out of range: there are 3 vertices"


def test_material_index_out_of_range():
    text = HEADER + (
        b"Mesh m { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;;\n"
        b" MeshMaterialList { 1; 1; 3;; Material { 1;1;1;1;; 0; 0;0;0;; 0;0;0;; } } }"
    )
    assert "material index 3 is out of range: there are 1 materials" in error_of(text)


def test_string_where_a_number_belongs():
    text = HEADER + b'Mesh m {\n 3; "x"; }'
    assert error_of(text) == 'cube.x:3:5: expected a number for Mesh.vertices of Mesh m, found string "x"'


def test_unclosed_string():
    assert error_of(HEADER + b'Material m { 1;1;1;1;; 0; 0;0;0;; 0;0;0;; TextureFilename { "abc } }') == (
        "cube.x:2:61: string is not closed: expected '\"' before the end of the data"
    )


def test_template_with_undeclared_member_type():
    text = HEADER + b"template T { <11111111-2222-3333-4444-555555555555> Unknown u; }"
    assert error_of(text) == "cube.x:2:53: template T: member type 'Unknown' is not a declared template"


def test_self_referencing_template_is_refused():
    text = HEADER + b"template Vector { <11111111-2222-3333-4444-555555555555> Vector v; }"
    assert "member type 'Vector' is not a declared template" in error_of(text)


def test_reference_to_nothing():
    text = HEADER + (
        b"Mesh m { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;;\n MeshMaterialList { 1; 1; 0;; { Nowhere } } }"
    )
    assert "MeshMaterialList: reference {Nowhere} does not name any Material in the file" in error_of(text)


def test_unexpected_character():
    assert error_of(HEADER + b"Frame f { @ }") == "cube.x:2:11: unexpected character '@'"


def test_binary_truncated_float_list_gives_byte_offset():
    data = b"xof 0303bin 0032" + struct.pack("<HI4s", 1, 4, b"Mesh") + struct.pack("<H", 10)
    data += struct.pack("<HII", 6, 1, 3) + struct.pack("<HI", 7, 9) + b"\0" * 8
    assert error_of(data) == "cube.x: byte 0x26: float list truncated: needs 36 bytes, 8 remain"


def test_binary_huge_count_is_not_an_allocation():
    data = b"xof 0303bin 0032" + struct.pack("<HI4s", 1, 4, b"Mesh") + struct.pack("<H", 10)
    data += struct.pack("<HI", 6, 0xFFFFFFFF)
    assert "integer list truncated: needs 17179869180 bytes" in error_of(data)


def test_binary_unknown_token():
    data = b"xof 0303bin 0032" + struct.pack("<H", 27)
    assert error_of(data) == "cube.x: byte 0x10: unknown binary token code 27"


def test_missing_file(tmp_path):
    with pytest.raises(XFileError, match="cannot read the file"):
        read_file(tmp_path / "nope.x")


@pytest.mark.parametrize(
    ("declaration", "expected"),
    [
        (
            b"template Mesh { <3D82AB44-62DA-11CF-AB39-0020AF71E433> DWORD nVertices;"
            b" array DWORD vertices[nVertices]; DWORD nFaces; array DWORD faces[nFaces]; [...] }",
            "cube.x:3:1: Mesh 'm' does not have the layout its template needs",
        ),
        (
            b"template Mesh { <3D82AB44-62DA-11CF-AB39-0020AF71E433> DWORD nVertices; [...] }",
            "cube.x:3:10: 6 numbers left over after the members of Mesh m",
        ),
        (
            b"template Matrix4x4 { <F6F23F45-7686-11CF-8F52-0040333594A3> array FLOAT matrix[3]; }\n"
            b"template FrameTransformMatrix { <F6F23F41-7686-11CF-8F52-0040333594A3>"
            b" Matrix4x4 frameMatrix; }",
            "cube.x:4:11: FrameTransformMatrix does not have the layout its template needs",
        ),
    ],
)
def test_standard_templates_redeclared_with_another_layout(declaration, expected):
    body = (
        b"Mesh m { 4; 1; 2; 3; 4; 1; 5; }"
        if b"Mesh" in declaration
        else b"Frame f { FrameTransformMatrix { 1.0, 0.0, 0.0;; } }"
    )
    assert error_of(HEADER + declaration + b"\n" + body).startswith(expected)


def test_overflowing_numbers():
    assert "must be an integer, found inf" in error_of(HEADER + b"Mesh m { 1e999; }")
    text = HEADER + b"template T { <11111111-2222-3333-4444-555555555555> array DWORD a[1e999]; }"
    assert "must be an integer" in error_of(text)


@pytest.mark.parametrize("index", [b"-1", b"-2147483648", b"3"])
def test_face_index_below_zero_or_at_the_count_is_out_of_range(index):
    text = HEADER + b"\nMesh tri { 3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,%s;; }" % index
    assert error_of(text) == (
        f"cube.x:3:1: Mesh 'tri': face index {int(index)} is out of range: there are 3 vertices"
    )


def test_binary_face_index_of_2_to_the_31_is_out_of_range():
    # DWORD 0x80000000 read as int32 is negative: the same message, not a huge index accepted
    body = struct.pack("<HI", 0x07, 9) + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    body += struct.pack("<HI", 0x06, 5) + struct.pack("<5I", 1, 3, 0, 1, 2**31)
    data = b"xof 0303bin 0032" + struct.pack("<HI", 0x01, 4) + b"Mesh" + struct.pack("<HI", 0x01, 3) + b"tri"
    data += struct.pack("<H", 0x0A) + struct.pack("<HI", 0x06, 1) + struct.pack("<I", 3) + body
    data += struct.pack("<H", 0x0B)
    assert error_of(data).endswith(f"face index {-(2**31)} is out of range: there are 3 vertices")


@pytest.mark.parametrize("time", [b"1.#INF00", b"-1.#INF00", b"1.#QNAN0", b"9007199254740992"])
def test_key_times_that_are_not_tick_counts(time):
    text = HEADER + (b"Frame b {}\nAnimationSet s { Animation { {b}\n"
                     b" AnimationKey { 2; 1; %s; 3; 0.0, 0.0, 0.0;;; } } }" % time)
    message = "key times must be whole tick counts, found a non-finite or huge one"
    if b"#" in time:  # MSVC specials read as 0: a tick count
        assert read_bytes(text).animation_sets[0].animations[0].keys[0].times.tolist() == [0]
    else:
        assert message in error_of(text)


COLOR_RGB = b"template ColorRGB { <D3E16E81-7835-11CF-8F52-0040333594A3> array FLOAT rgb[3]; }\n"


@pytest.mark.parametrize(("declaration", "specular"), [
    (b"", [0.25, -0.0, 2.0]),  # the standard struct of three FLOATs
    (COLOR_RGB, [0.25, -0.0, 2.0]),  # redeclared as an array: the same numbers, read the long way
])
def test_material_colors_and_matrices_read_alike_however_declared(declaration, specular):
    text = HEADER + declaration + (
        b"Material red { 1; 0.5; 0; 1;; 7; 0.25; -0.0; 2;; 0; 0; 0;; }\n"
        b"Frame f { FrameTransformMatrix { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 3, -0.0, 5, 1;; } }"
    )
    scene = read_bytes(text)
    material = scene.materials[0]
    assert material.face_color.tolist() == [1.0, 0.5, 0.0, 1.0] and material.face_color.dtype == np.float64
    assert material.specular_color.tolist() == specular and np.signbit(material.specular_color[1])
    matrix = scene.frames[0].matrix
    assert matrix.shape == (4, 4) and matrix.dtype == np.float64 and matrix[3].tolist() == [3, 0, 5, 1]
    assert np.signbit(matrix[3, 1])
