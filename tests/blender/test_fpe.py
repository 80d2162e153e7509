# SPDX-License-Identifier: GPL-3.0-or-later
"""FPS Creator / GameGuru entities (.fpe): model, skin, clips and fields, in an entity folder the
tests write (two entities sharing one model with different skins and clips)."""

from __future__ import annotations

import importlib
from pathlib import Path

import bpy
import pytest
from test_import_support import write_x
from test_textures_lookup import base_image, image_path, save_image, write_dds

TRI = "3; 0.0;0.0;0.0;, 0.0;1.0;0.0;, 1.0;0.0;0.0;; 1; 3;0,1,2;;"

# An animated model as the FPS Creator bank has them: key times are frame numbers (0..941).
MODEL = f"""
Frame Body {{
  FrameTransformMatrix {{ 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;; }}
  Mesh M {{ {TRI} MeshMaterialList {{ 1; 1; 0;;
    Material Skin {{ 1;1;1;1;; 0; 0;0;0;; 0;0;0;; TextureFilename {{ "ai_1_D2.tga"; }} }} }} }}
}}
AnimationSet Action {{ Animation {{ {{ Body }}
  AnimationKey {{ 2; 2; 0;3;0,0,0;;, 941;3;9.41,0,0;;; }} }} }}
"""

ASSAULT = """
;header

desc          = ai (assault)

;ai
aiinit\t      = appear1.fpi
aimain\t      = people\\cautious10.fpi

;orientation
model         = AI.X
scale         = 80
fixnewy       = 180

;visualinfo
textured      = ai_3_D2.tga
effect        = effectbank\\bumpbone\\bumpbone.fx
castshadow    = 0

;animationinfo
animmax       = 100
anim0         = 190,209
anim1         = 210,234
anim7         = 160,189
anim11        = 0,19
anim32        = 381,405
anim33        = 381,405
"""

PISTOL = """;header
desc          = ai (pistol)
model         = ai.x
textured      = ai_5_D2.tga
anim0         = 40,59
anim2         = 60,79
"""


@pytest.fixture
def entity_folder(xdir) -> Path:
    return make_entity_folder(xdir)


def make_entity_folder(xdir: Path) -> Path:
    """characters/: AI.X naming ai_1_D2.tga (only .dds files ship), two .fpe with their own skins."""
    folder = xdir / "entitybank" / "characters"
    write_x(folder, MODEL, "AI.X")
    write_dds(folder / "ai_1_D2.dds")
    save_image(folder / "ai_3_D2.tga", "TARGA", (1.0, 0.0, 0.0, 1.0))
    write_dds(folder / "ai_5_D2.dds")  # named ai_5_D2.tga by the .fpe
    (folder / "AI (Assault).fpe").write_bytes(ASSAULT.replace("\n", "\r\n").encode("cp1252"))
    (folder / "AI (Pistol).fpe").write_text(PISTOL, encoding="ascii")
    return folder


def fpe(addon):
    return importlib.import_module(addon.__name__ + ".fpe.build")


def import_entity(addon, path: Path):
    return fpe(addon).import_fpe(bpy.context, str(path))


def clip_strips(ob: bpy.types.Object) -> dict[str, tuple[float, float, float, float, bool]]:
    """strip name -> (frame_start, frame_end, action_frame_start, action_frame_end, mute)."""
    out = {}
    for track in ob.animation_data.nla_tracks:
        for s in track.strips:
            out[s.name] = (s.frame_start, s.frame_end, s.action_frame_start, s.action_frame_end, s.mute)
            assert s.action == ob.animation_data.action
    return out


