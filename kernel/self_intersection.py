"""Where a closed triangle mesh passes through itself.

A deformation can fold a surface through itself (a vertex pushed across a
neighbouring sheet); the result is then no solid, and booleans on it (the
mold's cavity) are meaningless. :func:`self_intersections` finds the pairs
of faces that cross: two triangles with at most one shared corner cross
when an edge of one passes through the inside of the other (the segment two
crossing triangles share has its ends on such edges). Faces sharing an edge
are not tested; coplanar overlaps are not reported.

Candidate pairs are the faces whose bounding boxes overlap, found by a
sweep along x (sort and prune); the sweep and the edge-triangle tests are
compiled.
"""

from __future__ import annotations

import numpy as np
from numba import njit

RELATIVE_MARGIN = 1e-9
"""Barycentric and segment margin: touching at a corner or an edge is not crossing."""


@njit(cache=True)
def _segment_crosses(p, q, a, b, c) -> bool:
    """Whether the segment pq (3,) passes through the inside of triangle abc (Moller-Trumbore)."""
    first, second = b - a, c - a
    along = q - p
    h = np.cross(along, second)
    determinant = first @ h
    scale = np.sqrt((first @ first) * (along @ along) * (second @ second))
    if abs(determinant) <= 1e-12 * scale:
        return False  # parallel, or a degenerate triangle
    inverse = 1.0 / determinant
    offset = p - a
    u = inverse * (offset @ h)
    if u <= RELATIVE_MARGIN or u >= 1.0 - RELATIVE_MARGIN:
        return False
    k = np.cross(offset, first)
    v = inverse * (along @ k)
    if v <= RELATIVE_MARGIN or u + v >= 1.0 - RELATIVE_MARGIN:
        return False
    t = inverse * (second @ k)
    return RELATIVE_MARGIN < t < 1.0 - RELATIVE_MARGIN


@njit(cache=True)
def _crossing(corners_1, corners_2) -> bool:
    for k in range(3):
        if _segment_crosses(corners_1[k], corners_1[(k + 1) % 3], corners_2[0], corners_2[1], corners_2[2]):
            return True
        if _segment_crosses(corners_2[k], corners_2[(k + 1) % 3], corners_1[0], corners_1[1], corners_1[2]):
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
            if _shared_corners(faces[first], faces[second]) < 2 and _crossing(corners[first], corners[second]):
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
