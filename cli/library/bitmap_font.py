# SPDX-License-Identifier: GPL-3.0-or-later
"""A 3x5 pixel font for the contact sheets' labels, drawn into numpy arrays (no bpy, no fonts).

Blender 4.2's ``blf`` draws only on the GPU, so the names under the previews are drawn here:
digits, A-Z (lower case is drawn as upper case) and common punctuation; any other character
is drawn as ``?``. A glyph is 3 pixels wide and 5 high, a character advances 4 pixels, each
pixel drawn as a ``scale`` x ``scale`` square.
"""

from __future__ import annotations

import numpy as np

WIDTH, HEIGHT, ADVANCE = 3, 5, 4

# Each block: the characters, then their five rows, 3 columns a glyph and one space between.
_BLOCKS = (
    ("0123456789", (
        "### .#. ### ### #.# ### ### ### ### ###",
        "#.# ##. ..# ..# #.# #.. #.. ..# #.# #.#",
        "#.# .#. ### .## ### ### ### ..# ### ###",
        "#.# .#. #.. ..# ..# ..# #.# .#. #.# ..#",
        "### ### ### ### ..# ### ### .#. ### ###",
    )),
    ("ABCDEFGHIJKLM", (
        ".#. ##. .## ##. ### ### .## #.# ### ..# #.# #.. #.#",
        "#.# #.# #.. #.# #.. #.. #.. #.# .#. ..# #.# #.. ###",
        "### ##. #.. #.# ##. ##. #.# ### .#. ..# ##. #.. ###",
        "#.# #.# #.. #.# #.. #.. #.# #.# .#. #.# #.# #.. #.#",
        "#.# ##. .## ##. ### #.. .## #.# ### .#. #.# ### #.#",
    )),
    ("NOPQRSTUVWXYZ", (
        "##. .#. ##. .#. ##. .## ### #.# #.# #.# #.# #.# ###",
        "#.# #.# #.# #.# #.# #.. .#. #.# #.# #.# #.# #.# ..#",
        "#.# #.# ##. #.# ##. .#. .#. #.# #.# ### .#. .#. .#.",
        "#.# #.# #.. ##. #.# ..# .#. #.# #.# ### #.# .#. #..",
        "#.# .#. #.. .## #.# ##. .#. ### .#. #.# #.# .#. ###",
    )),
    (" .-_()/+:,'?!=[]#", (
        "... ... ... ... ..# #.. ..# ... ... ... .#. ##. .#. ... .## ##. #.#",
        "... ... ... ... .#. .#. ..# .#. .#. ... .#. ..# .#. ### .#. .#. ###",
        "... ... ### ... .#. .#. .#. ### ... ... ... .#. .#. ... .#. .#. #.#",
        "... ... ... ... .#. .#. #.. .#. .#. .#. ... ... ... ### .#. .#. ###",
        "... .#. ... ### ..# #.. #.. ... ... #.. ... .#. .#. ... .## ##. #.#",
    )),
)


def _glyphs() -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for chars, rows in _BLOCKS:
        cells = [row.split(" ") for row in rows]
        if any(len(r) != len(chars) for r in cells):
            raise ValueError(f"font block {chars!r}: a row has the wrong number of glyphs")
        for i, ch in enumerate(chars):
            out[ch] = np.array([[c == "#" for c in r[i]] for r in cells], bool)
    return out


GLYPHS = _glyphs()


def glyph(ch: str) -> np.ndarray:
    """The (5, 3) bool mask of a character (upper case for lower case, ``?`` for any unknown one)."""
    return GLYPHS.get(ch.upper(), GLYPHS["?"])


def text_width(text: str, scale: int = 1) -> int:
    """Pixels ``text`` takes across (the last character without its trailing gap)."""
    return max(0, len(text) * ADVANCE - (ADVANCE - WIDTH)) * scale


def fit(text: str, width: int, scale: int = 1, keep_end: bool = False) -> str:
    """``text``, cut with ``..`` when it would be wider than ``width`` pixels: at the end, or
    with ``keep_end`` at the start (a path's file name matters more than its first folders)."""
    room = (width // scale + (ADVANCE - WIDTH)) // ADVANCE
    if len(text) <= room:
        return text
    if room < 2:
        return text[len(text) - room:] if keep_end else text[:room]
    return ".." + text[len(text) - room + 2:] if keep_end else text[:room - 2] + ".."


def draw(canvas: np.ndarray, text: str, x: int, y: int, color: tuple[int, int, int], scale: int = 1) -> None:
    """Draw ``text`` into an (H, W, 4) uint8 canvas (row 0 at the top), its top left at (x, y).

    Opaque pixels of ``color``; what falls outside the canvas is cut off."""
    h, w = canvas.shape[:2]
    for ch in text:
        mask = np.repeat(np.repeat(glyph(ch), scale, axis=0), scale, axis=1)
        y0, x0 = max(y, 0), max(x, 0)
        y1, x1 = min(y + mask.shape[0], h), min(x + mask.shape[1], w)
        if y1 > y0 and x1 > x0:
            sub = mask[y0 - y:y1 - y, x0 - x:x1 - x]
            region = canvas[y0:y1, x0:x1]
            region[sub, :3] = color
            region[sub, 3] = 255
        x += ADVANCE * scale
