# SPDX-License-Identifier: GPL-3.0-or-later
"""Real-world files come in whole: references anywhere, Shift-JIS names, custom data kept, patches.

Every file here is written by the test; the kwxport cube comes from the shared corpus.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from test_export_common import export, mod

HEADER = b"xof 0303txt 0032\n"
TRI = b"3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;;"


def _import(addon, path, **kw):
    opts = mod(addon, "importer.options").ImportOptions(**kw)
    return mod(addon, "importer").import_file(bpy.context, str(path), opts)


def _tree(addon, path, encoding="auto"):
    return mod(addon, "xfile_core").read_tree(str(path), encoding)


def _mat(name: bytes, r: float) -> bytes:
    return b"Material " + name + b" { %g;0;0;1;; 5.0; 0;0;0;; 0;0;0;; }" % r


# -- references --------------------------------------------------------------------------------
def test_material_declared_inside_another_frame_and_forward_reference(addon, clean_scene, xdir):
    path = xdir / "refs.x"
    path.write_bytes(HEADER + (
        b"Frame Holder {\n " + _mat(b"Shared", 0.25) + b"\n}\n"
        b"Frame User {\n Mesh m {" + TRI + b"\n  MeshMaterialList { 2; 1; 0;; { Shared } { Later } } } }\n"
        b"Frame Deep { Frame Deeper { " + _mat(b"Later", 0.5) + b" } }"
    ))
    result = _import(addon, path)
    ob = bpy.data.objects["User"]
    assert [s.material.name for s in ob.material_slots] == ["Shared", "Later"]
    assert sum("comes later in the file" in w for w in result.warnings) == 1
    assert not any("{Shared}" in w for w in result.warnings)


# -- Shift-JIS names -----------------------------------------------------------------------------
FRAME_SJIS = "フレームボソ".encode("cp932")
MESH_SJIS = "形状".encode("cp932")
MAT_SJIS = "赤い材質".encode("cp932")


def _sjis_file(path):
    path.write_bytes(HEADER + (
        b"Frame " + FRAME_SJIS + b" {\n Mesh " + MESH_SJIS + b" {" + TRI + b"\n"
        b"  MeshMaterialList { 1; 1; 0;;\n   " + _mat(MAT_SJIS, 1.0) + b" } } }\n"
        b"Frame Plain {}\n"
    ))


def test_shift_jis_names_round_trip_byte_exact(addon, clean_scene, xdir):
    src = xdir / "sjis.x"
    _sjis_file(src)
    _import(addon, src)
    ob = bpy.data.objects["フレームボソ"]
    assert ob.data.name == "形状" and ob.material_slots[0].material.name == "赤い材質"
    assert bpy.context.scene["x_encoding"] == "shift-jis"
    bpy.data.objects["Plain"].name = "新しい名前"  # a new name: written in the file's encoding
    out = xdir / "sjis_out.x"
    export(addon, out)
    data = out.read_bytes()
    for raw in (FRAME_SJIS, MESH_SJIS, MAT_SJIS, "新しい名前".encode("cp932")):
        assert raw in data
    doc = _tree(addon, out)
    frames = {o.name.raw for o in doc.objects if o.template == "Frame" and hasattr(o.name, "raw")}
    assert frames == {FRAME_SJIS, "新しい名前".encode("cp932")}
    (mesh,) = doc.objects[0].child_objects("Mesh") if doc.objects[0].name.raw == FRAME_SJIS else \
        doc.objects[1].child_objects("Mesh")
    assert mesh.name.raw == MESH_SJIS
    # Asked for UTF-8: the new name is UTF-8, the names read from the file keep their bytes.
    out8 = xdir / "utf8_out.x"
    export(addon, out8, text_encoding="utf-8")
    data8 = out8.read_bytes()
    assert "新しい名前".encode() in data8 and FRAME_SJIS in data8 and MAT_SJIS in data8


def test_forced_encoding_on_import(addon, clean_scene, xdir):
    src = xdir / "sjis.x"
    _sjis_file(src)
    _import(addon, src, text_encoding="windows-1252")
    wrong = FRAME_SJIS.decode("cp1252", "xfile_latin1")
    assert wrong in bpy.data.objects
    out = xdir / "back.x"
    export(addon, out)
    assert FRAME_SJIS in out.read_bytes()  # read wrongly, still written back as it was


# -- custom data ---------------------------------------------------------------------------------
FSX = HEADER + b"""
template GuidToName { <11111111-0000-0000-0000-000000000001> STRING Guid; STRING Name; }
template FS10Material { <11111111-0000-0000-0000-000000000002> ColorRGBA Color; DWORD Flags; [...] }
template FSXTextureInfo { <11111111-0000-0000-0000-000000000003> STRING Kind; STRING File; }
template PartData { <11111111-0000-0000-0000-000000000004> DWORD nByteCount; array BYTE XMLData[nByteCount]; }
template AnimLinkName { <11111111-0000-0000-0000-000000000005> STRING linkname; }
template Unused { <11111111-0000-0000-0000-000000000006> DWORD x; }
GuidToName { "{6c6ceaa1-d1c5-4bea-b6df-9d41c2f1a6bb}"; "wheel_left"; }
PartData top_part { 5; 60, 80, 62, 0, 255; }
Frame Body {
 FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 1,2,3,1;; }
 AnimLinkName { "wheel_l"; }
 Mesh BodyMesh {
  3; 0;0;0;, 1;0;0;, 0;1;0;; 1; 3;0,1,2;;
  PartData mesh_part { 2; 1, 2; }
  MeshMaterialList { 1; 1; 0;;
   Material Paint { 1;0;0;1;; 5; 0;0;0;; 0;0;0;;
    FS10Material { 0.5;0.25;0.125;1.0;; 7;
     FSXTextureInfo { "Diffuse"; "body_t.dds"; }
     FSXTextureInfo { "Specular"; "body_s.dds"; }
    }
   }
  }
 }
 Frame Wheel { AnimLinkName { "wheel_r"; } }
}
GuidToName { "{00000000-d1c5-4bea-b6df-9d41c2f1a6bb}"; "last"; }
"""


def _custom_objects(doc, standard) -> list:
    """(parent path, template, name, members) of every object of a non-standard template, in order."""
    out = []
    stack = [(o, ()) for o in reversed(doc.objects)]
    while stack:
        obj, path = stack.pop()
        if not hasattr(obj, "members"):
            continue
        here = (*path, f"{obj.template}:{obj.name or ''}")
        if obj.template.lower() not in standard:
            out.append((path, obj.template, obj.name, _plain(obj.members)))
        stack.extend((c, here) for c in reversed(obj.children))
    return out


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if hasattr(value, "flat") and hasattr(value, "starts"):  # Rows
        return np.asarray(value.flat).tolist()
    return value


def _custom_templates(doc, standard) -> dict:
    # BYTE is written as UCHAR, the same one-byte type (no BYTE token in binary, none in Wine's text).
    return {t.name: (t.guid, [(m.name, m.type.replace("BYTE", "UCHAR"), m.dims) for m in t.members],
                     t.restriction)
            for t in doc.templates if t.name.lower() not in standard}


def _standard(addon) -> set:
    return {n.lower() for n in mod(addon, "xfile_core.standard_templates").standard_registry().names()}


def _compare_custom(addon, src, out):
    std = _standard(addon)
    a, b = _tree(addon, src), _tree(addon, out)
    assert _custom_templates(a, std) == _custom_templates(b, std)

    def by_parent(entries) -> dict:  # parent path -> its custom children in order
        out: dict = {}
        for path, template, name, members in entries:
            out.setdefault(path, []).append((template, name, repr(members)))
        return out

    got, want = _custom_objects(b, std), _custom_objects(a, std)
    assert by_parent(got) == by_parent(want)

    def top(doc):  # top-level custom objects stay before or after the frames, as they were
        return [o.template for o in doc.objects if o.template == "Frame" or o.template.lower() not in std]

    assert top(b) == top(a)
    return want


def test_fsx_custom_templates_survive_blender(addon, clean_scene, xdir):
    src = xdir / "fsx.x"
    src.write_bytes(FSX)
    _import(addon, src)
    body, wheel = bpy.data.objects["Body"], bpy.data.objects["Wheel"]
    assert "AnimLinkName" in body["x_data"] and '"wheel_l"' in body["x_data"]
    assert "template AnimLinkName" in body["x_data"]  # the declaration travels with the data
    assert '"wheel_r"' in wheel["x_data"]
    assert "mesh_part" in body.data["x_data"]
    mat = bpy.data.materials["Paint"]
    assert "FS10Material" in mat["x_data"] and "body_s.dds" in mat["x_data"]
    assert "GuidToName" in bpy.context.scene["x_data"] and "top_part" in bpy.context.scene["x_data"]
    out = xdir / "fsx_out.x"
    export(addon, out)
    want = _compare_custom(addon, src, out)
    assert len(want) == 9  # 2 GuidToName, 2 PartData, 2 AnimLinkName, FS10Material, 2 FSXTextureInfo
    # The same file through binary keeps them too.
    outb = xdir / "fsx_out.bin.x"
    export(addon, outb, format="bin")
    _compare_custom(addon, src, outb)


def test_kwxport_cube_keeps_key_value_pairs_and_matrix_comment(addon, clean_scene, xdir, corpus_dir):
    src = corpus_dir / "assimp/test/models/X/kwxport_test_cubewithvcolors.x"
    _import(addon, src)
    assert bpy.context.scene["x_data"].count("\nKeyValuePair {") == 4
    assert "ObjectMatrixComment" in bpy.data.objects["Box01"]["x_data"]
    out = xdir / "kw.x"
    export(addon, out)
    want = _compare_custom(addon, src, out)
    assert [e[1] for e in want] == ["KeyValuePair"] * 4 + ["ObjectMatrixComment"]


def test_broken_custom_text_is_a_warning_not_a_failure(addon, clean_scene, xdir):
    src = xdir / "fsx.x"
    src.write_bytes(FSX)
    _import(addon, src)
    bpy.data.objects["Wheel"]["x_data"] = "not an x file"
    result = export(addon, xdir / "out.x")
    assert any("object 'Wheel'" in w and "not .x text" in w for w in result.warnings)


ANIMATED_CUSTOM = HEADER + b"""
template LinkInfo { <11111111-0000-0000-0000-000000000011> STRING link; DWORD flags; }
template SetNote { <11111111-0000-0000-0000-000000000012> STRING text; }
Frame Root {
 FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;; }
 Frame Holder { LinkInfo { "handle"; 3; }
  Frame Part { Mesh PartMesh { """ + TRI + b""" } }
 }
}
AnimationSet Spin {
 SetNote { "loops"; }
 Animation { {Part} LinkInfo { "part_track"; 7; }
  AnimationKey { 2; 2; 0; 3; 0,0,0;;, 10; 3; 1,0,0;;; }
 }
}
"""


def test_animation_set_and_animation_custom_data_survive(addon, clean_scene, xdir):
    src = xdir / "animcustom.x"
    src.write_bytes(ANIMATED_CUSTOM)
    _import(addon, src)
    act = bpy.data.actions["Spin"]
    assert "SetNote" in act["x_data"] and '"loops"' in act["x_data"]
    assert '"part_track"' in act["x_animation_data"]["Part"]
    out = xdir / "animcustom_out.x"
    export(addon, out)
    want = _compare_custom(addon, src, out)
    assert [(e[0][-1], e[1]) for e in want] == [
        ("Frame:Holder", "LinkInfo"), ("AnimationSet:Spin", "SetNote"), ("Animation:", "LinkInfo")]
    export(addon, xdir / "animcustom_out.bin.x", format="bin")
    _compare_custom(addon, src, xdir / "animcustom_out.bin.x")


def test_frame_with_custom_data_keeps_its_empty_when_empties_are_off(addon, clean_scene, xdir):
    src = xdir / "animcustom.x"
    src.write_bytes(ANIMATED_CUSTOM)
    result = _import(addon, src, empties_for_frames=False)
    assert not any("not kept" in w for w in result.warnings)
    holder = bpy.data.objects["Holder"]
    assert holder.type == "EMPTY" and '"handle"' in holder["x_data"]
    assert "Root" not in bpy.data.objects  # a frame with nothing to keep is still folded away
    assert bpy.data.objects["Part"].parent == holder
    out = xdir / "folded.x"
    export(addon, out)
    custom = _custom_objects(_tree(addon, out), _standard(addon))
    assert next(c[0][-1] for c in custom if c[1] == "LinkInfo") == "Frame:Holder"


TOP_A = HEADER + b"""template Tag { <11111111-0000-0000-0000-000000000021> STRING t; }
Tag { "a_first"; }
Frame A { Mesh { """ + TRI + b""" } }
Tag { "a_last"; }
"""
TOP_B = HEADER + b"""template Other { <11111111-0000-0000-0000-000000000022> DWORD n; }
Other { 1; }
Frame B { Mesh { """ + TRI + b""" } }
Other { 2; }
"""


def test_second_import_adds_its_top_level_data_to_the_scenes(addon, clean_scene, xdir):
    (xdir / "a.x").write_bytes(TOP_A)
    (xdir / "b.x").write_bytes(TOP_B)
    _import(addon, xdir / "a.x")
    _import(addon, xdir / "b.x")
    kept = bpy.context.scene["x_data"]
    assert all(s in kept for s in ('"a_first"', '"a_last"', "Other {", "template Tag", "template Other"))
    assert "template Tag" in bpy.context.scene["x_templates"]
    assert "template Other" in bpy.context.scene["x_templates"]
    out = xdir / "ab.x"
    export(addon, out)
    doc = _tree(addon, out)
    std = _standard(addon)
    top = [(o.template, _plain(o.members)) for o in doc.objects if o.template.lower() not in std]
    frames = [i for i, o in enumerate(doc.objects) if o.template == "Frame"]
    first_custom = [i for i, o in enumerate(doc.objects) if o.template.lower() not in std]
    # Each file's leading object still leads, each trailing one still trails.
    assert top == [("Tag", {"t": "a_first"}), ("Other", {"n": 1}),
                   ("Tag", {"t": "a_last"}), ("Other", {"n": 2})]
    assert first_custom[:2] == [0, 1] and first_custom[2] > frames[-1]
    assert {t.name for t in doc.templates} >= {"Tag", "Other"}


def test_second_import_declaring_a_template_otherwise_keeps_the_first_files_data(addon, clean_scene, xdir):
    (xdir / "a.x").write_bytes(TOP_A)
    clash = TOP_B.replace(b"template Other", b"template Tag").replace(b"Other {", b"Tag {")
    (xdir / "b.x").write_bytes(clash + b"Frame C { Tag { 5; } Mesh { " + TRI + b" } }\n")
    _import(addon, xdir / "a.x")
    result = _import(addon, xdir / "b.x")
    assert "the file's top-level custom data is not kept: it declares template 'Tag' differently from a " \
           "file imported into this scene before" in result.warnings
    assert '"a_first"' in bpy.context.scene["x_data"] and "DWORD n" not in bpy.context.scene["x_templates"]
    out = xdir / "clash.x"
    exported = export(addon, out)  # frame C's Tag cannot be written with a.x's Tag: a warning, no crash
    assert any("template 'Tag' is declared differently in other custom data" in w and "object 'C'" in w
               for w in exported.warnings)
    doc = _tree(addon, out)
    tags = [_plain(o.members) for o in doc.objects if o.template == "Tag"]
    assert tags == [{"t": "a_first"}, {"t": "a_last"}]


LONG = "長い名前のフレームはブレンダーのプロパティのキーに入らない"  # 29 characters, 87 bytes in UTF-8


def test_animated_frame_with_a_name_longer_than_a_property_key(addon, clean_scene, xdir):
    body = ANIMATED_CUSTOM.decode().replace("Part", LONG)
    src = xdir / "long.x"
    src.write_bytes(body.encode("utf-8"))
    result = _import(addon, src)
    assert not [w for w in result.warnings if "not kept" in w]
    out = xdir / "long_out.x"
    export(addon, out)
    want = _compare_custom(addon, src, out)
    assert ("Animation:", "LinkInfo") in [(e[0][-1], e[1]) for e in want]
    anim = next(a for s in _tree(addon, out).objects if s.template == "AnimationSet" for a in s.children
                if getattr(a, "template", "") == "Animation")
    key = next(c for c in anim.children if getattr(c, "template", "") == "AnimationKey")
    assert key.members["keyType"] == 2  # the file's position keys, from x_keys under the long name


def test_animated_bone_with_a_name_longer_than_blender_keeps_keys_it_had(addon, clean_scene, xdir):
    """Bone names are cut at 63 bytes; what the importer keeps per animated frame (the key
    types the file had, its custom data) is found again under the cut name."""
    rig = (HEADER + b"""template LinkInfo { <11111111-0000-0000-0000-000000000011> STRING link; DWORD flags; }
