# SPDX-License-Identifier: GPL-3.0-or-later
"""What the user meets in Blender: the import and export operators, their menu entries and
drag and drop."""

from __future__ import annotations


def register() -> None:
    from . import file_handler, operators

    operators.register()
    file_handler.register()


def unregister() -> None:
    from . import file_handler, operators

    file_handler.unregister()
    operators.unregister()
