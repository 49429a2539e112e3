"""Triangle meshes as manifold3d solids: conversion, placement and checks.

The mold box does its booleans with manifold3d, whose results are closed
2-manifolds by construction. Meshes enter and leave as ``(V, F)`` arrays in
double precision (``Mesh64``). A mesh manifold3d refuses, or a boolean whose
result reports an error status, becomes a :class:`GeometryError` that names
the part (house style rule 8).
"""

from __future__ import annotations

import manifold3d
import numpy as np

from kernel.core.errors import GeometryError


def checked(solid: manifold3d.Manifold, what: str) -> manifold3d.Manifold:
    """Return ``solid``, or raise if manifold3d flagged it or it is empty.

    Parameters
    ----------
    solid : manifold3d.Manifold
    what : str
        Name of the part, for the message, e.g. ``"mold half 1"``.
    """
    status = solid.status()
    if status != manifold3d.Error.NoError:
        raise GeometryError(f"{what}: manifold3d reports {status.name}")
    if solid.is_empty():
        raise GeometryError(f"{what}: the solid is empty")
    return solid


def to_manifold(vertices: np.ndarray, faces: np.ndarray, what: str) -> manifold3d.Manifold:
    """A manifold3d solid from a closed, outward triangle mesh.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, counter-clockwise seen from outside
    what : str
        Name of the mesh, for the error message.
    """
    mesh = manifold3d.Mesh64(
        vert_properties=np.array(vertices, dtype=np.float64, order="C"),  # a writable copy: nanobind refuses read-only arrays
        tri_verts=np.array(faces, dtype=np.uint64, order="C"),
    )
    return checked(manifold3d.Manifold(mesh), what)


def to_arrays(solid: manifold3d.Manifold) -> tuple[np.ndarray, np.ndarray]:
    """``(V, F)`` of a solid: (n, 3) float64 mm and (m, 3) int64, outward."""
    mesh = solid.to_mesh64()
    vertices = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    return vertices.copy(), np.asarray(mesh.tri_verts, dtype=np.int64).copy()


def placed(solid: manifold3d.Manifold, origin, z_axis, x_axis) -> manifold3d.Manifold:
    """``solid`` moved so that its local z axis runs along ``z_axis`` from ``origin``.

    Parameters
    ----------
    solid : manifold3d.Manifold
        Built around its own z axis (a manifold3d cylinder, for example).
    origin : (3,) float, mm
        Where the local origin goes.
    z_axis, x_axis : (3,) float
        Directions of the local z and x axes; ``x_axis`` is made orthogonal
        to ``z_axis``, and the frame is right-handed.
    """
    z = np.asarray(z_axis, dtype=np.float64)
    z = z / np.linalg.norm(z)
    x = np.asarray(x_axis, dtype=np.float64)
    x = x - z * (x @ z)
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    matrix = np.column_stack([x, y, z, np.asarray(origin, dtype=np.float64)])
    return solid.transform(matrix)


def translated(solid: manifold3d.Manifold, offset) -> manifold3d.Manifold:
    """``solid`` translated by ``offset`` (3,) mm."""
    return solid.translate(tuple(float(value) for value in offset))


def union(solids: list[manifold3d.Manifold]) -> manifold3d.Manifold:
    """The union of ``solids`` (one batched boolean; empty list gives an empty solid)."""
    if not solids:
        return manifold3d.Manifold()
    return manifold3d.Manifold.batch_boolean(list(solids), manifold3d.OpType.Add)



def solid_pieces(solid: manifold3d.Manifold, smallest_volume: float) -> list[manifold3d.Manifold]:
    """The connected pieces of ``solid`` of more than ``smallest_volume`` mm^3 (booleans
    can leave zero-volume slivers where input faces lie in a cutting plane)."""
    return [piece for piece in solid.decompose() if piece.volume() > smallest_volume]
