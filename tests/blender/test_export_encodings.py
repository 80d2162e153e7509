# SPDX-License-Identifier: GPL-3.0-or-later
"""One scene, every encoding and float size: the files read back as the same model."""

from __future__ import annotations

import numpy as np
import pytest
from test_export_assimp import gather_scene
from test_export_common import export, mod

ENCODINGS = [(f, s) for f in ("txt", "bin", "tzip", "bzip") for s in (32, 64)]


def dump(model) -> list:
    """Frames in order with their matrices and meshes' arrays."""
    out = []
    for frame, parent in model.all_frames():
        row = [frame.name, parent.name if parent else None, np.asarray(frame.matrix)]
        for m in frame.meshes:
            row += [m.name, np.asarray(m.positions), m.faces.sizes.tolist(), m.faces.indices.tolist(),
                    np.asarray(m.normals.vectors), np.asarray(m.uvs),
                    m.material_list.face_indexes.tolist() if m.material_list else None,
                    [(mt.name, np.asarray(mt.face_color), mt.power) for mt in
                     (m.material_list.materials if m.material_list else [])]]
        out.append(row)
    return out


def assert_close(a, b, atol):
    assert type(a) is type(b) or isinstance(a, np.ndarray) or isinstance(b, np.ndarray)
    if isinstance(a, list | tuple):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_close(x, y, atol)
    elif isinstance(a, np.ndarray | float):
        np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), atol=atol)
    else:
        assert a == b


@pytest.mark.parametrize(("fmt", "float_size"), ENCODINGS)
def test_every_encoding_reads_back_the_same_model(addon, clean_scene, xdir, fmt, float_size):
    gather_scene()
    reference = xdir / "ref.x"
    export(addon, reference, format="bin", float_size=64)
    path = xdir / f"s_{fmt}{float_size}.x"
    export(addon, path, format=fmt, float_size=float_size)
    read = mod(addon, "xfile_core").read_file
    # text keeps 6 decimals; binary 32-bit floats about 7 significant digits
    assert_close(dump(read(str(path))), dump(read(str(reference))), 1e-6 if fmt in ("bin", "bzip") else 2e-6)
