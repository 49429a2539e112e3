"""Smoothing a field of per-tetrahedron rotations by quaternion blending (seed 000 §5.4).

Eq. (8): R_t* = blend((1 - gamma), R_t; gamma / n, R_u1; ...; gamma / n, R_un)
over the n tetrahedra u sharing a face with t. Rotation matrices are not
closed under linear blending, so the blend is done on unit quaternions
(Gramkow): each neighbour's quaternion is taken on the same hemisphere as
t's (q and -q are one rotation), summed with the weights and normalized.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from kernel.casting.deformation.quaternions import quaternion_of, write_matrix
from kernel.core.tbb_order import prefer_bundled_tbb

prefer_bundled_tbb()  # lagrange's TBB before this module's parallel loops first run: see kernel.core.tbb_order


def face_neighbours(tets: np.ndarray) -> np.ndarray:
    """Pairs (k, 2) of tetrahedra (t, 4) that share a face, each pair once."""
    faces = np.concatenate([np.sort(tets[:, list(corners)], axis=1) for corners in ((1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2))])
    owners = np.tile(np.arange(len(tets)), 4)
    order = np.lexsort(faces.T[::-1])
    faces, owners = faces[order], owners[order]
    shared = np.flatnonzero((faces[1:] == faces[:-1]).all(axis=1))
    return np.column_stack([owners[shared], owners[shared + 1]])


def smooth_rotations(rotations: np.ndarray, neighbours: np.ndarray, strength: float, iterations: int) -> np.ndarray:
    """Rotations (t, 3, 3) blended ``iterations`` times with their face neighbours (eq. 8).

    Parameters
    ----------
    rotations : (t, 3, 3) float
    neighbours : (k, 2) int
        From :func:`face_neighbours`.
    strength : float
        gamma of (8), in [0, 1] (seed 000 Table C.2 uses 0.01-0.2).
    iterations : int
        Blending passes (Table C.2: 1-5).
    """
    if not 0.0 <= strength <= 1.0:
        raise ValueError(f"smoothing strength = {strength}: must be in [0, 1]")
    if strength == 0.0 or iterations == 0:
        return rotations
    offsets, adjacent = _adjacency(np.asarray(neighbours, dtype=np.int64), len(rotations))
    return _smoothed(np.ascontiguousarray(rotations, dtype=np.float64), offsets, adjacent, float(strength), int(iterations))


@njit(cache=True)
def _adjacency(neighbours: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Compressed rows of the face-neighbour graph: tetrahedron t's neighbours are
    ``adjacent[offsets[t]:offsets[t + 1]]``."""
    offsets = np.zeros(count + 1, dtype=np.int64)
    for pair in range(neighbours.shape[0]):
        offsets[neighbours[pair, 0] + 1] += 1
        offsets[neighbours[pair, 1] + 1] += 1
    for t in range(count):
        offsets[t + 1] += offsets[t]
    filled = offsets[:-1].copy()
    adjacent = np.empty(offsets[-1], dtype=np.int64)
    for pair in range(neighbours.shape[0]):
        first, second = neighbours[pair, 0], neighbours[pair, 1]
        adjacent[filled[first]] = second
        filled[first] += 1
        adjacent[filled[second]] = first
        filled[second] += 1
    return offsets, adjacent


@njit(cache=True, parallel=True)
def _smoothed(rotations: np.ndarray, offsets: np.ndarray, adjacent: np.ndarray, strength: float, iterations: int) -> np.ndarray:
    count = rotations.shape[0]
    quaternions = np.empty((count, 4))
    for t in prange(count):
        quaternions[t] = quaternion_of(rotations[t])
    blended = np.empty_like(quaternions)
    for _ in range(iterations):
        for t in prange(count):
            own = quaternions[t]
            degree = offsets[t + 1] - offsets[t]
            if degree == 0:
                blended[t] = own
                continue
            # The neighbours' quaternions, each turned to t's hemisphere (q and -q are one rotation).
            gathered = np.zeros(4)
            for slot in range(offsets[t], offsets[t + 1]):
                other = quaternions[adjacent[slot]]
                gathered += other if own @ other >= 0.0 else -other
            mixed = (1.0 - strength) * own + (strength / degree) * gathered
            blended[t] = mixed / np.sqrt(mixed @ mixed)
        quaternions, blended = blended, quaternions
    smoothed = np.empty_like(rotations)
    for t in prange(count):
        w, x, y, z = quaternions[t]
        write_matrix(w, x, y, z, smoothed[t])
    return smoothed
