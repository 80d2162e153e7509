# SPDX-License-Identifier: GPL-3.0-or-later
"""Import `.x` scenes into Blender: ``import_file(context, filepath, options) -> ImportResult``.

The passes (``build_*``: meshes, hierarchy, materials, armatures, animation, custom data) run
in :mod:`.run`. This package imports Blender's modules only when they are first used, so the
bpy-free planners (geometry, skeleton, patches, vertex_data, options) load in a plain Python.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..xfile_core import XFileError
    from .options import ImportOptions
    from .run import ImportResult, import_file, import_scene

__all__ = ["ImportOptions", "ImportResult", "XFileError", "import_file", "import_scene"]
_WHERE = {"ImportOptions": "options", "ImportResult": "run", "import_file": "run", "import_scene": "run"}


def __getattr__(name: str):
    if name == "XFileError":
        from ..xfile_core import XFileError

        return XFileError
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
