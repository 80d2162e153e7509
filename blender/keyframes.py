# SPDX-License-Identifier: GPL-3.0-or-later
"""Keyframe enum values as ``foreach_get`` and ``foreach_set`` give and take them (the same in
Blender 4.2 .. 5.x): bulk key data is read and written as these integers, not as names."""

from __future__ import annotations

# Keyframe.interpolation
CONSTANT, LINEAR, BEZIER, ELASTIC = 0, 1, 2, 7
# Keyframe.type: contract.ADDED_KEY_TYPE, the keys the importer adds between the file's keys.
GENERATED = 5
