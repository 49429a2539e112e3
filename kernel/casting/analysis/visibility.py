"""Castability of a direction for a two-part mold, undercuts and draft (seed 002).

Implements seed ``002_4e287786d706f45e`` §3.1-3.3 on the CPU. A part is
castable along d with some parting surface iff it is monotone along d, iff
no two up-facets (N.d > 0) overlap when projected along d (§3.1). The seed
decides this with a GPU z-buffer; here a compiled (numba) rasterizer does
the same on a ``resolution`` x ``resolution`` grid of pixel centres over the
projection of the up-facets: the part is castable iff no pixel centre lies
inside two up-facets. Pixel centres on a shared edge belong to neither
facet. Overlaps smaller than a pixel can be missed, as on the GPU; the
resolution is stated with every result.

Undercuts (§3.2) are the faces in shadow of lights at +d and -d: up-facets
hidden by nearer up-facets seen from +d, and down-facets likewise seen
from -d (a two-pass z-buffer).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from kernel.core.tbb_order import prefer_bundled_tbb
from kernel.mesh.primitives import face_normals
from kernel.pictures.raster import barycentric, bounds, signed_area, view_basis

prefer_bundled_tbb()  # lagrange's TBB before this module's parallel loops first run: see kernel.core.tbb_order

DEFAULT_RESOLUTION = 256
"""Pixels along the larger side of the projection (the seed's 256 x 256 buffer)."""
INSET = 1e-9
"""Barycentric margin: a pixel centre on a shared edge belongs to neither facet."""


@njit(cache=True)
def _no_overlap(grid: np.ndarray, resolution: int) -> bool:
    """True if no pixel centre lies inside two of the triangles (k, 3, 2), pixel units.

    Edge functions are evaluated incrementally along each row (area-scaled
    barycentric weights, linear in x and y), the hot loop of the visibility test.
    """
    covered = np.zeros(resolution * resolution, dtype=np.uint8)
    for triangle in range(grid.shape[0]):
        area = signed_area(grid, triangle)
        if area == 0.0:
            continue
        orientation = 1.0 if area > 0.0 else -1.0
        ax, ay = grid[triangle, 0, 0], grid[triangle, 0, 1]
        bx, by = grid[triangle, 1, 0], grid[triangle, 1, 1]
        cx, cy = grid[triangle, 2, 0], grid[triangle, 2, 1]
        # area * weight_b = (x - ax)(cy - ay) - (y - ay)(cx - ax); area * weight_c = (bx - ax)(y - ay) - (by - ay)(x - ax)
        step_b, step_c = orientation * (cy - ay), -orientation * (by - ay)
        threshold = INSET * abs(area)
        x0, x1, y0, y1 = bounds(grid, triangle, resolution, resolution)
        for row in range(y0, y1 + 1):
            y = row + 0.5
            first_x = x0 + 0.5
            weight_b = orientation * ((first_x - ax) * (cy - ay) - (y - ay) * (cx - ax))
            weight_c = orientation * ((bx - ax) * (y - ay) - (by - ay) * (first_x - ax))
            for column in range(x0, x1 + 1):
                if weight_b > threshold and weight_c > threshold and abs(area) - weight_b - weight_c > threshold:
                    pixel = row * resolution + column
                    if covered[pixel]:
                        return False
                    covered[pixel] = 1
                weight_b += step_b
                weight_c += step_c
    return True


@njit(cache=True)
def _hidden(grid: np.ndarray, depths: np.ndarray, resolution: int, tolerance: float) -> np.ndarray:
    """Triangles with a pixel centre where another triangle is nearer (higher depth)."""
    nearest = np.full(resolution * resolution, -np.inf)
    hidden = np.zeros(grid.shape[0], dtype=np.bool_)
    for sweep in range(2):
        for triangle in range(grid.shape[0]):
            area = signed_area(grid, triangle)
            if area == 0.0:
                continue
            x0, x1, y0, y1 = bounds(grid, triangle, resolution, resolution)
            for row in range(y0, y1 + 1):
                for column in range(x0, x1 + 1):
                    a, b, c = barycentric(grid, triangle, column + 0.5, row + 0.5, area)
                    if a > INSET and b > INSET and c > INSET:
                        depth = a * depths[triangle, 0] + b * depths[triangle, 1] + c * depths[triangle, 2]
                        pixel = row * resolution + column
                        if sweep == 0:
                            nearest[pixel] = max(nearest[pixel], depth)
                        elif depth < nearest[pixel] - tolerance:
                            hidden[triangle] = True
    return hidden


@njit(cache=True)
def _facing_grid(vertices, faces, normals, basis, resolution):
    """Faces with N.d > 0 (d = basis[2]), their corners projected across d in pixel
    units of a ``resolution`` grid over their extent (k, 3, 2), and their depths (k, 3)."""
    projected = vertices @ basis.T
    facing = np.flatnonzero(normals @ basis[2] > 0.0)
    grid = np.empty((len(facing), 3, 2))
    depths = np.empty((len(facing), 3))
    low_x = low_y = np.inf
    high_x = high_y = -np.inf
    for index in range(len(facing)):
        for corner in range(3):
            point = projected[faces[facing[index], corner]]
            grid[index, corner, 0], grid[index, corner, 1], depths[index, corner] = point[0], point[1], point[2]
            low_x, high_x = min(low_x, point[0]), max(high_x, point[0])
            low_y, high_y = min(low_y, point[1]), max(high_y, point[1])
    scale = resolution / max(high_x - low_x, high_y - low_y, 1e-12)
    for index in range(len(facing)):
        for corner in range(3):
            grid[index, corner, 0] = (grid[index, corner, 0] - low_x) * scale
            grid[index, corner, 1] = (grid[index, corner, 1] - low_y) * scale
    return facing, grid, depths


@njit(cache=True, parallel=True)
def _castable_batch(vertices, faces, normals, bases, resolution):
    """:meth:`DirectionTester.is_castable` for each basis (k, 3, 3), on all cores."""
    castable = np.zeros(bases.shape[0], dtype=np.bool_)
    for index in prange(bases.shape[0]):
        _, grid, _ = _facing_grid(vertices, faces, normals, bases[index], resolution)
        castable[index] = _no_overlap(grid, resolution)
    return castable


class DirectionTester:
    """Tests many directions on one mesh; normals are computed once.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward
    resolution : int, default 256
        Pixels along the larger side of each projection.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, resolution: int = DEFAULT_RESOLUTION):
        if resolution < 2:
            raise ValueError(f"resolution = {resolution!r}: must be >= 2")
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64)
        self.normals = face_normals(self.vertices, self.faces)
        self.resolution = int(resolution)

    def _facing(self, direction) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Indices of the faces facing d, their corners in pixel units (k, 3, 2) and depths (k, 3)."""
        return _facing_grid(self.vertices, self.faces, self.normals, view_basis(direction), self.resolution)

    def is_castable(self, direction) -> bool:
        """True if a two-part mold pulled apart along +-d releases the part (§3.1)."""
        _, grid, _ = self._facing(direction)
        return bool(_no_overlap(grid, self.resolution))

    def castable_directions(self, directions: np.ndarray) -> np.ndarray:
        """:meth:`is_castable` for each of the directions (k, 3), in parallel; (k,) bool."""
        bases = np.array([view_basis(direction) for direction in np.asarray(directions, dtype=np.float64).reshape(-1, 3)])
        return _castable_batch(self.vertices, self.faces, self.normals, bases.reshape(-1, 3, 3), self.resolution)

    def occluded_facing(self, direction) -> np.ndarray:
        """Faces facing d hidden by nearer faces facing d, seen from +d, (m,) bool."""
        facing, grid, depths = self._facing(direction)
        occluded = np.zeros(len(self.faces), dtype=bool)
        if len(facing):
            tolerance = 1e-7 * (float(np.ptp(depths)) or 1.0)
            occluded[facing[_hidden(grid, depths, self.resolution, tolerance)]] = True
        return occluded

    def undercut_faces(self, direction) -> np.ndarray:
        """Faces in shadow of lights at +d and at -d: the undercuts along d (§3.2), (m,) bool."""
        direction = np.asarray(direction, dtype=np.float64)
        return self.occluded_facing(direction) | self.occluded_facing(-direction)


def is_castable(vertices: np.ndarray, faces: np.ndarray, direction, resolution: int = DEFAULT_RESOLUTION) -> bool:
    """True if the part can be cast in a two-part mold pulled apart along +-d (§3.1)."""
    return DirectionTester(vertices, faces, resolution).is_castable(direction)


def undercut_faces(vertices: np.ndarray, faces: np.ndarray, direction, resolution: int = DEFAULT_RESOLUTION) -> np.ndarray:
    """The undercuts of the part along d (§3.2), (m,) bool."""
    return DirectionTester(vertices, faces, resolution).undercut_faces(direction)


def draft_angles(vertices: np.ndarray, faces: np.ndarray, direction) -> np.ndarray:
    """Draft angle of each face against ``direction``, degrees (m,): asin(|N.d|) (§3.3).

    90 for a face square to d, 0 for a face parallel to it (a vertical wall).
    """
    unit = view_basis(direction)[2]
    sines = np.abs(face_normals(np.asarray(vertices, dtype=np.float64), faces) @ unit)
    return np.degrees(np.arcsin(np.clip(sines, 0.0, 1.0)))


def insufficient_draft(vertices: np.ndarray, faces: np.ndarray, direction, minimum_draft: float) -> np.ndarray:
    """Faces whose draft against ``direction`` is below ``minimum_draft`` degrees, (m,) bool."""
    if not 0.0 <= minimum_draft < 90.0:
        raise ValueError(f"minimum_draft = {minimum_draft!r}: must be in [0, 90) degrees")
    return draft_angles(vertices, faces, direction) < minimum_draft