def test_entity_imports_its_model_skin_clips_and_fields(addon, clean_scene, entity_folder):
    result = import_entity(addon, entity_folder / "AI (Assault).fpe")
    (body,) = result.objects
    assert body.name == "Body"
    col = bpy.data.collections["AI (Assault)"]
    assert [o.name for o in col.objects] == ["Body"] and list(body.users_collection) == [col]
    # The entity's skin on the model's material.
    img = base_image(body.material_slots[0].material.name)
    assert image_path(img) == entity_folder / "ai_3_D2.tga" and tuple(img.size) == (2, 2)
    # Clip ranges: muted strips over the one action, at the action's own frames.
    action = body.animation_data.action
    assert action is not None and tuple(action.frame_range) == (0.0, 941.0)
    strips = clip_strips(body)
    assert strips == {
        "anim11": (0.0, 19.0, 0.0, 19.0, True),
        "anim7": (160.0, 189.0, 160.0, 189.0, True),
        "anim0": (190.0, 209.0, 190.0, 209.0, True),
        "anim1": (210.0, 234.0, 210.0, 234.0, True),
        "anim32": (381.0, 405.0, 381.0, 405.0, True),
        "anim33": (381.0, 405.0, 381.0, 405.0, True),
    }
    # Same range twice: two tracks, the first holding every clip that does not overlap.
    tracks = body.animation_data.nla_tracks
    assert [t.name for t in tracks] == ["AI (Assault) clips", "AI (Assault) clips 2"]
    assert [s.name for s in tracks[1].strips] == ["anim33"]
    # Fields not turned into Blender data stay on the object.
    assert body["x_fpe"].to_dict() == {
        "desc": "ai (assault)", "aiinit": "appear1.fpi", "aimain": "people\\cautious10.fpi", "scale": "80",
        "fixnewy": "180", "effect": "effectbank\\bumpbone\\bumpbone.fx", "castshadow": "0", "animmax": "100"}
    assert body["x_fpe_source"] == (entity_folder / "AI (Assault).fpe").read_bytes()
    assert not [w for w in result.warnings if "not found" in w]
    assert result.infos[-1] == ("entity 'AI (Assault)': model AI.X, skin ai_3_D2.tga, "
                                "6 clip ranges as NLA strips")


def test_missing_skin_keeps_the_models_texture(addon, clean_scene, entity_folder):
    (entity_folder / "Ghost.fpe").write_text("model = AI.X\ntextured = nowhere.tga\n")
    result = import_entity(addon, entity_folder / "Ghost.fpe")
    (body,) = result.objects
    assert image_path(base_image(body.material_slots[0].material.name)) == entity_folder / "ai_1_D2.dds"
    (warning,) = [w for w in result.warnings if "skin" in w]
    assert warning.startswith(f"entity 'Ghost': its skin 'nowhere.tga' was not found (looked in "
                              f"{entity_folder} and the ")
    assert warning.endswith("; the model's own textures are kept")


def test_two_entities_share_one_model_with_their_own_skins_and_clips(addon, clean_scene, entity_folder):
    a = import_entity(addon, entity_folder / "AI (Assault).fpe")
    b = import_entity(addon, entity_folder / "AI (Pistol).fpe")
    (ob_a,), (ob_b,) = a.objects, b.objects
    assert ob_a != ob_b
    mat_a, mat_b = ob_a.material_slots[0].material, ob_b.material_slots[0].material
    assert mat_a != mat_b
    assert image_path(base_image(mat_a.name)) == entity_folder / "ai_3_D2.tga"
    assert image_path(base_image(mat_b.name)) == entity_folder / "ai_5_D2.dds"  # .tga named, .dds found
    assert f"texture 'ai_5_D2.tga' not found; used '{entity_folder / 'ai_5_D2.dds'}' (the same name, " \
           "another extension)" in b.infos
    assert sorted(clip_strips(ob_b)) == ["anim0", "anim2"]
    assert clip_strips(ob_b)["anim0"][:4] == (40.0, 59.0, 40.0, 59.0)
    assert clip_strips(ob_a)["anim0"][:4] == (190.0, 209.0, 190.0, 209.0)
    assert ob_b["x_fpe"].to_dict() == {"desc": "ai (pistol)"}
    assert {c.name for c in bpy.context.scene.collection.children} == {"AI (Assault)", "AI (Pistol)"}


