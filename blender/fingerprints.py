# SPDX-License-Identifier: GPL-3.0-or-later
"""Fingerprints of Blender data: has the user edited what the importer made?"""

from __future__ import annotations

import zlib

import bpy
import numpy as np


def mesh_fingerprint(me: bpy.types.Mesh) -> str:
    """A fingerprint of a mesh's vertex positions and face count (is it still the tessellation?)."""
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    return f"{len(me.vertices)}:{len(me.polygons)}:{zlib.crc32(np.round(co, 5).tobytes()):08x}"
