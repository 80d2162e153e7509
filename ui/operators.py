# SPDX-License-Identifier: GPL-3.0-or-later
"""Import and export operators: properties -> typed options; errors -> reports.

No ``from __future__ import annotations`` here: Blender reads the property
annotations as live objects. The importer, exporter and codec are imported
in ``execute()`` so that enabling the add-on stays cheap.
"""

import dataclasses
import os
import traceback

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    StringProperty,
)
from bpy_extras.io_utils import ExportHelper, ImportHelper, orientation_helper, path_reference_mode

from ..xfile_core.header import FORMATS

_FORMAT_LABELS = {
    "txt": ("Text", "Plain text (xof ... txt)"),
    "bin": ("Binary", "Binary tokens (xof ... bin)"),
    "tzip": ("Compressed Text", "MSZIP-compressed text (xof ... tzip)"),
    "bzip": ("Compressed Binary", "MSZIP-compressed binary (xof ... bzip)"),
}
FORMAT_ITEMS = [(fmt, *_FORMAT_LABELS[fmt]) for fmt in FORMATS]
FLOAT_ITEMS = [
    ("32", "32-bit", "Single-precision floats, what most DirectX 9 tools expect"),
    ("64", "64-bit", "Double-precision floats"),
]
TEXT_ENCODING_ITEMS = [
    ("auto", "Auto", "UTF-8 where the text is valid UTF-8, else Shift-JIS, else Windows-1252"),
    ("utf-8", "UTF-8", "Unicode text"),
    ("shift-jis", "Shift-JIS", "Japanese (code page 932), as Japanese DirectX 9 tools write it"),
    ("windows-1252", "Windows-1252", "Western European (code page 1252)"),
]
TIME_BASE_ITEMS = [
    ("AUTO", "Auto", "AnimTicksPerSecond when the file has it; frame numbers when the key times step by 1 "
     "(FPS Creator, Dark Basic, Blitz3D); else 4800 ticks per second (the DirectX default)"),
    ("TICKS", "Ticks per Second", "Key times are ticks at the rate given below"),
    ("FRAMES", "Frame Numbers", "Key times are frame numbers (Irrlicht plays them so)"),
]
BONE_AXES_ITEMS = [
    ("CHILD", "Point at Child", "Bone tails point at their only child, like bones built in Blender"),
    ("FILE", "Keep File Axes", "Keep the bone orientation the file's frame matrices give"),
]


OBJECT_TYPE_ITEMS = [
    ("EMPTY", "Empty", "Empties, written as frames without a mesh"),
    ("CAMERA", "Camera", "Cameras, written as frames (only where an exported object hangs below them)"),
    ("LIGHT", "Light", "Lights, written as frames (only where an exported object hangs below them)"),
    ("ARMATURE", "Armature", "Armatures, written as bone frames with the skins that use them"),
    ("MESH", "Mesh", "Mesh objects"),
    ("OTHER", "Other", "Other geometry (curves, surfaces, text, metaballs), converted to meshes"),
]
ALL_OBJECT_TYPES = {item[0] for item in OBJECT_TYPE_ITEMS}

# The .x file is left-handed (DirectX): its z is mirrored before (import) or after (export) the
# axis choice, which then maps right-handed axes to right-handed axes.
IMPORT_AXIS_TOOLTIPS = {
    "axis_forward": "The file's axis that becomes Blender's forward (-Y) axis. The file is left-handed: "
                    "its z is mirrored first, and this choice then applies to the mirrored axes",
    "axis_up": "The file's axis that becomes Blender's up (+Z) axis. The file is left-handed: its z is "
               "mirrored first, and this choice then applies to the mirrored axes",
}
EXPORT_AXIS_TOOLTIPS = {
    "axis_forward": "The file's axis that Blender's forward (-Y) axis becomes. The file is left-handed: "
                    "its z is mirrored first (reading the file's axes as right-handed), and this choice "
                    "applies to those mirrored axes",
    "axis_up": "The file's axis that Blender's up (+Z) axis becomes. The file is left-handed: its z is "
               "mirrored first (reading the file's axes as right-handed), and this choice applies to "
               "those mirrored axes",
}


def axis_tooltips(tooltips: dict[str, str]):
    """After ``orientation_helper``: give its Forward/Up properties descriptions that mention the mirror."""

    def wrap(cls):
        for name, text in tooltips.items():
            prop = cls.__annotations__[name]
            cls.__annotations__[name] = prop.function(**{**prop.keywords, "description": text})
        return cls

    return wrap


