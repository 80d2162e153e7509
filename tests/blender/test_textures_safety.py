# SPDX-License-Identifier: GPL-3.0-or-later
"""A model cannot make Blender pick up, or an export with Copy Images carry, a file that is not
its texture; a real image outside the model's folder comes in, is reported and is copied."""

from __future__ import annotations

import importlib
import os
from pathlib import Path

import bpy
import pytest
from test_export_common import cube_object, export, principled
from test_import_support import import_x, write_x
from test_textures_lookup import base_image, image_path, save_image, textured_mesh

SECRET = b"my bank pin is 1234\n"


def layout(xdir: Path) -> tuple[Path, Path]:
    """xdir/home/me/notes.txt and a model in xdir/home/me/downloads/model/."""
    notes = xdir / "home" / "me" / "notes.txt"
    notes.parent.mkdir(parents=True)
    notes.write_bytes(SECRET)
    model_dir = xdir / "home" / "me" / "downloads" / "model"
    model_dir.mkdir(parents=True)
    return notes, model_dir


def references(target: Path, model_dir: Path) -> list[str]:
    """``target`` named three ways, as the file writes them: absolute, ``..`` and a Windows tail."""
    rel = os.path.relpath(target, model_dir).replace(os.sep, "\\\\")
    tail = "\\\\".join(target.parts[-3:])  # me\notes.txt under the folder above the model's
    return [target.as_posix(), rel, f"C:\\\\Users\\\\{tail}"]


def files_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.parametrize("way", [0, 1, 2], ids=["absolute", "dotdot", "windows-tail"])
def test_a_text_file_is_neither_an_image_nor_copied(addon, clean_scene, xdir, way):
    notes, model_dir = layout(xdir)
    written = references(notes, model_dir)[way]
    result = import_x(addon, write_x(model_dir, textured_mesh(written), "m.x"))
    img = base_image("Skin")
    assert image_path(img) != notes and img.name == "notes.txt"
    assert image_path(img) == model_dir / "notes.txt"  # the placeholder waits beside the model
    assert not any(bpy.path.abspath(i.filepath) == str(notes) for i in bpy.data.images)
    assert [w for w in result.warnings if "notes" in w] == [
        f"texture '{written}' names '{notes}', which is not an image file; using a placeholder"]
    out = xdir / "share"
    out.mkdir()
    export_result = export(addon, out / "m.x", path_mode="COPY")
    assert files_in(out) == ["m.x"]
    assert SECRET not in (out / "m.x").read_bytes()
    assert any("is missing" in w for w in export_result.warnings)


def test_a_text_file_named_like_an_image_is_not_taken(addon, clean_scene, xdir):
    _notes, model_dir = layout(xdir)
    fake = xdir / "home" / "me" / "notes.png"
    fake.write_bytes(SECRET)
    written = references(fake, model_dir)[1]
    result = import_x(addon, write_x(model_dir, textured_mesh(written), "m.x"))
    assert image_path(base_image("Skin")) == model_dir / "notes.png"
    assert [w for w in result.warnings if "notes" in w] == [
        f"texture '{written}' names '{fake}', which Blender cannot read as an image; using a placeholder"]
    assert [i.name for i in bpy.data.images] == ["notes.png"]  # the failed load left nothing behind


@pytest.mark.parametrize("name", ["notes.txt", "notes.png"])
def test_copy_images_refuses_a_file_that_is_not_an_image(addon, clean_scene, xdir, name):
    """Whatever put it into the .blend (a user, a script, an older importer), it is not copied."""
    src = xdir / "src" / name
    src.parent.mkdir()
    src.write_bytes(SECRET)
    img = bpy.data.images.load(str(src))
    ob = cube_object("Box")
    ob.data.materials.append(principled("Paper", image=img))
    out = xdir / "out"
    out.mkdir()
    result = export(addon, out / "box.x", path_mode="COPY")
    assert files_in(out) == ["box.x"]
    assert result.warnings == [f"material 'Paper': the file '{src}' of image '{name}' is not an image (its "
                               "bytes are no image format Blender reads); not copied"]


def test_copy_function_never_writes_data_that_is_not_an_image(addon, xdir):
    materials = importlib.import_module(addon.__name__ + ".exporter.materials")
    src = xdir / "notes.txt"
    src.write_bytes(SECRET)
    warnings: list[str] = []
    copies = {"notes.txt": materials.ImageCopy(str(src), str(xdir / "out.txt")),
              "packed.png": materials.ImageCopy("packed.png", str(xdir / "packed.png"), packed=SECRET)}
    materials.copy_images(copies, warnings.append)
    assert files_in(xdir) == ["notes.txt"]
    assert warnings == [f"'{src}' is not an image file; not copied",
                        "'packed.png' is not an image file; not copied"]


@pytest.mark.parametrize("way", [0, 1, 2], ids=["absolute", "dotdot", "windows-tail"])
def test_a_real_image_outside_the_tree_is_imported_reported_and_copied(addon, clean_scene, xdir, way):
    _notes, model_dir = layout(xdir)
    photo = save_image(xdir / "home" / "me" / "photo.png", "PNG")
    written = references(photo, model_dir)[way]
    result = import_x(addon, write_x(model_dir, textured_mesh(written), "m.x"))
    img = base_image("Skin")
    assert image_path(img) == photo and tuple(img.size) == (2, 2)
    assert [w for w in result.warnings if "outside" in w] == [
        f"1 texture file found outside the model's folder {model_dir}: {photo}"]
    out = xdir / "share"
    out.mkdir()
    export_result = export(addon, out / "m.x", path_mode="COPY")
    assert export_result.warnings == []
    assert files_in(out) == ["m.x", "photo.png"]
    assert (out / "photo.png").read_bytes() == photo.read_bytes()
    assert b'"photo.png"' in (out / "m.x").read_bytes()