Frame Root { FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;; }
 Frame BONE { FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,1,0,1;; } }
 Frame Skin { Mesh M { """ + TRI + b"""
  SkinWeights { "BONE"; 3; 0,1,2; 1.0,1.0,1.0; 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,-1,0,1;; } } }
}
AnimationSet Move { Animation { {BONE} LinkInfo { "bone_track"; 2; }
 AnimationKey { 2; 2; 0;3;0,1,0;;, 100;3;0,2,0;;; } } }
""").replace(b"BONE", LONG.encode("utf-8"))
    src = xdir / "longbone.x"
    src.write_bytes(rig)
    _import(addon, src)
    out = xdir / "longbone_out.x"
    export(addon, out)
    doc = _tree(addon, out)
    anim = next(a for s in doc.objects if s.template == "AnimationSet" for a in s.children
                if getattr(a, "template", "") == "Animation")
    kinds = [c.members["keyType"] for c in anim.children if getattr(c, "template", "") == "AnimationKey"]
    assert kinds == [2]  # the file's position keys only, not rotation and scale too
    assert [c.members["link"] for c in anim.children if getattr(c, "template", "") == "LinkInfo"] == [
        "bone_track"]


def test_the_same_file_imported_twice_keeps_each_copys_animation_data(addon, clean_scene, xdir):
    src = xdir / "animcustom.x"
    src.write_bytes(ANIMATED_CUSTOM)
    _import(addon, src)
    _import(addon, src)
    assert "Part.001" in bpy.data.objects
    out = xdir / "twice.x"
    export(addon, out)
    doc = _tree(addon, out)
    links = [c.members["link"] for s in doc.objects if s.template == "AnimationSet" for a in s.children
             if getattr(a, "template", "") == "Animation" for c in a.children
             if getattr(c, "template", "") == "LinkInfo"]
    assert links == ["part_track", "part_track"]  # Part and Part.001 (written Part_001) both


def test_custom_data_of_an_animation_without_keys_is_reported(addon, clean_scene, xdir):
    src = xdir / "keyless.x"
    src.write_bytes(ANIMATED_CUSTOM.replace(b"AnimationSet Spin {", b"AnimationSet Spin {\n"
                                            b" Animation { {Holder} LinkInfo { \"lonely\"; 1; } }"))
    result = _import(addon, src)
    assert ("AnimationSet 'Spin', animation of 'Holder': it has no keys, so its custom data objects are "
            "not kept") in result.warnings


# -- patches ---------------------------------------------------------------------------------
def _quad_patch_points(addon):
    """A bicubic patch with P_ij = (i/3, j/3, i*j/9): the surface is z = x*y over the unit square."""
    spiral = mod(addon, "importer.patches").quad_spiral(3)
    return [(i / 3, j / 3, i * j / 9) for i, j in spiral]


def _tri_patch_points(addon, degree):
    """Triangular patch with b_{ijk} at (j/d, k/d, j*k/(d(d-1))): the surface is z = x*y."""
    spiral = mod(addon, "importer.patches").triangle_spiral(degree)
    return [(j / degree, k / degree, j * k / (degree * (degree - 1))) for j, k in spiral]


def _patch_file(path, patches: list[list[tuple]], nine=False):
    verts, rows = [], []
    for pts in patches:
        rows.append(f"{len(pts)}; " + ",".join(str(len(verts) + i) for i in range(len(pts))) + ";")
        verts.extend(pts)
    vtext = ",\n".join(f"{x!r};{y!r};{z!r};" for x, y, z in verts) + ";"
    head = "PatchMesh9 Surface { 1; 3; 0;\n" if nine else "PatchMesh Surface {\n"  # rect, cubic, Bézier
    body = f"{head}{len(verts)};\n{vtext}\n{len(rows)};\n" + ",\n".join(rows) + ";\n}"
    path.write_bytes(HEADER + b"Frame Patchy {\n" + body.encode() + b"\n}\n")


@pytest.mark.parametrize("nine", [False, True])
def test_bezier_patch_tessellates_onto_its_analytic_surface_and_exports_back(addon, clean_scene, xdir, nine):
    src = xdir / "patch.x"
    _patch_file(src, [_quad_patch_points(addon), _tri_patch_points(addon, 3), _tri_patch_points(addon, 4)],
                nine)
    result = _import(addon, src, patch_tessellation=4)
    assert not any("PatchMesh" in w for w in result.warnings)
    ob = bpy.data.objects["Patchy"]
    me = ob.data
    co = np.empty(len(me.vertices) * 3, dtype=np.float64)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    x, z_file, y = co[:, 0], co[:, 1], co[:, 2]  # Blender (x, y, z) = file (x, z, y)
    np.testing.assert_allclose(z_file, x * y, atol=1e-6)
    # 25 quad-grid points, triangles' 15 points (3 shared with the quad's edge at y=0 / x=0 lines).
    assert len(me.polygons) == 16 + 16 + 16
    assert {len(p.vertices) for p in me.polygons} == {3, 4}
    assert np.any(np.all(np.isclose(co, [0.5, 0.25, 0.5]), axis=1))  # the quad's centre (0.5, 0.5, 0.25)
    # Corners in the xy plane turning counter-clockwise seen from +z face +z in Direct3D's
    # left-handed space (clockwise seen from the front), which is Blender's +y.
    normals = np.empty(len(me.polygons) * 3)
    me.polygons.foreach_get("normal", normals)
    assert (normals.reshape(-1, 3)[:, 1] > 0).all()
    assert bpy.data.meshes[me.name]["x_patch"].count("PatchMesh") >= 1
    out = xdir / "patch_out.x"
    export(addon, out)
    scene = mod(addon, "xfile_core").read_file(str(out))
    (frame,) = scene.frames
    assert frame.meshes == [] and len(frame.patch_meshes) == 1
    back, orig = frame.patch_meshes[0], mod(addon, "xfile_core").read_file(str(src)).frames[0].patch_meshes[0]
    np.testing.assert_allclose(back.vertices, orig.vertices, atol=1e-6)
    assert back.patches.sizes.tolist() == [16, 10, 15]
    assert back.patches.indices.tolist() == orig.patches.indices.tolist()
    assert (back.type, back.degree, back.basis) == ((1, 3, 0) if nine else (None, None, None))
    # Edited, it is a mesh again (with a warning).
    me.vertices[0].co.z += 1.0
    result = export(addon, out)
    assert any("was a PatchMesh and has been edited" in w for w in result.warnings)
    assert len(mod(addon, "xfile_core").read_file(str(out)).frames[0].meshes) == 1


def test_tessellation_level_sets_the_segments(addon, clean_scene, xdir):
    src = xdir / "patch.x"
    _patch_file(src, [_quad_patch_points(addon)])
    _import(addon, src, patch_tessellation=7)
    me = bpy.data.objects["Patchy"].data
    assert len(me.polygons) == 49 and len(me.vertices) == 64


def test_custom_data_of_frames_that_became_bones(addon, clean_scene, xdir, corpus_dir):
    src = corpus_dir / "assimp/test/models/X/BCN_Epileptic.X"
    _import(addon, src, import_animation=False)
    (arm,) = [ob for ob in bpy.data.objects if ob.type == "ARMATURE"]
    assert sum("ObjectMatrixComment" in b.get("x_data", "") for b in arm.data.bones) >= 50
    out = xdir / "bcn.x"
    export(addon, out, export_animation=False)
    want = _compare_custom(addon, src, out)
    assert sum(e[1] == "ObjectMatrixComment" for e in want) == 57


def test_patch_materials_go_to_their_faces(addon, clean_scene, xdir):
    quad = _quad_patch_points(addon)
    lifted = [(2.0 - x, y, z) for x, y, z in quad]  # its mirror image beside it: one shared edge
    verts = quad + lifted
    vtext = ",\n".join(f"{x!r};{y!r};{z!r};" for x, y, z in verts) + ";"
    rows = ",\n".join(f"16; {','.join(str(i + o) for i in range(16))};" for o in (0, 16)) + ";"
    src = xdir / "patch_mats.x"
    src.write_bytes(HEADER + (
        f"Frame Patchy {{ PatchMesh Surface {{ 32;\n{vtext}\n2;\n{rows}\n"
        "MeshMaterialList { 2; 2; 1, 0;; Material Red { 1;0;0;1;; 5; 0;0;0;; 0;0;0;; }\n"
        "Material Blue { 0;0;1;1;; 5; 0;0;0;; 0;0;0;; } } } }\n").encode())
    _import(addon, src, patch_tessellation=2)
    me = bpy.data.objects["Patchy"].data
    assert [m.name for m in me.materials] == ["Red", "Blue"]
    idx = np.empty(len(me.polygons), dtype=np.int32)
    me.polygons.foreach_get("material_index", idx)
    centers = np.array([p.center[0] for p in me.polygons])
    assert (idx[centers < 1.0] == 1).all() and (idx[centers > 1.0] == 0).all()
    assert len(me.vertices) == 3 * 3 * 2 - 3  # the shared edge is welded


def test_custom_data_text_cannot_hold_is_a_warning(addon, clean_scene, xdir):
    xc = mod(addon, "xfile_core")
    doc = xc.read_tree_bytes(HEADER + b'template Note { <11111111-0000-0000-0000-0000000000AB> STRING t; }\n'
                             b'Frame F { Note { "x"; } }')
    doc.objects[0].children[0].members["t"] = 'say "hi"'  # fine in binary, not in text
    src = xdir / "quote.x"
    src.write_bytes(xc.write_tree_bytes(doc, "bin"))
    result = _import(addon, src)
    assert "F" in bpy.data.objects and "x_data" not in bpy.data.objects["F"]
    assert any("frame 'F': its custom data cannot be kept as text" in w for w in result.warnings)
