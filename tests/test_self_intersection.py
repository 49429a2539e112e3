"""Self-intersections of closed meshes."""

from __future__ import annotations

import manifold3d
import numpy as np

from kernel.manifold_mesh import to_arrays
from kernel.self_intersection import self_intersections


def _sphere(radius=10.0, segments=24):
    return to_arrays(manifold3d.Manifold.sphere(radius, segments))


def test_a_sphere_does_not_cross_itself():
    vertices, faces = _sphere()
    assert self_intersections(vertices, faces).shape == (0, 2)


def test_a_vertex_pushed_through_the_far_side_crosses_it():
    vertices, faces = _sphere()
    top = int(np.argmax(vertices[:, 2]))
    vertices[top] = (0.7, 0.3, -15.0)  # through the bottom of the sphere, off its symmetry planes
    crossings = self_intersections(vertices, faces)
    assert len(crossings)
    around_top = np.flatnonzero((faces == top).any(axis=1))
    # Every crossing pairs a face of the pushed vertex with a face it passes through.
    assert np.isin(crossings, around_top).any(axis=1).all()
    bottom = vertices[faces[crossings].reshape(-1, 3)].mean(axis=1)[:, 2]
    assert bottom.min() < -8.0


def test_two_triangles_cross_only_through_their_insides():
    vertices = np.array([[0, 0, 0], [4, 0, 0], [0, 4, 0], [1, 1, -1], [1, 1, 1], [3, 3, 0.0]], dtype=float)
    crossing = self_intersections(vertices, np.array([[0, 1, 2], [3, 4, 5]]))
    assert crossing.tolist() == [[0, 1]]
    # Sharing a corner and fanning out from it is not crossing.
    fan = np.array([[0, 0, 0], [4, 0, 0], [0, 4, 0], [4, 0, 1], [0, 4, 1.0]])
    assert len(self_intersections(fan, np.array([[0, 1, 2], [0, 3, 4]]))) == 0
