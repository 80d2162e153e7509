# SPDX-License-Identifier: GPL-3.0-or-later
"""FPS Creator and GameGuru entities (``.fpe``): the entity text and the maps it gives its model
(bpy-free), their import into Blender and their writing back beside an exported model."""
