"""Directions on the Gaussian sphere for the exact mode: tolerances, the canonical half, the half cube.

The arrangement of seed 002 §4.2 is centrally symmetric, so directions are kept
in the canonical half (largest component positive) and arcs are drawn on the
three faces x = 1, y = 1, z = 1 of the circumscribing cube (§4.2.1), where
great circles are straight lines: :func:`face_coordinates` is that central
projection and :func:`grid_cell` indexes the uniform grids over a face. The
compiled 3-vector helpers (no BLAS call, no allocation) serve the numba
kernels of the other stages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class ExactTolerances:
    """Angular tolerances of the exact mode, radians (of unit vectors on the Gaussian sphere).

    Attributes
    ----------
    angle : float, radians
        A point within this of an arc counts as on it (arc-arc crossings at
        the arcs' ends are kept, not lost), and three hull points closer
        than this to one great circle are collinear (the middle one is
        dropped). Unit vectors normalized in float64 carry ~1e-16 of error
        and the great-circle crossing n1 x n2 amplifies it by 1/sin of the
        crossing angle, so 1e-10 leaves a margin of 1e4 at crossings as
        shallow as 1e-2 rad; over a 1 m part it moves a projected point by
        1e-7 mm, below ``TOLERANCES.distance``.
    parallel : float
        Arcs whose great circles' unit normals have a cross product shorter
        than this are co-circular: they overlap or miss, and the overlap's
        ends are hull vertices, so no crossing is computed.
    pole : float
        Smallest cosine between the tangent-plane pole and any of the nine
        vectors: below it the vectors are not in an open hemisphere (the
        triangles share an edge or intersect) and there is no region.
    merge : float, radians
        Candidate directions are deduplicated on a grid of this spacing.
    inside : float
        A direction (or arc piece) is pruned as certainly non-castable only
        if it lies deeper than this inside a non-castable region, measured in
        cube-face coordinates (at least the angle in radians, at most three
        times it). Ten times ``angle``, so a crossing kept by the on-arc slack
        at a region's boundary is never pruned by that region.
    """

    angle: float = 1e-10
    parallel: float = 1e-12
    pole: float = 1e-9
    merge: float = 1e-9
    inside: float = 1e-9


EXACT_TOLERANCES = ExactTolerances()

@njit(cache=True)
def dot3(a, b):
    """Dot product of two 3-vectors (no BLAS call, no allocation)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def cross3(a, b):
    """Cross product of two 3-vectors, a new (3,) array."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def unit3(vector):
    """The 3-vector scaled to unit length (unchanged if zero)."""
    length = np.sqrt(dot3(vector, vector))
    return vector / length if length > 0.0 else vector

FACE_PLANES = np.array(
    [[1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [0.0, 1.0, -1.0], [0.0, 1.0, 1.0]]
) / np.sqrt(2.0)
"""Great circles |x| = |y|, |x| = |z|, |y| = |z| bounding the six cube-face regions."""


def canonical(directions: np.ndarray) -> np.ndarray:
    """Unit directions (k, 3) flipped so that their component of largest magnitude is positive."""
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    largest = directions[np.arange(len(directions)), np.argmax(np.abs(directions), axis=1)]
    return directions * np.where(largest < 0, -1.0, 1.0)[:, None]

@njit(cache=True)
def face_coordinates(point, face):
    """(u, v) of a direction on cube face ``face`` (x = 1, y = 1 or z = 1): central projection."""
    return point[(face + 1) % 3] / point[face], point[(face + 2) % 3] / point[face]

@njit(cache=True)
def grid_cell(coordinate, cells):
    """Index of the cell, of ``cells`` across a cube face's side [-1, 1], holding ``coordinate`` (clamped)."""
    index = int(np.floor((coordinate + 1.0) * 0.5 * cells))
    return min(max(index, 0), cells - 1)

def unit_rows(directions) -> np.ndarray:
    """Unit rows (k, 3) of ``directions``, unflipped; ValueError for zero or non-finite rows."""
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    lengths = np.linalg.norm(directions, axis=1)
    if not (np.isfinite(lengths).all() and (lengths > 0).all()):
        raise ValueError("directions: every row must be a finite non-zero vector")
    return directions / lengths[:, None]


def deduplicate(directions: np.ndarray, spacing: float) -> np.ndarray:
    """Canonical directions, the first of each ``spacing`` grid cell, in their order."""
    if len(directions) == 0:
        return np.zeros((0, 3))
    directions = canonical(directions)
    keys = np.round(directions / spacing).astype(np.int64)
    order = np.lexsort(keys.T)
    ordered = keys[order]
    starts = np.flatnonzero(np.concatenate([[True], (ordered[1:] != ordered[:-1]).any(axis=1)]))
    first = np.minimum.reduceat(order, starts)
    return directions[np.sort(first)]
