# SPDX-License-Identifier: GPL-3.0-or-later
"""Materials as artists build them: a Mapping node between the UV map and the image is baked
into the written UVs (or named when it cannot be), and a UDIM image writes its first tile."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from mathutils import Euler
from motion_helpers import cube, reimport
from test_export_common import export, mod


def image_file(path, name: str = "Checker", size: int = 4, seed: int = 0) -> bpy.types.Image:
    img = bpy.data.images.new(name, size, size)
    img.pixels.foreach_set(np.random.default_rng(seed).random(size * size * 4).astype(np.float32))
    img.filepath_raw = str(path)
    img.file_format = "PNG"
    img.save()
    return img


def mapped(kind: str, loc, rot, scale, uv: np.ndarray) -> np.ndarray:
    """Blender's Mapping node on UVs with z = 0 (as checked against a Cycles bake)."""
    r = np.array(Euler(rot, "XYZ").to_matrix())
    v = np.c_[uv, np.zeros(len(uv))]
    if kind == "POINT":
        out = (v * scale) @ r.T + loc
    elif kind == "TEXTURE":
        out = ((v - loc) @ r) / scale
    else:
        out = (v * scale) @ r.T
    return out[:, :2]


def mapped_box(xdir, kind: str, loc, rot, scale, coords: str = "UVMAP", link_scale: bool = False):
    """A cube with random per-corner UVs, its base colour an image read through a Mapping node."""
    ob = cube("Box")
    me = ob.data
    uvs = np.random.default_rng(1).random((len(me.loops), 2)).astype(np.float32)
    me.uv_layers.new(name="UVMap").data.foreach_set("uv", uvs.ravel())
    mat = bpy.data.materials.new("Mat")
    if mat.node_tree is None:
        mat.use_nodes = True
    nt = mat.node_tree
    bsdf = next(n for n in nt.nodes if n.type == "BSDF_PRINCIPLED")
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = image_file(xdir / "checker.png")
    mp = nt.nodes.new("ShaderNodeMapping")
    mp.vector_type = kind
    if kind not in ("VECTOR", "NORMAL"):
        mp.inputs["Location"].default_value = loc
    mp.inputs["Rotation"].default_value = rot
    mp.inputs["Scale"].default_value = scale
    if coords == "UVMAP":
        src = nt.nodes.new("ShaderNodeUVMap")
        src.uv_map = "UVMap"
    else:
        src = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(src.outputs["UV"], mp.inputs["Vector"])
    nt.links.new(mp.outputs["Vector"], tex.inputs["Vector"])
    nt.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    if link_scale:
        value = nt.nodes.new("ShaderNodeValue")
        nt.links.new(value.outputs[0], mp.inputs["Scale"])
    me.materials.append(mat)
    return ob


def corners(ob) -> dict:
    """{(corner position, its face's centre), rounded: UV} of a mesh object."""
    me = ob.data
    cv = np.empty(len(me.loops), np.int32)
    me.loops.foreach_get("vertex_index", cv)
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3).astype(np.float64)
    sizes = np.empty(len(me.polygons), np.int32)
    me.polygons.foreach_get("loop_total", sizes)
    face = np.repeat(np.arange(len(sizes)), sizes)
    centre = np.array([co[cv[face == f]].mean(axis=0) for f in range(len(sizes))])
    uv = np.empty(len(me.loops) * 2, np.float32)
    me.uv_layers[0].data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2)
    return {tuple(np.round(np.r_[co[cv[i]], centre[face[i]]], 4)): uv[i] for i in range(len(cv))}


def uv_error(want: dict, got: dict) -> float:
    assert set(want) == set(got)
    return max(float(np.abs(want[k] - got[k]).max()) for k in want)


@pytest.mark.parametrize(("kind", "coords"),
                         [("POINT", "UVMAP"), ("TEXTURE", "TEXCOORD"), ("VECTOR", "UVMAP")])
def test_a_mapping_node_is_baked_into_the_uvs(addon, clean_scene, xdir, kind, coords):
    loc, rot, scale = (0.25, 0.5, 0.0), (0.0, 0.0, math.radians(30)), (2.0, 3.0, 1.0)
    ob = mapped_box(xdir, kind, loc, rot, scale, coords)
    before = corners(ob)
    uv = mapped(kind, np.array(loc), rot, np.array(scale), np.array(list(before.values())))
    want = dict(zip(before, uv, strict=True))
    path = xdir / "mapped.x"
    result = export(addon, path)
    assert "the Mapping node of 1 material ('Mat') is baked into the written UVs" in result.infos
    assert not any("Mapping" in w for w in result.warnings)
    reimport(addon, path)
    got = corners(next(o for o in bpy.data.objects if o.type == "MESH"))
    assert uv_error(want, got) <= 1e-6


