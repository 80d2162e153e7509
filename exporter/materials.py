# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender materials -> model Materials, the inverse of the importer's mapping.

- Base Color + Alpha -> faceColor; Roughness -> power (``materials_math.roughness_to_power``);
  Specular IOR Level + Specular Tint -> specularColor; Emission Color x Strength -> emissiveColor.
  Materials without a node tree use the viewport values (``diffuse_color``, ``roughness``,
  ``specular_intensity`` x ``specular_color``).
- TextureFilename: the image of the Image Texture node feeding Base Color, written relative
  to the `.x` file's folder with FORWARD slashes. Windows' file APIs (and so D3DX) accept
  them, and Assimp and engines on other systems do not take ``\\`` as a separator; a path on
  another drive stays absolute. With ``copy_images`` the image is copied beside the `.x` file
  and the bare file name is written, but only a file that is an image: Blender decoded it and
  its first bytes are an image format's (``image_files``); anything else is not copied, with a
  warning (``copy_refusal``), so a model cannot make an export carry other files. Nor may it
  choose what a copy replaces: a name that is an output of the export (or of the x_convert
  run) or another file already there goes to ``NAME_1.EXT`` instead (``write_policy``).
- An image whose file is missing keeps the importer's original TextureFilename string
  (custom property ``x_texture_filename``; its colour or sphere-map part) when there is
  one, else its expected path; a warning names it either way.
