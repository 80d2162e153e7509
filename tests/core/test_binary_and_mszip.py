# SPDX-License-Identifier: GPL-3.0-or-later
"""Binary tokens and MSZIP exactly as docs/format.md describes them."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from xfile_core import FaceList, Mesh, Scene, XFileError, read_bytes, write_bytes
from xfile_core.mszip import BLOCK_SIZE, compress, decompress

# The worked example of docs/format.md#binary-example: a triangle in 117 bytes, loaded by assimp.
TRIANGLE = bytes.fromhex(
    "786f66203033303362696e20303033320100040000004d6573680100030000007472 69".replace(" ", "")
    + "0a00"
    + "06000100000003000000"
    + "070009000000"
    + "00000000" * 3
    + "0000803f"
    + "00000000" * 2
    + "00000000"
    + "0000803f"
    + "00000000"
    + "0600050000000100000003000000"
    + "000000000100000002000000"
    + "0b00"
)


def test_worked_example_reads():
    assert len(TRIANGLE) == 117
    mesh = read_bytes(TRIANGLE).meshes[0]
    assert mesh.name == "tri"
    assert mesh.positions.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert mesh.faces.indices.tolist() == [0, 1, 2]


def test_writer_emits_the_worked_example_tokens():
    scene = Scene(
        meshes=[
            Mesh(
                name="tri",
                positions=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float),
                faces=FaceList.triangles([[0, 1, 2]]),
            )
        ]
    )
    data = write_bytes(scene, "bin", 32)
    assert data[:16] == TRIANGLE[:16]
    assert data.endswith(TRIANGLE[16:])  # templates come first, then exactly the example's object


def test_binary_64_bit_floats_are_eight_bytes():
    scene = Scene(
        meshes=[
            Mesh(name="m", positions=np.array([[0.1, 0.2, 0.3]] * 3), faces=FaceList.triangles([[0, 1, 2]]))
        ]
    )
    data = write_bytes(scene, "bin", 64)
    assert struct.pack("<HI", 7, 9) + np.array([0.1, 0.2, 0.3] * 3).tobytes() in data
    assert read_bytes(data).meshes[0].positions[0].tolist() == [0.1, 0.2, 0.3]


def test_strings_end_with_a_terminator_word():
    from xfile_core import Material

    scene = Scene(materials=[Material(name="m", texture_filename="a.bmp")])
    data = write_bytes(scene, "bin", 32)
    assert struct.pack("<HI", 2, 5) + b"a.bmp" + struct.pack("<H", 20) in data


def test_lists_split_anywhere_read_the_same():
    # mariorun.x style: one member per list, and a list boundary inside the vertex array.
    name = struct.pack("<HI4s", 1, 4, b"Mesh")
    body = (
        struct.pack("<HI", 3, 3)
        + struct.pack("<HI4f", 7, 4, 0, 0, 0, 1)
        + struct.pack("<HI5f", 7, 5, 0, 0, 0, 1, 0)
        + struct.pack("<HII", 6, 1, 1)
        + struct.pack("<HI4I", 6, 4, 3, 0, 1, 2)
    )
    data = b"xof 0303bin 0032" + name + b"\x0a\x00" + body + b"\x0b\x00"
    mesh = read_bytes(data).meshes[0]
    assert mesh.positions.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def test_mszip_blocks_are_chained_by_dictionary():
    payload = (b"Frame repeated_name_" * 5000)[:100_000]
    packed = compress(payload)
    (total,) = struct.unpack_from("<I", packed)
    assert total == len(payload) + 16
    blocks, pos = [], 4
    while pos < len(packed):
        raw, comp = struct.unpack_from("<HH", packed, pos)
        assert packed[pos + 4 : pos + 6] == b"CK" and raw <= BLOCK_SIZE
        blocks.append(packed[pos + 6 : pos + 4 + comp])
        pos += 4 + comp
    assert len(blocks) == 4
    # Block 2 refers back into block 1: it cannot be inflated alone.
    with pytest.raises(zlib.error):
        zlib.decompressobj(-15).decompress(blocks[1])
    assert decompress(b"\0" * 16 + packed, 16) == payload


@pytest.mark.parametrize("fmt", ["tzip", "bzip"])
def test_compressed_files_round_trip(fmt):
    scene = Scene(
        meshes=[
            Mesh(
                name="m",
                positions=np.random.default_rng(1).random((5000, 3)),
                faces=FaceList.triangles(np.arange(15000) % 5000),
            )
        ]
    )
    back = read_bytes(write_bytes(scene, fmt, 32))
    np.testing.assert_allclose(back.meshes[0].positions, scene.meshes[0].positions, atol=1e-6)


def test_broken_compressed_blocks():
    data = write_bytes(
        Scene(meshes=[Mesh(name="m", positions=np.zeros((3, 3)), faces=FaceList.triangles([[0, 1, 2]]))]),
        "bzip",
        32,
    )
    with pytest.raises(XFileError, match=r"byte 0x18: expected 'CK' block signature"):
        read_bytes(data[:24] + b"XX" + data[26:])
    with pytest.raises(XFileError, match="runs past the end of the file"):
        read_bytes(data[:-10])
    wrong_total = data[:16] + struct.pack("<I", 99999) + data[20:]
    with pytest.raises(XFileError, match="the file declares 99983"):
        read_bytes(wrong_total)
    flipped = bytearray(data)
    flipped[30] ^= 0xFF
    with pytest.raises(XFileError):
        read_bytes(bytes(flipped))
