# SPDX-License-Identifier: GPL-3.0-or-later
"""fpe_maps: the maps an entity names, and those the engines find from its skin's name (no bpy)."""

from __future__ import annotations

from io_scene_x.fpe import entity as fpe_file
from io_scene_x.fpe import maps as fm


def _derived(skin, effect):
    return [(r.kind, r.names, r.source) for r in fm.derived_maps(skin, effect)]


def test_fps_creator_naming_follows_the_effect():
    assert _derived("ai_3_D2.tga", r"effectbank\bumpbone\bumpbone.fx") == [
        (fm.NORMAL, ("ai_3_N.tga", "ai_N.tga"), "FPS Creator naming"),
        (fm.SPECULAR, ("ai_3_S.tga", "ai_S.tga"), "FPS Creator naming")]
    assert [k for k, _n, _s in _derived("crate_D2.tga", r"effectbank\bumpent\bumpent.fx")] == [fm.NORMAL]
    assert [k for k, _n, _s in _derived("lamp_D2.tga", "effectbank/illuminationent/illuminationent.fx")] == [
        fm.EMISSION]
    # Any other effect: the standard set, illumination, normal and specular.
    assert [k for k, _n, _s in _derived("wall_D2.TGA", "effectbank\\common\\x.fx")] == [
        fm.EMISSION, fm.NORMAL, fm.SPECULAR]
    assert _derived(r"textures\wall_D2.tga", "x.fx")[1][1] == ("textures\\wall_N.tga",)


def test_gameguru_naming_dns_and_pbr():
    assert _derived("crate_d.dds", r"effectbank\reloaded\entity_basic.fx") == [
        (fm.NORMAL, ("crate_n.dds", "crate_normal.dds"), "GameGuru naming"),
        (fm.SPECULAR, ("crate_s.dds",), "GameGuru naming"),
        (fm.EMISSION, ("crate_i.dds",), "GameGuru naming"),
        (fm.OCCLUSION, ("crate_o.dds", "crate_ao.dds"), "GameGuru naming")]
    pbr = _derived("Barrel_Color.png", r"effectbank\reloaded\apbr_basic.fx")
    assert [(k, n) for k, n, _s in pbr] == [
        (fm.NORMAL, ("Barrel_normal.png",)), (fm.METALLIC, ("Barrel_metalness.png",)),
        (fm.SPECULAR, ("Barrel_specular.png",)), (fm.GLOSS, ("Barrel_gloss.png",)),
        (fm.EMISSION, ("Barrel_illumination.png", "Barrel_emissive.png")), (fm.OCCLUSION, ("Barrel_ao.png",))]
    assert _derived("rock_albedo.dds", "apbr_basic.fx")[0][1] == ("rock_normal.dds",)


def test_no_effect_or_no_convention_derives_nothing():
    assert _derived("ai_3_D2.tga", None) == [] and _derived("ai_3_D2.tga", "  ") == []
    assert _derived("skin.tga", "bumpbone.fx") == []
    assert _derived("", "bumpbone.fx") == []


def test_fields_that_name_maps():
    ent = fpe_file.parse_entity(b"textured = a_D2.tga\r\ntexturealtd = a_alt.tga\r\nnormalmap0 = n0.dds\r\n"
                                b"SurfaceMap1 = s1.dds\r\nemissivemap0 = e0.dds\r\nnormalmap0 = again.dds\r\n"
                                b"occlusionmap2 =\r\nbaseColorMap3 = b3.dds\r\ndisplacementmap0 = d0.dds\r\n")
    assert [(r.kind, r.material, r.names, r.source, r.derived) for r in fm.named_maps(ent)] == [
        (fm.ALT_BASE_COLOR, None, ("a_alt.tga",), "texturealtd", False),
        (fm.NORMAL, 0, ("n0.dds",), "normalmap0", False),
        (fm.SURFACE, 1, ("s1.dds",), "SurfaceMap1", False),
        (fm.EMISSION, 0, ("e0.dds",), "emissivemap0", False),
        (fm.BASE_COLOR, 3, ("b3.dds",), "baseColorMap3", False),
        (fm.DISPLACEMENT, 0, ("d0.dds",), "displacementmap0", False)]
