"""Structured tetrahedral meshes of boxes for the deformation tests (no mesher needed)."""

from __future__ import annotations

import numpy as np

from kernel.casting.deformation.deform import TetrahedralCast
from kernel.mesh.tetrahedra import boundary_of

# Six tetrahedra per cube around its main diagonal 0-7 (Kuhn subdivision): the
# cubes' faces match across the grid, and every tetrahedron is positive.
_KUHN = ((0, 1, 3, 7), (0, 3, 2, 7), (0, 2, 6, 7), (0, 6, 4, 7), (0, 4, 5, 7), (0, 5, 1, 7))


def box_cast(size, divisions, centre=(0.0, 0.0, 0.0)) -> TetrahedralCast:
    """A box ``size`` (3,) mm in ``divisions`` (3,) cubes, each in six tetrahedra."""
    size, divisions = np.asarray(size, dtype=float), np.asarray(divisions)
    axes = [np.linspace(-s / 2, s / 2, d + 1) for s, d in zip(size, divisions)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3) + centre
    index = np.arange(len(grid)).reshape(*(divisions + 1))
    tets = []
    for i, j, k in np.ndindex(*divisions):
        corner = [index[i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)] for c in range(8)]
        tets += [[corner[a] for a in tet] for tet in _KUHN]
    tets = np.array(tets)
    signed = np.einsum("ij,ij->i", grid[tets[:, 1]] - grid[tets[:, 0]], np.cross(grid[tets[:, 2]] - grid[tets[:, 0]], grid[tets[:, 3]] - grid[tets[:, 0]]))
    tets[signed < 0] = tets[signed < 0][:, [1, 0, 2, 3]]
    boundary_faces, boundary_tets = boundary_of(tets)
    return TetrahedralCast(grid, tets, boundary_faces, boundary_tets)
