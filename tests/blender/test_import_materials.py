# SPDX-License-Identifier: GPL-3.0-or-later
"""Materials and textures after import: Principled values, blending, image lookup, MMD names."""

from __future__ import annotations

import importlib
import os
import struct
from pathlib import Path

import bpy
import numpy as np
import pytest
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper
from test_import_support import import_text, import_x, write_x

TRI = "3; 0.0;0.0;0.0;, 0.0;1.0;0.0;, 1.0;0.0;0.0;; 1; 3;0,1,2;;"


def mesh_with_materials(*materials: str) -> str:
    """A one-triangle mesh whose MeshMaterialList holds the given Material bodies."""
    mats = "\n".join(materials)
    return f"Mesh M {{ {TRI} MeshMaterialList {{ {len(materials)}; 1; 0;; {mats} }} }}"


def material(name: str, texture: str | None = None, rgba="1;1;1;1", power="0",
             spec="0;0;0", emit="0;0;0") -> str:
    tex = f'TextureFilename {{ "{texture}"; }}' if texture is not None else ""
    return f"Material {name} {{ {rgba};; {power}; {spec};; {emit};; {tex} }}"


def write_bmp(path: Path) -> None:
    """A valid 1x1 24-bit BMP, so that Blender can really load it."""
    pixel = b"\x00\x00\xff\x00"  # BGR + row padding to 4 bytes
    header = struct.pack("<2sIHHI", b"BM", 14 + 40 + len(pixel), 0, 0, 54)
    info = struct.pack("<IiiHHIIiiII", 40, 1, 1, 1, 24, 0, len(pixel), 2835, 2835, 0, 0)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header + info + pixel)


def principled(mat: bpy.types.Material) -> PrincipledBSDFWrapper:
    return PrincipledBSDFWrapper(mat, is_readonly=True)


def math_module(addon):
    return importlib.import_module(addon.__name__ + ".common.materials_math")


def test_material_values_map_to_principled(addon, clean_scene, xdir):
    body = mesh_with_materials(material("Paint", rgba="0.8;0.4;0.2;0.5", power="20.0",
                                        spec="0.5;0.25;0.0", emit="0.1;0.2;0.3"))
    import_text(addon, xdir, body)
    mat = bpy.data.materials["Paint"]
    w = principled(mat)
    np.testing.assert_allclose(w.base_color[:3], [0.8, 0.4, 0.2], atol=1e-6)
    assert w.alpha == pytest.approx(0.5)
    assert mat.surface_render_method == "BLENDED"  # transparency shows in EEVEE
    assert w.roughness == pytest.approx((2.0 / 22.0) ** 0.25, abs=1e-6)
    assert w.specular == pytest.approx(0.25, abs=1e-6)  # level: half the peak of specularColor
    np.testing.assert_allclose(w.specular_tint[:3], [1.0, 0.5, 0.0], atol=1e-6)
    np.testing.assert_allclose(w.emission_color[:3], [0.1, 0.2, 0.3], atol=1e-6)
    assert w.emission_strength == pytest.approx(1.0)
    assert bpy.data.meshes["M"].materials[0] == mat


def test_opaque_black_material_has_no_emission_and_no_blending(addon, clean_scene, xdir):
    import_text(addon, xdir, mesh_with_materials(material("Plain", rgba="0.5;0.5;0.5;1.0")))
    mat = bpy.data.materials["Plain"]
    w = principled(mat)
    assert w.emission_strength == 0.0
    assert w.specular == 0.0
    assert w.roughness == pytest.approx(1.0)  # power 0: no highlight
    assert mat.surface_render_method == "DITHERED"


@pytest.mark.parametrize("power", [0.0, 1.0, 8.0, 20.0, 64.0, 512.0])
def test_power_and_roughness_invert_exactly(addon, power):
    mm = math_module(addon)
    assert mm.roughness_to_power(mm.power_to_roughness(power)) == pytest.approx(power, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("rgb", [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.5, 0.25, 0.0), (0.2, 0.9, 0.4)])
def test_specular_mapping_inverts_exactly(addon, rgb):
    mm = math_module(addon)
    level, tint = mm.specular_to_principled(rgb)
    np.testing.assert_allclose(mm.principled_to_specular(level, tint), rgb, atol=1e-12)


def test_texture_found_case_insensitively_through_backslashes(addon, clean_scene, xdir):
    write_bmp(xdir / "Maps" / "wood.bmp")
    result = import_text(addon, xdir, mesh_with_materials(material("Wood", "maps\\\\WOOD.BMP")))
    img = principled(bpy.data.materials["Wood"]).base_color_texture.image
    assert Path(bpy.path.abspath(img.filepath)) == xdir / "Maps" / "wood.bmp"
    assert img.size[:] == (1, 1)
    assert bpy.data.materials["Wood"]["x_texture_filename"] == "maps\\\\WOOD.BMP"
    assert not [w for w in result.warnings if "texture" in w]


