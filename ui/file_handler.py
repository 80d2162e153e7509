# SPDX-License-Identifier: GPL-3.0-or-later
"""Drag and drop of .x files (and FPS Creator .fpe entities), and the Collection Exporters entry."""

import bpy
from bpy_extras.io_utils import poll_file_object_drop


class IO_FH_directx_x(bpy.types.FileHandler):
    bl_idname = "IO_FH_directx_x"
    bl_label = "DirectX"
    bl_import_operator = "import_scene.directx_x"
    bl_export_operator = "export_scene.directx_x"
    bl_file_extensions = ".x"

    @classmethod
    def poll_drop(cls, context):
        return poll_file_object_drop(context)


class IO_FH_fpscreator_fpe(bpy.types.FileHandler):
    """Dropping an entity imports it (import only: the export writes the .fpe as an option)."""

    bl_idname = "IO_FH_fpscreator_fpe"
    bl_label = "FPS Creator Entity"
    bl_import_operator = "import_scene.directx_x"
    bl_file_extensions = ".fpe"

    @classmethod
    def poll_drop(cls, context):
        return poll_file_object_drop(context)


def register() -> None:
    bpy.utils.register_class(IO_FH_directx_x)
    bpy.utils.register_class(IO_FH_fpscreator_fpe)


def unregister() -> None:
    bpy.utils.unregister_class(IO_FH_fpscreator_fpe)
    bpy.utils.unregister_class(IO_FH_directx_x)