@pytest.mark.parametrize(("kind", "link_scale", "why"), [
    ("NORMAL", False, "a Normal-type mapping normalizes the coordinates"),
    ("POINT", True, "its Scale input is linked"),
])
def test_a_mapping_that_cannot_be_baked_is_named(addon, clean_scene, xdir, kind, link_scale, why):
    ob = mapped_box(xdir, kind, (0.25, 0.5, 0.0), (0.0, 0.0, 0.5), (2.0, 3.0, 1.0), link_scale=link_scale)
    before = corners(ob)
    path = xdir / "unmapped.x"
    result = export(addon, path)
    lines = [w for w in result.warnings if "Mapping" in w]
    assert lines == [f"material 'Mat': its Mapping node cannot be baked into the UVs ({why}); the texture "
                     "is written unmapped"]
    assert not any("Mapping" in i for i in result.infos)
    reimport(addon, path)
    assert uv_error(before, corners(next(o for o in bpy.data.objects if o.type == "MESH"))) <= 1e-6


def test_no_mapping_changes_nothing(addon, clean_scene, xdir):
    ob = cube("Plain")
    uvs = np.random.default_rng(2).random((len(ob.data.loops), 2)).astype(np.float32)
    ob.data.uv_layers.new(name="UVMap").data.foreach_set("uv", uvs.ravel())
    before = corners(ob)
    mat = bpy.data.materials.new("Mat")
    ob.data.materials.append(mat)
    result = export(addon, xdir / "plain.x")
    assert not any("Mapping" in line for line in result.infos + result.warnings)
    reimport(addon, xdir / "plain.x")
    assert uv_error(before, corners(next(o for o in bpy.data.objects if o.type == "MESH"))) <= 1e-6
    assert mod(addon, "exporter.uv_mapping").uv_transform(None) is None


# --- UDIM images ---------------------------------------------------------------------------------


def udim_box(folder) -> bpy.types.Image:
    """A cube whose base colour is a UDIM image tex.<UDIM>.png with tiles 1001 and 1002."""
    folder.mkdir(parents=True, exist_ok=True)
    for tile, seed in ((1001, 3), (1002, 4)):
        img = image_file(folder / f"tex.{tile}.png", f"t{tile}", seed=seed)
        bpy.data.images.remove(img)
    img = bpy.data.images.load(str(folder / "tex.1001.png"))
    img.source = "TILED"
    img.filepath = str(folder / "tex.<UDIM>.png")
    img.reload()
    ob = cube("Box")
    ob.data.uv_layers.new(name="UVMap")
    mat = bpy.data.materials.new("Mat")
    if mat.node_tree is None:
        mat.use_nodes = True
    nt = mat.node_tree
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = img
    nt.links.new(tex.outputs["Color"], next(n for n in nt.nodes if n.type == "BSDF_PRINCIPLED").inputs[0])
    ob.data.materials.append(mat)
    return img


@pytest.mark.parametrize("mode", ["AUTO", "COPY"])
def test_a_udim_image_writes_its_first_tile(addon, clean_scene, xdir, mode):
    img = udim_box(xdir / "udim_src")
    assert img.source == "TILED" and sorted(t.number for t in img.tiles) == [1001, 1002]
    out = xdir / "out"
    out.mkdir()
    path = out / "udim.x"
    result = export(addon, path, path_mode=mode)
    (mesh,) = mod(addon, "xfile_core").read_file(str(path)).all_meshes()
    name = mesh.material_list.materials[0].texture_filename
    assert name == ("../udim_src/tex.1001.png" if mode == "AUTO" else "tex.1001.png")
    if mode == "COPY":
        assert (out / "tex.1001.png").read_bytes() == (xdir / "udim_src" / "tex.1001.png").read_bytes()
        assert sorted(p.name for p in out.iterdir()) == ["tex.1001.png", "udim.x"]
    assert not any("missing" in w for w in result.warnings)
    assert [w for w in result.warnings if "UDIM" in w] == [
        "material 'Mat': image 'tex.1001.png' has 2 UDIM tiles; only tile 1001 ('tex.1001.png') is written "
        "(a .x material has one texture); tile 1002 is not"]
    imported = reimport(addon, path)
    assert not any("placeholder" in w for w in imported.warnings)
    (back,) = [i for i in bpy.data.images if i.name.startswith("tex.1001")]
    assert tuple(back.size) == (4, 4) and back.has_data


def test_a_packed_udim_image_copies_its_first_tile(addon, clean_scene, xdir):
    img = udim_box(xdir / "udim_src")
    img.pack()
    want = (xdir / "udim_src" / "tex.1001.png").read_bytes()
    for p in (xdir / "udim_src").iterdir():
        p.unlink()
    out = xdir / "out"
    out.mkdir()
    result = export(addon, out / "udim.x", path_mode="COPY")
    assert (out / "tex.1001.png").read_bytes() == want
    assert not any("missing" in w or "not copied" in w for w in result.warnings)