def test_texture_found_in_a_sibling_textures_folder(addon, clean_scene, xdir):
    write_bmp(xdir / "Textures" / "stone.bmp")
    path = write_x(xdir / "models", mesh_with_materials(material("Stone", "C:\\\\art\\\\Stone.bmp")))
    import_x(addon, path)
    img = principled(bpy.data.materials["Stone"]).base_color_texture.image
    assert Path(bpy.path.abspath(img.filepath)) == xdir / "Textures" / "stone.bmp"


def test_texture_found_in_a_child_textures_folder(addon, clean_scene, xdir):
    write_bmp(xdir / "textures" / "grass.bmp")
    import_text(addon, xdir, mesh_with_materials(material("Grass", "grass.bmp")))
    img = principled(bpy.data.materials["Grass"]).base_color_texture.image
    assert Path(bpy.path.abspath(img.filepath)) == xdir / "textures" / "grass.bmp"


def test_missing_texture_is_one_placeholder_and_one_warning(addon, clean_scene, xdir):
    body = mesh_with_materials(material("A", "missing.dds"), material("B", "MISSING.dds"))
    result = import_text(addon, xdir, body)
    a = principled(bpy.data.materials["A"]).base_color_texture.image
    b = principled(bpy.data.materials["B"]).base_color_texture.image
    assert a == b and len(bpy.data.images) == 1
    assert a.name == "missing.dds"
    assert Path(a.filepath) == xdir / "missing.dds"  # where the user can put it
    above = len(Path(xdir).resolve().parents)
    assert [w for w in result.warnings if "missing" in w.lower()] == [
        f"texture 'missing.dds' not found (looked in {xdir} and the {above} folders above it, by its "
        "path and the path's tails, also as .dds/.tga/.png/.jpg/.bmp); using a placeholder"]


def test_materials_using_one_file_share_one_image(addon, clean_scene, xdir):
    write_bmp(xdir / "skin.bmp")
    import_text(addon, xdir, mesh_with_materials(material("A", "skin.bmp"), material("B", "Skin.BMP")))
    assert len(bpy.data.images) == 1
    assert (principled(bpy.data.materials["A"]).base_color_texture.image
            == principled(bpy.data.materials["B"]).base_color_texture.image)


def test_mmd_sphere_map_is_split_and_kept(addon, clean_scene, xdir):
    write_bmp(xdir / "face.bmp")
    write_bmp(xdir / "shine.sph")
    import_text(addon, xdir, mesh_with_materials(material("Face", "face.bmp*shine.sph")))
    mat = bpy.data.materials["Face"]
    color = principled(mat).base_color_texture.image
    assert os.path.basename(color.filepath) == "face.bmp"
    sphere = mat.node_tree.nodes["x_sphere_map"]
    assert sphere.bl_idname == "ShaderNodeTexImage" and sphere.label == "Sphere map"
    assert os.path.basename(sphere.image.filepath) == "shine.sph"
    assert not sphere.outputs["Color"].is_linked  # kept for the user and the exporter, not shaded


def test_top_level_material_referenced_twice_is_one_material(addon, clean_scene, xdir):
    body = f"""
{material("Steel", rgba="0.3;0.3;0.3;1")}
Mesh A {{ {TRI} MeshMaterialList {{ 1; 1; 0;; {{Steel}} }} }}
Mesh B {{ {TRI} MeshMaterialList {{ 1; 1; 0;; {{Steel}} }} }}
"""
    import_text(addon, xdir, body)
    assert [m.name for m in bpy.data.materials] == ["Steel"]
    assert bpy.data.meshes["A"].materials[0] == bpy.data.meshes["B"].materials[0]


def test_alpha_zero_means_opaque_with_one_warning(addon, clean_scene, xdir):
    # conv3ds-era files (the SDK's car.x) write alpha 0; Direct3D draws them opaque.
    body = mesh_with_materials(material("Body", rgba="0.67;0.67;0.67;0.0"),
                               material("Glass", rgba="0.2;0.2;0.3;0.0"),
                               material("Tint", rgba="0.1;0.1;0.1;0.25"))
    result = import_text(addon, xdir, body)
    for name in ("Body", "Glass"):
        mat = bpy.data.materials[name]
        assert principled(mat).alpha == 1.0
        assert mat.surface_render_method == "DITHERED"
        assert mat["x_alpha"] == 0.0
    tint = bpy.data.materials["Tint"]
    assert principled(tint).alpha == pytest.approx(0.25)
    assert "x_alpha" not in tint
    assert [w for w in result.warnings if "alpha 0" in w] == [
        "2 materials have faceColor alpha 0, which Direct3D draws opaque unless alpha blending "
        "is on; imported as opaque: Body, Glass"]


