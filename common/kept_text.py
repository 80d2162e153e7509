# SPDX-License-Identifier: GPL-3.0-or-later
"""Custom data objects kept as text: what the importer stores in ``x_data`` and the exporter
reads back. A small text `.x` file (UTF-8) that declares the templates its objects use, so it
reads on its own and can be edited by hand. No bpy here.
"""

from __future__ import annotations

from ..xfile_core import strings
from ..xfile_core.reader import read_tree_bytes
from ..xfile_core.standard_templates import standard_registry
from ..xfile_core.templates import Template
from ..xfile_core.tree import DataObject, Document
from ..xfile_core.writer import write_tree_bytes

STANDARD_NAMES = frozenset(n.lower() for n in standard_registry().names())  # lower case


def text_form(objects: list[DataObject], templates: list[Template], declare_all: bool = False) -> str:
    """``objects`` as a text ``.x`` file (UTF-8 text) declaring the templates they use.

    ``declare_all``: declare every template in ``templates`` even when no object uses it."""
    registry = standard_registry()
    for t in templates:
        registry.add(t)
    declared = [t for t in templates if t.name.lower() not in STANDARD_NAMES] if declare_all else []
    doc = Document(objects=list(objects), registry=registry, templates=declared)
    raw = write_tree_bytes(strings.encode_document(doc, "utf-8", keep_raw=False), "txt")
    return raw.decode("utf-8")


def read_text_form(text, label: str) -> Document | None:
    """A kept text (:func:`text_form`) read back, its strings plain (new text from now on);
    None when ``text`` is empty or not a string, XFileError when it is not ``.x`` text."""
    if not isinstance(text, str) or not text.strip():
        return None
    doc = read_tree_bytes(text.encode("utf-8"), label, encoding="utf-8")
    strings.plain(doc)
    return doc