def options_from_properties(op: bpy.types.Operator, options_cls: type):
    """Build the frozen options dataclass from the operator properties of the same names."""
    values = {}
    for f in dataclasses.fields(options_cls):
        # Cast to the dataclass default's type: enum strings such as "32" become ints, flag sets frozensets.
        values[f.name] = type(f.default)(getattr(op, f.name))
    return options_cls(**values)


# What the file browser's side panel shows: these above the panels, then collapsible sections;
# every visible property once.
IMPORT_TOP = ("new_collection",)
IMPORT_PANELS = (
    ("Transform", ("global_scale", "axis_forward", "axis_up")),
    ("Geometry", ("use_file_normals", "merge_duplicates", "empties_for_frames")),
    ("Textures", ("texture_folders",)),
    ("Armature", ("import_skin", "bone_axes")),
    ("Animation", ("import_animation", "time_base", "ticks_per_second", "set_frame_rate")),
    ("File", ("text_encoding", "patch_tessellation")),
)
# The Format choice is drawn above the panels, as FBX draws its Path Mode.
EXPORT_TOP = ("format", "float_size")
# What only the file browser shows: in a Collection Exporter the collection is the choice.
FILE_BROWSER_ONLY = ("selection_only", "visible_only", "use_active_collection", "collection")
EXPORT_PANELS = (
    ("Target", ("target",)),
    ("Include", ("selection_only", "visible_only", "use_active_collection", "collection", "object_types")),
    ("Transform", ("global_scale", "axis_forward", "axis_up")),
    ("Geometry", ("apply_modifiers", "triangulate", "export_normals", "export_uvs", "export_colors",
                  "instance_meshes")),
    ("Materials", ("export_materials", "path_mode")),
    ("Armature and Animation", ("export_skin", "deform_bones_only", "max_bone_weights", "export_animation",
                                "animation_sets", "sample_every_frame", "time_base", "one_timeline")),
    ("File", ("text_encoding", "write_fpe")),
)


def export_panels(is_file_browser: bool) -> tuple:
    """EXPORT_PANELS as drawn: outside the file browser (Collection Exporters) without FILE_BROWSER_ONLY."""
    if is_file_browser:
        return EXPORT_PANELS
    return tuple((title, tuple(n for n in names if n not in FILE_BROWSER_ONLY))
                 for title, names in EXPORT_PANELS)


def is_file_browser(context) -> bool:
    """True when the operator is drawn in the file browser (not in a Collection Exporter's panel)."""
    space = getattr(context, "space_data", None)
    return space is not None and space.type == 'FILE_BROWSER'


def draw_panels(op: bpy.types.Operator, layout: bpy.types.UILayout, panels) -> None:
    """Lay the operator's properties out in collapsible panels (UILayout.panel, Blender 4.1+)."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    for title, names in panels:
        header, body = layout.panel(f"{op.bl_idname}.{title}", default_closed=title != panels[0][0])
        header.label(text=title)
        if body:
            for name in names:
                body.prop(op, name)


def _target_items():
    from ..exporter.targets import TARGETS

    return [(t.key, t.label, t.description) for t in TARGETS]


def _apply_target(op, context) -> None:
    """Set the options the chosen target controls; the user can still change each afterwards.
    A scene imported from .x keeps its file's size (exporter/targets.py)."""
    from ..exporter.targets import imported_scale, target_values

    imported = imported_scale(getattr(context, "scene", None))
    for name, value in target_values(op.target, imported).items():
        setattr(op, name, str(value) if isinstance(getattr(op, name), str) else value)


def _reasons(errors: list[str], warnings: dict[str, None], report) -> None:
    for w in warnings:
        report({'WARNING'}, w)
    for e in errors:
        report({'ERROR'}, e)



def _unexpected(path: str, error: Exception) -> str:
    """The one-line report of an error that is not the file's fault."""
    if isinstance(error, MemoryError):  # the machine's limit, not a bug: say what to do
        return f"{path}: not enough memory for this file (close other programs or free memory, then retry)"
    return (f"{path}: unexpected {type(error).__name__}: {error} "
            "(this is a bug in the DirectX add-on; the full trace is in the system console)")