def test_the_models_own_tga_finds_the_dds_beside_it(addon, clean_scene, entity_folder):
    imp = importlib.import_module(addon.__name__ + ".importer")
    result = imp.import_file(bpy.context, str(entity_folder / "AI.X"), imp.ImportOptions())
    img = base_image("Skin")
    assert image_path(img) == entity_folder / "ai_1_D2.dds" and tuple(img.size) == (1, 1)
    texture_infos = [i for i in result.infos if i.startswith("texture ")]
    assert texture_infos == [f"texture 'ai_1_D2.tga' not found; used '{entity_folder / 'ai_1_D2.dds'}' "
                             "(the same name, another extension)"]


def test_operator_opens_fpe_files(addon, clean_scene, entity_folder):
    path = entity_folder / "AI (Pistol).fpe"
    assert bpy.ops.import_scene.directx_x(filepath=str(path)) == {'FINISHED'}
    assert "AI (Pistol)" in bpy.data.collections
    assert [o.name for o in bpy.data.collections["AI (Pistol)"].objects] == ["Body"]


def test_entity_without_a_model_or_with_a_missing_model_is_a_clear_error(addon, clean_scene, xdir):
    errors = importlib.import_module(addon.__name__ + ".xfile_core.errors")
    (xdir / "none.fpe").write_text("desc = nothing\n")
    with pytest.raises(errors.XFileError, match="the entity names no model"):
        import_entity(addon, xdir / "none.fpe")
    (xdir / "lost.fpe").write_text("model = gone.x\n")
    with pytest.raises(errors.XFileError, match=r"the model 'gone.x' the entity names was not found"):
        import_entity(addon, xdir / "lost.fpe")
    (xdir / "barrel.dbo").write_bytes(b"\x00DBO")
    (xdir / "barrel.fpe").write_text("model = barrel.dbo\n")
    dbo = r"'barrel.dbo' is a DarkBASIC object \(.dbo\), which cannot be imported, and there is no 'barrel.x'"
    with pytest.raises(errors.XFileError, match=dbo):
        import_entity(addon, xdir / "barrel.fpe")
    assert len(bpy.data.objects) == 0 and len(bpy.data.collections) == 0


def test_gameguru_entity_naming_a_dbo_imports_the_x_beside_it(addon, clean_scene, entity_folder):
    (entity_folder / "AI.dbo").write_bytes(b"\x00DBO")
    (entity_folder / "Guru.fpe").write_text("model = ai.dbo\ntextured = ai_3_D2.tga\n")
    (body,) = import_entity(addon, entity_folder / "Guru.fpe").objects
    assert image_path(base_image(body.material_slots[0].material.name)) == entity_folder / "ai_3_D2.tga"


def test_parse_keeps_every_line(addon):
    ent = fpe(addon).parse_entity(ASSAULT.encode("ascii"), "x/AI (Assault).fpe")
    assert ent.name == "AI (Assault)"
    assert ent.lines == ASSAULT.split("\n")
    assert ent.get("MODEL") == "AI.X" and ent.get("textured") == "ai_3_D2.tga"
    assert ent.clips()[:2] == [("anim0", 190, 209), ("anim1", 210, 234)]


SKINNED = f"""
Frame Root {{
  FrameTransformMatrix {{ 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1;; }}
  Frame Spine {{ FrameTransformMatrix {{ 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,1,0,1;; }} }}
  Frame Skin {{ Mesh M {{ {TRI}
    SkinWeights {{ "Spine"; 3; 0,1,2; 1.0,1.0,1.0; 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,-1,0,1;; }} }} }}
}}
AnimationSet Action {{ Animation {{ {{ Spine }}
  AnimationKey {{ 2; 2; 0;3;0,1,0;;, 100;3;0,2,0;;; }} }} }}
"""


