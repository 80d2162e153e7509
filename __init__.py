# SPDX-License-Identifier: GPL-3.0-or-later
"""DirectX .x import and export. Registration only: the work lives in the packages.

Blender's modules are imported when the extension registers, so the bpy-free packages
(``xfile_core``, ``common``, the entity files, x_convert's planning) load in a plain Python.
"""


def register():
    from . import cli, ui

    ui.register()
    cli.register()


def unregister():
    from . import cli, ui

    cli.unregister()
    ui.unregister()
