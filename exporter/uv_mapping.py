# SPDX-License-Identifier: GPL-3.0-or-later
"""A Mapping node between the UV map and the base colour's Image Texture, baked into the UVs.

A .x material has one texture read at the mesh's texture coordinates, so a Mapping node that
moves, turns or scales the texture in Blender is lost unless the written UVs carry it. Blender's
Mapping node (node_shader_mapping.cc, checked against a Cycles bake) gives, for a UV ``v`` with
z = 0 and ``R`` the Euler XYZ rotation:

- Point: ``R · (v ∘ S) + L``;
- Texture: ``R⁻¹ · (v − L) / S``;
- Vector: ``R · (v ∘ S)``.

The Image Texture reads x and y only, so each is a 2-D affine map of the UVs (rotations about X
or Y included). What cannot be baked is said, with the reason, and the UVs are written as they
are: the Normal type (it normalizes), linked Location, Rotation or Scale inputs, Box, Sphere or
Tube projection, coordinates other than a UV map, and a Texture mapping with a zero scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper
from mathutils import Euler


@dataclass(frozen=True)
class UVTransform:
    """``uv' = uv @ matrix.T + offset`` for the corners of one material; ``layer``: the UV map the
    mapping reads (None: the mesh's render UV map)."""

    matrix: np.ndarray
    offset: np.ndarray
    layer: str | None
    clamps: bool  # the image's extension is CLIP or EXTEND: Blender clamps where engines wrap


def _source(socket: bpy.types.NodeSocket):
    """The socket feeding ``socket``, through reroutes (None: unlinked)."""
    while socket.is_linked:
        link = socket.links[0]
        if link.from_node.type != "REROUTE":
            return link.from_socket
        socket = link.from_node.inputs[0]
    return None


def uv_transform(mat: bpy.types.Material) -> UVTransform | str | None:
    """The UV transform of ``mat``'s base colour Mapping node; None when there is none; the
    reason as a string when it cannot be baked."""
    if mat is None or mat.node_tree is None:
        return None
    tex = PrincipledBSDFWrapper(mat, is_readonly=True).base_color_texture
    image = tex.node_image if tex is not None else None
    if image is None:
        return None
    fed = _source(image.inputs["Vector"])
    if fed is None or fed.node.bl_idname != "ShaderNodeMapping":
        return None
    node = fed.node
    if node.vector_type == "NORMAL":
        return "a Normal-type mapping normalizes the coordinates"
    for name in ("Location", "Rotation", "Scale"):
        socket = node.inputs.get(name)
        if socket is not None and socket.is_linked:
            return f"its {name} input is linked"
    if image.projection != "FLAT":
        return f"the image uses {image.projection.title()} projection"
    coords = _source(node.inputs["Vector"])
    layer = None
    if coords is not None and coords.node.bl_idname == "ShaderNodeUVMap":
        layer = coords.node.uv_map or None
    elif coords is None or coords.node.bl_idname != "ShaderNodeTexCoord" or coords.name != "UV":
        what = "nothing" if coords is None else f"{coords.name} coordinates"
        return f"it maps {what}, not a UV map"
    rot = np.array(Euler(tuple(node.inputs["Rotation"].default_value), "XYZ").to_matrix(), dtype=np.float64)
    scale = np.array(node.inputs["Scale"].default_value, dtype=np.float64)
    loc = np.zeros(3) if node.vector_type == "VECTOR" else np.array(node.inputs["Location"].default_value,
                                                                    dtype=np.float64)
    if node.vector_type == "TEXTURE":
        if (np.abs(scale) < 1e-12).any():
            return "a Texture-type mapping with a zero scale has no inverse"
        a3 = np.diag(1.0 / scale) @ rot.T
        b3 = -a3 @ loc
    else:  # POINT, VECTOR (whose location is not used)
        a3 = rot @ np.diag(scale)
        b3 = loc
    return UVTransform(a3[:2, :2], b3[:2], layer, image.extension in ("CLIP", "EXTEND"))


def bake(uv: np.ndarray, sources: dict[str, np.ndarray], corner_slot: np.ndarray,
         transforms: dict[int, UVTransform]) -> tuple[np.ndarray, bool]:
    """The written UVs (corners, 2): for the corners whose face has slot ``k`` with a transform,
    that transform of the UV map it reads (``sources`` by name; ``uv`` when it names none or one
    the mesh lacks); and whether a clamping image's baked UVs leave 0..1."""
    out = uv.astype(np.float64)
    leaves = False
    for k, t in transforms.items():
        sel = corner_slot == k
        if not sel.any():
            continue
        src = sources.get(t.layer, uv) if t.layer else uv
        out[sel] = src[sel].astype(np.float64) @ t.matrix.T + t.offset
        if t.clamps and ((out[sel] < -1e-6) | (out[sel] > 1 + 1e-6)).any():
            leaves = True
    return out.astype(np.float32), leaves
