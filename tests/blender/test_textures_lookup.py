# SPDX-License-Identifier: GPL-3.0-or-later
"""Texture lookup on real folder layouts the tests write: game folders, Windows paths, Shift-JIS
names, user-given search folders and the same name with another image extension."""

from __future__ import annotations

import struct
from pathlib import Path

import bpy
import pytest
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper
from test_import_support import HEADER, import_x, write_x

TRI = "3; 0.0;0.0;0.0;, 0.0;1.0;0.0;, 1.0;0.0;0.0;; 1; 3;0,1,2;;"


def textured_mesh(texture: str, name: str = "Skin") -> str:
    """A one-triangle mesh with one material naming ``texture`` (as it appears in the file)."""
    return (f"Mesh M {{ {TRI} MeshMaterialList {{ 1; 1; 0;; Material {name} {{ 1;1;1;1;; 0; 0;0;0;; "
            f'0;0;0;; TextureFilename {{ "{texture}"; }} }} }} }}')


def save_image(path: Path, file_format: str, rgba=(1.0, 0.5, 0.0, 1.0)) -> Path:
    """A real 2x2 image file in ``file_format`` (PNG, JPEG, TARGA, BMP), written by Blender."""
    path.parent.mkdir(parents=True, exist_ok=True)
    img = bpy.data.images.new("tmp_save", 2, 2)
    img.pixels.foreach_set(list(rgba) * 4)
    img.filepath_raw = str(path)
    img.file_format = file_format
    img.save()
    bpy.data.images.remove(img)
    return path


def write_dds(path: Path) -> Path:
    """A 1x1 uncompressed 32-bit DDS (the FPS Creator bank's format), header by the DDS spec."""
    pixel_format = struct.pack("<II4sIIIII", 32, 0x41, b"\0\0\0\0", 32, 0x00FF0000, 0x0000FF00,
                               0x000000FF, 0xFF000000)
    header = struct.pack("<IIIIIII", 124, 0x100F, 1, 1, 4, 0, 0) + b"\0" * 44 + pixel_format
    header += struct.pack("<IIIII", 0x1000, 0, 0, 0, 0)
    assert len(header) == 124
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"DDS " + header + b"\x00\x80\xff\xff")
    return path


def base_image(mat_name: str) -> bpy.types.Image:
    return PrincipledBSDFWrapper(bpy.data.materials[mat_name], is_readonly=True).base_color_texture.image


def image_path(img: bpy.types.Image) -> Path:
    return Path(bpy.path.abspath(img.filepath))


def not_found(result) -> list[str]:
    return [w for w in result.warnings if "not found" in w]


def test_game_folder_layout_finds_paths_relative_to_a_folder_above(addon, clean_scene, xdir):
    game = xdir / "game"
    tex = save_image(game / "Data" / "Texture" / "Model" / "WALL.JPG", "JPEG")  # another case on disk
    model = write_x(game / "data" / "MODEL", textured_mesh("data\\\\TEXTURE\\\\MODEL\\\\wall.jpg"), "house.x")
    result = import_x(addon, model)
    img = base_image("Skin")
    assert image_path(img) == tex
    assert tuple(img.size) == (2, 2)
    assert not_found(result) == []


@pytest.mark.parametrize("written", [
    "C:\\\\Users\\\\taro\\\\Desktop\\\\game\\\\data\\\\TEXTURE\\\\floor.png",  # doubled backslashes
    "C:\\Users\\taro\\Desktop\\game\\data\\TEXTURE\\floor.png",  # single ones (the text keeps them)
    "/home/taro/game/data/TEXTURE/floor.png",  # another machine's Unix path
    "D:/work/game/data/TEXTURE/floor.png",
])
def test_absolute_paths_of_the_authors_machine_find_the_longest_tail(addon, clean_scene, xdir, written):
    game = xdir / "game"
    tex = save_image(game / "data" / "TEXTURE" / "floor.png", "PNG")
    save_image(game / "data" / "MODEL" / "floor.png", "PNG", (0.0, 0.0, 1.0, 1.0))  # shorter tail: not it
    model = write_x(game / "data" / "MODEL", textured_mesh(written), "room.x")
    result = import_x(addon, model)
    assert image_path(base_image("Skin")) == tex
    assert not_found(result) == []
    # data/TEXTURE is outside data/MODEL: the user is told where the file came from.
    assert [w for w in result.warnings if "outside" in w] == [
        f"1 texture file found outside the model's folder {game / 'data' / 'MODEL'}: {tex}"]


def test_a_dotdot_path_of_the_wrong_depth_finds_its_tail(addon, clean_scene, xdir):
    tex = save_image(xdir / "game" / "tex" / "x.png", "PNG")
    model = write_x(xdir / "game" / "models" / "props", textured_mesh("..\\\\..\\\\..\\\\..\\\\tex\\\\x.png"))
    result = import_x(addon, model)
    assert image_path(base_image("Skin")) == tex
    assert not_found(result) == []


