# SPDX-License-Identifier: GPL-3.0-or-later
"""xfile_core: a bpy-free codec for DirectX `.x` files.

Reads and writes text, binary and MSZIP-compressed files (``txt``, ``bin``,
``tzip``, ``bzip``) with 32- or 64-bit floats. ``read_file`` gives a typed
:class:`Scene`; ``read_tree`` the lossless generic tree underneath it.
"""

from __future__ import annotations

from .errors import XFileError
from .model import (
    Animation,
    AnimationKey,
    AnimationSet,
    DeclData,
    EffectInstance,
    EffectParam,
    FaceList,
    Frame,
    FVFData,
    Material,
    MaterialList,
    Mesh,
    MeshNormals,
    Patch,
    PatchMesh,
    Scene,
    SkinHeader,
    SkinWeights,
    VertexColors,
    VertexDuplicationIndices,
    VertexElement,
)
from .reader import read_bytes, read_data, read_file, read_tree, read_tree_bytes
from .strings import ENCODINGS, XString, decodings, raw_bytes
from .writer import FORMATS, write_bytes, write_file, write_tree, write_tree_bytes

__all__ = [
    "ENCODINGS",
    "FORMATS",
    "Animation",
    "AnimationKey",
    "AnimationSet",
    "DeclData",
    "EffectInstance",
    "EffectParam",
    "FVFData",
    "FaceList",
    "Frame",
    "Material",
    "MaterialList",
    "Mesh",
    "MeshNormals",
    "Patch",
    "PatchMesh",
    "Scene",
    "SkinHeader",
    "SkinWeights",
    "VertexColors",
    "VertexDuplicationIndices",
    "VertexElement",
    "XFileError",
    "XString",
    "decodings",
    "raw_bytes",
    "read_bytes",
    "read_data",
    "read_file",
    "read_tree",
    "read_tree_bytes",
    "write_bytes",
    "write_file",
    "write_tree",
    "write_tree_bytes",
]