@axis_tooltips(IMPORT_AXIS_TOOLTIPS)
@orientation_helper(axis_forward='-Z', axis_up='Y')
class IMPORT_SCENE_OT_directx_x(bpy.types.Operator, ImportHelper):
    """Import DirectX .x files (text, binary or compressed), or FPS Creator / GameGuru .fpe entities"""

    bl_idname = "import_scene.directx_x"
    bl_label = "Import DirectX"
    bl_options = {'REGISTER', 'UNDO', 'PRESET'}

    filename_ext = ".x"
    filter_glob: StringProperty(default="*.x;*.fpe", options={'HIDDEN'})
    directory: StringProperty(subtype='DIR_PATH', options={'HIDDEN', 'SKIP_PRESET'})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={'HIDDEN', 'SKIP_PRESET'})

    global_scale: FloatProperty(
        name="Scale", description="Scale the whole scene by this factor",
        default=1.0, min=1e-6, max=1e6, soft_min=0.001, soft_max=1000.0)
    use_file_normals: BoolProperty(
        name="File Normals",
        description="Use the normals stored in the file as custom normals; off lets Blender compute them",
        default=True)
    merge_duplicates: BoolProperty(
        name="Merge Split Vertices",
        description="Weld the vertices that the file split at UV seams, using its VertexDuplicationIndices",
        default=False)
    empties_for_frames: BoolProperty(
        name="Empties for Frames",
        description="Create an empty for every frame that holds no mesh, so the hierarchy is kept "
                    "(frames holding custom data objects always get one, to keep that data)",
        default=True)
    texture_folders: StringProperty(
        name="Texture Folders",
        description="More folders to look for textures in, separated by ';' (the model's folder, the "
                    "folders above it and its textures folders are always searched)",
        default="")
    import_skin: BoolProperty(
        name="Skin", description="Import SkinWeights as an armature with vertex groups", default=True)
    bone_axes: EnumProperty(
        name="Bone Axes", description="How to orient the bones built from frames",
        items=BONE_AXES_ITEMS, default="CHILD")
    import_animation: BoolProperty(
        name="Animation", description="Import AnimationSets as actions", default=True)
    time_base: EnumProperty(
        name="Time Base", description="What the file's key times count; the import says which it used",
        items=TIME_BASE_ITEMS, default="AUTO")
    ticks_per_second: FloatProperty(
        name="Ticks per Second",
        description="Key time units per second, with Time Base 'Ticks per Second' (D3DX's default: 4800)",
        default=0.0, min=0.0, soft_max=10000.0)
    set_frame_rate: BoolProperty(
        name="Set Frame Rate",
        description="When the keys sit on a regular grid, set the scene's frame rate so that they land on "
                    "whole frames (keys between frames keep their fractional frame)",
        default=True)
    text_encoding: EnumProperty(
        name="Text Encoding", description="How names and strings in the file are decoded",
        items=TEXT_ENCODING_ITEMS, default="auto")
    patch_tessellation: IntProperty(
        name="Patch Tessellation",
        description="Segments along each edge of a PatchMesh patch (Bézier surfaces become meshes)",
        default=8, min=1, soft_max=64, max=256)
    new_collection: BoolProperty(
        name="New Collection",
        description="Import each file into a new collection named after it, inside the active collection",
        default=False)

    def to_options(self):
        """The typed ImportOptions for the current property values."""
        from ..importer.options import ImportOptions

        return options_from_properties(self, ImportOptions)

    def invoke(self, context, event):
        return ImportHelper.invoke_popup(self, context)

    def draw(self, context):
        self.layout.use_property_split = True
        for name in IMPORT_TOP:
            self.layout.prop(self, name)
        draw_panels(self, self.layout, IMPORT_PANELS)

    def paths(self) -> list[str]:
        """The files to import: every selected file, or ``filepath`` alone."""
        names = [f.name for f in self.files if f.name]
        if names:
            return [os.path.join(self.directory, n) for n in names]
        return [self.filepath]

    def execute(self, context):
        from ..common.file_checks import not_regular
        from ..fpe.build import import_fpe
        from ..importer import import_file
        from ..xfile_core import XFileError

        options = self.to_options()
        paths = self.paths()
        errors: list[str] = []
        warnings: dict[str, None] = {}  # ordered set: each warning is reported once
        wm = context.window_manager
        wm.progress_begin(0, len(paths))
        try:
            for i, path in enumerate(paths):
                try:
                    odd = not_regular(path)  # a named pipe or a device would block the read
                    if odd:
                        raise XFileError(odd, source=path)
                    # One bar over all files: file i fills the range [i, i + 1].
                    load = import_fpe if path.lower().endswith(".fpe") else import_file
                    result = load(context, path, options, progress=lambda f, i=i: wm.progress_update(i + f))
                except (XFileError, OSError) as e:
                    errors.append(str(e))
                except Exception as e:  # a bug of ours: say so in one line, keep the trace in the console
                    traceback.print_exc()
                    errors.append(_unexpected(path, e))
                else:
                    warnings.update(dict.fromkeys(result.warnings))
                    for line in getattr(result, "infos", ()):
                        self.report({'INFO'}, f"{os.path.basename(path)}: {line}")
                wm.progress_update(i + 1)
        finally:
            wm.progress_end()
        _reasons(errors, warnings, self.report)
        return {'CANCELLED'} if len(errors) == len(paths) else {'FINISHED'}


