# SPDX-License-Identifier: GPL-3.0-or-later
"""Frame names as keys of custom-property groups (the importer's ``x_keys`` and the like).

Blender takes at most 63 bytes for a key of a custom-property group, and a frame name can be
longer (22 Japanese characters are 66 bytes in UTF-8). A longer name is keyed by its first
bytes and a digest of the whole, the same for the same name, so the exporter finds the entry
by computing the key again. No bpy here.
"""

from __future__ import annotations

import hashlib

MAX_KEY_BYTES = 63
_DIGEST = 12  # hex digits of the name's SHA-1 after a '~'


def target_key(name: str) -> str:
    """The key for ``name``: the name itself when it fits, else a cut name and a digest."""
    name = str(name)
    raw = name.encode("utf-8", "surrogateescape")
    if len(raw) <= MAX_KEY_BYTES:
        return name
    digest = hashlib.sha1(raw).hexdigest()[:_DIGEST]
    head = raw[:MAX_KEY_BYTES - _DIGEST - 1].decode("utf-8", "ignore")
    return f"{head}~{digest}"
