# SPDX-License-Identifier: GPL-3.0-or-later
"""Names and strings: UTF-8, else Shift-JIS, else Windows-1252; the file's bytes come back unchanged."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from xfile_core import (
    Animation,
    AnimationKey,
    AnimationSet,
    Frame,
    Scene,
    XFileError,
    read_bytes,
    read_tree_bytes,
    write_bytes,
    write_tree_bytes,
)
from xfile_core.strings import XString, decode_bytes, decodings, detect, raw_bytes, reads_as_name

HEADER = b"xof 0303txt 0032\n"
# 'ボ' and 'ソ' end in the bytes '{' (0x7B) and '\' (0x5C) in Shift-JIS.
FRAME_SJIS = "フレームボソ３".encode("cp932")
MAT_SJIS = "赤い材質".encode("cp932")
TEX_SJIS = "bill_３.jpg".encode("cp932")


def _sjis_file() -> bytes:
    return HEADER + (
        b"Frame " + FRAME_SJIS + b" {\n Mesh {\n  3; 0;0;0;, 1;0;0;, 0;1;0;;\n  1; 3;0,1,2;;\n"
        b"  MeshMaterialList { 1; 1; 0;;\n   Material " + MAT_SJIS + b" { 1;0;0;1;; 5; 0;0;0;; 0;0;0;;\n"
        b'    TextureFilename { "' + TEX_SJIS + b'"; } } } } }\n'
    )


def test_codec_order_utf8_then_shift_jis_then_windows_1252():
    assert decode_bytes("名前".encode()) == "名前" and decode_bytes("名前".encode()).encoding == "utf-8"
    sjis = decode_bytes("名前".encode("cp932"))
    assert sjis == "名前" and sjis.encoding == "shift-jis" and sjis.raw == "名前".encode("cp932")
    latin = decode_bytes(b"caf\xe9")  # 0xE9 needs a second byte in Shift-JIS
    assert latin == "café" and latin.encoding == "windows-1252"
    assert decode_bytes(b"x\x81") == "x\x81"  # undefined in Windows-1252: read as Latin-1
    assert type(decode_bytes(b"plain")) is str
    assert detect([b"caf\xe9", "名".encode()]) == "windows-1252"
    assert detect(["名".encode("cp932"), "前".encode("cp932")]) == "shift-jis"


def test_forced_encodings():
    raw = "名前".encode("cp932")
    assert decode_bytes(raw, "windows-1252") == raw.decode("cp1252")
    with pytest.raises(XFileError, match="not valid UTF-8"):
        decode_bytes(raw, "utf-8")


def test_text_not_valid_in_the_forced_encoding_is_read_as_auto_with_one_warning():
    scene = read_bytes(_sjis_file(), encoding="utf-8")
    assert scene.frames[0].name == "フレームボソ３" and scene.frames[0].name.raw == FRAME_SJIS
    (warning,) = [w for w in scene.warnings if "not valid UTF-8" in w]
    assert warning.startswith("3 names or strings are not valid UTF-8") and "Shift-JIS" in warning


def test_raw_bytes_helper_and_other_decodings():
    text = decode_bytes(TEX_SJIS)
    assert raw_bytes(text) == TEX_SJIS
    assert raw_bytes("新しい", "shift-jis") == "新しい".encode("cp932")
    assert raw_bytes("新しい") == "新しい".encode()
    forced = decode_bytes(TEX_SJIS, "windows-1252")
    assert "bill_３.jpg" in decodings(forced)
    with pytest.raises(XFileError, match="cannot be written in Windows-1252"):
        raw_bytes("新", "windows-1252")


def test_shift_jis_names_and_strings_decode_and_come_back_byte_exact():
    scene = read_bytes(_sjis_file())
    assert scene.encoding == "shift-jis"
    frame = scene.frames[0]
    assert frame.name == "フレームボソ３" and isinstance(frame.name, XString)
    mat = frame.meshes[0].material_list.materials[0]
    assert mat.name == "赤い材質"
    assert mat.texture_filename == "bill_３.jpg"
    for fmt in ("txt", "bin", "bzip"):
        out = write_bytes(scene, fmt)
        if fmt == "txt":
            assert FRAME_SJIS in out and MAT_SJIS in out and b'"' + TEX_SJIS + b'"' in out
        again = read_bytes(out)
        assert again.frames[0].name == "フレームボソ３"
        assert again.frames[0].name.raw == FRAME_SJIS
        assert again.frames[0].meshes[0].material_list.materials[0].texture_filename.raw == TEX_SJIS


def test_tree_round_trip_is_byte_exact_even_when_decoded_wrongly():
    doc = read_tree_bytes(_sjis_file(), encoding="windows-1252")
    assert doc.objects[0].name == FRAME_SJIS.decode("cp1252", "xfile_latin1")
    first = write_tree_bytes(doc)
    assert FRAME_SJIS in first
    assert write_tree_bytes(read_tree_bytes(first)) == first


def test_new_names_are_written_in_the_chosen_encoding():
    scene = Scene(frames=[Frame(name="新しい枠", matrix=np.eye(4))])
    assert "新しい枠".encode("cp932") in write_bytes(scene, encoding="shift-jis")
    assert "新しい枠".encode() in write_bytes(scene)  # auto, nothing read: UTF-8
    assert read_bytes(write_bytes(scene, encoding="shift-jis")).frames[0].name == "新しい枠"
    with pytest.raises(XFileError, match="cannot be written in Windows-1252"):
        write_bytes(scene, encoding="windows-1252")
    # Auto writes new text the way the file the scene came from was written.
    read = read_bytes(_sjis_file())
    read.frames[0].children.append(Frame(name="追加"))
    assert "追加".encode("cp932") in write_bytes(read)


def test_command_line_encoding_flag(tmp_path):
    src = tmp_path / "sjis.x"
    src.write_bytes(_sjis_file())
    out = subprocess.run(
        [sys.executable, "-m", "xfile_core", "info", "--encoding", "shift-jis", str(src)],
        capture_output=True, check=True,
    ).stdout.decode()
    assert "フレームボソ３" in out and "bill_３.jpg" in out
    dst = tmp_path / "out.x"
    subprocess.run(
        [sys.executable, "-m", "xfile_core", "convert", "--encoding", "windows-1252", str(src), str(dst),
         "--format", "bin"],
        check=True, capture_output=True,
    )
    assert read_bytes(dst.read_bytes()).frames[0].name.raw == FRAME_SJIS


def test_corpus_file_with_a_windows_1252_path_decodes_it():
    from xsamples import CORPUS

    from xfile_core import read_tree

    doc = read_tree(CORPUS / "assimp/test/models/X/Testwuson.X")
    assert doc.encoding == "windows-1252"
    values = [o.members.get("value", "") for o in doc.objects if o.template == "KeyValuePair"]
    assert any("üffel Wuson" in v for v in values)
    assert b"\xfcffel Wuson" in write_tree_bytes(doc)


@pytest.mark.parametrize("name", ["い", "ない", "はい", "アイ", "長い名前"])
def test_utf8_name_ending_in_a_shift_jis_lead_byte_closes_its_reference(name):
    """The UTF-8 of 'い' (E3 81 84) ends in a byte that leads a Shift-JIS pair, and '}' may
    follow it as a pair's second byte: in a UTF-8 file it is the '}' closing the reference.
    With and without a space, on the whole-file path and (a '#' comment sends the file there)
    the token-by-token one, and with a Windows-1252 byte in a comment."""
    for sep, extra in (("", b""), (" ", b""), ("", b"# comment\n"), ("", b"// (c) 2004 \xa9\n")):
        body = f"Frame {name} {{}}\nAnimationSet {{ Animation {{ {{{name}{sep}}} }} }}\n"
        data = HEADER + extra + body.encode()
        doc = read_tree_bytes(data)
        anim = doc.objects[1].children[0]
        assert [c.name for c in anim.children] == [name]
        assert read_bytes(data).animation_sets[0].animations[0].target == name
    # The same name in a Shift-JIS file still reads, with its pairs.
    sjis = HEADER + f"Frame {name}ボ {{}}\nAnimationSet {{ Animation {{ {{{name}ボ}} }} }}\n".encode("cp932")
    assert read_bytes(sjis).animation_sets[0].animations[0].target == name + "ボ"


def test_windows_1252_name_before_a_brace_reads_in_every_encoding_but_shift_jis():
    """'é' (0xE9) before '}' looks like a Shift-JIS character to the first guess; the reader
    then reads the names the other way."""
    data = HEADER + b"Frame Caf\xe9 {}\nAnimationSet { Animation { {Caf\xe9} } }\n"
    for encoding in ("auto", "windows-1252", "utf-8"):
        assert read_bytes(data, encoding=encoding).animation_sets[0].animations[0].target == "Café"


def test_shift_jis_file_read_with_another_encoding_still_splits_its_names_by_pairs():
    assert read_bytes(_sjis_file(), encoding="windows-1252").frames[0].name.raw == FRAME_SJIS


@pytest.mark.parametrize("extra", [b"", b"# comment\n"])
def test_digit_led_name_in_another_script_on_both_lexer_paths(extra):
    data = HEADER + extra + "Frame 3号機 {}\n".encode()
    assert read_bytes(data).frames[0].name == "3号機"


@pytest.mark.parametrize("name", ["い}", "い{x", "い~", "い@"])
def test_writer_refuses_a_name_a_reader_would_split(name):
    scene = Scene(frames=[Frame(name=name)])
    with pytest.raises(XFileError, match=r"is not a valid \.x identifier"):
        write_bytes(scene, "txt", 32, "utf-8")


_SCRIPTS = "abcXYZ_09いなアイ長名機ボソ３éüßÅ中文字한국"


@given(st.text(alphabet=_SCRIPTS, min_size=1, max_size=8).filter(lambda n: not n[0].isdigit()),
       st.sampled_from(["utf-8", "shift-jis"]))
def test_any_name_written_reads_back_and_references_resolve(name, encoding):
    try:
        name.encode("cp932" if encoding == "shift-jis" else "utf-8")
    except UnicodeEncodeError:
        return
    scene = Scene(frames=[Frame(name=name)])
    scene.animation_sets.append(AnimationSet(name="S", animations=[Animation(target=name, keys=[
        AnimationKey(2, np.array([0, 10]), np.zeros((2, 3)))])]))
    back = read_bytes(write_bytes(scene, "txt", 32, encoding))
    assert back.frames[0].name == name
    assert back.animation_sets[0].animations[0].target == name


@pytest.mark.parametrize("name", ["02_-_Default", "3dsBox", "1E5a", "0x1F", "1-2a", "Box.001", "mesh-1",
                                  "3号機"])
@pytest.mark.parametrize("fmt", ["txt", "bin"])
def test_names_other_readers_accept_are_written_and_read_back(name, fmt):
    scene = Scene(frames=[Frame(name=name)])
    scene.animation_sets.append(AnimationSet(name=name, animations=[Animation(target=name, keys=[
        AnimationKey(2, np.array([0, 10]), np.zeros((2, 3)))])]))
    back = read_bytes(write_bytes(scene, fmt, 32, "utf-8"))
    assert back.frames[0].name == name
    assert (back.animation_sets[0].name, back.animation_sets[0].animations[0].target) == (name, name)


@pytest.mark.parametrize("name", ["12", "1e5", "1.5", "1-2", "-Ab", ".Ab", "A+b"])
def test_writer_refuses_a_name_our_reader_reads_otherwise(name):
    # Numbers ('1e5' is a float to us, '1-2' a bad number), and what our lexer does not start
    # a name with: written, these would not read back as the name.
    assert reads_as_name(name.encode()) is (name[0] in "-.A")
    with pytest.raises(XFileError, match=r"is not a valid \.x identifier"):
        write_bytes(Scene(frames=[Frame(name=name)]), "txt", 32, "utf-8")


@given(st.binary(max_size=300))
def test_high_byte_runs_are_the_regular_expression_s(data):
    import re

    from xfile_core.strings import _high_runs

    assert _high_runs(data) == [m.span() for m in re.finditer(rb"[\x80-\xff]+", data)]
