"""Self-intersections of closed meshes."""

from __future__ import annotations

import manifold3d
import numpy as np

from kernel.mesh.manifold import to_arrays
from kernel.mesh.self_intersection import self_intersections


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


def _overlapping_cubes(shift):
    import trimesh

    first, second = trimesh.creation.box(extents=(20, 20, 20)), trimesh.creation.box(extents=(20, 20, 20))
    second.apply_translation(shift)
    both = trimesh.util.concatenate([first, second])
    return np.asarray(both.vertices), np.asarray(both.faces)


import pytest  # noqa: E402


@pytest.mark.parametrize("shift", [(10, 10, 10), (10, 0, 0), (7.3, 4.1, 2.9)])
def test_overlapping_cubes_cross_even_where_the_crossings_end_on_diagonals(shift):
    """Axis-aligned overlaps put the ends of every crossing segment on the other
    face's diagonal or rim: the closed-rim test still finds them."""
    vertices, faces = _overlapping_cubes(shift)
    crossings = self_intersections(vertices, faces)
    assert len(crossings) and (crossings[:, 0] < 12).all() and (crossings[:, 1] >= 12).all()


@pytest.mark.parametrize("shift", [(20, 0, 0), (25, 3, 1)])
def test_cubes_side_by_side_or_apart_do_not_cross(shift):
    vertices, faces = _overlapping_cubes(shift)
    assert len(self_intersections(vertices, faces)) == 0


def test_nearly_flat_neighbours_sharing_a_corner_do_not_cross():
    """A fine torus: faces around a vertex are within a few degrees of each other,
    where an edge ending at the shared corner comes out a hair short of it."""
    import trimesh

    torus = trimesh.creation.torus(major_radius=30.0, minor_radius=10.0, major_sections=96, minor_sections=48)
    assert len(self_intersections(torus.vertices, torus.faces)) == 0
