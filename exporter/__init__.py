# SPDX-License-Identifier: GPL-3.0-or-later
"""The exporter: what the user sees in Blender -> a `.x` file, through the model and the codec.

``export_file(context, filepath, options)`` walks the evaluated depsgraph
(:mod:`.scene`), converts meshes (:mod:`.mesh`) and materials (:mod:`.materials`) into a
:class:`~xfile_core.model.Scene`, then lets ``xfile_core.write_file`` write it atomically
(a temporary file in the same folder, then a rename): a failed export leaves any existing
file untouched. Copied images replace no other file (``write_policy``). Nothing in the user's
scene is changed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from ..common.reports import Lines
from ..common.write_policy import WritePolicy
from ..xfile_core.errors import XFileError
from ..xfile_core.header import FORMATS
from .options import ExportOptions


@dataclass
class ExportResult:
    """What one export wrote, the warnings to report (each distinct one once) and the info lines
    (what the export chose: matrix keys, the sets written, a timeline's clip ranges)."""

    filepath: str
    warnings: list[str] = field(default_factory=list)
    # (kind, Blender name, written name, why) per changed name; the warnings sum them up in one line.
    renamed: list[tuple[str, str, str, str]] = field(default_factory=list)
    frames: int = 0
    meshes: int = 0
    vertices: int = 0
    faces: int = 0
    materials: int = 0
    infos: list[str] = field(default_factory=list)


class _Warnings(Lines):
    """Warnings, each once, in first-seen order.

    Changed names are collected in ``renames`` and become one line at :meth:`finish`
    (five cubes named ``Cube.000``.. would otherwise give nine warnings). Info lines, which
    tell what the export chose rather than what it lost, go to :meth:`info` (each once too).
    """

    def __init__(self) -> None:
        super().__init__()
        self.renames: list[tuple[str, str, str, str]] = []
        self.infos = Lines()
        self._summed = 0

    def info(self, line: str) -> None:
        self.infos(line)

    def renamed(self, kind: str, name: str, out: str, why: str) -> None:
        self.renames.append((kind, name, out, why))

    def finish(self) -> None:
        """Add (or update) the one line that sums up the changed names."""
        from .names import renames_summary

        if len(self.renames) == self._summed:
            return
        line = renames_summary(self.renames)
        if self._summed:
            self[0] = line
        else:
            self.insert(0, line)
        self._seen.add(line)
        self._summed = len(self.renames)


def check_target(filepath: str, options: ExportOptions) -> str:
    """The absolute target path; XFileError for a bad encoding, float size or missing folder."""
    if options.format not in FORMATS:
        raise XFileError(f"unknown encoding '{options.format}' (expected one of {', '.join(FORMATS)})",
                         source=filepath)
    if options.float_size not in (32, 64):
        raise XFileError(f"float size must be 32 or 64, not {options.float_size}", source=filepath)
    path = os.path.abspath(filepath)
    folder = os.path.dirname(path)
    if not os.path.isdir(folder):
        raise XFileError(f"the folder '{folder}' does not exist", source=filepath)
    if os.path.isdir(path):
        raise XFileError("the path is a folder, not a file", source=filepath)
    return path


def gather_scene(context, filepath: str, options: ExportOptions, warn=None,
                 policy: WritePolicy | None = None):
    """The model Scene of what ``options`` pick in ``context``, and the SceneBuild that made it.

    ``policy``: which files copied images may replace (write_policy; by default none but
    identical copies)."""
    from . import scene as scene_mod

    warn = _Warnings() if warn is None else warn
    path = os.path.abspath(filepath)
    objects = scene_mod.chosen_objects(context, options)
    wm = getattr(context, "window_manager", None)
    build = scene_mod.SceneBuild(context, options, os.path.dirname(path), warn,
                                 policy=policy or WritePolicy())
    if isinstance(warn, _Warnings):
        build.info = warn.info
    if wm is not None:
        wm.progress_begin(0, max(len(objects), 1))
        build.progress = wm.progress_update
    try:
        model = scene_mod.gather_frames(build, objects)
    finally:
        if wm is not None:
            wm.progress_end()
    build.stats.materials = len(build.materials.all())
    if isinstance(warn, _Warnings):
        warn.finish()
    return model, build


def export_file(context, filepath: str, options: ExportOptions,
                policy: WritePolicy | None = None) -> ExportResult:
    """Write what ``options`` pick in ``context`` to ``filepath``; raises XFileError on failure.

    ``policy`` (x_convert's): which files copied images may replace besides identical copies;
    the export's own outputs (the file, its clips sidecar) are never among them."""
    from ..xfile_core import write_file
    from . import clips
    from .materials import copy_images

    path = check_target(filepath, options)
    warn = _Warnings()
    policy = (policy or WritePolicy()).reserving([path, clips.sidecar_path(path)])
    model, build = gather_scene(context, path, options, warn, policy)
    if not model.frames:
        warn("nothing to export: no objects match the options; the file holds no frames")
    # Images first: a texture that is the file's own target (``c.x``) is copied before it is replaced.
    if build.materials.copy_images:
        copy_images(build.materials.copies, warn, policy)
    try:
        write_file(path, model, format=options.format, float_size=options.float_size,
                   encoding=build.encoding)
    except OSError as exc:
        raise XFileError(f"cannot write the file: {exc.strerror or exc}", source=path) from exc
    if getattr(options, "one_timeline", False) and model.animation_sets:
        render = context.scene.render
        try:
            clips.write_sidecar(path, clips.clip_ranges(model), render.fps / render.fps_base)
        except XFileError as exc:
            warn(f"cannot write {clips.sidecar_path(path)}: {exc.reason}")
    if getattr(options, "write_fpe", False):
        from ..fpe import write as fpe
        from . import scene

        fpe.write_entities(scene.chosen_objects(context, options), path, warn)
    s = build.stats
    return ExportResult(path, list(warn), list(warn.renames), s.frames, s.meshes, s.vertices, s.faces,
                        s.materials, list(warn.infos))