def test_clips_of_a_skinned_model_go_on_its_armature(addon, clean_scene, xdir):
    write_x(xdir, SKINNED, "rig.x")
    (xdir / "Rig.fpe").write_text("model = rig.x\nanim0 = 0,49\nanim1 = 50,100\n")
    result = import_entity(addon, xdir / "Rig.fpe")
    (arm,) = [o for o in result.objects if o.type == "ARMATURE"]
    assert tuple(arm.animation_data.action.frame_range) == (0.0, 100.0)
    assert clip_strips(arm) == {"anim0": (0.0, 49.0, 0.0, 49.0, True),
                                "anim1": (50.0, 100.0, 50.0, 100.0, True)}
    assert [t.name for t in arm.animation_data.nla_tracks] == ["Rig clips"]
    roots = [o for o in result.objects if o.parent is None]
    assert all("x_fpe_source" in o for o in roots) and roots


def test_a_skin_that_is_no_image_keeps_the_models_texture(addon, clean_scene, entity_folder):
    (entity_folder / "readme.txt").write_text("not a texture")
    (entity_folder / "Odd.fpe").write_text("model = AI.X\ntextured = readme.txt\n")
    result = import_entity(addon, entity_folder / "Odd.fpe")
    (body,) = result.objects
    assert image_path(base_image(body.material_slots[0].material.name)) == entity_folder / "ai_1_D2.dds"
    assert f"texture 'readme.txt' names '{entity_folder / 'readme.txt'}', which is not an image file; " \
           "using a placeholder" in result.warnings
    assert result.infos[-1] == "entity 'Odd': model AI.X"


def test_fpe_files_can_be_dropped_and_picked(addon):
    fh = bpy.types.IO_FH_fpscreator_fpe
    assert fh.bl_file_extensions == ".fpe"
    assert fh.bl_import_operator == "import_scene.directx_x"
    assert not getattr(fh, "bl_export_operator", "")  # no Collection Exporter entry of its own
    props = bpy.ops.import_scene.directx_x.get_rna_type().properties
    assert "*.fpe" in props["filter_glob"].default.split(";")


# -- the entity's other maps ---------------------------------------------------------------------
def _map_node(mat: bpy.types.Material, kind: str) -> bpy.types.ShaderNodeTexImage:
    return mat.node_tree.nodes[f"x_fpe_{kind}"]


def _feeds(node, depth: int = 3) -> set[str]:
    """'node type:socket' of every input the node's outputs reach, through up to ``depth`` nodes."""
    out: set[str] = set()
    for sock in node.outputs:
        for link in sock.links:
            out.add(f"{link.to_node.bl_idname}:{link.to_socket.name}")
            if depth > 1:
                out |= _feeds(link.to_node, depth - 1)
    return out


