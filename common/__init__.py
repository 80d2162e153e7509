# SPDX-License-Identifier: GPL-3.0-or-later
"""Rules the importer, the exporter, the entity files and x_convert share, without Blender.

Never imports bpy (ruff bans it here; tests/core imports every module with Blender blocked):
what is decided here can be tested in any Python.
"""
