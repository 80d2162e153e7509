# SPDX-License-Identifier: GPL-3.0-or-later
"""The one place where `.x` coordinates meet Blender's, for both directions.

DirectX is left-handed: a file point is first mirrored in z, then rotated by
``bpy_extras.io_utils.axis_conversion(axis_forward, axis_up)`` (always a
rotation). With the defaults ``("-Z", "Y")`` a file point (x, y, z) lands at
Blender (x, z, y). Because the result is a mirror, winding order flips.

File matrices are row-vector (``v' = v @ M``); Blender's are column-vector.
"""

from __future__ import annotations

import numpy as np

_MIRROR_Z = np.diag([1.0, 1.0, -1.0])


def conversion(axis_forward: str = "-Z", axis_up: str = "Y") -> np.ndarray:
    """3x3 matrix taking file coordinates to Blender coordinates (column vectors)."""
    from bpy_extras.io_utils import axis_conversion

    rot = np.array(axis_conversion(from_forward=axis_forward, from_up=axis_up).to_3x3(), dtype=np.float64)
    return rot @ _MIRROR_Z


def flips_winding(conv: np.ndarray) -> bool:
    """True when the conversion is a mirror, so polygons must reverse their corners."""
    return bool(np.linalg.det(conv) < 0)


def _embed(conv: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = conv
    return out


def matrix_to_blender(file_matrix: np.ndarray, conv: np.ndarray) -> np.ndarray:
    """A file (row-vector) transform as a Blender (column-vector) 4x4 in converted space."""
    c4 = _embed(conv)
    return c4 @ np.asarray(file_matrix, dtype=np.float64).T @ np.linalg.inv(c4)


def matrix_from_blender(blender_matrix: np.ndarray, conv: np.ndarray) -> np.ndarray:
    """The inverse of :func:`matrix_to_blender`."""
    c4 = _embed(conv)
    return (np.linalg.inv(c4) @ np.asarray(blender_matrix, dtype=np.float64) @ c4).T