- An MMD sphere map (the importer's unconnected Image Texture node ``x_sphere_map``) is
  written after a ``*``: ``color.bmp*shine.sph``, or alone when there is no colour texture.

What the importer keeps in custom properties goes back into the file:
- ``x_alpha``: the file's faceColor alpha where the importer drew alpha 0 as opaque; it is
  written while the material's alpha is still the 1.0 the importer gave it.
- ``x_effect`` / ``x_effect_params``: the EffectInstance, parameters in their stored order
  (float arrays -> EffectParamFloats, ints -> EffectParamDWord, strings ->
  EffectParamString). A texture the importer took from the effect's ``Texture…@Name``
  parameter (the material had no TextureFilename) is not written as a TextureFilename
  while the image is still that file.
- ``x_name``: the full name of a material whose name Blender cut at 63 bytes.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field

import bpy
import numpy as np
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper

from ..common import contract, image_files, materials_math
from ..common.texture_search import split_texture_filename
from ..common.write_policy import REPLACE, SAME, TAKEN, WritePolicy, free_name, same_bytes, same_file
from ..xfile_core.model import EffectInstance, EffectParam, Material
from .names import NameTable, full_name


@dataclass
class ImageCopy:
    """An image file to copy beside the `.x` file once it is written."""

    source: str
    target: str
    packed: bytes | None = None  # the image's packed data when it is packed into the .blend


@dataclass
class MaterialTable:
    """One model Material per Blender material (and one default for empty slots)."""

    x_dir: str
    copy_images: bool
    warn: Callable[[str], None]
    path_mode: str = "AUTO"  # bpy_extras.io_utils.path_reference's modes; COPY is copy_images
    policy: WritePolicy = field(default_factory=WritePolicy)  # which files the copies may replace
    names: NameTable = field(init=False)
    materials: dict[int, Material] = field(default_factory=dict)
    copies: dict[str, ImageCopy] = field(default_factory=dict)  # target name -> copy
    baked: list[str] = field(default_factory=list)  # materials whose Mapping node the UVs carry
    _default: Material | None = None
    _uv: dict[int, object] = field(default_factory=dict)
    _udim_told: set[int] = field(default_factory=set)

    def __post_init__(self) -> None:
        self.names = NameTable("material", self.warn)

    def get(self, mat: bpy.types.Material | None) -> Material:
        """The model Material for ``mat`` (``None``: an empty slot, drawn white)."""
        if mat is None:
            if self._default is None:
                self._default = Material(name=self.names.name_for(None, "DefaultMaterial"),
                                         face_color=np.array([1.0, 1.0, 1.0, 1.0]))
            return self._default
        key = mat.as_pointer()
        found = self.materials.get(key)
        if found is None:
            found = self._convert(mat)
            self.materials[key] = found
        return found

    def uv_transform(self, mat: bpy.types.Material | None):
        """The UV transform of ``mat``'s Mapping node (uv_mapping.py), or None: worked out once
        per material, which is then named in the info line or, when it cannot be baked, in a
        warning."""
        if mat is None:
            return None
        key = mat.as_pointer()
        if key not in self._uv:
            from .uv_mapping import uv_transform

            found = uv_transform(mat)
            if isinstance(found, str):
                self.warn(f"material '{mat.name}': its Mapping node cannot be baked into the UVs ({found}); "
                          "the texture is written unmapped")
                found = None
            elif found is not None:
                self.baked.append(mat.name)
            self._uv[key] = found
        return self._uv[key]

    def all(self) -> list[Material]:
        """Every material made so far, in first-use order."""
        out = list(self.materials.values())
        if self._default is not None:
            out.append(self._default)
        return out

    def _convert(self, mat: bpy.types.Material) -> Material:
        out = Material(name=self.names.name_for(mat.as_pointer(), full_name(mat)))
        out.effect = effect_instance(mat)
        w = PrincipledBSDFWrapper(mat, is_readonly=True) if mat.node_tree else None
        if w is None or w.node_principled_bsdf is None:
            rgba = list(mat.diffuse_color)
            out.face_color = np.array(rgba[:4], dtype=np.float64)
            out.face_color[3] = file_alpha(mat, out.face_color[3])
            out.power = materials_math.roughness_to_power(mat.roughness)
            out.specular_color = np.array(mat.specular_color[:3], dtype=np.float64) * mat.specular_intensity
            return out
        out.face_color = np.array([*list(w.base_color)[:3], file_alpha(mat, w.alpha)], dtype=np.float64)
        out.power = materials_math.roughness_to_power(w.roughness)
        out.specular_color = np.array(materials_math.principled_to_specular(w.specular, w.specular_tint))
        out.emissive_color = np.array(list(w.emission_color)[:3], dtype=np.float64) * w.emission_strength
        tex = w.base_color_texture
        image = tex.image if tex is not None and tex.node_image is not None else None
        kept_color, kept_sphere = _split_kept(mat.get(contract.TEXTURE_FILENAME))
        color = None
        if image is not None and not _from_effect(mat, out.effect, image):
            color = self._texture_name(mat, image, kept_color)
        # An MMD sphere map (the importer's unconnected node) goes back after a '*'.
        node = mat.node_tree.nodes.get(contract.SPHERE_NODE)
        sphere = None
        if node is not None and getattr(node, "image", None) is not None:
            sphere = self._texture_name(mat, node.image, kept_sphere)
        if color or sphere:
            out.texture_filename = "*".join(n for n in (color, sphere) if n)
        return out

    def _texture_name(self, mat: bpy.types.Material, image: bpy.types.Image,
                      original: str | None = None) -> str | None:
        """The name to write for ``image``; ``original`` is the file's own for it, if kept."""
        raw = image.filepath_raw or image.filepath
        packed = image.packed_file is not None
        tile_data = None
        if image.source == "TILED" and image.tiles:
            raw, tile_data = self._first_tile(mat, image, raw)
            packed = tile_data is not None
        if not raw and not packed:
            self.warn(f"material '{mat.name}': image '{image.name}' has no file; no texture written")
            return None
        if raw:
            path = os.path.normpath(bpy.path.abspath(raw, library=image.library))
        else:  # packed with no file name (glTF embeds images so): name it after the image
            path = os.path.join(self.x_dir, _image_file_name(image))
        exists = os.path.isfile(path)
        if not exists and not packed:
            self.warn(f"material '{mat.name}': image file '{path}' is missing; its name is written anyway")
            if original:
                return original
            return self._reference(raw, path, image)
        if self.copy_images:
            refusal = copy_refusal(image, path, None if exists else tile_data)
            if refusal:
                self.warn(f"material '{mat.name}': {refusal}; not copied")
                return original or (self._relative(path) if raw else None)
            data = None if exists else tile_data if tile_data is not None else bytes(image.packed_file.data)
            name = self._copy_name(mat, path, data)
            if name not in self.copies:
                self.copies[name] = ImageCopy(path, os.path.join(self.x_dir, name), data)
            return name
        if not exists:
            self.warn(f"material '{mat.name}': image '{image.name}' is packed into the .blend and not on "
                      "disk; set Path Mode to Copy to write it beside the .x file")
            return self._relative(path) if raw else os.path.basename(path)
        return self._reference(raw, path, image)

    def _first_tile(self, mat: bpy.types.Material, image: bpy.types.Image,
                    raw: str) -> tuple[str, bytes | None]:
        """(the file path, and its packed bytes if packed) of the tile a UDIM image is written
        as: 1001 (the 0..1 square of UV space every engine samples), else its first tile. A .x
        material has one texture: the other tiles are named in a warning, once per image."""
        tiles = sorted(t.number for t in image.tiles)
        tile = 1001 if 1001 in tiles else tiles[0]
        u, v = (tile - 1001) % 10 + 1, (tile - 1001) // 10 + 1
        path = raw.replace("<UDIM>", str(tile)).replace("<UVTILE>", f"u{u}_v{v}")
        data = next((bytes(pf.packed_file.data) for pf in getattr(image, "packed_files", ())
                     if getattr(pf, "tile_number", None) == tile), None)
        if len(tiles) > 1 and image.as_pointer() not in self._udim_told:
            self._udim_told.add(image.as_pointer())
            others = [str(t) for t in tiles if t != tile]
            self.warn(f"material '{mat.name}': image '{image.name}' has {len(tiles)} UDIM tiles; only tile "
                      f"{tile} ('{os.path.basename(path)}') is written (a .x material has one texture); "
                      f"tile{'s' if len(others) > 1 else ''} {', '.join(others)} "
                      f"{'are' if len(others) > 1 else 'is'} not")
        return path, data

    def _copy_name(self, mat: bpy.types.Material, path: str, data: bytes | None) -> str:
        """The file name the copy of ``path`` (or packed ``data``) gets beside the `.x` file: its
        own, unless another image of this export has it or the policy keeps the file there
        (write_policy: an output of the run, or another file), then the next free ``NAME_n``."""
        given = next((n for n, c in self.copies.items() if c.source == path), None)
        if given is not None:
            return given
        base = os.path.basename(path)
        same = same_file(path) if data is None else same_bytes(data)
        name, _ = free_name(self.x_dir, base, self.policy, same, taken=lambda n: n in self.copies)
        if name != base and base not in self.copies:
            self.warn(f"material '{mat.name}': '{os.path.join(self.x_dir, base)}' is another file or an "
                      f"output, and is kept; the image '{path}' is copied as '{name}'")
        return name

    def _reference(self, raw: str, path: str, image: bpy.types.Image) -> str:
        """How the file names ``path`` (``raw`` made absolute) for the Path Mode, with forward slashes.

        AUTO and RELATIVE: relative to the .x file's folder wherever one exists (not across
        drives), as old engines resolve them from the model's folder (Blender's own AUTO would
        write textures above that folder absolute); STRIP: the bare file name, which many old
        engines look up beside the model; MATCH: relative where the image's own path is
        ``//``-relative.
        """
        from bpy_extras.io_utils import path_reference

        mode = self.path_mode if self.path_mode in ("ABSOLUTE", "MATCH", "STRIP") else "RELATIVE"
        source = raw if mode == "MATCH" else path
        ref = path_reference(source, os.path.dirname(bpy.data.filepath), self.x_dir, mode,
                             library=image.library)
        return ref.replace("\\", "/")

    def _relative(self, path: str) -> str:
        try:
            rel = os.path.relpath(path, self.x_dir)
        except ValueError:  # another drive on Windows
            rel = path
        return rel.replace("\\", "/")


def _split_kept(raw) -> tuple[str | None, str | None]:
    """(colour part, sphere-map part) of the importer's kept TextureFilename string, as it splits it."""
    if not isinstance(raw, str) or not raw:
        return None, None
    ref = split_texture_filename(raw)
    return ref.color, ref.sphere


def file_alpha(mat: bpy.types.Material, alpha: float) -> float:
    """The faceColor alpha to write: the file's own (``x_alpha``) while the material still has
    the opaque 1.0 the importer gave it, else the material's."""
    kept = mat.get(contract.ALPHA)
    if isinstance(kept, (int, float)) and alpha == 1.0:
        return float(kept)
    return float(alpha)


def effect_instance(mat: bpy.types.Material) -> EffectInstance | None:
    """The EffectInstance the importer kept in ``x_effect`` / ``x_effect_params``, or None."""
    filename = mat.get(contract.EFFECT)
    if not isinstance(filename, str):
        return None
    params = mat.get(contract.EFFECT_PARAMS)
    out = EffectInstance(filename=filename)
    if not hasattr(params, "items"):
        return out
    for name, value in params.items():
        if isinstance(value, str):
            out.params.append(EffectParam("string", name, value))
        elif isinstance(value, int):
            # IDProperties hold 32-bit signed ints: the importer wraps DWORDs above 2^31 - 1.
            out.params.append(EffectParam("dword", name, int(value) & 0xFFFFFFFF))
        elif hasattr(value, "to_list") or isinstance(value, (list, tuple, float)):
            values = value.to_list() if hasattr(value, "to_list") else value
            out.params.append(EffectParam("floats", name, np.asarray(values, dtype=np.float64).ravel()))
    return out


def _from_effect(mat: bpy.types.Material, effect: EffectInstance | None, image: bpy.types.Image) -> bool:
    """True when ``image`` is the texture the importer took from the effect's ``Texture…@Name``
    parameter (the file had no TextureFilename): writing it again would add one."""
    if effect is None or isinstance(mat.get(contract.TEXTURE_FILENAME), str):
        return False
    name = next((p.value for p in effect.params if p.kind == "string" and p.name.lower().startswith("texture")
                 and p.name.lower().endswith("@name") and p.value), None)
    raw = image.filepath_raw or image.filepath
    return bool(name) and bool(raw) and _base(name) == _base(raw)


def _base(path: str) -> str:
    return path.replace("\\", "/").rsplit("/", 1)[-1].lower()


_EXTENSIONS = {"PNG": ".png", "JPEG": ".jpg", "BMP": ".bmp", "TARGA": ".tga", "TARGA_RAW": ".tga",
               "TIFF": ".tif", "OPEN_EXR": ".exr", "HDR": ".hdr", "WEBP": ".webp", "DDS": ".dds"}


def _image_file_name(image: bpy.types.Image) -> str:
    """A file name for an image that has none: its name, made file-safe, and its format's extension."""
    stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in image.name) or "image"
    ext = _EXTENSIONS.get(image.file_format, ".png")
    return stem if stem.lower().endswith(ext) else stem + ext


