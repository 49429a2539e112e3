"""Pictures of a rib reinforcement (thesis 003 ch. 3), as PNG images.

- :func:`field_picture`: the surface with the cross-field drawn as crosses,
  salient faces (regimes 1 and 3 of §3.6.3) tinted purple like Fig. 3.13;
- :func:`design_picture`: every block of the cell design drawn as its strip
  of the cell, coloured by thickness on a log scale (Fig. 3.28), over the
  grey shell; blocks at the minimum width are left out;
- :func:`volume_chart`: the volume after each local-global iteration (Fig. 3.18).

Images are (h, w, 3) uint8, rendered by :func:`kernel.pictures.render.render_mesh`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kernel.pictures.pixel_font import GLYPH_HEIGHT, draw_text, text_width
from kernel.pictures.render import render_mesh, side_by_side, write_png

SHELL_GREY = (0.82, 0.82, 0.82)
SALIENT_PURPLE = (0.72, 0.58, 0.86)
CROSS_INK = (0.1, 0.1, 0.12)
RAMP = np.array([(0.23, 0.30, 0.75), (0.0, 0.70, 0.85), (0.45, 0.80, 0.30), (0.98, 0.80, 0.15), (0.85, 0.15, 0.10)])
"""Colours from the thinnest to the thickest block."""
VISIBLE_WIDTH = 1.01
"""Blocks wider than this many times the minimum width are drawn."""
MIN_DRAWN_PIXELS = 1.5
"""Blocks narrower than this many pixels are drawn this wide (up to a third of their triangle), so every rib shows."""
LIFT = 1e-3
"""Blocks are lifted off the shell by this share of their thickness, so the thickest shows where strips overlap."""


def view_direction_of(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(3,): a view onto the side the normals face: against the mean normal, or across the thinnest extent."""
    corners = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    weighted = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]).sum(axis=0)
    total = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1).sum()
    if np.linalg.norm(weighted) > 0.3 * total:
        return -weighted / np.linalg.norm(weighted)
    centred = vertices - vertices.mean(axis=0)
    return np.linalg.svd(centred, full_matrices=False)[2][-1]


def colour_ramp(shares: np.ndarray) -> np.ndarray:
    """(k, 3) float: colours of ``shares`` (k,) in 0..1 along :data:`RAMP`."""
    positions = np.clip(np.asarray(shares, dtype=float), 0.0, 1.0) * (len(RAMP) - 1)
    low = np.minimum(positions.astype(int), len(RAMP) - 2)
    fraction = (positions - low)[:, None]
    return RAMP[low] * (1 - fraction) + RAMP[low + 1] * fraction


def block_strips(vertices: np.ndarray, triangles: np.ndarray, normalized_width: np.ndarray) -> np.ndarray:
    """(t, 3, 4, 3) float: each block's strip of its triangle (the trapezoid of §3.4.1, Fig. 3.7).

    Block s of triangle (p0, p1, p2) (s = 0 runs p0 -> p1) reaches a share y
    of the way towards the opposite corner: corners p0, p1, p1 + y (p2 - p1), p0 + y (p2 - p0).
    """
    corners = np.asarray(vertices, dtype=float)[triangles]
    strips = np.empty(triangles.shape + (4, 3))
    for side in range(3):
        start, end, opposite = corners[:, side], corners[:, (side + 1) % 3], corners[:, (side + 2) % 3]
        share = normalized_width[:, side, None]
        strips[:, side] = np.stack([start, end, end + share * (opposite - end), start + share * (opposite - start)], axis=1)
    return strips


