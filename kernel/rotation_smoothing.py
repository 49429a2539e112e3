"""Smoothing a field of per-tetrahedron rotations by quaternion blending (seed 000 §5.4).

Eq. (8): R_t* = blend((1 - gamma), R_t; gamma / n, R_u1; ...; gamma / n, R_un)
over the n tetrahedra u sharing a face with t. Rotation matrices are not
closed under linear blending, so the blend is done on unit quaternions
(Gramkow): each neighbour's quaternion is taken on the same hemisphere as
t's (q and -q are one rotation), summed with the weights and normalized.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.spatial.transform import Rotation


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
    if strength == 0.0:
        return rotations
    quaternions = Rotation.from_matrix(rotations).as_quat()
    count = np.bincount(neighbours.ravel(), minlength=len(rotations)).astype(np.float64)
    share = np.where(count > 0, strength / np.maximum(count, 1.0), 0.0)
    first, second = neighbours[:, 0], neighbours[:, 1]
    for _ in range(iterations):
        sign = np.sign(np.einsum("ij,ij->i", quaternions[first], quaternions[second]))
        sign[sign == 0] = 1.0
        # Each tetrahedron gathers its neighbours' quaternions, turned to its own hemisphere.
        gather = csr_matrix((np.concatenate([sign, sign]), (np.concatenate([first, second]), np.concatenate([second, first]))), shape=(len(rotations), len(rotations)))
        gathered = gather @ quaternions
        blended = (1.0 - np.where(count > 0, strength, 0.0))[:, None] * quaternions + share[:, None] * gathered
        quaternions = blended / np.linalg.norm(blended, axis=1, keepdims=True)
    return Rotation.from_quat(quaternions).as_matrix()