def test_fps_creator_maps_found_from_the_skins_name(addon, clean_scene, entity_folder):
    write_dds(entity_folder / "ai_N.dds")  # the normal map every ai_*_D2 skin shares
    save_image(entity_folder / "ai_3_S.tga", "TARGA", (0.5, 0.5, 0.5, 1.0))
    write_dds(entity_folder / "ai_3_I.dds")  # bumpbone.fx loads no illumination map: not used
    result = import_entity(addon, entity_folder / "AI (Assault).fpe")
    mat = result.objects[0].material_slots[0].material
    normal, spec = _map_node(mat, "normal"), _map_node(mat, "specular")
    assert image_path(normal.image) == entity_folder / "ai_N.dds" and normal.image.colorspace_settings.is_data
    assert {"ShaderNodeNormalMap:Color", "ShaderNodeBsdfPrincipled:Normal"} <= _feeds(normal)
    assert image_path(spec.image) == entity_folder / "ai_3_S.tga"
    assert _feeds(spec, 1) == {"ShaderNodeBsdfPrincipled:Specular IOR Level"}
    assert "x_fpe_emission" not in mat.node_tree.nodes
    assert image_path(base_image(mat.name)) == entity_folder / "ai_3_D2.tga"  # the skin stays the colour
    assert result.infos[-1] == ("entity 'AI (Assault)': model AI.X, skin ai_3_D2.tga, maps: normal ai_N.dds "
                                "(FPS Creator naming), specular ai_3_S.tga (FPS Creator naming), "
                                "6 clip ranges as NLA strips")
    assert not [i for i in result.infos if "ai_N" in i and i.startswith("texture ")]  # said above
    # The .x export still names the skin alone: the maps are the engine's, not the model's.
    out = entity_folder.parent / "out.x"
    exp = importlib.import_module(addon.__name__ + ".exporter")
    exp.export_file(bpy.context, str(out), exp.ExportOptions())
    text = out.read_text()
    assert 'ai_3_D2.tga"' in text and "ai_N" not in text and "ai_3_S" not in text
    # An entity with no effect gets no maps: the engine loads them only for an effect.
    pistol = import_entity(addon, entity_folder / "AI (Pistol).fpe")
    assert not [n for n in pistol.objects[0].material_slots[0].material.node_tree.nodes
                if n.name.startswith("x_fpe_")]


CRATE = f"""
Frame Crate {{ Mesh {{ {TRI} MeshMaterialList {{ 1; 1; 0;;
  Material Wood {{ 1;1;1;1;; 0; 0;0;0;; 0;0;0;; TextureFilename {{ "crate_d.tga"; }} }} }} }} }}
"""


def _crate_entity(addon, folder: Path, fields: str, images: tuple[str, ...], model: str = CRATE):
    """``crate.x`` (one material) in ``folder`` with 1x1 DDS ``images`` beside it and
    ``Crate.fpe`` holding ``fields``, imported; returns the result and the model's material."""
    write_x(folder, model, "crate.x")
    for name in images:
        write_dds(folder / name)
    (folder / "Crate.fpe").write_text(fields)
    result = import_entity(addon, folder / "Crate.fpe")
    return result, result.objects[0].material_slots[0].material


def test_gameguru_maps_found_from_the_skins_name(addon, clean_scene, xdir):
    folder = xdir / "entitybank" / "user"
    result, mat = _crate_entity(
        addon, folder, "model = crate.x\ntextured = crate_d.tga\n"
                       "effect = effectbank\\reloaded\\entity_basic.fx\n",
        ("crate_d.dds", "crate_normal.dds", "crate_i.dds", "crate_ao.dds"))
    assert image_path(_map_node(mat, "normal").image) == folder / "crate_normal.dds"  # _n missing: _normal
    emission = _map_node(mat, "emission")
    assert _feeds(emission, 1) == {"ShaderNodeBsdfPrincipled:Emission Color"}
    assert mat.node_tree.nodes["Principled BSDF"].inputs["Emission Strength"].default_value == 1.0
    ao = _map_node(mat, "occlusion")
    assert image_path(ao.image) == folder / "crate_ao.dds" and _feeds(ao) == set()  # no input for it
    assert "maps: normal crate_normal.dds (GameGuru naming), illumination crate_i.dds (GameGuru naming), " \
           "occlusion crate_ao.dds (GameGuru naming)" in result.infos[-1]