@axis_tooltips(EXPORT_AXIS_TOOLTIPS)
@orientation_helper(axis_forward='-Z', axis_up='Y')
class EXPORT_SCENE_OT_directx_x(bpy.types.Operator, ExportHelper):
    """Export the scene, the selection or a collection to a DirectX .x file"""

    bl_idname = "export_scene.directx_x"
    bl_label = "Export DirectX"
    bl_options = {'PRESET'}

    filename_ext = ".x"
    filter_glob: StringProperty(default="*.x", options={'HIDDEN'})
    # A preset, not an option: choosing one sets the options below (exporter/targets.py).
    target: EnumProperty(
        name="Target", description="Set the options below to what this consumer of .x files reads",
        items=_target_items(), default="D3DX", update=_apply_target)
    # Set by Blender's Collection Exporters to the collection's name.
    collection: StringProperty(
        name="Source Collection", description="Export only this collection (empty: the scene)", default="")

    global_scale: FloatProperty(
        name="Scale", description="Scale the whole scene by this factor",
        default=1.0, min=1e-6, max=1e6, soft_min=0.001, soft_max=1000.0)
    selection_only: BoolProperty(
        name="Selected Only", description="Export only the selected objects", default=False)
    visible_only: BoolProperty(
        name="Visible Only", description="Export only objects visible in the viewport", default=False)
    apply_modifiers: BoolProperty(
        name="Apply Modifiers", description="Export the evaluated meshes, with modifiers applied",
        default=True)
    write_fpe: BoolProperty(
        name="Write Entity (.fpe)",
        description="Also write the FPS Creator / GameGuru entity (.fpe) the exported objects were imported "
                    "from, beside the .x file, with every field it had and this file as its model",
        default=False)
    triangulate: BoolProperty(
        name="Triangulate", description="Write triangles only (some old loaders need them)", default=False)
    export_normals: BoolProperty(
        name="Normals", description="Write MeshNormals with the meshes' corner normals", default=True)
    export_uvs: BoolProperty(
        name="UVs", description="Write the active UV map as MeshTextureCoords", default=True)
    export_colors: BoolProperty(
        name="Vertex Colors", description="Write the active color attribute as MeshVertexColors",
        default=True)
    export_materials: BoolProperty(
        name="Materials", description="Write materials and their base color textures", default=True)
    path_mode: path_reference_mode
    use_active_collection: BoolProperty(
        name="Active Collection",
        description="Export only objects from the active collection (and its children)", default=False)
    object_types: EnumProperty(
        name="Object Types", description="Which kinds of object to export", items=OBJECT_TYPE_ITEMS,
        options={'ENUM_FLAG'}, default=ALL_OBJECT_TYPES)
    deform_bones_only: BoolProperty(
        name="Only Deform Bones",
        description="Write only the bones that deform (and the bones above them), leaving out control "
                    "and mechanism bones of rigs such as Rigify; objects parented to a left-out bone hang "
                    "below the nearest written one",
        default=False)
    export_skin: BoolProperty(
        name="Skin", description="Write armatures as frames and vertex groups as SkinWeights", default=True)
    max_bone_weights: IntProperty(
        name="Max Bone Weights",
        description="Keep only each vertex's strongest bone weights, renormalized (0: all of them). "
                    "Engines that skin on the GPU (XNA/MonoGame, Luanti, GameGuru) take 4",
        default=0, min=0, max=64, soft_max=8)
    export_animation: BoolProperty(
        name="Animation", description="Write actions as AnimationSets", default=True)
    animation_sets: EnumProperty(
        name="Animation Sets", description="Which actions become AnimationSets (the export report lists "
                                           "them, and the actions left out)",
        items=[("ACTIONS", "All Actions", "What plays now, the actions in the objects' NLA tracks, and every "
                "other action of an exported object, such as those kept only by a fake user: what a "
                "character file needs"),
               ("NLA", "NLA Tracks",
                "What plays now and the actions in the objects' NLA tracks (muted or not)"),
               ("ACTIVE", "Playing Only", "Only what plays now")],
        default="ACTIONS")
    time_base: EnumProperty(
        name="Key Times",
        description="What the written key times count",
        items=[("AUTO", "As Imported", "An imported action's own time base (frame numbers or ticks, and its "
                 "AnimTicksPerSecond); 4800 ticks per second for actions made in Blender (D3DX's default)"),
               ("FRAMES", "Frame Numbers", "Frame numbers, with AnimTicksPerSecond set to the scene's frame "
                "rate: Irrlicht plays key times as frames, D3DX reads the rate")],
        default="AUTO")
    sample_every_frame: BoolProperty(
        name="Sample Every Frame",
        description="Write a key at every whole frame instead of the keys that exist: for rigs that "
                    "constraints, IK or drivers move between keys",
        default=False)
    one_timeline: BoolProperty(
        name="Sets on One Timeline",
        description="Write the animation sets one after another in frame numbers (each starts one frame "
                    "after the previous one ends) and list each one's frame range in the report and in "
                    "NAME.clips.json beside the file: Irrlicht and Luanti read all sets onto one timeline "
                    "and play clips by frame range",
        default=False)
    instance_meshes: BoolProperty(
        name="Instance Shared Meshes",
        description="Write a mesh used by several objects once and reference it by name from the other "
                    "objects. Only for tools known to read these references: keep it OFF for Assimp-based "
                    "tools, D3DX's hierarchy loader and Irrlicht, which fail or lose objects on them; off "
                    "(the default) writes a full copy of the mesh for every object",
        default=False)
    format: EnumProperty(
        name="Format", description="File encoding", items=FORMAT_ITEMS, default="txt")
    float_size: EnumProperty(
        name="Float Size", description="Size of floating-point numbers in the file", items=FLOAT_ITEMS,
        default="32")
    text_encoding: EnumProperty(
        name="Text Encoding",
        description="How new names and strings are written (Auto: as the imported file was, else "
                    "UTF-8); names read from a file keep their bytes",
        items=TEXT_ENCODING_ITEMS, default="auto")

    def to_options(self):
        """The typed ExportOptions for the current property values."""
        from ..exporter.options import ExportOptions

        return options_from_properties(self, ExportOptions)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        for name in EXPORT_TOP:
            layout.prop(self, name)
        draw_panels(self, layout, export_panels(is_file_browser(context)))

    def execute(self, context):
        from ..exporter import export_file
        from ..xfile_core import XFileError

        options = self.to_options()
        path = bpy.path.abspath(self.filepath)
        wm = context.window_manager
        wm.progress_begin(0, 1)
        try:
            if self.collection:
                # A Collection Exporter's folder is made when missing, as glTF's does; the file
                # browser picks existing folders only, so there a missing one stays an error.
                os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
            result = export_file(context, path, options)
        except (XFileError, OSError) as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        except Exception as e:  # a bug of ours: say so in one line, keep the trace in the console
            traceback.print_exc()
            self.report({'ERROR'}, _unexpected(path, e))
            return {'CANCELLED'}
        finally:
            wm.progress_end()
        for line in result.infos:
            self.report({'INFO'}, line)
        _reasons([], dict.fromkeys(result.warnings), self.report)
        return {'FINISHED'}


def menu_func_import(self, context):
    self.layout.operator(IMPORT_SCENE_OT_directx_x.bl_idname, text="DirectX (.x)")


def menu_func_export(self, context):
    self.layout.operator(EXPORT_SCENE_OT_directx_x.bl_idname, text="DirectX (.x)")


classes = (IMPORT_SCENE_OT_directx_x, EXPORT_SCENE_OT_directx_x)


def register() -> None:
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(menu_func_import)
    bpy.types.TOPBAR_MT_file_export.append(menu_func_export)


def unregister() -> None:
    bpy.types.TOPBAR_MT_file_export.remove(menu_func_export)
    bpy.types.TOPBAR_MT_file_import.remove(menu_func_import)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
