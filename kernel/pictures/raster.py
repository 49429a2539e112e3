"""Compiled triangle rasterization on pixel-centre grids (numba).

Shared by the visibility test of :mod:`kernel.casting.analysis.visibility` and the renders of
:mod:`kernel.pictures.render`, with the basis both project along (:func:`view_basis`).
Triangles are given in pixel units, (k, 3, 2); pixel (column, row) has its centre at
(column + 0.5, row + 0.5).
"""

from __future__ import annotations

import numpy as np
from numba import njit


def view_basis(direction) -> np.ndarray:
    """(3, 3) rows: two unit vectors across ``direction``, then the unit direction."""
    direction = np.asarray(direction, dtype=np.float64)
    length = float(np.linalg.norm(direction))
    if not np.isfinite(length) or length == 0.0:
        raise ValueError(f"direction = {direction.tolist()}: must be a finite non-zero vector")
    direction = direction / length
    helper = np.eye(3)[int(np.argmin(np.abs(direction)))]
    across = np.cross(direction, helper)
    across /= np.linalg.norm(across)
    return np.array([across, np.cross(direction, across), direction])


@njit(cache=True)
def pixel_range(low: float, high: float, count: int) -> tuple[int, int]:
    """First and last pixel index in [0, count) whose centre lies in [low, high]."""
    first = max(int(np.floor(low - 0.5)) + 1, 0)
    last = min(int(np.floor(high - 0.5)), count - 1)
    return first, last


@njit(cache=True)
def signed_area(grid: np.ndarray, triangle: int) -> float:
    """Twice the signed area of triangle ``triangle`` of ``grid`` (k, 3, 2), pixel units."""
    ax, ay = grid[triangle, 0, 0], grid[triangle, 0, 1]
    return (grid[triangle, 1, 0] - ax) * (grid[triangle, 2, 1] - ay) - (grid[triangle, 1, 1] - ay) * (grid[triangle, 2, 0] - ax)


@njit(cache=True)
def barycentric(grid: np.ndarray, triangle: int, x: float, y: float, area: float) -> tuple[float, float, float]:
    """Barycentric weights of the point (x, y) in triangle ``triangle``; ``area`` from :func:`signed_area`."""
    ax, ay = grid[triangle, 0, 0], grid[triangle, 0, 1]
    bx, by = grid[triangle, 1, 0], grid[triangle, 1, 1]
    cx, cy = grid[triangle, 2, 0], grid[triangle, 2, 1]
    weight_b = ((x - ax) * (cy - ay) - (y - ay) * (cx - ax)) / area
    weight_c = ((bx - ax) * (y - ay) - (by - ay) * (x - ax)) / area
    return 1.0 - weight_b - weight_c, weight_b, weight_c


@njit(cache=True)
def bounds(grid: np.ndarray, triangle: int, width: int, height: int) -> tuple[int, int, int, int]:
    """Pixel columns x0..x1 and rows y0..y1 whose centres the triangle's bounding box holds."""
    ax, bx, cx = grid[triangle, 0, 0], grid[triangle, 1, 0], grid[triangle, 2, 0]
    ay, by, cy = grid[triangle, 0, 1], grid[triangle, 1, 1], grid[triangle, 2, 1]
    x0, x1 = pixel_range(min(ax, bx, cx), max(ax, bx, cx), width)
    y0, y1 = pixel_range(min(ay, by, cy), max(ay, by, cy), height)
    return x0, x1, y0, y1


@njit(cache=True)
def nearest_faces(grid: np.ndarray, depths: np.ndarray, width: int, height: int) -> np.ndarray:
    """Index of the nearest triangle (highest depth) at each pixel centre, -1 where none.

    Parameters
    ----------
    grid : (k, 3, 2) float, pixel units
    depths : (k, 3) float, larger is nearer the eye

    Returns
    -------
    (height, width) int64
    """
    nearest = np.full(width * height, -np.inf)
    owner = np.full(width * height, -1, dtype=np.int64)
    for triangle in range(grid.shape[0]):
        area = signed_area(grid, triangle)
        if area == 0.0:
            continue
        x0, x1, y0, y1 = bounds(grid, triangle, width, height)
        for row in range(y0, y1 + 1):
            for column in range(x0, x1 + 1):
                a, b, c = barycentric(grid, triangle, column + 0.5, row + 0.5, area)
                if a >= 0.0 and b >= 0.0 and c >= 0.0:
                    depth = a * depths[triangle, 0] + b * depths[triangle, 1] + c * depths[triangle, 2]
                    pixel = row * width + column
                    if depth > nearest[pixel]:
                        nearest[pixel] = depth
                        owner[pixel] = triangle
    return owner.reshape(height, width)