def design_picture(design, size: int = 700, view_direction=None) -> np.ndarray:
    """The blocks of a :class:`kernel.reinforcement.cells.CellDesign` coloured by log thickness over the shell.

    Returns
    -------
    (size, size + legend, 3) uint8, the legend giving the thickness range in mm.
    """
    beams = design.beams
    view = view_direction_of(beams.vertices, beams.triangles) if view_direction is None else np.asarray(view_direction)
    shown = _drawn_blocks(design.width / beams.side_height)
    normals = np.cross(beams.vertices[beams.triangles[:, 1]] - beams.vertices[beams.triangles[:, 0]],
                       beams.vertices[beams.triangles[:, 2]] - beams.vertices[beams.triangles[:, 0]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    pixel = float(np.ptp(beams.vertices, axis=0).max()) / size
    drawn_width = np.minimum(np.maximum(design.width, MIN_DRAWN_PIXELS * pixel), beams.side_height / 3)
    strips = block_strips(beams.vertices, beams.triangles, np.where(shown, drawn_width, design.width) / beams.side_height)
    strips += (LIFT * design.thickness)[:, :, None, None] * normals[:, None, None, :]
    picked = np.argwhere(shown)
    quads = strips[picked[:, 0], picked[:, 1]]
    thickness = design.thickness[shown]
    low, high = _positive_range(thickness)
    shares = (np.log(thickness) - np.log(low)) / max(np.log(high) - np.log(low), 1e-12) if len(thickness) else thickness
    points = np.vstack([beams.vertices, quads.reshape(-1, 3)])
    base = len(beams.vertices) + 4 * np.arange(len(quads))
    faces = np.vstack([beams.triangles, np.column_stack([base, base + 1, base + 2]),
                       np.column_stack([base, base + 2, base + 3])])
    block_colours = colour_ramp(shares)
    colours = np.vstack([np.tile(SHELL_GREY, (len(beams.triangles), 1)), block_colours, block_colours])
    image = render_mesh(points, faces, colours, view, size, size)
    return side_by_side(image, _legend(size, low, high))


def _drawn_blocks(normalized_width: np.ndarray) -> np.ndarray:
    """(t, 3) bool: blocks wider than the design's minimum width (all blocks of positive width when all are equal)."""
    narrowest = normalized_width.min(initial=0.0)
    if normalized_width.max(initial=0.0) <= VISIBLE_WIDTH * narrowest:
        return normalized_width > 0
    return normalized_width > VISIBLE_WIDTH * narrowest


def _positive_range(values: np.ndarray) -> tuple[float, float]:
    """The least and largest of the positive ``values``, mm (1, 1 when there are none)."""
    positive = values[values > 0]
    return (float(positive.min()), float(positive.max())) if len(positive) else (1.0, 1.0)


def _legend(height: int, low: float, high: float, width: int = 150) -> np.ndarray:
    """(height, width, 3) uint8: the colour ramp from ``low`` to ``high`` mm on a log scale."""
    image = np.full((height, width, 3), 255, dtype=np.uint8)
    top, bottom = 40, height - 40
    shares = np.linspace(1.0, 0.0, bottom - top)
    image[top:bottom, 20:50] = np.round(colour_ramp(shares) * 255).astype(np.uint8)[:, None, :]
    draw_text(image, f"{high:.3g}", top - GLYPH_HEIGHT, 58)
    draw_text(image, f"{low:.3g}", bottom - GLYPH_HEIGHT, 58)
    draw_text(image, "mm", (top + bottom) // 2 - GLYPH_HEIGHT, 58)
    return image


def field_picture(vertices: np.ndarray, faces: np.ndarray, directions: np.ndarray, salient: np.ndarray,
                  size: int = 700, crosses: int = 600, view_direction=None) -> np.ndarray:
    """The surface with the cross-field as crosses on up to ``crosses`` faces, salient faces purple.

    Parameters
    ----------
    directions : (m, 3) float
        One unit tangent of the cross per face; the other is normal x direction.
    salient : (m,) bool
    """
    vertices, faces = np.asarray(vertices, dtype=float), np.asarray(faces)
    view = view_direction_of(vertices, faces) if view_direction is None else np.asarray(view_direction)
    corners = vertices[faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    areas = np.linalg.norm(normals, axis=1) / 2
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    step = max(1, int(np.ceil(len(faces) / crosses)))
    chosen = np.arange(0, len(faces), step)
    arm = 0.45 * np.sqrt(areas.mean() * step)
    pixel = float(np.ptp(vertices, axis=0).max()) / size
    bar = max(0.06 * arm, 0.8 * pixel)  # at least 1.6 pixels across, or the rasterizer drops the arms
    centres = corners[chosen].mean(axis=1) + 1e-3 * arm * normals[chosen]
    glyphs = []
    for along in (directions[chosen], np.cross(normals[chosen], directions[chosen])):
        side = np.cross(normals[chosen], along)
        glyphs.append(np.stack([centres - arm * along - bar * side, centres + arm * along - bar * side,
                                centres + arm * along + bar * side, centres - arm * along + bar * side], axis=1))
    quads = np.concatenate(glyphs)
    base = len(vertices) + 4 * np.arange(len(quads))
    points = np.vstack([vertices, quads.reshape(-1, 3)])
    all_faces = np.vstack([faces, np.column_stack([base, base + 1, base + 2]), np.column_stack([base, base + 2, base + 3])])
    surface = np.where(np.asarray(salient, dtype=bool)[:, None], SALIENT_PURPLE, SHELL_GREY)
    colours = np.vstack([surface, np.tile(CROSS_INK, (2 * len(quads), 1))])
    return render_mesh(points, all_faces, colours, view, size, size)


def volume_chart(volumes: np.ndarray, width: int = 640, height: int = 420) -> np.ndarray:
    """(height, width, 3) uint8: volume (mm^3) against iteration, from 0, with the first and last values marked."""
    volumes = np.asarray(volumes, dtype=float)
    image = np.full((height, width, 3), 255, dtype=np.uint8)
    left, right, top, bottom = 90, width - 30, 40, height - 50
    image[top:bottom + 1, left] = 0
    image[bottom, left:right + 1] = 0
    highest = max(float(volumes.max(initial=0.0)), 1e-12)
    columns = left + (right - left) * np.arange(len(volumes)) / max(len(volumes) - 1, 1)
    rows = bottom - (bottom - top) * volumes / highest
    _polyline(image, columns, rows, (200, 40, 30))
    draw_text(image, "volume (mm^3) per iteration", 10, left)
    draw_text(image, f"{highest:.4g}", top - GLYPH_HEIGHT, left - 10 - text_width(f"{highest:.4g}"))
    draw_text(image, "0", bottom - GLYPH_HEIGHT, left - 10 - text_width("0"))
    final = f"{volumes[-1]:.4g}" if len(volumes) else ""
    draw_text(image, final, int(rows[-1]) - 2 * GLYPH_HEIGHT - 4 if len(volumes) else top, right - text_width(final))
    draw_text(image, "1", bottom + 10, left - 4)
    draw_text(image, f"{len(volumes)}", bottom + 10, right - text_width(f"{len(volumes)}"))
    draw_text(image, "iteration", bottom + 28, (left + right - text_width("iteration")) // 2)
    return image


def _polyline(image: np.ndarray, columns: np.ndarray, rows: np.ndarray, colour) -> None:
    """Draw a 3-pixel line through the points (columns, rows) into ``image`` in place."""
    if len(columns) == 1:
        columns, rows = np.repeat(columns, 2), np.repeat(rows, 2)
    for start in range(len(columns) - 1):
        steps = int(max(abs(columns[start + 1] - columns[start]), abs(rows[start + 1] - rows[start]))) + 2
        shares = np.linspace(0.0, 1.0, steps)
        x = np.round(columns[start] + shares * (columns[start + 1] - columns[start])).astype(int)
        y = np.round(rows[start] + shares * (rows[start + 1] - rows[start])).astype(int)
        for offset_row in (-1, 0, 1):
            for offset_column in (-1, 0, 1):
                inside = (0 <= y + offset_row) & (y + offset_row < image.shape[0]) & (0 <= x + offset_column) & (x + offset_column < image.shape[1])
                image[y[inside] + offset_row, x[inside] + offset_column] = colour


def write_design_plots(directory: Path, stem: str, design, cross_field=None, surface=None) -> list[Path]:
    """Write ``<stem>_design.png``, ``<stem>_volume.png`` and, given the field and its surface
    ((vertices, faces)), ``<stem>_field.png`` into ``directory``; the paths written."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = [write_png(directory / f"{stem}_design.png", design_picture(design)),
             write_png(directory / f"{stem}_volume.png", volume_chart(design.volume_history))]
    if cross_field is not None and surface is not None:
        paths.append(write_png(directory / f"{stem}_field.png",
                               field_picture(surface[0], surface[1], cross_field.directions, cross_field.salient)))
    return paths
