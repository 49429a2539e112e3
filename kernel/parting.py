"""Castability of a direction for a two-part mold, undercuts and draft (seed 002).

Implements seed ``002_4e287786d706f45e`` §3.1-3.3 on the CPU. A part is
castable along d with some parting surface iff it is monotone along d, iff
no up-facet (N.d > 0) is hidden behind another up-facet when the part is
seen from +d (§3.1). Visibility is decided the way the seed's GPU does it,
with an orthographic z-buffer: up-facets are rasterized at pixel centres on
a ``resolution`` x ``resolution`` grid over the part's projection; a facet
is occluded if, at one of its pixels, another facet is nearer the eye.
Features smaller than a pixel can be missed, as on the GPU; the resolution
is stated with every result.

Undercuts (§3.2) are the faces in shadow of lights at +d and -d: up-facets
occluded seen from +d, and down-facets occluded seen from -d.
"""

from __future__ import annotations

import numpy as np

DEFAULT_RESOLUTION = 256
"""Pixels along the larger side of the projection (the seed's 256 x 256 buffer)."""
INSET = 1e-9
"""Barycentric margin: a pixel centre on a shared edge belongs to neither facet."""


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit outward normals (m, 3) of the faces (zero for degenerate faces)."""
    corners = vertices[faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    lengths = np.linalg.norm(cross, axis=1)
    return cross / np.where(lengths > 0, lengths, 1.0)[:, None]


def _view_basis(direction: np.ndarray) -> np.ndarray:
    """Rows: two unit vectors across ``direction`` and the direction itself."""
    direction = direction / np.linalg.norm(direction)
    helper = np.eye(3)[int(np.argmin(np.abs(direction)))]
    across = np.cross(direction, helper)
    across /= np.linalg.norm(across)
    return np.array([across, np.cross(direction, across), direction])


def _pixel_samples(points: np.ndarray, resolution: int):
    """Pixel centres covered by each projected triangle.

    Parameters
    ----------
    points : (k, 3, 3) float
        Triangle corners in view coordinates (x, y across, z = depth towards the eye).

    Returns
    -------
    triangle : (s,) int, pixel : (s,) int, depth : (s,) float
        One row per covered pixel centre of each triangle.
    """
    flat = points[:, :, :2]
    low, high = flat.reshape(-1, 2).min(axis=0), flat.reshape(-1, 2).max(axis=0)
    size = max(float((high - low).max()), 1e-12) / resolution
    grid = (flat - low) / size  # pixel units
    first = np.clip(np.floor(grid.min(axis=1) - 0.5).astype(np.int64) + 1, 0, resolution - 1)
    last = np.clip(np.floor(grid.max(axis=1) - 0.5).astype(np.int64), 0, resolution - 1)
    width = np.maximum(last[:, 0] - first[:, 0] + 1, 0)
    height = np.maximum(last[:, 1] - first[:, 1] + 1, 0)
    counts = width * height
    triangle = np.repeat(np.arange(len(points)), counts)
    local = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    column = first[triangle, 0] + local % np.maximum(width[triangle], 1)
    row = first[triangle, 1] + local // np.maximum(width[triangle], 1)
    centre = np.column_stack([column, row]) + 0.5
    a, b, c = grid[triangle, 0], grid[triangle, 1], grid[triangle, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    weight_b = ((centre[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (centre[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / area
    weight_c = ((b[:, 0] - a[:, 0]) * (centre[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (centre[:, 0] - a[:, 0])) / area
    weight_a = 1 - weight_b - weight_c
    inside = (weight_a > INSET) & (weight_b > INSET) & (weight_c > INSET)
    depths = points[triangle, :, 2]
    depth = weight_a * depths[:, 0] + weight_b * depths[:, 1] + weight_c * depths[:, 2]
    pixel = row * resolution + column
    return triangle[inside], pixel[inside], depth[inside]


def occluded_facing(vertices: np.ndarray, faces: np.ndarray, direction, resolution: int = DEFAULT_RESOLUTION) -> np.ndarray:
    """Faces facing ``direction`` (N.d > 0) that other such faces hide, seen from +d.

    Returns
    -------
    (m,) bool
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    basis = _view_basis(np.asarray(direction, dtype=np.float64))
    facing = np.flatnonzero(face_normals(vertices, faces) @ basis[2] > 0)
    occluded = np.zeros(len(faces), dtype=bool)
    if len(facing) < 2:
        return occluded
    points = (vertices @ basis.T)[faces[facing]]
    triangle, pixel, depth = _pixel_samples(points, resolution)
    nearest = np.full(resolution * resolution, -np.inf)
    np.maximum.at(nearest, pixel, depth)
    extent = float(np.ptp(points[:, :, 2])) or 1.0
    hidden = depth < nearest[pixel] - 1e-7 * extent
    occluded[facing[np.unique(triangle[hidden])]] = True
    return occluded


def is_castable(vertices: np.ndarray, faces: np.ndarray, direction, resolution: int = DEFAULT_RESOLUTION) -> bool:
    """True if the part can be cast in a two-part mold pulled apart along +-d (§3.1)."""
    return not occluded_facing(vertices, faces, direction, resolution).any()


def undercut_faces(vertices: np.ndarray, faces: np.ndarray, direction, resolution: int = DEFAULT_RESOLUTION) -> np.ndarray:
    """Faces in shadow of lights at +d and at -d: the undercuts along d (§3.2), (m,) bool."""
    direction = np.asarray(direction, dtype=np.float64)
    return occluded_facing(vertices, faces, direction, resolution) | occluded_facing(vertices, faces, -direction, resolution)


def draft_angles(vertices: np.ndarray, faces: np.ndarray, direction) -> np.ndarray:
    """Draft angle of each face against ``direction``, degrees (m,): asin(|N.d|) (§3.3).

    90 for a face square to d, 0 for a face parallel to it (a vertical wall).
    """
    direction = np.asarray(direction, dtype=np.float64)
    sines = np.abs(face_normals(vertices, faces) @ (direction / np.linalg.norm(direction)))
    return np.degrees(np.arcsin(np.clip(sines, 0.0, 1.0)))


def insufficient_draft(vertices: np.ndarray, faces: np.ndarray, direction, minimum_draft: float) -> np.ndarray:
    """Faces whose draft against ``direction`` is below ``minimum_draft`` degrees, (m,) bool."""
    if not 0.0 <= minimum_draft < 90.0:
        raise ValueError(f"minimum_draft = {minimum_draft!r}: must be in [0, 90) degrees")
    return draft_angles(vertices, faces, direction) < minimum_draft