def test_gameguru_max_fields_name_maps_per_material(addon, clean_scene, xdir):
    folder = xdir / "max"
    result, mat = _crate_entity(
        addon, folder, "model = crate.x\ntextured = crate_d.tga\ntexturealtd = crate_alt.tga\n"
                       "normalmap0 = wood_n.dds\nsurfacemap0 = wood_surface.dds\n"
                       "emissivemap1 = glow.dds\nocclusionmap0 = gone.dds\n",
        ("crate_d.dds", "wood_n.dds", "wood_surface.dds", "crate_alt.dds"))
    assert image_path(_map_node(mat, "normal").image) == folder / "wood_n.dds"
    surface = _map_node(mat, "surface")
    assert {"ShaderNodeBsdfPrincipled:Roughness", "ShaderNodeBsdfPrincipled:Metallic"} <= _feeds(surface)
    split = surface.outputs["Color"].links[0].to_node
    assert {(link.from_socket.name, link.to_socket.name) for o in split.outputs for link in o.links} == {
        ("Green", "Roughness"), ("Blue", "Metallic")}
    alt = _map_node(mat, "alt_base_color")
    assert image_path(alt.image) == folder / "crate_alt.dds" and _feeds(alt) == set()
    assert image_path(base_image(mat.name)) == folder / "crate_d.dds"
    assert "entity 'Crate': emissivemap1 not used: it is for material index 1 (from 0), and the model " \
        "has 1 material" in result.warnings
    (gone,) = [w for w in result.warnings if "occlusionmap0" in w]
    assert gone.startswith("entity 'Crate': occlusionmap0 = 'gone.dds' was not found (looked in ")
    assert "x_fpe_occlusion" not in mat.node_tree.nodes


def test_a_map_a_field_names_wins_over_the_one_the_skins_name_suggests(addon, clean_scene, xdir):
    folder = xdir / "both"
    result, mat = _crate_entity(
        addon, folder, "model = crate.x\ntextured = crate_d.tga\nnormalmap0 = wood_n.dds\n"
                       "effect = effectbank\\reloaded\\entity_basic.fx\n",
        ("crate_d.dds", "crate_n.dds", "crate_s.dds", "wood_n.dds"))
    assert image_path(_map_node(mat, "normal").image) == folder / "wood_n.dds"
    assert image_path(_map_node(mat, "specular").image) == folder / "crate_s.dds"  # no field for it
    line = result.infos[-1]
    assert "normal wood_n.dds, specular crate_s.dds (GameGuru naming)" in line and "crate_n" not in line


def test_a_material_without_principled_bsdf_gets_no_map(addon, clean_scene, xdir):
    """wire() leaves a material a user rebuilt without Principled BSDF alone (the wrapper would
    add a second BSDF and output that nothing renders); the entity import then warns."""
    maps = importlib.import_module(addon.__name__ + ".fpe.build_maps")
    mat = bpy.data.materials.new("Glow")
    if not mat.node_tree:
        mat.use_nodes = True
    nodes = mat.node_tree.nodes
    for n in [n for n in nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"]:
        nodes.remove(n)
    emit = nodes.new("ShaderNodeEmission")
    out = next(n for n in nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    mat.node_tree.links.new(emit.outputs[0], out.inputs["Surface"])
    before = sorted(n.bl_idname for n in nodes)
    image = bpy.data.images.load(str(write_dds(xdir / "n.dds")))
    assert maps.wire(mat, "normal", image) is None
    assert sorted(n.bl_idname for n in mat.node_tree.nodes) == before


def test_a_surface_map_field_leaves_roughness_and_metalness_to_itself(addon, clean_scene, xdir):
    folder = xdir / "pbr"
    result, mat = _crate_entity(
        addon, folder, "model = crate.x\ntextured = crate_color.tga\nsurfacemap0 = mysurface.dds\n"
                       "effect = effectbank\\reloaded\\apbr_basic.fx\n",
        ("crate_color.dds", "crate_gloss.dds", "crate_metalness.dds", "mysurface.dds"),
        model=CRATE.replace("crate_d.tga", "crate_color.tga"))
    assert "x_fpe_gloss" not in mat.node_tree.nodes and "x_fpe_metallic" not in mat.node_tree.nodes
    surface = _map_node(mat, "surface")
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    for socket in ("Roughness", "Metallic"):
        (link,) = bsdf.inputs[socket].links
        assert link.from_node == surface.outputs["Color"].links[0].to_node  # the Separate Color
    assert "gloss" not in result.infos[-1] and "metalness" not in result.infos[-1]
