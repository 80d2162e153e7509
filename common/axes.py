# SPDX-License-Identifier: GPL-3.0-or-later
"""The one place where `.x` coordinates meet Blender's, for both directions.

DirectX is left-handed: a file point is first mirrored in z, then rotated by
:func:`axis_conversion` (Blender's ``bpy_extras.io_utils.axis_conversion``, in numpy: always a
rotation). With the defaults ``("-Z", "Y")`` a file point (x, y, z) lands at
Blender (x, z, y). Because the result is a mirror, winding order flips.

File matrices are row-vector (``v' = v @ M``); Blender's are column-vector.
"""

from __future__ import annotations

import numpy as np

_MIRROR_Z = np.diag([1.0, 1.0, -1.0])
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0),
         "-X": (-1.0, 0.0, 0.0), "-Y": (0.0, -1.0, 0.0), "-Z": (0.0, 0.0, -1.0)}


def axis_conversion(forward: str = "Y", up: str = "Z") -> np.ndarray:
    """The rotation taking ``forward`` to Blender's forward (+Y) and ``up`` to its up (+Z): what
    ``bpy_extras.io_utils.axis_conversion(from_forward, from_up)`` gives, for the 24 choices
    of two perpendicular axes (ValueError for others)."""
    f, u = np.array(_AXES[forward]), np.array(_AXES[up])
    if f @ u != 0:
        raise ValueError(f"forward {forward} and up {up} are not perpendicular")
    return np.array([np.cross(f, u), f, u])


def conversion(axis_forward: str = "-Z", axis_up: str = "Y") -> np.ndarray:
    """3x3 matrix taking file coordinates to Blender coordinates (column vectors)."""
    return axis_conversion(axis_forward, axis_up) @ _MIRROR_Z


def apply_linear(rows: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``rows @ m.T`` for (n, 3) rows and a 3x3 ``m``, by einsum rather than ``@``.

    numpy hands a (n, 3) x (3, 3) product to BLAS: with some builds (the bpy 4.2 wheel's) it
    costs 0.1 s for 500k float32 rows where einsum takes 0.01 s, and OpenBLAS runs a large one
    on all its threads, which then spin for milliseconds after each call (about 7% of the CPU
    time of the real-file import benchmark went there). The values are the product's (bit for
    bit for the axis conversions, signed permutations times a scale)."""
    return np.einsum("ij,kj->ik", rows, m)


def flips_winding(conv: np.ndarray) -> bool:
    """True when the conversion is a mirror, so polygons must reverse their corners."""
    return bool(np.linalg.det(conv) < 0)


def embed(conv: np.ndarray) -> np.ndarray:
    """``conv`` as the 4x4 ``C`` of :func:`matrix_to_blender` (``C · Mᵀ · C⁻¹``), for callers that
    fold ``C`` and ``C⁻¹`` into factors of their own."""
    out = np.eye(4)
    out[:3, :3] = conv
    return out


_EMBEDDED: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}


def _embedded(conv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(C, C⁻¹) of ``conv``, computed once per conversion: LAPACK's inverse costs 0.1-0.4 ms a
    call on a busy machine, and an import converts one matrix per frame (481 in mak_running.x)."""
    key = np.asarray(conv, dtype=np.float64).tobytes()
    found = _EMBEDDED.get(key)
    if found is None:
        c4 = embed(conv)
        found = (c4, np.linalg.inv(c4))
        if len(_EMBEDDED) > 64:
            _EMBEDDED.clear()
        _EMBEDDED[key] = found
    return found


def matrix_to_blender(file_matrix: np.ndarray, conv: np.ndarray) -> np.ndarray:
    """File (row-vector) transforms, (4, 4) or (..., 4, 4), as Blender (column-vector) 4x4s in
    converted space; ``conv`` may hold the global scale."""
    c4, c4_inv = _embedded(conv)
    return c4 @ np.swapaxes(np.asarray(file_matrix, dtype=np.float64), -1, -2) @ c4_inv


def matrix_from_blender(blender_matrix: np.ndarray, conv: np.ndarray) -> np.ndarray:
    """The inverse of :func:`matrix_to_blender`."""
    c4, c4_inv = _embedded(conv)
    return np.swapaxes(c4_inv @ np.asarray(blender_matrix, dtype=np.float64) @ c4, -1, -2)
