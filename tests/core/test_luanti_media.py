# SPDX-License-Identifier: GPL-3.0-or-later
"""luanti_media: which tree a model's mod belongs to, and the media Luanti sends from it (no bpy)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from io_scene_x.common import luanti_media as lm


def key(name: str) -> str:
    return name.casefold()


def image(name: str) -> bool:
    return name.lower().endswith((".png", ".jpg", ".tga"))


def touch(path: Path, data: bytes = b"x") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


@pytest.fixture(autouse=True)
def fresh_cache():
    lm.forget()
    yield
    lm.forget()


@pytest.mark.parametrize(("model", "root"), [
    ("mods/a/models", "."),  # the user's (or a server's) mods: the folder above mods/
    ("mods/pack/a/models/sub", "."),  # a mod pack's mod, a models subfolder
    ("games/G/mods/a/models", "."),  # a game: the folder holding games/
    ("server_game/mods/a/models", "."),  # a game kept right in the tree (it has game.conf)
    ("worlds/W/worldmods/a/models", "."),  # a world's mods: the folder holding worlds/
    ("worlds/V/game/mods/a/models", "worlds/V"),  # a world with its own game loads nothing else
    ("worlds/V/worldmods/a/models", "worlds/V"),
    ("somewhere/models", None),  # no mods/ above: not a Luanti layout
])
def test_the_tree_a_model_sees(tmp_path, model, root):
    touch(tmp_path / "server_game" / "game.conf")
    touch(tmp_path / "worlds" / "V" / "world.mt")
    (tmp_path / "worlds" / "V" / "game").mkdir(parents=True)
    (tmp_path / model).mkdir(parents=True, exist_ok=True)
    got = lm.tree_root(str(tmp_path / model))
    assert got == (None if root is None else os.path.normpath(str(tmp_path / root)))


def test_every_mods_media_is_indexed_as_luanti_sends_it(tmp_path):
    wool = touch(tmp_path / "minetestforfun_game" / "mods" / "wool" / "textures" / "wool_white.png")
    touch(tmp_path / "minetestforfun_game" / "game.conf")
    packed = touch(tmp_path / "mods" / "pack" / "c" / "textures" / "mobs" / "deep.png")
    touch(tmp_path / "mods" / "pack" / "modpack.conf")
    media = touch(tmp_path / "games" / "G" / "mods" / "m" / "media" / "Other.JPG")
    game = touch(tmp_path / "games" / "G" / "textures" / "game_tex.tga")
    world = touch(tmp_path / "worlds" / "W" / "worldmods" / "w" / "models" / "skin.png")
    server = touch(tmp_path / "textures" / "server" / "override.png")
    touch(tmp_path / "mods" / "a" / "textures" / "_unused" / "hidden.png")  # '_' folders are skipped
    touch(tmp_path / "mods" / "a" / "textures" / ".git" / "dot.png")  # and '.' folders
    touch(tmp_path / "mods" / "a" / "textures" / "readme.txt")  # not an image
    touch(tmp_path / "mods" / "a" / "init.lua")  # not in a media folder
    touch(tmp_path / "mods" / "nopack" / "d" / "textures" / "lost.png")  # no modpack.conf: d is no mod
    touch(tmp_path / "tools" / "textures" / "stray.png")  # no game (no game.conf, no mods/)
    touch(tmp_path / "textures" / "my_pack" / "pack.png")  # a player's texture pack: not sent
    index = lm.media_index(str(tmp_path), key, image)
    assert {k: [Path(p) for p in v] for k, v in index.files.items()} == {
        "wool_white.png": [wool], "deep.png": [packed], "other.jpg": [media], "game_tex.tga": [game],
        "skin.png": [world], "override.png": [server]}
    assert not index.truncated


def test_the_nearest_file_of_a_name_wins_and_a_folders_own_file_before_its_subfolders(tmp_path):
    mine = touch(tmp_path / "mods" / "a" / "textures" / "sub" / "t.png")
    theirs = touch(tmp_path / "mods" / "b" / "textures" / "t.png")
    deeper = touch(tmp_path / "mods" / "b" / "textures" / "more" / "t.png")
    index = lm.media_index(str(tmp_path), key, image)
    assert index.find("t.png", str(tmp_path / "mods" / "a" / "models")) == str(mine)
    assert index.find("t.png", str(tmp_path / "mods" / "c" / "models")) == str(theirs)
    assert index.files["t.png"].index(str(theirs)) < index.files["t.png"].index(str(deeper))


def test_one_walk_per_tree_until_a_folder_changes(tmp_path):
    touch(tmp_path / "mods" / "b" / "textures" / "t.png")
    first = lm.media_index(str(tmp_path), key, image)
    assert lm.media_index(str(tmp_path / "mods" / ".."), key, image) is first
    added = touch(tmp_path / "mods" / "b" / "textures" / "new.png")
    os.utime(added.parent, ns=(0, 0))  # a changed folder, whatever the clock's resolution
    again = lm.media_index(str(tmp_path), key, image)
    assert again is not first and again.find("new.png", str(tmp_path)) == str(added)
    assert lm.media_index(str(tmp_path), key, image) is again


def test_the_walk_is_bounded(tmp_path, monkeypatch):
    for i in range(30):
        touch(tmp_path / "mods" / f"m{i:02d}" / "textures" / f"t{i:02d}.png")
    monkeypatch.setattr(lm, "MAX_FOLDERS", 20)
    index = lm.media_index(str(tmp_path), key, image)
    assert index.truncated
    assert len(index.listed) == 20
    assert 0 < len(index.files) < 30
