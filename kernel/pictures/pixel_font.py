"""Labels on raster pictures: a 5 x 7 pixel font for numbers and short captions.

Enough glyphs for axis ticks (digits, '.', '-', '+', 'e') and the captions
of the kernel's charts; an unknown character raises ValueError. Drawing is
into (h, w, 3) uint8 images in place.
"""

from __future__ import annotations

import numpy as np

GLYPH_WIDTH, GLYPH_HEIGHT = 5, 7
_GLYPHS = {
    "0": ("01110", "10001", "10011", "10101", "11001", "10001", "01110"),
    "1": ("00100", "01100", "00100", "00100", "00100", "00100", "01110"),
    "2": ("01110", "10001", "00001", "00010", "00100", "01000", "11111"),
    "3": ("11110", "00001", "00001", "01110", "00001", "00001", "11110"),
    "4": ("00010", "00110", "01010", "10010", "11111", "00010", "00010"),
    "5": ("11111", "10000", "11110", "00001", "00001", "10001", "01110"),
    "6": ("00110", "01000", "10000", "11110", "10001", "10001", "01110"),
    "7": ("11111", "00001", "00010", "00100", "01000", "01000", "01000"),
    "8": ("01110", "10001", "10001", "01110", "10001", "10001", "01110"),
    "9": ("01110", "10001", "10001", "01111", "00001", "00010", "01100"),
    ".": ("00000", "00000", "00000", "00000", "00000", "01100", "01100"),
    "-": ("00000", "00000", "00000", "11111", "00000", "00000", "00000"),
    "+": ("00000", "00100", "00100", "11111", "00100", "00100", "00000"),
    "^": ("00100", "01010", "10001", "00000", "00000", "00000", "00000"),
    "(": ("00010", "00100", "01000", "01000", "01000", "00100", "00010"),
    ")": ("01000", "00100", "00010", "00010", "00010", "00100", "01000"),
    " ": ("00000",) * 7,
    "a": ("00000", "00000", "01110", "00001", "01111", "10001", "01111"),
    "c": ("00000", "00000", "01110", "10000", "10000", "10001", "01110"),
    "e": ("00000", "00000", "01110", "10001", "11111", "10000", "01110"),
    "h": ("10000", "10000", "10110", "11001", "10001", "10001", "10001"),
    "i": ("00100", "00000", "01100", "00100", "00100", "00100", "01110"),
    "k": ("10000", "10000", "10010", "10100", "11000", "10100", "10010"),
    "l": ("01100", "00100", "00100", "00100", "00100", "00100", "01110"),
    "m": ("00000", "00000", "11010", "10101", "10101", "10001", "10001"),
    "n": ("00000", "00000", "10110", "11001", "10001", "10001", "10001"),
    "o": ("00000", "00000", "01110", "10001", "10001", "10001", "01110"),
    "p": ("00000", "00000", "11110", "10001", "11110", "10000", "10000"),
    "r": ("00000", "00000", "10110", "11001", "10000", "10000", "10000"),
    "s": ("00000", "00000", "01110", "10000", "01110", "00001", "11110"),
    "t": ("01000", "01000", "11100", "01000", "01000", "01001", "00110"),
    "u": ("00000", "00000", "10001", "10001", "10001", "10011", "01101"),
    "v": ("00000", "00000", "10001", "10001", "10001", "01010", "00100"),
}


def text_mask(text: str, scale: int = 2) -> np.ndarray:
    """(7 scale, 6 scale len(text)) bool: the pixels of ``text``, one blank column between glyphs."""
    unknown = sorted({character for character in text if character not in _GLYPHS})
    if unknown:
        raise ValueError(f"bitmap_text has no glyph for {unknown}; known: {''.join(sorted(_GLYPHS))}")
    columns = []
    for character in text:
        glyph = np.array([[bit == "1" for bit in row] for row in _GLYPHS[character]])
        columns += [glyph, np.zeros((GLYPH_HEIGHT, 1), dtype=bool)]
    mask = np.hstack(columns) if columns else np.zeros((GLYPH_HEIGHT, 0), dtype=bool)
    return np.kron(mask, np.ones((scale, scale), dtype=bool)).astype(bool)


def draw_text(image: np.ndarray, text: str, row: int, column: int, colour=(0, 0, 0), scale: int = 2) -> None:
    """Draw ``text`` into ``image`` (h, w, 3) uint8 with its top-left corner at (row, column), clipped."""
    mask = text_mask(text, scale)
    height, width = image.shape[:2]
    top, left = max(row, 0), max(column, 0)
    bottom, right = min(row + mask.shape[0], height), min(column + mask.shape[1], width)
    if bottom <= top or right <= left:
        return
    window = mask[top - row:bottom - row, left - column:right - column]
    image[top:bottom, left:right][window] = np.asarray(colour, dtype=np.uint8)


def text_width(text: str, scale: int = 2) -> int:
    """Pixels ``text`` takes across."""
    return (GLYPH_WIDTH + 1) * scale * len(text)
