# SPDX-License-Identifier: GPL-3.0-or-later
"""What the Blender-side packages share: the differences between Blender versions, and reports."""
