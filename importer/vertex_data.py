# SPDX-License-Identifier: GPL-3.0-or-later
"""Extra per-vertex texture coordinates from DeclData and FVFData, numpy only
(docs/format.md#decldata-and-fvfdata).

Both store float bits in DWORDs: the values are reinterpreted with ``.view(np.float32)``,
never converted numerically (that is Assimp's bug). Two-component sets become UV layers
named ``TEXCOORD<n>`` (n: the DeclData usage index or the FVF set number); sets of 1, 3
or 4 components (cube-map skyboxes use 3) become point attributes of that name, because a
UV layer cannot hold them. Tangents and binormals are not kept: Blender derives them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..xfile_core.model import Mesh

# D3DDECLTYPE -> size in DWORDs (docs/format.md#decldata-and-fvfdata); index = enum value 0..16.
DECL_TYPE_DWORDS = (1, 2, 3, 4, 1, 1, 1, 2, 1, 1, 2, 1, 2, 1, 1, 1, 2)
DECL_FLOAT1, DECL_FLOAT2, DECL_FLOAT3, DECL_FLOAT4 = 0, 1, 2, 3
DECL_FLOAT16_2, DECL_FLOAT16_4 = 15, 16
USAGE_TEXCOORD = 5

FVF_NORMAL, FVF_PSIZE, FVF_DIFFUSE, FVF_SPECULAR = 0x10, 0x20, 0x40, 0x80
_FVF_SET_FLOATS = (2, 3, 4, 1)  # the 2 bits at 16 + 2i


def _as_words(data: np.ndarray) -> np.ndarray:
    """The DWORDs as uint32 (a reader may hand over int64: keep the low 32 bits)."""
    return np.asarray(data).astype(np.uint32, copy=False)


def _decl_values(words: np.ndarray, dtype: int) -> np.ndarray | None:
    """(V, k) float32 values of one DeclData element, or None if it is not a float type."""
    if dtype in (DECL_FLOAT1, DECL_FLOAT2, DECL_FLOAT3, DECL_FLOAT4):
        return np.ascontiguousarray(words).view(np.float32)
    if dtype in (DECL_FLOAT16_2, DECL_FLOAT16_4):
        return np.ascontiguousarray(words).view(np.float16).astype(np.float32)
    return None


def fvf_layout(fvf: int) -> tuple[int, list[int]]:
    """(DWORD offset of the first texture set, float count of every set) for an FVF code."""
    offset = (3 if fvf & FVF_NORMAL else 0) + sum(1 for bit in (FVF_PSIZE, FVF_DIFFUSE, FVF_SPECULAR)
                                                  if fvf & bit)
    n_sets = (fvf & 0xF00) >> 8
    return offset, [_FVF_SET_FLOATS[(fvf >> (16 + 2 * i)) & 3] for i in range(n_sets)]


def texcoord_sets(mesh: Mesh, n_vertices: int, label: str,
                  warn: Callable[[str], None]) -> list[tuple[str, np.ndarray]]:
    """Every extra texture-coordinate set as (name, (V, k) float32), DeclData first."""
    out: list[tuple[str, np.ndarray]] = []
    decl = mesh.decl_data
    if decl is not None and decl.elements and n_vertices:
        sizes = [DECL_TYPE_DWORDS[e.type] if 0 <= e.type < len(DECL_TYPE_DWORDS) else -1
                 for e in decl.elements]
        stride = sum(sizes)
        words = _as_words(decl.data)
        if min(sizes) < 0 or stride * n_vertices != len(words):
            warn(f"mesh {label}: DeclData does not hold {stride} DWORDs for each of its "
                 f"{n_vertices} vertices; ignored")
        else:
            table = words.reshape(n_vertices, stride)
            col = 0
            for element, size in zip(decl.elements, sizes, strict=True):
                if element.usage == USAGE_TEXCOORD:
                    values = _decl_values(table[:, col:col + size], element.type)
                    if values is not None:
                        out.append((f"TEXCOORD{element.usage_index}", values.reshape(n_vertices, -1)))
                col += size
    fvf = mesh.fvf_data
    if fvf is not None and n_vertices:
        offset, floats = fvf_layout(int(fvf.fvf))
        words = _as_words(fvf.data)
        stride = offset + sum(floats)
        if floats and stride * n_vertices != len(words):
            warn(f"mesh {label}: FVFData 0x{int(fvf.fvf):X} does not hold {stride} DWORDs for each "
                 f"of its {n_vertices} vertices; ignored")
        elif floats:
            table = np.ascontiguousarray(words.reshape(n_vertices, stride)).view(np.float32)
            col = offset
            for i, k in enumerate(floats):
                out.append((f"TEXCOORD{i}", table[:, col:col + k].copy()))
                col += k
    return out