def test_shift_jis_names_find_the_japanese_file(addon, clean_scene, xdir):
    tex = save_image(xdir / "data" / "TEXTURE" / "bill_３.jpg", "JPEG")
    folder = xdir / "data" / "MODEL"
    folder.mkdir(parents=True)
    body = (HEADER + textured_mesh("..\\\\TEXTURE\\\\bill_３.jpg") + "\n"
            + textured_mesh("ビル_看板.png", "Sign").replace("Mesh M", "Mesh N"))
    model = folder / "bill.x"
    model.write_bytes(body.encode("cp932"))
    assert b"bill_\x82R.jpg" in model.read_bytes()  # the bytes the issue quotes
    result = import_x(addon, model)
    img = base_image("Skin")
    assert image_path(img) == tex and img.name == "bill_３.jpg"
    sign = base_image("Sign")  # missing: the placeholder carries the decoded name
    assert sign.name == "ビル_看板.png"
    assert image_path(sign) == folder / "ビル_看板.png"
    assert len(not_found(result)) == 1 and "'ビル_看板.png'" in not_found(result)[0]


def test_user_search_folders(addon, clean_scene, xdir):
    library = xdir / "library"
    tex = save_image(library / "stone" / "Rock.png", "PNG")
    model = write_x(xdir / "models" / "props", textured_mesh("stone\\\\rock.png"), "rock.x")
    result = import_x(addon, model)
    assert len(not_found(result)) == 1
    warning = not_found(result)[0]
    assert warning.startswith(f"texture 'stone\\\\rock.png' not found (looked in {model.parent} and the ")
    assert "also as .dds/.tga/.png/.jpg/.bmp); using a placeholder" in warning
    bpy.ops.wm.read_homefile(use_empty=True)
    other = xdir / "elsewhere"
    other.mkdir()
    result = import_x(addon, model, texture_folders=f"{other};{library}")
    assert image_path(base_image("Skin")) == tex
    assert not_found(result) == []
    assert not [w for w in result.warnings if "outside" in w]  # the user's own folders are not news


def test_one_warning_per_missing_texture_names_the_search_folders(addon, clean_scene, xdir):
    extra = xdir / "extra"
    extra.mkdir()
    (xdir / "m" / "textures").mkdir(parents=True)
    body = (textured_mesh("gone.png", "A") + textured_mesh("GONE.png", "B").replace("Mesh M", "Mesh N")
            + textured_mesh("lost.tga", "C").replace("Mesh M", "Mesh O"))
    result = import_x(addon, write_x(xdir / "m", body), texture_folders=str(extra))
    warnings = not_found(result)
    assert [w.split("'")[1] for w in warnings] == ["gone.png", "lost.tga"]
    for w in warnings:
        assert f"{xdir / 'm'} and the " in w
        assert f", in {xdir / 'm' / 'textures'}, {extra}, also as" in w
    assert base_image("A") == base_image("B")


def test_same_name_with_another_extension(addon, clean_scene, xdir):
    folder = xdir / "entitybank" / "characters"
    dds = write_dds(folder / "ai_1_D2.DDS")
    png = save_image(folder / "other.png", "PNG")
    other = textured_mesh("textures\\\\OTHER.bmp", "B").replace("Mesh M", "Mesh N")
    body = textured_mesh("ai_1_D2.tga") + other
    result = import_x(addon, write_x(folder, body, "AI.X"))
    img = base_image("Skin")
    assert image_path(img) == dds and tuple(img.size) == (1, 1)
    assert image_path(base_image("B")) == png
    assert not_found(result) == []
    assert result.infos == [
        f"texture 'ai_1_D2.tga' not found; used '{dds}' (the same name, another extension)",
        f"texture 'textures\\\\OTHER.bmp' not found; used '{png}' (the same name, another extension)"]


def test_the_named_file_wins_over_another_extension(addon, clean_scene, xdir):
    tga = save_image(xdir / "skin.tga", "TARGA")
    write_dds(xdir / "skin.dds")
    result = import_x(addon, write_x(xdir, textured_mesh("skin.tga")))
    assert image_path(base_image("Skin")) == tga
    assert result.infos == []


def test_a_bare_name_prefers_the_models_textures_folder_to_folders_above(addon, clean_scene, xdir):
    save_image(xdir / "crate.png", "PNG", (0.0, 0.0, 1.0, 1.0))  # a stray file above the model
    tex = save_image(xdir / "props" / "Textures" / "crate.png", "PNG")
    result = import_x(addon, write_x(xdir / "props", textured_mesh("crate.png")))
    assert image_path(base_image("Skin")) == tex
    assert not [w for w in result.warnings if "outside" in w]
    bpy.ops.wm.read_homefile(use_empty=True)
    # A path below a folder the user gave wins over the same path above the model.
    save_image(xdir / "maps" / "crate.png", "PNG", (0.0, 0.0, 1.0, 1.0))
    mine = save_image(xdir / "mine" / "maps" / "crate.png", "PNG")
    import_x(addon, write_x(xdir / "props", textured_mesh("maps\\\\crate.png"), "u.x"),
             texture_folders=str(xdir / "mine"))
    assert image_path(base_image("Skin")) == mine


