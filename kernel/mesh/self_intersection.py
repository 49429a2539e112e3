"""Where a closed triangle mesh passes through itself.

A deformation can fold a surface through itself (a vertex pushed across a
neighbouring sheet); the result is then no solid, and booleans on it (the
mold's cavity) are meaningless. :func:`self_intersections` finds the pairs
of faces that cross: two triangles with at most one shared corner cross
when the inside of an edge of one meets the other, its rim included (the
segment two crossing triangles share has its ends on such edges; on two
overlapping axis-aligned cubes those ends lie on the other face's diagonal,
so a test of the open triangle alone misses them). An edge's own end
touching a face is not crossing; faces sharing an edge are not tested;
coplanar overlaps are not reported.

Candidate pairs are the faces whose bounding boxes overlap, found by a
sweep along x (sort and prune); the sweep and the edge-triangle tests are
compiled.
"""

from __future__ import annotations

import numpy as np
from numba import njit

RELATIVE_MARGIN = 1e-9
"""Barycentric and segment margin: an edge meets a triangle whose closed rim it
reaches within this (barycentric) share; an edge's ends within this share of
its length are its own corners touching, not crossing."""


@njit(cache=True)
def _segment_crosses(corners, first, k, second) -> bool:
    """Whether edge k -> k + 1 of face ``first`` passes through the inside of face
    ``second`` (Moller-Trumbore on scalars: no temporary arrays in the sweep's loop)."""
    p, q = corners[first, k], corners[first, (k + 1) % 3]
    a, b, c = corners[second, 0], corners[second, 1], corners[second, 2]
    e1x, e1y, e1z = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    e2x, e2y, e2z = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    dx, dy, dz = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    hx, hy, hz = dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x
    determinant = e1x * hx + e1y * hy + e1z * hz
    scale = np.sqrt((e1x * e1x + e1y * e1y + e1z * e1z) * (dx * dx + dy * dy + dz * dz) * (e2x * e2x + e2y * e2y + e2z * e2z))
    if abs(determinant) <= 1e-12 * scale:
        return False  # parallel, or a degenerate triangle
    inverse = 1.0 / determinant
    ox, oy, oz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    u = inverse * (ox * hx + oy * hy + oz * hz)
    if u < -RELATIVE_MARGIN or u > 1.0 + RELATIVE_MARGIN:
        return False
    kx, ky, kz = oy * e1z - oz * e1y, oz * e1x - ox * e1z, ox * e1y - oy * e1x
    v = inverse * (dx * kx + dy * ky + dz * kz)
    if v < -RELATIVE_MARGIN or u + v > 1.0 + RELATIVE_MARGIN:
        return False
    t = inverse * (e2x * kx + e2y * ky + e2z * kz)
    return RELATIVE_MARGIN < t < 1.0 - RELATIVE_MARGIN


@njit(cache=True)
def _is_corner(faces, face, vertex) -> bool:
    return faces[face, 0] == vertex or faces[face, 1] == vertex or faces[face, 2] == vertex


@njit(cache=True)
def _crossing(corners, faces, first, second) -> bool:
    """Whether an edge of either face meets the other; an edge from a shared corner
    meets the other face only there (or lies in its plane), so it is skipped."""
    for one, other in ((first, second), (second, first)):
        for k in range(3):
            if _is_corner(faces, other, faces[one, k]) or _is_corner(faces, other, faces[one, (k + 1) % 3]):
                continue
            if _segment_crosses(corners, one, k, other):
                return True
    return False


@njit(cache=True)
def _shared_corners(first, second) -> int:
    shared = 0
    for i in range(3):
        for j in range(3):
            if first[i] == second[j]:
                shared += 1
    return shared


@njit(cache=True)
def _crossing_pairs(vertices, faces) -> np.ndarray:
    """Pairs (k, 2) of crossing faces: sweep along x over the faces' bounding boxes."""
    corners = np.empty((faces.shape[0], 3, 3))
    for f in range(faces.shape[0]):
        for k in range(3):
            corners[f, k] = vertices[faces[f, k]]
    low = np.empty((faces.shape[0], 3))
    high = np.empty((faces.shape[0], 3))
    for f in range(faces.shape[0]):
        for axis in range(3):
            low[f, axis] = min(corners[f, 0, axis], corners[f, 1, axis], corners[f, 2, axis])
            high[f, axis] = max(corners[f, 0, axis], corners[f, 1, axis], corners[f, 2, axis])
    order = np.argsort(low[:, 0])
    found = []
    for position in range(order.shape[0]):
        first = order[position]
        for later in range(position + 1, order.shape[0]):
            second = order[later]
            if low[second, 0] > high[first, 0]:
                break
            if low[second, 1] > high[first, 1] or low[first, 1] > high[second, 1]:
                continue
            if low[second, 2] > high[first, 2] or low[first, 2] > high[second, 2]:
                continue
            if _shared_corners(faces[first], faces[second]) < 2 and _crossing(corners, faces, first, second):
                found.append((min(first, second), max(first, second)))
    pairs = np.empty((len(found), 2), dtype=np.int64)
    for index in range(len(found)):
        pairs[index, 0], pairs[index, 1] = found[index]
    return pairs


def self_intersections(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Pairs (k, 2) of face indices whose triangles cross, each pair once (smaller index first).

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    """
    if len(faces) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    return _crossing_pairs(np.ascontiguousarray(vertices, dtype=np.float64), np.ascontiguousarray(faces, dtype=np.int64))
