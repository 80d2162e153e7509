# SPDX-License-Identifier: GPL-3.0-or-later
"""Wire a texture map of a given kind (``fpe_maps``) into a material's Principled BSDF.

Base colour, normal (through a Normal Map node), specular (Specular IOR Level), metalness
and illumination (Emission Color, strength 1) go through Blender's own
``PrincipledBSDFWrapper``, as its importers do. A gloss map drives Roughness through
``1 - gloss``; GameGuru MAX's packed surface map gives Roughness from its green channel
and Metallic from its blue. Maps Principled has no input for (ambient occlusion,
displacement, an alternate base colour a game script swaps in) are added as Image Texture
nodes that are not linked, so they are in the material for the user to use. The Image
Texture node of each map is named ``x_fpe_<kind>``.
"""

from __future__ import annotations

import bpy
from bpy_extras.node_shader_utils import PrincipledBSDFWrapper

from ..common import contract
from . import maps as fpe_maps

_WRAPPED = {fpe_maps.BASE_COLOR: "base_color_texture", fpe_maps.NORMAL: "normalmap_texture",
            fpe_maps.SPECULAR: "specular_texture", fpe_maps.METALLIC: "metallic_texture",
            fpe_maps.EMISSION: "emission_color_texture"}
_DATA = frozenset({fpe_maps.NORMAL, fpe_maps.SPECULAR, fpe_maps.METALLIC, fpe_maps.GLOSS,
                   fpe_maps.SURFACE, fpe_maps.OCCLUSION, fpe_maps.DISPLACEMENT})


def node_name(kind: str) -> str:
    """The name of the Image Texture node a map of ``kind`` is in."""
    return contract.FPE_MAP_PREFIX + kind


def wire(mat: bpy.types.Material, kind: str, image: bpy.types.Image) -> bpy.types.ShaderNodeTexImage | None:
    """Put ``image`` into ``mat`` as a map of ``kind``; returns its Image Texture node, or None
    when no Principled BSDF is linked to the material's output (Blender's wrapper would add a
    second one that nothing renders)."""
    if mat.node_tree is None or PrincipledBSDFWrapper(mat, is_readonly=True).node_principled_bsdf is None:
        return None
    if kind in _DATA and not image.colorspace_settings.is_data:
        image.colorspace_settings.is_data = True  # numbers, not colours (before the wrapper sees it)
    wrapper = PrincipledBSDFWrapper(mat, is_readonly=False)
    slot = _WRAPPED.get(kind)
    if slot is not None:
        tex = getattr(wrapper, slot)
        tex.image = image
        node = tex.node_image
        if kind == fpe_maps.EMISSION:
            wrapper.emission_strength = 1.0
    else:
        node = mat.node_tree.nodes.get(node_name(kind))
        if node is not None:  # a second entity over the same material: its map replaces the first
            node.image = image
            return node
        node = _image_node(mat, image, wrapper)
        bsdf = wrapper.node_principled_bsdf
        links = mat.node_tree.links
        if kind == fpe_maps.GLOSS:
            invert = mat.node_tree.nodes.new("ShaderNodeMath")
            invert.operation = "SUBTRACT"
            invert.inputs[0].default_value = 1.0
            invert.location = (node.location.x + 300, node.location.y)
            links.new(node.outputs["Color"], invert.inputs[1])
            links.new(invert.outputs[0], bsdf.inputs["Roughness"])
        elif kind == fpe_maps.SURFACE:
            split = mat.node_tree.nodes.new("ShaderNodeSeparateColor")
            split.location = (node.location.x + 300, node.location.y)
            links.new(node.outputs["Color"], split.inputs[0])
            links.new(split.outputs[1], bsdf.inputs["Roughness"])
            links.new(split.outputs[2], bsdf.inputs["Metallic"])
    node.name = node_name(kind)
    node.label = f"{fpe_maps.LABELS[kind].capitalize()} (entity)"
    return node


def _image_node(mat: bpy.types.Material, image: bpy.types.Image,
                wrapper: PrincipledBSDFWrapper) -> bpy.types.ShaderNodeTexImage:
    nodes = mat.node_tree.nodes
    node = nodes.new("ShaderNodeTexImage")
    node.image = image
    lowest = min((n.location.y for n in nodes), default=0.0)
    node.location = (wrapper.node_principled_bsdf.location.x - 900, lowest - 300)
    return node
