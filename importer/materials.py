# SPDX-License-Identifier: GPL-3.0-or-later
"""The materials pass: `.x` Materials become Principled BSDF materials.

Mapping (inverse functions for the exporter in ``materials_math``):

- faceColor RGB -> Base Color, faceColor alpha -> Alpha; alpha < 1 also switches the
  material to blended transparency (``compat.set_alpha_blend``). Alpha exactly 0 is taken
  as opaque (with one warning listing the materials): Direct3D draws materials opaque
  unless the application turns alpha blending on, and exporters such as conv3ds write 0
  for "unset" (the SDK's car.x would be invisible otherwise). The file's alpha is kept in
  the custom property ``x_alpha`` so an export can write it back.
- power -> Roughness = (2 / (power + 2)) ** 0.25 (Blinn-Phong exponent to GGX).
- specularColor -> Specular IOR Level (brightness, 0.5 for white) and Specular Tint (hue).
- emissiveColor -> Emission Color, Emission Strength 1 when it is not black, else 0.
- TextureFilename -> an Image Texture node on Base Color (see ``textures``); an MMD sphere
  map goes into a second, unconnected Image Texture node labelled "Sphere map". The raw
  TextureFilename string is kept in the custom property ``x_texture_filename``.

- EffectInstance: its file name and parameters are kept in the custom properties
  ``x_effect`` and ``x_effect_params`` (floats as float arrays, DWORDs as ints, strings as
  strings) for the exporter; IDProperty ints are 32-bit signed, so a DWORD above 2^31 - 1
  is stored wrapped (0xFFFFFFFF as -1) and the exporter unwraps it. A material without
  TextureFilename takes the first ``Texture…@Name`` string parameter (the DXSAS convention
  of the SDK samples) as its texture.

A name longer than Blender holds (names.MAX_NAME_BYTES) is cut, the full one kept in
``x_name`` for the exporter.

One model Material (a top-level Material referenced by ``{Name}`` from several lists, or
the same list instanced) gives one Blender material, shared by every mesh slot using it. A
top-level Material no list uses is kept too, with a fake user, and listed on the scene
(``x_materials``) for the exporter.
"""

from __future__ import annotations

import os

import bpy
import numpy as np
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper

from ..blender import compat
from ..common import contract, materials_math, texture_search
from ..xfile_core.model import Material
from . import names, textures
from .build import ImportBuild


def build_materials(build: ImportBuild) -> None:
    """Give every mesh datablock its material slots, in MeshMaterialList order."""
    finder = texture_finder(build)
    cache = textures.TextureCache()
    done: set[int] = set()
    for mesh in build.scene.all_meshes():
        ml = mesh.material_list
        me = build.mesh_data.get(id(mesh))
        if ml is None or me is None or id(me) in done:
            continue
        done.add(id(me))
        for mat in ml.materials:
            me.materials.append(material_for(build, mat, finder, cache))
    _keep_unused(build, finder, cache)
    textures.report_outside(build, finder, cache)
    if build.zero_alpha_materials:
        listed = ", ".join(build.zero_alpha_materials[:5])
        more = len(build.zero_alpha_materials) - 5
        build.warn(f"{len(build.zero_alpha_materials)} materials have faceColor alpha 0, which Direct3D "
                   f"draws opaque unless alpha blending is on; imported as opaque: {listed}"
                   + (f" and {more} more" if more > 0 else ""))


def _keep_unused(build: ImportBuild, finder: texture_search.TextureFinder,
                 cache: textures.TextureCache) -> None:
    """Top-level Materials no mesh uses (3ds Max lists every material at the top of the file)
    become materials with a fake user; the custom-data pass lists them on the scene
    (``x_materials``) so that the export writes them back."""
    unused = [m for m in build.scene.materials if id(m) not in build.materials]
    for mat in unused:
        bmat = material_for(build, mat, finder, cache)
        bmat.use_fake_user = True
        build.unused_materials.append(bmat)
    if unused:
        names = ", ".join(m.name for m in build.unused_materials[:5])
        more = len(unused) - 5
        build.info(f"{len(unused)} top-level material{'s' if len(unused) != 1 else ''} that no mesh uses "
                   f"kept with a fake user (written back on export): {names}"
                   + (f" and {more} more" if more > 0 else ""))


def texture_finder(build: ImportBuild) -> texture_search.TextureFinder:
    """The texture lookup around the imported file, with the user's extra search folders."""
    x_dir = os.path.dirname(os.path.abspath(build.filepath)) if build.filepath else os.getcwd()
    return texture_search.TextureFinder(x_dir, split_folders(build.options.texture_folders))


def split_folders(text: str) -> tuple[str, ...]:
    """The folders of the Texture Folders option, separated by ``;``."""
    return tuple(p.strip() for p in (text or "").split(";") if p.strip())


