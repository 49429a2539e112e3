"""B-rep solids to closed triangle meshes (V, F) for STL, 3MF and mesh booleans.

OCCT's tessellation is exact per face but leaves a duplicate vertex (and a
zero-area triangle) at sphere poles; merging by position and dropping those
triangles gives the closed, consistently oriented mesh a slicer expects.
"""

from __future__ import annotations

import build123d as bd
import numpy as np
import trimesh

from kernel.core.errors import GeometryError
from kernel.core.tolerances import TOLERANCES


def solid_to_mesh(
    shape: bd.Shape,
    linear_deflection: float = TOLERANCES.stl_linear_deflection,
    angular_deflection: float = TOLERANCES.stl_angular_deflection,
) -> trimesh.Trimesh:
    """Watertight triangle mesh of ``shape`` (all its solids), in mm.

    Parameters
    ----------
    shape : build123d.Shape
        A solid or a compound of disjoint solids.
    linear_deflection : float, mm
        Largest distance between a triangle and the exact surface.
    angular_deflection : float, radians
        Largest angle between neighbouring facets on a curved edge.

    Returns
    -------
    trimesh.Trimesh
        ``vertices`` (n, 3) float64 and ``faces`` (m, 3) int64, outward.

    Raises
    ------
    GeometryError
        The tessellation is not closed (a defect of the solid).
    """
    points, triangles = shape.tessellate(linear_deflection, angular_deflection)
    vertices = np.array([(point.X, point.Y, point.Z) for point in points], dtype=np.float64)
    mesh = trimesh.Trimesh(vertices, np.asarray(triangles, dtype=np.int64), process=True)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    if not mesh.is_watertight:
        raise GeometryError("tessellation is not closed; the solid has gaps (check it with is_valid)")
    return mesh
