"""Tests of the cell network's input: validation, field singularities, the shell's size (kernel.reinforcement.network.surface)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kernel.reinforcement.network.build import build_cell_network
from kernel.reinforcement.network.surface import field_singularities

from network_cases import plate, quarter_singular_field, surface_area, tangent_part


def test_cross_field_singularities_are_found():
    vertices, faces = plate()
    directions = quarter_singular_field(vertices, faces, (70.0, 30.0), (130.0, 30.0))
    singular, index = field_singularities(vertices, faces, directions)
    assert sorted(index.tolist()) == [-0.25, 0.25]
    plus, minus = vertices[singular[index > 0][0]], vertices[singular[index < 0][0]]
    step = math.sqrt(2 * surface_area(vertices, faces) / len(faces))
    assert np.linalg.norm(plus[:2] - (70, 30)) < 2 * step and np.linalg.norm(minus[:2] - (130, 30)) < 2 * step


def test_singularity_indices_sum_to_the_euler_characteristic():
    """Poincare-Hopf on a closed sphere with the projected constant field (singular only near the poles)."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3, radius=50.0)
    directions = tangent_part(sphere.vertices, sphere.faces, [1.0, 0.0, 0.0])
    singular, index = field_singularities(sphere.vertices, sphere.faces, directions)
    assert index.sum() == pytest.approx(2.0)
    assert (np.abs(np.abs(sphere.vertices[singular, 0]) - 50.0) < 15.0).all(), "only near the poles (+-x)"


@pytest.fixture(scope="module")
def small_plate():
    vertices, faces = plate(100.0, 40.0, 600)
    return vertices, faces, np.tile([1.0, 0.0, 0.0], (len(faces), 1))


def test_spacing_larger_than_the_shell_is_refused(small_plate):
    vertices, faces, directions = small_plate
    with pytest.raises(ValueError, match=r"H = 41 mm is larger than the shell \(size") as caught:
        build_cell_network(vertices, faces, directions, 41.0)
    # The size is twice the largest distance to the boundary: the plate's width, 40 mm, to within a face.
    size = float(str(caught.value).split("size ")[1].split(" mm")[0])
    step = math.sqrt(2 * surface_area(vertices, faces) / len(faces))
    assert 40.0 - step <= size <= 40.0
    network = build_cell_network(vertices, faces, directions, 0.9 * size)
    assert len(network.cell_sizes) >= 1
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="spacing"):
            build_cell_network(vertices, faces, directions, bad)


def test_non_manifold_mesh_is_refused(small_plate):
    vertices, faces, directions = small_plate
    a, b = faces[0, 0], faces[0, 1]
    extra = np.vstack([vertices, [[10.0, 10.0, 5.0]]])
    faces = np.vstack([faces, [[b, a, len(vertices)]], [[a, b, len(vertices)]]])
    with pytest.raises(ValueError, match="non-manifold"):
        build_cell_network(extra, faces, np.vstack([directions, [[1.0, 0, 0], [1.0, 0, 0]]]), 10.0)


def test_inconsistent_orientation_is_refused(small_plate):
    vertices, faces, directions = small_plate
    faces = faces.copy()
    faces[5] = faces[5, ::-1]
    with pytest.raises(ValueError, match="inconsistently oriented"):
        build_cell_network(vertices, faces, directions, 10.0)


def test_bad_directions_are_refused(small_plate):
    vertices, faces, directions = small_plate
    with pytest.raises(ValueError, match=r"directions: shape \(3, 3\)"):
        build_cell_network(vertices, faces, directions[:3], 10.0)
    tilted = directions.copy()
    tilted[7] = [1.0, 0.0, 0.5]
    with pytest.raises(ValueError, match="row 7 is not tangent"):
        build_cell_network(vertices, faces, tilted, 10.0)
    zero = directions.copy()
    zero[2] = 0.0
    with pytest.raises(ValueError, match="row 2 is zero"):
        build_cell_network(vertices, faces, zero, 10.0)