def material_for(build: ImportBuild, mat: Material, finder: texture_search.TextureFinder,
                 cache: textures.TextureCache) -> bpy.types.Material:
    """The Blender material of a model Material, created on first use."""
    found = build.materials.get(id(mat))
    if found is not None:
        return found
    full = mat.name or "Material"
    key = content_key(mat)
    twin = build.material_contents.get(key) if key is not None else None
    if twin is not None:
        # The same content as a material made before (ROOM.X: 130 materials, 10 distinct): a
        # copy of it is the same node tree and properties, at a fraction of the cost.
        bmat = build.track(twin.copy())
        bmat.name = names.fit(full, build.warn)
        if contract.NAME in bmat:
            del bmat[contract.NAME]
        if contract.ALPHA in bmat:
            build.zero_alpha_materials.append(bmat.name)
    else:
        bmat = build.track(bpy.data.materials.new(names.fit(full, build.warn)))
    if bmat.name != full and len(full.encode("utf-8")) > names.MAX_NAME_BYTES:
        bmat[contract.NAME] = full
    build.materials[id(mat)] = bmat
    if twin is None:
        fill_material(build, bmat, mat, finder, cache)
        if key is not None:
            build.material_contents[key] = bmat
    return bmat


def content_key(mat: Material) -> tuple | None:
    """What :func:`fill_material` reads of ``mat``, as a key (None: not shared, for materials
    with an EffectInstance): materials with equal keys become equal Blender materials."""
    if mat.effect is not None:
        return None
    tf = mat.texture_filename
    numbers = [np.asarray(v, dtype=np.float64).tobytes()
               for v in (mat.face_color, mat.power, mat.specular_color, mat.emissive_color)]
    return (*numbers, None if tf is None else (str(tf), getattr(tf, "raw", None)))


def fill_material(build: ImportBuild, bmat: bpy.types.Material, mat: Material,
                  finder: texture_search.TextureFinder, cache: textures.TextureCache) -> None:
    """Set the Principled BSDF inputs of ``bmat`` from ``mat`` (mapping in the module docstring)."""
    if not bmat.node_tree:  # 4.2 starts without nodes; 5.0 already has them (use_nodes is deprecated)
        bmat.use_nodes = True
    w = PrincipledBSDFWrapper(bmat, is_readonly=False)
    # NaN float bits in a binary file would poison every node input: read them as 0.
    rgba = [float(c) for c in np.nan_to_num(np.asarray(mat.face_color, dtype=np.float64), nan=0.0)]
    rgba += [1.0] * (4 - len(rgba))
    if not np.all(np.isfinite(mat.face_color)):
        rgba[3] = 1.0
    w.base_color = rgba[:3]
    alpha = min(max(rgba[3], 0.0), 1.0) if rgba[3] == rgba[3] else 1.0  # NaN: opaque
    if alpha == 0.0:
        build.zero_alpha_materials.append(bmat.name)
        bmat[contract.ALPHA] = 0.0
        alpha = 1.0
    w.alpha = alpha
    bmat.diffuse_color = (*rgba[:3], w.alpha)  # the viewport's solid-mode colour
    if w.alpha < 1.0:
        compat.set_alpha_blend(bmat)
    w.roughness = materials_math.power_to_roughness(mat.power)
    level, tint = materials_math.specular_to_principled(mat.specular_color)
    w.specular = level
    w.specular_tint = tint
    emissive = np.nan_to_num(np.asarray(mat.emissive_color, dtype=np.float64), nan=0.0).tolist()[:3]
    w.emission_color = emissive
    w.emission_strength = 0.0 if materials_math.is_black(emissive) else 1.0

    texture = mat.texture_filename
    if mat.effect is not None:
        # Kept even when there is a TextureFilename (which then wins as the texture).
        effect_texture = _keep_effect(bmat, mat.effect)
        texture = texture or effect_texture
    if texture:
        if mat.texture_filename:
            bmat[contract.TEXTURE_FILENAME] = mat.texture_filename
        # Each reading of the name's bytes (UTF-8, Shift-JIS, ...) split alike, best first.
        refs = [texture_search.split_texture_filename(v) for v in texture_search.name_variants(texture)]
        colors = list(dict.fromkeys(r.color for r in refs if r.color))
        spheres = list(dict.fromkeys(r.sphere for r in refs if r.sphere))
        if colors:
            w.base_color_texture.image = textures.load_image(build, finder, cache, colors[0], colors)
        if spheres:
            _sphere_node(bmat, textures.load_image(build, finder, cache, spheres[0], spheres))


def _keep_effect(bmat: bpy.types.Material, effect) -> str | None:
    """Store the EffectInstance on the material; return its first texture name parameter."""
    bmat[contract.EFFECT] = effect.filename
    params: dict = {}
    texture = None
    for p in effect.params:
        if p.kind == "floats":
            params[p.name] = [float(v) for v in np.asarray(p.value, dtype=np.float64).ravel()]
        elif p.kind == "dword":
            v = int(p.value) & 0xFFFFFFFF
            params[p.name] = v - (1 << 32) if v >= 1 << 31 else v  # IDProperty ints are int32
        else:
            params[p.name] = str(p.value)
            if texture is None and p.name.lower().startswith("texture") and p.name.lower().endswith("@name"):
                texture = str(p.value) or None
    bmat[contract.EFFECT_PARAMS] = params
    return texture


def _sphere_node(bmat: bpy.types.Material, image: bpy.types.Image) -> None:
    node = bmat.node_tree.nodes.new("ShaderNodeTexImage")
    node.name = contract.SPHERE_NODE
    node.label = "Sphere map"
    node.image = image
    node.location = (-600.0, -400.0)
