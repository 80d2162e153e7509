# SPDX-License-Identifier: GPL-3.0-or-later
"""Enabling registers the operators, menus, FileHandler and CLI command; disabling removes them."""

from __future__ import annotations

import dataclasses
import importlib
import re
from pathlib import Path
from types import SimpleNamespace

import addon_utils
import bpy
import dev_extension
import pytest

IMPORT_OP = "IMPORT_SCENE_OT_directx_x"
EXPORT_OP = "EXPORT_SCENE_OT_directx_x"
HANDLER = "IO_FH_directx_x"


def _options_classes(addon):
    return (importlib.import_module(addon.__name__ + ".importer.options").ImportOptions,
            importlib.import_module(addon.__name__ + ".exporter.options").ExportOptions)


def _rna_defaults(op) -> dict:
    """Default of every value property of an operator, by identifier."""
    return {p.identifier: set(p.default_flag) if getattr(p, "is_enum_flag", False) else p.default
            for p in op.get_rna_type().properties if p.type not in {'POINTER', 'COLLECTION'}}


def test_package_is_the_extension_module(addon):
    assert addon.__name__ == "bl_ext.dev.io_scene_x"
    assert addon.__name__ in {a.module for a in bpy.context.preferences.addons}
    # Loaded through the symlink, so nothing may depend on the checkout's folder name.
    assert Path(addon.__file__).parent.name == "io_scene_x"


def test_operators_are_registered(addon):
    assert hasattr(bpy.types, IMPORT_OP)
    assert hasattr(bpy.types, EXPORT_OP)
    assert bpy.ops.import_scene.directx_x.get_rna_type().identifier == IMPORT_OP
    assert bpy.ops.export_scene.directx_x.get_rna_type().identifier == EXPORT_OP


def test_menu_entries(addon):
    assert addon.ui.operators.menu_func_import in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
    assert addon.ui.operators.menu_func_export in bpy.types.TOPBAR_MT_file_export._dyn_ui_initialize()


def test_file_handler(addon):
    fh = getattr(bpy.types, HANDLER)
    assert fh.bl_import_operator == "import_scene.directx_x"
    assert fh.bl_export_operator == "export_scene.directx_x"
    assert fh.bl_file_extensions == ".x"
    # No area in background mode: dropping is not offered.
    assert fh.poll_drop(bpy.context) is False


def test_collection_exporter_uses_our_operator(addon, clean_scene):
    col = bpy.data.collections.new("Props")
    clean_scene.collection.children.link(col)
    with bpy.context.temp_override(collection=col):
        assert bpy.ops.collection.exporter_add(name=HANDLER) == {'FINISHED'}
    props = col.exporters[0].export_properties
    assert props.format == "txt"
    assert props.float_size == "32"
    assert props.axis_forward == "-Z"


def test_multi_file_import_properties(addon):
    props = {p.identifier: p for p in bpy.ops.import_scene.directx_x.get_rna_type().properties}
    assert props["files"].type == 'COLLECTION'
    assert props["directory"].subtype == 'DIR_PATH'
    assert props["filter_glob"].default == "*.x;*.fpe"


@pytest.mark.parametrize("which", ["import", "export"])
def test_properties_map_to_options_with_the_same_defaults(addon, which):
    import_cls, export_cls = _options_classes(addon)
    cls, op = ((import_cls, bpy.ops.import_scene.directx_x) if which == "import"
               else (export_cls, bpy.ops.export_scene.directx_x))
    defaults = _rna_defaults(op)
    missing = [f.name for f in dataclasses.fields(cls) if f.name not in defaults]
    assert not missing, f"options without an operator property: {missing}"
    # The operator's own conversion of its default values gives the dataclass defaults.
    built = addon.ui.operators.options_from_properties(SimpleNamespace(**defaults), cls)
    assert built == cls()


def test_options_conversion_casts_and_keeps_values(addon):
    _, export_cls = _options_classes(addon)
    defaults = _rna_defaults(bpy.ops.export_scene.directx_x)
    values = dict(defaults, format="bzip", float_size="64", global_scale=2.5, collection="Props",
                  triangulate=True, axis_up="Z", axis_forward="Y")
    opts = addon.ui.operators.options_from_properties(SimpleNamespace(**values), export_cls)
    assert opts.format == "bzip"
    assert opts.float_size == 64 and isinstance(opts.float_size, int)
    assert (opts.global_scale, opts.collection, opts.triangulate) == (2.5, "Props", True)
    assert (opts.axis_forward, opts.axis_up) == ("Y", "Z")
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.format = "txt"


def test_enum_items_match_what_the_options_accept(addon):
    fmt = bpy.ops.export_scene.directx_x.get_rna_type().properties["format"]
    assert {i.identifier for i in fmt.enum_items} == {"txt", "bin", "tzip", "bzip"}
    size = bpy.ops.export_scene.directx_x.get_rna_type().properties["float_size"]
    assert {int(i.identifier) for i in size.enum_items} == {32, 64}
    bone_axes = bpy.ops.import_scene.directx_x.get_rna_type().properties["bone_axes"]
    assert {i.identifier for i in bone_axes.enum_items} == {"CHILD", "FILE"}


@pytest.mark.parametrize("which", ["import", "export"])
def test_every_visible_property_is_drawn_once(addon, which):
    ops = addon.ui.operators
    if which == "import":
        op, panels, top = bpy.ops.import_scene.directx_x, ops.IMPORT_PANELS, ops.IMPORT_TOP
    else:
        op, panels, top = bpy.ops.export_scene.directx_x, ops.EXPORT_PANELS, ops.EXPORT_TOP
    # Above the panels (Format, New Collection), then in the panels.
    drawn = [*top, *(name for _, names in panels for name in names)]
    visible = {p.identifier for p in op.get_rna_type().properties
               if not p.is_hidden and p.identifier not in {"rna_type", "filepath", "check_existing"}}
    assert sorted(drawn) == sorted(visible)


def test_cli_command_registered(addon):
    assert addon.cli._handle is not None


def test_no_hard_coded_package_name(repo_root):
    """The add-on must work under any package name: only relative imports of itself."""
    offenders = []
    for path in repo_root.rglob("*.py"):
        rel = path.relative_to(repo_root)
        if rel.parts[0] in {"tests", "scripts", "samples", "bench", "build"}:
            continue
        text = path.read_text(encoding="utf-8")
        if re.search(r"^\s*(from|import)\s+(io_scene_x|bl_ext)\b", text, re.MULTILINE):
            offenders.append(str(rel))
    assert not offenders


def test_disable_removes_everything_and_enable_restores(addon):
    try:
        addon_utils.disable(addon.__name__, default_set=True, handle_error=dev_extension.raise_error)
        assert not hasattr(bpy.types, IMPORT_OP)
        assert not hasattr(bpy.types, EXPORT_OP)
        assert not hasattr(bpy.types, HANDLER)
        assert addon.ui.operators.menu_func_import not in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
        assert addon.ui.operators.menu_func_export not in bpy.types.TOPBAR_MT_file_export._dyn_ui_initialize()
        assert addon.cli._handle is None
        assert addon.__name__ not in {a.module for a in bpy.context.preferences.addons}
    finally:
        addon_utils.enable(addon.__name__, default_set=True, handle_error=dev_extension.raise_error)
    assert hasattr(bpy.types, IMPORT_OP)
    assert hasattr(bpy.types, HANDLER)
    assert addon.cli._handle is not None
