"""Compiled conversions between rotation matrices and unit quaternions (w, x, y, z).

Shared by the ARAP local step (:mod:`kernel.casting.deformation.arap`, which finds rotations as
quaternions) and the rotation smoothing (:mod:`kernel.casting.deformation.rotation_smoothing`,
which blends them); both run inside numba kernels, one tetrahedron at a time.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def quaternion_of(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (3, 3) (Shepperd's method)."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    q = np.empty(4)
    if trace >= r[0, 0] and trace >= r[1, 1] and trace >= r[2, 2]:
        q[0] = 0.5 * np.sqrt(max(1.0 + trace, 0.0))
        scale = 0.25 / q[0]
        q[1], q[2], q[3] = (r[2, 1] - r[1, 2]) * scale, (r[0, 2] - r[2, 0]) * scale, (r[1, 0] - r[0, 1]) * scale
    elif r[0, 0] >= r[1, 1] and r[0, 0] >= r[2, 2]:
        q[1] = 0.5 * np.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 0.0))
        scale = 0.25 / q[1]
        q[0], q[2], q[3] = (r[2, 1] - r[1, 2]) * scale, (r[0, 1] + r[1, 0]) * scale, (r[0, 2] + r[2, 0]) * scale
    elif r[1, 1] >= r[2, 2]:
        q[2] = 0.5 * np.sqrt(max(1.0 - r[0, 0] + r[1, 1] - r[2, 2], 0.0))
        scale = 0.25 / q[2]
        q[0], q[1], q[3] = (r[0, 2] - r[2, 0]) * scale, (r[0, 1] + r[1, 0]) * scale, (r[1, 2] + r[2, 1]) * scale
    else:
        q[3] = 0.5 * np.sqrt(max(1.0 - r[0, 0] - r[1, 1] + r[2, 2], 0.0))
        scale = 0.25 / q[3]
        q[0], q[1], q[2] = (r[1, 0] - r[0, 1]) * scale, (r[0, 2] + r[2, 0]) * scale, (r[1, 2] + r[2, 1]) * scale
    return q / np.sqrt(q @ q)


@njit(cache=True)
def write_matrix(w: float, x: float, y: float, z: float, r: np.ndarray) -> None:
    """Write the rotation matrix of the unit quaternion (w, x, y, z) into ``r`` (3, 3)."""
    r[0, 0], r[0, 1], r[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    r[1, 0], r[1, 1], r[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    r[2, 0], r[2, 1], r[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