def test_missing_texture_with_a_windows_path_waits_beside_the_file(addon, clean_scene, xdir):
    result = import_text(addon, xdir, mesh_with_materials(material("Far", "D:\\\\assets\\\\Far.TGA")))
    img = principled(bpy.data.materials["Far"]).base_color_texture.image
    assert img.name == "Far.TGA"
    assert Path(img.filepath) == xdir / "Far.TGA"
    assert sum("not found" in w for w in result.warnings) == 1


def test_effect_instance_is_kept_and_names_the_texture(addon, clean_scene, xdir):
    write_bmp(xdir / "rock01.bmp")
    effect = """EffectInstance { "textbump.fx";
        EffectParamString { "Texture0@Name"; "Rock01.BMP"; }
        EffectParamFloats { "Diffuse"; 4; 1.0, 0.5, 0.25, 1.0; }
        EffectParamFloats { "Power"; 1; 32.0; }
        EffectParamDWord { "Passes"; 2; } }"""
    body = mesh_with_materials(f"Material Rock {{ 1;1;1;1;; 0; 0;0;0;; 0;0;0;; {effect} }}")
    import_text(addon, xdir, body)
    mat = bpy.data.materials["Rock"]
    assert mat["x_effect"] == "textbump.fx"
    params = mat["x_effect_params"]
    assert params["Texture0@Name"] == "Rock01.BMP"
    np.testing.assert_allclose(list(params["Diffuse"]), [1.0, 0.5, 0.25, 1.0])
    np.testing.assert_allclose(list(params["Power"]), [32.0])
    assert params["Passes"] == 2
    img = principled(mat).base_color_texture.image
    assert Path(bpy.path.abspath(img.filepath)) == xdir / "rock01.bmp"
    assert "x_texture_filename" not in mat


def _node_setup(mat: bpy.types.Material) -> tuple:
    """Every node (type, name, location, image, input values) and link of a material."""
    nodes = []
    for node in mat.node_tree.nodes:
        values = []
        for socket in node.inputs:
            value = getattr(socket, "default_value", None)
            values.append(tuple(value) if hasattr(value, "__len__") else value)
        nodes.append((node.bl_idname, node.name, tuple(node.location), getattr(node, "image", None), values))
    links = sorted((lk.from_node.name, lk.from_socket.identifier, lk.to_node.name, lk.to_socket.identifier)
                   for lk in mat.node_tree.links)
    return sorted(nodes, key=lambda n: n[1]), links, tuple(mat.diffuse_color), mat.surface_render_method


def test_materials_of_equal_content_are_equal_copies(addon, clean_scene, xdir):
    # ROOM.X holds 130 materials of 10 distinct contents: each content is built once and copied.
    write_bmp(xdir / "wall.bmp")
    limit = 255 if bpy.app.version >= (5, 0, 0) else 63  # Blender's name bytes (importer/names.py)
    long_name = "W" * (limit + 17)
    body = mesh_with_materials(material("Wall", "wall.bmp", rgba="0.5;0.5;0.5;0.0", power="20"),
                               material(long_name, "wall.bmp", rgba="0.5;0.5;0.5;0.0", power="20"),
                               material("Wall2", "wall.bmp", rgba="0.5;0.5;0.5;0.0", power="20"),
                               material("Other", "wall.bmp", rgba="0.5;0.5;0.5;0.0", power="21"))
    result = import_text(addon, xdir, body)
    mats = list(bpy.data.meshes["M"].materials)
    assert len({m.as_pointer() for m in mats}) == 4
    first, long_one, third, other = mats
    assert first.name == "Wall" and third.name == "Wall2" and long_one.name == "W" * limit
    assert long_one["x_name"] == long_name and "x_name" not in first and "x_name" not in third
    assert _node_setup(long_one) == _node_setup(first) == _node_setup(third)
    assert _node_setup(other) != _node_setup(first)  # another power: another roughness
    assert all(m["x_alpha"] == 0.0 and m["x_texture_filename"] == "wall.bmp" for m in mats)
    assert len(bpy.data.images) == 1
    assert [w for w in result.warnings if "alpha 0" in w] == [
        f"4 materials have faceColor alpha 0, which Direct3D draws opaque unless alpha blending "
        f"is on; imported as opaque: Wall, {'W' * limit}, Wall2, Other"]
