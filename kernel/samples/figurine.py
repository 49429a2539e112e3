"""A castable sample figurine, generated at run time (no mesh ships with fabkernel).

A teddy bear of ellipsoids (body, head, ears) and capsules (arms, legs),
fused with manifold3d. Every piece is convex and mirror-symmetric about the
plane z = 0, with its centre on it, so the figurine is castable in a two-piece
mold cut at z = 0 with removal directions +z and -z (castability energy
exactly 0): above the plane each piece meets every line parallel to z in one
interval that starts at the plane, and so does their union; the faces of a
convex polytope symmetric about z = 0 that lie above it have N.z >= 0. The
ears and limbs reach out in the plane, so any other cut plane leaves
undercuts: the plane and directions matter.
"""

from __future__ import annotations

import manifold3d
import numpy as np

from kernel.mesh.manifold import to_arrays, union

FIGURINE_PLANE = (0.0, 0.0, 1.0, 0.0)
"""The figurine's parting plane (nx, ny, nz, offset): z = 0."""

_ELLIPSOIDS = (
    # centre x, y (mm), semi-axes x, y, z (mm), turn about z (deg)
    ((0.0, 0.0), (14.0, 18.0, 11.0), 0.0),  # body
    ((0.0, 27.0), (12.5, 11.0, 10.0), 0.0),  # head
    ((-9.5, 37.0), (4.5, 5.5, 3.5), 25.0),  # left ear
    ((9.5, 37.0), (4.5, 5.5, 3.5), -25.0),  # right ear
)
_CAPSULES = (
    # end x, y (mm), other end x, y (mm), radius (mm)
    ((-10.0, 8.0), (-24.0, -1.0), 4.5),  # left arm
    ((10.0, 8.0), (24.0, -1.0), 4.5),  # right arm
    ((-7.0, -12.0), (-11.0, -27.0), 5.5),  # left leg
    ((7.0, -12.0), (11.0, -27.0), 5.5),  # right leg
)


def _turned_about_z(solid: manifold3d.Manifold, degrees: float) -> manifold3d.Manifold:
    return solid.rotate((0.0, 0.0, degrees))


def _ellipsoid(centre, semi_axes, turn_degrees, segments) -> manifold3d.Manifold:
    sphere = manifold3d.Manifold.sphere(1.0, segments).scale(tuple(semi_axes))
    return _turned_about_z(sphere, turn_degrees).translate((centre[0], centre[1], 0.0))


def _capsule(start, end, radius, segments) -> manifold3d.Manifold:
    ball = manifold3d.Manifold.sphere(radius, segments)
    return manifold3d.Manifold.batch_hull([ball.translate((*start, 0.0)), ball.translate((*end, 0.0))])


def figurine(scale: float = 1.0, segments: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """The sample teddy bear as ``(V, F)``: about 57 x 75 x 22 mm at ``scale`` 1.

    Parameters
    ----------
    scale : float
        Uniform scale factor (the parting plane z = 0 stays the plane).
    segments : int
        Segments around each sphere (rounded up to a multiple of 4 by manifold3d).

    Returns
    -------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64, outward
    """
    pieces = [_ellipsoid(*piece, segments) for piece in _ELLIPSOIDS]
    pieces += [_capsule(*piece, segments) for piece in _CAPSULES]
    vertices, faces = to_arrays(union(pieces).scale((scale, scale, scale)))
    return vertices, faces
