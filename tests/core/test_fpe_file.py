# SPDX-License-Identifier: GPL-3.0-or-later
"""fpe_file: FPS Creator entity text read and written back (no bpy)."""

from __future__ import annotations

from io_scene_x.fpe import entity as fpe_file

SAMPLE = (b";header\r\ndesc   = caf\xe9 guard\r\nmodel  = AI.X\r\n\r\nanim0  = 190,209\r\nanim1 =5,5\r\n"
          b"not a field\r\n")


def test_fields_and_clips():
    ent = fpe_file.parse_entity(SAMPLE, "bank/Guard.fpe")
    assert ent.name == "Guard" and ent.encoding == "cp1252"
    assert [(f.line, f.key, f.value) for f in ent.fields] == [
        (1, "desc", "café guard"), (2, "model", "AI.X"), (4, "anim0", "190,209"), (5, "anim1", "5,5")]
    assert ent.clips() == [("anim0", 190, 209), ("anim1", 5, 5)]
    assert ent.kept_fields() == {"desc": "café guard"}
    assert ent.get("MODEL") == "AI.X" and ent.get("textured") is None


def test_render_without_changes_is_the_files_bytes():
    for data in (SAMPLE, SAMPLE.rstrip(b"\r\n"), b"a=1\nb=2\rc=3", b"\x81\x8d weird = \x90\n", b""):
        assert fpe_file.render(fpe_file.parse_entity(data)) == data


def test_render_changes_only_the_values_and_appends_new_keys():
    ent = fpe_file.parse_entity(SAMPLE)
    out = fpe_file.render(ent, {"Model": "new.x", "anim0": "190,209", "scale": "80"})
    assert out == SAMPLE.replace(b"model  = AI.X", b"model  = new.x") + b"scale = 80\r\n"
    unterminated = fpe_file.parse_entity(b"model = a.x")
    assert fpe_file.render(unterminated, {"model": "b.x", "x": "1"}) == b"model = b.x\r\nx = 1"
