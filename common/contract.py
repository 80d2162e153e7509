# SPDX-License-Identifier: GPL-3.0-or-later
"""What the importer leaves in Blender for the exporter to read back: one definition each.

Custom-property keys (all start with ``x_``), the node names given to what has no Principled
input, and the keys of per-frame property groups. Both directions import them from here; the
exporter never imports the importer. No bpy here.
"""

from __future__ import annotations

import hashlib

# -- any datablock ---------------------------------------------------------------------------
NAME = "x_name"  # the file's full name, where Blender had to cut it
RAW_NAME = "x_raw_name"  # the name's bytes as the file had them, when they are not plain text
DATA = "x_data"  # custom data objects kept as a small text .x file (common/kept_text.py)

# -- the scene -------------------------------------------------------------------------------
TEMPLATES = "x_templates"  # the files' template declarations, in their order
ENCODING = "x_encoding"  # the first imported file's text encoding
IMPORT_SCALE = "x_import_scale"  # the Scale the first imported file was imported at
DATA_LEADING = "x_data_leading"  # how many of the scene's x_data objects come before the frames
MATERIALS = "x_materials"  # the top-level materials no mesh uses, by name

# -- meshes ----------------------------------------------------------------------------------
PATCH = "x_patch"  # the PatchMesh a tessellated mesh came from
PATCH_CHECK = "x_patch_check"  # the tessellation's fingerprint: unedited when it still matches

# -- materials -------------------------------------------------------------------------------
ALPHA = "x_alpha"  # the file's alpha when it was 0 (Blender shows such a material opaque)
TEXTURE_FILENAME = "x_texture_filename"  # the TextureFilename as written
EFFECT = "x_effect"  # an EffectInstance's file name
EFFECT_PARAMS = "x_effect_params"  # and its parameters
SPHERE_NODE = "x_sphere_map"  # the Image Texture node of an MMD sphere map (no Principled input)

# -- actions (an AnimationSet) ----------------------------------------------------------------
SET = "x_set"  # the set's name as the file wrote it ("" for none)
SET_INDEX = "x_set_index"  # its place among the file's sets: export writes them in that order
TICKS_PER_FRAME = "x_ticks_per_frame"  # file ticks per Blender frame at import
TICKS_PER_SECOND = "x_ticks_per_second"  # the time base: ticks per second, 0 = frame numbers
FILE_TICKS_PER_SECOND = "x_anim_ticks_per_second"  # the file's AnimTicksPerSecond, -1 when absent
KEYS = "x_keys"  # {frame key: key types as read, "4" (matrix) or "0,1,2"}
ANIMATION_OPTIONS = "x_animation_options"  # {frame key: [openclosed, positionquality], -1 = absent}
ANIMATION_DATA = "x_animation_data"  # {frame key: its Animation's custom objects}
# Keys the importer adds between the file's keys (where Blender's interpolation would stray
# from the engines') get this Keyframe type; the exporter leaves them out.
ADDED_KEY_TYPE = "GENERATED"

# -- FPS Creator / GameGuru entities ----------------------------------------------------------
FPE = "x_fpe"  # the entity's other fields, on its root objects
FPE_SOURCE = "x_fpe_source"  # the entity's bytes, written back with what changed
FPE_PATH = "x_fpe_path"  # where the entity was read from
FPE_TEXTURED = "x_fpe_textured"  # on a material: the skin the entity gave it
FPE_MAP_PREFIX = "x_fpe_"  # Image Texture nodes of the entity's maps: x_fpe_normal, ...

# -- keys of per-frame property groups (x_keys, x_animation_options, x_animation_data) --------
MAX_KEY_BYTES = 63  # Blender's limit for a key of a custom-property group
_DIGEST = 12  # hex digits of the name's SHA-1 after a '~'


def target_key(name: str) -> str:
    """The key for frame ``name``: the name itself when it fits in 63 bytes, else its first
    bytes and a digest of the whole (22 Japanese characters are 66 bytes in UTF-8), the same
    for the same name, so the exporter finds the entry by computing the key again."""
    name = str(name)
    raw = name.encode("utf-8", "surrogateescape")
    if len(raw) <= MAX_KEY_BYTES:
        return name
    digest = hashlib.sha1(raw).hexdigest()[:_DIGEST]
    head = raw[:MAX_KEY_BYTES - _DIGEST - 1].decode("utf-8", "ignore")
    return f"{head}~{digest}"
