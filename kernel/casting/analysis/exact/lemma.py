"""Face pairs that may interact: the a-priori lemma of seed 002 §4.2.

Two facets A and B *potentially interact* if some direction makes both
up-facets while their projections overlap with positive area. The lemma
eliminates the pairs that lie in each other's closed half spaces of the same
sign; the rest, found by vectorized half-space tests over blocks of faces,
are the pairs whose regions :mod:`kernel.casting.analysis.exact.regions` computes.
"""

from __future__ import annotations

import numpy as np

from kernel.core.tolerances import TOLERANCES
from kernel.mesh.primitives import checked_mesh_arrays, face_normals


def _half_space_codes(first: np.ndarray, second: np.ndarray, third: np.ndarray, tolerance: float) -> np.ndarray:
    """Signed distances of the faces' three corners to planes, each (b, m) -> bit 1: face in
    the closed positive half space, bit 2: in the closed negative half space (both: coplanar)."""
    positive = np.minimum(np.minimum(first, second), third) >= -tolerance
    negative = np.maximum(np.maximum(first, second), third) <= tolerance
    return positive.astype(np.uint8) | (negative.astype(np.uint8) << 1)


def potentially_interacting_pairs(
    vertices: np.ndarray,
    faces: np.ndarray,
    tolerance: float = TOLERANCES.distance,
    block: int = 256,
) -> np.ndarray:
    """Face pairs not eliminated a priori by the lemma of seed 002 §4.2, (p, 2) int, i < j.

    Lemma (§4.2): if facets A and B each lie entirely in one closed half
    space bounded by the plane of the other, and both half spaces have the
    same sign (A in the positive half space of B and B in the positive half
    space of A, or both negative), then A and B cannot interact: wherever
    both are up-facets, the projection of the planes' common line separates
    their projections. The positive half space is the side the outward
    normal points to.

    What the lemma prunes: every pair of a convex part (all facets lie in
    each other's negative half space); every coplanar pair; every pair of
    faces sharing an edge of a consistently oriented mesh (the apex of
    either face has the same signed distance sign to the other's plane, so
    edge-adjacent pairs are always eliminated, whether the edge is convex
    or reflex); degenerate (zero-area) faces, whose normal is zero. Left:
    pairs where one facet straddles the other's plane, and "stacked" pairs
    (A above B's plane, B below A's plane), the undercut configuration.
    How much it prunes on the test parts: docs/notes/casting-analysis.md.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward oriented
    tolerance : float, mm, default ``TOLERANCES.distance``
        A vertex within this of a plane lies in both its closed half spaces.
    block : int
        Faces per block of the vectorized test; memory is 2 m^2 bytes plus
        O(block * m) floats (a 5000-face part: 50 MB + 30 MB).

    Returns
    -------
    (p, 2) int64
        Pairs (i, j), i < j, sorted.
    """
    vertices, faces = checked_mesh_arrays(vertices, faces)
    if block < 1:
        raise ValueError(f"block = {block!r}: must be >= 1")
    normals = face_normals(vertices, faces)
    offsets = np.einsum("ij,ij->i", normals, vertices[faces[:, 0]])
    face_count = len(faces)
    corners = [vertices[faces[:, corner]].T for corner in range(3)]  # 3 x (3, m)
    # codes[i, j]: where face j lies relative to the plane of face i (m^2 bytes).
    codes = np.empty((face_count, face_count), dtype=np.uint8)
    for start in range(0, face_count, block):
        rows = slice(start, min(start + block, face_count))
        distances = [normals[rows] @ corner - offsets[rows, None] for corner in corners]
        codes[rows] = _half_space_codes(*distances, tolerance)
    transposed = np.ascontiguousarray(codes.T)
    found = []
    for start in range(0, face_count, block):
        rows = np.arange(start, min(start + block, face_count))
        eliminated = (codes[rows] & transposed[rows]) != 0  # same-sign half spaces both ways
        first, second = np.nonzero(~eliminated & (np.arange(face_count)[None, :] > rows[:, None]))
        found.append(np.column_stack([rows[first], second]))
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    return np.vstack(found).astype(np.int64)
