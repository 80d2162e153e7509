# SPDX-License-Identifier: GPL-3.0-or-later
"""``x_convert --asset-library``: a folder of models becomes a browsable Blender asset library.

``plan`` says which input becomes which asset ``.blend``; ``asset`` builds one (import, mark,
preview, tags from ``summary`` and ``text``, images copied by ``images``); ``finish`` merges the
``catalogs``, draws the ``contact_sheet`` (``sheets``, ``bitmap_font``) and registers the
library. Shards and workers share the library's files under ``file_lock``.
"""
