# SPDX-License-Identifier: GPL-3.0-or-later
"""One model to one asset ``.blend``: ``x_convert --asset-library`` runs this for each task.

The model (or entity) is imported into an empty file, into one collection named after it,
which becomes the asset: a collection brings the whole model when it is dragged in (marking
its root object would bring that object alone, not its children), with the armature, the
actions (playing or in NLA tracks), materials and images. Then:

1. the preview: the middle frame of the first animation rendered (``blender/preview.py``)
   and written into the collection's preview, saved with the file;
2. the asset data: tags and description (``text``), and the catalog of its folder;
3. its images copied beside the ``.blend`` and named by ``//`` paths (``images``);
4. the file saved, compressed, under a temporary name in the ``.blend``'s folder, checked and
   renamed into place (``outputs.Staged``): a failure leaves no ``.blend``, or the old one whole.

A file that cannot be imported fails alone; the record says why.
"""

from __future__ import annotations

import dataclasses
import sys
import time
import traceback
from pathlib import Path

import bpy

from ...blender import preview
from ...common.file_checks import check_start, not_regular
from ...importer.options import ImportOptions
from ...xfile_core import XFileError
from ..convert import ConversionError, operator_error, quiet_stdout
from ..inputs import FPE_EXT
from ..outputs import OutputError, Staged
from ..plan import Record, Task, task_policy
from .catalogs import LOCK_FILE, catalog_id
from .images import localize
from .plan import catalog_entry
from .summary import summarize
from .text import description, tags


def build_asset(task: Task, verbose: bool = False) -> Record:
    """Make the asset ``.blend`` of one task; never raises for a bad file (the record says why)."""
    start = time.monotonic()
    rec = Record(task.src, task.dst, "ok")
    try:
        with quiet_stdout(not verbose):
            _build(task, rec)
    except ConversionError as e:
        rec.status, rec.reason = "failed", str(e)
    except (XFileError, OSError, OutputError) as e:
        rec.status, rec.reason = "failed", str(e)
    except RuntimeError as e:  # a Blender operator failed; its report is the message
        rec.status, rec.reason = "failed", operator_error(str(e))
    except Exception as e:  # one broken file must not stop the library; the traceback says where
        traceback.print_exc(file=sys.stderr)
        rec.status, rec.reason = "failed", f"{type(e).__name__}: {e}"
    rec.seconds = round(time.monotonic() - start, 3)
    return rec


def import_model(src: Path, import_kw: dict):
    """Import ``src`` (a ``.x`` or ``.fpe``) into the current, empty file; (collection, result,
    model path, entity or None). ConversionError when there is nothing to make an asset of."""
    from ...fpe.build import find_model, import_fpe, read_entity
    from ...importer import import_file

    options = ImportOptions(**import_kw)
    if src.suffix.lower() == FPE_EXT:
        entity = read_entity(str(src))
        result = import_fpe(bpy.context, str(src), options)  # into a collection named after the entity
        model = Path(find_model(str(src), entity.get("model") or ""))
    else:
        entity, model = None, src
        result = import_file(bpy.context, str(src), dataclasses.replace(options, new_collection=True))
    if not result.objects:
        raise ConversionError("the file holds nothing to make an asset of (no frames or meshes)")
    held = {c.as_pointer(): c for ob in result.objects for c in ob.users_collection}
    if len(held) != 1:
        raise ConversionError(f"the import left its objects in {len(held)} collections, not one")
    collection = next(iter(held.values()))
    return collection, result, model, entity


def _preview(collection: bpy.types.Collection, size: int, samples: int, rec: Record) -> None:
    """Render the collection at the current frame into its preview; the seconds in the record."""
    try:
        pixels, seconds = preview.render_pixels(bpy.context.scene, list(collection.all_objects), size,
                                                samples)
    except RuntimeError as e:
        if "nothing to render" not in str(e):
            raise
        rec.warnings.append("the model has no mesh to render: the asset has no preview")
        return
    preview.set_preview(collection, pixels)
    rec.asset["preview_seconds"] = round(seconds, 3)


def _build(task: Task, rec: Record) -> None:
    """Import, preview, asset data, images, staged save: the record gets what was made."""
    src, dst, entry = Path(task.src), Path(task.dst), task.asset
    if not src.exists():
        raise ConversionError("no such file")
    odd = not_regular(src)
    if odd:
        raise ConversionError(odd)
    check_start(src, src.suffix.lower() != FPE_EXT)  # before any Blender work
    bpy.ops.wm.read_homefile(use_empty=True)
    collection, result, model, entity = import_model(src, task.import_kw)
    rec.warnings = list(result.warnings)
    summary = summarize(collection, entry["source"], model, entity)
    frame = preview.preview_frame(collection.all_objects)
    if frame is not None:
        bpy.context.scene.frame_set(frame)
    rec.asset = {"name": collection.name, **catalog_entry(entry["catalog"]), "tags": tags(summary),
                 "description": description(summary), "frame": bpy.context.scene.frame_current,
                 "preview_seconds": None}
    if entry["previews"]:
        _preview(collection, entry["size"], entry["samples"], rec)
    collection.asset_mark()
    data = collection.asset_data
    data.description = rec.asset["description"]
    for tag in rec.asset["tags"]:
        data.tags.new(tag, skip_if_exists=True)
    if entry["catalog"]:
        data.catalog_id = catalog_id(entry["catalog"])
    dst.parent.mkdir(parents=True, exist_ok=True)
    policy = task_policy(task)
    staged = Staged(dst, policy)
    try:
        images, notes = localize(dst.parent, src.parent, policy, Path(entry["library"]) / LOCK_FILE)
        rec.warnings += notes
        rec.asset["images"] = images
        # The '//' paths are already the ones beside the .blend: no remapping on this first save.
        # 5.x compresses by default, 4.2 does not (tiny.x: 3 MB against 0.6 MB).
        bpy.ops.wm.save_as_mainfile(filepath=str(staged.path), check_existing=False, compress=True,
                                    relative_remap=False)
        staged.commit()
    finally:
        staged.discard()
    counts = rec.counts
    counts["objects"] = len(collection.all_objects)
    counts["triangles"] = summary.triangles
    counts["bones"] = summary.bones
    counts["animation_sets"] = len(summary.animation_sets)