def copy_refusal(image: bpy.types.Image, path: str, data: bytes | None = None) -> str | None:
    """Why ``image`` (its file ``path``, or its packed data: ``data`` for a packed UDIM tile)
    must not be copied, or None.

    Only images are copied: Blender must have decoded the image (reading its size loads it)
    and the bytes must begin as an image format Blender reads does.
    """
    packed = image.packed_file
    if data is not None or packed is not None:
        head = bytes((data if data is not None else packed.data)[:image_files.HEAD_BYTES])
        where = f"image '{image.name}' (packed)"
    else:
        try:
            with open(path, "rb") as fh:
                head = fh.read(image_files.HEAD_BYTES)
        except OSError as exc:
            return f"image file '{path}' cannot be read ({exc.strerror or exc})"
        where = f"file '{path}' of image '{image.name}'"
    if image_files.image_format(head) is None:
        return f"the {where} is not an image (its bytes are no image format Blender reads)"
    if image.source == "FILE" and tuple(image.size) == (0, 0):
        return f"the {where} is not an image Blender can decode"
    return None


def copy_images(copies: dict[str, ImageCopy], warn: Callable[[str], None],
                policy: WritePolicy | None = None) -> None:
    """Copy (or unpack) every image beside the `.x` file; failures are warnings, not errors.

    This is the one place that writes image files next to an export; ``copies`` maps target
    file names to ``ImageCopy`` (``MaterialTable.copies`` builds them, with names the
    ``policy`` allows). Data whose first bytes are not an image format's is never written
    (``copy_refusal`` has already warned for images it refused). A file already there with the
    same bytes is left alone; one with other bytes is replaced (atomically, with a warning)
    only where the policy lets it (``x_convert --overwrite``).
    """
    from ..xfile_core.errors import XFileError
    from ..xfile_core.writer import write_atomically

    policy = policy or WritePolicy()
    for copy in copies.values():
        src, dst = (os.path.normcase(os.path.abspath(p)) for p in (copy.source, copy.target))
        if copy.packed is None and src == dst:
            continue  # the image already sits beside the .x file
        try:
            same = same_file(copy.source) if copy.packed is None else same_bytes(copy.packed)
            verdict = policy.verdict(copy.target, same)
            if verdict == SAME:
                continue
            if verdict == TAKEN:  # it appeared after the name was chosen
                warn(f"'{copy.target}' is another file or an output, and is kept; the image "
                     f"'{copy.source}' is not copied")
                continue
            if verdict == REPLACE:
                warn(f"replaced the existing '{copy.target}' with the image '{copy.source}'")
            data = copy.packed if copy.packed is not None else _file_bytes(copy.source)
            if image_files.image_format(data[:image_files.HEAD_BYTES]) is None:
                warn(f"'{copy.source}' is not an image file; not copied")
                continue
            write_atomically(copy.target, [data])
        except (OSError, XFileError) as exc:
            warn(f"could not copy image '{copy.source}' to '{copy.target}': {exc}")


def _file_bytes(path: str) -> bytes:
    with open(path, "rb") as fh:
        return fh.read()