def test_accents_match_composed_or_decomposed_and_in_any_case(addon, clean_scene, xdir):
    import unicodedata

    folder = unicodedata.normalize("NFD", "Château")  # as macOS stores names
    tex = save_image(xdir / folder / "Façade.png", "PNG")
    model = xdir / "t.x"
    model.write_bytes((HEADER + textured_mesh("CHÂTEAU\\\\FAÇADE.PNG")).encode("utf-8"))
    result = import_x(addon, model)
    assert image_path(base_image("Skin")) == tex
    assert not_found(result) == []


@pytest.fixture
def luanti(addon):
    """The add-on's luanti_media with an empty tree cache, before and after the test."""
    import importlib

    lm = importlib.import_module(addon.__name__ + ".common.luanti_media")
    lm.forget()
    yield lm
    lm.forget()


def test_luanti_model_finds_a_texture_of_another_mod_of_its_tree(addon, clean_scene, xdir, luanti):
    tex = save_image(xdir / "game" / "mods" / "b" / "textures" / "t.png", "PNG")
    model = write_x(xdir / "mods" / "a" / "models", textured_mesh("t.png"), "m.x")
    result = import_x(addon, model)
    img = base_image("Skin")
    assert image_path(img) == tex and tuple(img.size) == (2, 2)
    assert not_found(result) == []


def test_a_luanti_server_tree_with_mod_packs(addon, clean_scene, xdir, luanti):
    """The server layout: the server's mods beside a game, its mods in mod packs, textures in
    subfolders of textures/ (as Luanti sends them)."""
    server = xdir / "server"
    (server / "minetestforfun_game" / "game.conf").parent.mkdir(parents=True)
    (server / "minetestforfun_game" / "game.conf").write_text("name = MinetestForFun\n")
    (server / "minetestforfun_game" / "mods" / "blocks" / "modpack.txt").parent.mkdir(parents=True)
    (server / "minetestforfun_game" / "mods" / "blocks" / "modpack.txt").write_text("")
    wool = save_image(server / "minetestforfun_game" / "mods" / "blocks" / "wool" / "textures" / "colours"
                      / "wool_white.png", "PNG")
    save_image(server / "minetestforfun_game" / "mods" / "blocks" / "wool" / "textures" / "_old"
               / "wool_black.png", "PNG")  # '_' folders are not sent
    ball = write_x(server / "mods" / "soccer" / "models",
                   textured_mesh("wool_white.png") + textured_mesh("wool_black.png", "Black").replace(
                       "Mesh M", "Mesh N"), "soccer_ball.x")
    result = import_x(addon, ball)
    assert image_path(base_image("Skin")) == wool
    (missing,) = not_found(result)
    assert missing.startswith("texture 'wool_black.png' not found")
    assert f", in the 2 media folders of the Luanti tree {server}, also as" in missing
    # From the game's side the server's mods are seen too: the tree is above the game.
    tex = save_image(server / "mods" / "soccer" / "textures" / "soccer_ball.png", "PNG")
    bpy.ops.wm.read_homefile(use_empty=True)
    import_x(addon, write_x(server / "minetestforfun_game" / "mods" / "balls" / "models",
                            textured_mesh("soccer_ball.png"), "b.x"))
    assert image_path(base_image("Skin")) == tex


def test_the_models_own_mod_wins_and_only_images_come_in(addon, clean_scene, xdir, luanti):
    mine = save_image(xdir / "mods" / "mobs" / "textures" / "zombie" / "skin.png", "PNG")
    save_image(xdir / "mods" / "other" / "textures" / "skin.png", "PNG", (0.0, 0.0, 1.0, 1.0))
    fake = xdir / "mods" / "other" / "textures" / "fake.png"
    fake.write_text("not a picture")
    body = textured_mesh("skin.png") + textured_mesh("fake.png", "Fake").replace("Mesh M", "Mesh N")
    result = import_x(addon, write_x(xdir / "mods" / "mobs" / "models", body, "mobs_zombie.x"))
    assert image_path(base_image("Skin")) == mine
    assert base_image("Fake").source == "FILE" and tuple(base_image("Fake").size) == (0, 0)
    assert any(f"names '{fake}', which Blender cannot read as an image" in w for w in result.warnings)


def test_a_folder_of_luanti_models_walks_its_tree_once(addon, clean_scene, xdir, luanti):
    save_image(xdir / "mods" / "shared" / "textures" / "t.png", "PNG")
    models = [write_x(xdir / "mods" / f"m{i}" / "models", textured_mesh("t.png"), "m.x") for i in range(3)]
    indexes = []
    for path in models:
        bpy.ops.wm.read_homefile(use_empty=True)
        assert not_found(import_x(addon, path)) == []
        assert luanti.cached_roots() == [str(xdir)]  # the import walked the tree (the first time)
        accept = image_files(addon).has_image_extension
        indexes.append(luanti.media_index(str(xdir), textures_key(addon), accept))
    assert indexes[0] is indexes[1] is indexes[2]


def textures_key(addon):
    import importlib

    return importlib.import_module(addon.__name__ + ".common.texture_search")._key


def image_files(addon):
    import importlib

    return importlib.import_module(addon.__name__ + ".common.image_files")
