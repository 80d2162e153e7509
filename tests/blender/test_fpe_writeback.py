# SPDX-License-Identifier: GPL-3.0-or-later
"""Exporting an imported entity writes its model; the .fpe is written back only as an option,
with every field it had."""

from __future__ import annotations

import importlib

import bpy
import pytest
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper
from test_export_common import export
from test_fpe import ASSAULT, import_entity, make_entity_folder
from test_textures_lookup import save_image


@pytest.fixture
def entity_folder(xdir):
    return make_entity_folder(xdir)


def read(addon, path):
    return importlib.import_module(addon.__name__ + ".xfile_core").read_file(str(path))


def original(entity_folder):
    return (entity_folder / "AI (Assault).fpe").read_bytes()


def test_export_writes_the_model_and_no_fpe_by_default(addon, clean_scene, entity_folder, xdir):
    import_entity(addon, entity_folder / "AI (Assault).fpe")
    out = xdir / "out"
    out.mkdir()
    result = export(addon, out / "AI.X")
    assert sorted(p.name for p in out.iterdir()) == ["AI.X"]
    assert not [w for w in result.warnings if "fpe" in w]
    (mesh,) = read(addon, out / "AI.X").all_meshes()
    assert len(mesh.faces) == 1
    # The entity's skin is what the model now shows, so that is the texture written.
    assert mesh.material_list.materials[0].texture_filename == "../entitybank/characters/ai_3_D2.tga"


def test_unchanged_entity_is_written_back_byte_for_byte(addon, clean_scene, entity_folder, xdir):
    import_entity(addon, entity_folder / "AI (Assault).fpe")
    out = xdir / "out"
    out.mkdir()
    result = export(addon, out / "AI.X", write_fpe=True)
    assert result.warnings == []
    assert (out / "AI (Assault).fpe").read_bytes() == original(entity_folder)


def test_written_back_entity_names_the_exported_model_and_the_users_changes(addon, clean_scene, entity_folder,
                                                                           xdir):
    (body,) = import_entity(addon, entity_folder / "AI (Assault).fpe").objects
    strip = next(s for t in body.animation_data.nla_tracks for s in t.strips if s.name == "anim0")
    strip.action_frame_end = 215
    body["x_fpe"]["scale"] = "100"
    body["x_fpe"]["ishero"] = "1"
    new_skin = bpy.data.images.load(str(save_image(xdir / "paint" / "ai_9_D2.png", "PNG")))
    mat = body.material_slots[0].material
    PrincipledBSDFWrapper(mat, is_readonly=False).base_color_texture.image = new_skin
    out = xdir / "out"
    out.mkdir()
    export(addon, out / "soldier.x", write_fpe=True, path_mode="COPY")
    text = (out / "AI (Assault).fpe").read_bytes().decode("cp1252")
    expected = (ASSAULT.replace("model         = AI.X", "model         = soldier.x")
                .replace("scale         = 80", "scale         = 100")
                .replace("textured      = ai_3_D2.tga", "textured      = ai_9_D2.png")
                .replace("anim0         = 190,209", "anim0         = 190,215"))
    expected = expected.rstrip("\n") + "\nishero = 1\n"
    assert text == expected.replace("\n", "\r\n")
    assert sorted(p.name for p in out.iterdir()) == ["AI (Assault).fpe", "ai_9_D2.png", "soldier.x"]


def test_two_entities_write_two_fpe_files_naming_one_model(addon, clean_scene, entity_folder, xdir):
    import_entity(addon, entity_folder / "AI (Assault).fpe")
    import_entity(addon, entity_folder / "AI (Pistol).fpe")
    out = xdir / "out"
    out.mkdir()
    export(addon, out / "both.x", write_fpe=True, instance_meshes=False)
    assert sorted(p.name for p in out.iterdir()) == ["AI (Assault).fpe", "AI (Pistol).fpe", "both.x"]
    pistol = (out / "AI (Pistol).fpe").read_text()
    assert pistol == (entity_folder / "AI (Pistol).fpe").read_text().replace("model         = ai.x",
                                                                              "model         = both.x")


def test_write_fpe_without_an_entity_warns(addon, clean_scene, entity_folder, xdir):
    imp = importlib.import_module(addon.__name__ + ".importer")
    imp.import_file(bpy.context, str(entity_folder / "AI.X"), imp.ImportOptions())
    out = xdir / "out"
    out.mkdir()
    result = export(addon, out / "AI.X", write_fpe=True)
    assert result.warnings == ["no exported object came from an FPS Creator entity (.fpe); no .fpe written"]
    assert sorted(p.name for p in out.iterdir()) == ["AI.X"]
