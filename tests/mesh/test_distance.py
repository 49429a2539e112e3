"""Hausdorff distance of surfaces: exact point-to-triangle distances, closed forms, the sampling bound."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kernel.core.parameters import ParameterError
from kernel.mesh.distance import (
    bounding_box_diagonal,
    directed_hausdorff,
    hausdorff_distance,
    point_triangle_distance,
    relative_hausdorff,
    sampling_error_bound,
    surface_distance,
    surface_samples,
    upsampled_points,
)
from kernel.mesh.io import read_mesh

ROUNDING = 1e-12


def _sphere(radius: float = 10.0, subdivisions: int = 3) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def _grid_square(cells: int) -> tuple[np.ndarray, np.ndarray]:
    """The unit square at z = 0 as a cells x cells grid of triangle pairs."""
    steps = np.linspace(0.0, 1.0, cells + 1)
    x, y = np.meshgrid(steps, steps, indexing="ij")
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    index = np.arange(x.size).reshape(cells + 1, cells + 1)
    corner = index[:-1, :-1].ravel()
    right, up, diagonal = index[1:, :-1].ravel(), index[:-1, 1:].ravel(), index[1:, 1:].ravel()
    faces = np.concatenate([np.column_stack([corner, right, diagonal]), np.column_stack([corner, diagonal, up])])
    return vertices, faces


@pytest.fixture(scope="module")
def spot(shared_mesh):
    mesh = read_mesh(shared_mesh("spot", "spot_low_resolution.obj"))
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


# -- point to triangle -------------------------------------------------------------------------

TRIANGLE = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 3.0, 0.0]])


@pytest.mark.parametrize(
    "point, expected",
    [
        ((1.0, 1.0, 2.0), 2.0),  # above the interior: the height
        ((-3.0, -4.0, 0.0), 5.0),  # beyond corner a
        ((7.0, -4.0, 0.0), 5.0),  # beyond corner b
        ((0.0, 7.0, 12.0), np.hypot(4.0, 12.0)),  # beyond corner c, above the plane
        ((2.0, -1.0, 0.0), 1.0),  # beyond edge ab
        ((-2.0, 1.5, 0.0), 2.0),  # beyond edge ca
        ((4.0, 3.0, 0.0), 12.0 / 5.0),  # beyond the hypotenuse bc: 3-4-5 triangle
        ((0.0, 0.0, 0.0), 0.0),  # on a corner
    ],
)
def test_point_triangle_distance_closed_forms(point, expected):
    assert point_triangle_distance(np.array(point), *TRIANGLE) == pytest.approx(expected, abs=ROUNDING)


def test_point_triangle_distance_matches_a_dense_lattice_and_broadcasts():
    generator = np.random.default_rng(7)
    a, b, c = generator.normal(size=(3, 200, 3))
    points = 2.0 * generator.normal(size=(200, 3))
    exact = point_triangle_distance(points, a, b, c)
    steps = 120
    lattice = np.array([(i, j) for i in range(steps + 1) for j in range(steps + 1 - i)]) / steps
    samples = a[:, None] + (b - a)[:, None] * lattice[None, :, :1] + (c - a)[:, None] * lattice[None, :, 1:]
    brute = np.linalg.norm(samples - points[:, None], axis=2).min(axis=1)
    longest = np.max([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1), np.linalg.norm(a - c, axis=1)], axis=0)
    assert np.all(exact <= brute + ROUNDING)  # the exact closest point is at least as close as any sample
    assert np.all(brute - exact <= longest / steps)  # and a lattice point lies within one step of it
    assert point_triangle_distance(points[:, None], a[None, :5], b[None, :5], c[None, :5]).shape == (200, 5)


def test_a_collinear_triangle_counts_as_its_edges():
    a, b = np.zeros(3), np.array([2.0, 0.0, 0.0])
    degenerate = [a, b, 0.5 * (a + b)]
    assert point_triangle_distance(np.array([1.0, 1.0, 0.0]), *degenerate) == pytest.approx(1.0)
    assert point_triangle_distance(np.array([3.0, 0.0, 0.0]), a, a, a) == pytest.approx(3.0)


# -- point to surface ----------------------------------------------------------------------------


def test_surface_distance_is_exact_above_and_beside_a_square():
    vertices, faces = _grid_square(6)
    points = np.array([[0.3, 0.7, 0.25], [0.5, 0.5, -2.0], [1.5, 0.5, 0.0], [-3.0, -4.0, 0.0], [2.0, 2.0, 1.0]])
    expected = [0.25, 2.0, 0.5, 5.0, np.sqrt(3.0)]
    np.testing.assert_allclose(surface_distance(points, vertices, faces), expected, atol=ROUNDING)


def test_surface_distance_agrees_with_trimesh_on_a_sphere():
    vertices, faces = _sphere()
    points = np.random.default_rng(3).normal(scale=12.0, size=(500, 3))
    _, reference, _ = trimesh.proximity.closest_point_naive(trimesh.Trimesh(vertices, faces, process=False), points)
    np.testing.assert_allclose(surface_distance(points, vertices, faces), reference, atol=1e-9)


# -- upsampling and samples ------------------------------------------------------------------------


@pytest.mark.parametrize("levels", [0, 1, 2, 3])
def test_upsampled_points_are_the_vertices_of_midpoint_subdivision(levels):
    vertices, faces = _sphere(subdivisions=1)
    subdivided_vertices, subdivided_faces = vertices, faces
    for _ in range(levels):
        subdivided_vertices, subdivided_faces = trimesh.remesh.subdivide(subdivided_vertices, subdivided_faces)
    points = upsampled_points(vertices, faces, levels)
    assert len(points) == len(subdivided_vertices)
    gaps = np.linalg.norm(points[:, None] - subdivided_vertices[None], axis=2)
    assert gaps.min(axis=0).max() < 1e-9 and gaps.min(axis=1).max() < 1e-9


def test_surface_samples_are_on_the_surface_and_spread_by_area():
    vertices, faces = _grid_square(1)
    vertices = vertices * [3.0, 1.0, 1.0]  # two triangles of equal area
    samples = surface_samples(vertices, faces, 20_000, seed=1)
    assert np.all(samples[:, 2] == 0.0) and np.all((samples[:, :2] >= 0) & (samples[:, :2] <= [3.0, 1.0]))
    below_diagonal = np.count_nonzero(samples[:, 1] < samples[:, 0] / 3.0)
    assert abs(below_diagonal / 20_000 - 0.5) < 0.02
    np.testing.assert_array_equal(samples, surface_samples(vertices, faces, 20_000, seed=1))


# -- Hausdorff ---------------------------------------------------------------------------------------


def test_a_remeshed_plane_is_at_distance_zero_though_its_vertices_differ():
    coarse, fine = _grid_square(1), _grid_square(7)
    assert hausdorff_distance(*coarse, *fine) == pytest.approx(0.0, abs=ROUNDING)


@pytest.mark.parametrize("scale", [0.8, 0.97, 1.05, 1.5])
def test_a_scaled_sphere_is_the_radius_difference_away(scale):
    # Inscribed in its sphere, the polyhedron scaled about the centre moves no
    # point by more than (s - 1) R, and its vertices exactly that far.
    radius = 10.0
    vertices, faces = _sphere(radius)
    assert hausdorff_distance(vertices, faces, scale * vertices, faces) == pytest.approx(abs(scale - 1) * radius, rel=1e-12)


@pytest.mark.parametrize("translation", [(0.0, 0.0, 1e-3), (2.0, -1.0, 0.5), (25.0, 0.0, 0.0)])
def test_a_translated_sphere_is_the_translation_away(translation):
    vertices, faces = _sphere()
    expected = np.linalg.norm(translation)
    assert hausdorff_distance(vertices, faces, vertices + translation, faces) == pytest.approx(expected, rel=1e-12)


def test_hausdorff_is_symmetric_without_random_samples():
    vertices, faces = _sphere()
    bumped = vertices * (1.0 + 0.1 * (vertices[:, :1] > 8.0))
    forward = hausdorff_distance(vertices, faces, bumped, faces, samples=0)
    assert forward > 0 and forward == hausdorff_distance(bumped, faces, vertices, faces, samples=0)


def test_sampling_finds_a_maximum_inside_a_face_within_the_stated_bound():
    # A triangle through the centre of a sphere is farthest from it at its
    # centroid, far from its corners: the corners alone fall short.
    sphere = _sphere(10.0, subdivisions=4)
    triangle = np.array([[6.0, 0.0, 0.0], [-3.0, 5.196, 0.0], [-3.0, -5.196, 0.0]]), np.array([[0, 1, 2]])
    # (The icosphere is centrally symmetric, so its deepest inner point is the centre.)
    true_directed = float(surface_distance(np.zeros((1, 3)), *sphere)[0])
    for levels, samples in [(0, 0), (1, 0), (2, 0), (1, 20_000)]:
        found = directed_hausdorff(*triangle, *sphere, samples=samples, levels=levels)
        assert true_directed - sampling_error_bound(*triangle, levels=levels) <= found <= true_directed + ROUNDING
    corners_only = directed_hausdorff(*triangle, *sphere, samples=0, levels=0)
    assert corners_only < directed_hausdorff(*triangle, *sphere, samples=0, levels=2) < true_directed


def test_hausdorff_is_the_larger_directed_distance():
    # Inscribed polyhedra: every point of the half-size copy is within 5 of the
    # big one, its vertices exactly 5 from the big one's vertices, but the big
    # one's faces come nearer; from the big one's vertices the small one is 5 away.
    sphere = _sphere(10.0)
    inner = 0.5 * sphere[0], sphere[1]
    inward = directed_hausdorff(*sphere, *inner)
    outward = directed_hausdorff(*inner, *sphere)
    assert inward == pytest.approx(5.0, rel=1e-12) and outward < inward
    assert hausdorff_distance(*inner, *sphere) == hausdorff_distance(*sphere, *inner, seed=5) == inward
    triangle = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), np.array([[0, 1, 2]])
    near = directed_hausdorff(*triangle, *sphere, samples=0)
    far = directed_hausdorff(*sphere, *triangle, samples=0)
    assert near < far == hausdorff_distance(*triangle, *sphere, samples=0)


def test_relative_hausdorff_divides_by_the_first_diagonal():
    vertices, faces = _sphere()
    absolute = hausdorff_distance(vertices, faces, 1.2 * vertices, faces)
    assert relative_hausdorff(vertices, faces, 1.2 * vertices, faces) == pytest.approx(absolute / bounding_box_diagonal(vertices))


def test_spot_is_at_zero_from_itself_and_at_the_translation_from_a_shifted_copy(spot):
    vertices, faces = spot
    assert hausdorff_distance(vertices, faces, vertices, faces) == pytest.approx(0.0, abs=ROUNDING)
    shift = np.array([0.02, -0.05, 0.01])
    assert hausdorff_distance(vertices, faces, vertices + shift, faces) == pytest.approx(np.linalg.norm(shift), rel=1e-9)
    assert relative_hausdorff(vertices, faces, vertices + shift, faces) == pytest.approx(
        np.linalg.norm(shift) / bounding_box_diagonal(vertices), rel=1e-9
    )


# -- raise paths --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "vertices, faces, rule",
    [
        (np.zeros((4, 2)), np.array([[0, 1, 2]]), "shape"),
        (np.zeros((4, 3)), np.zeros((0, 3), dtype=int), "shape"),
        (np.zeros((4, 3)), np.array([[0.0, 1.0, 2.0]]), "integers"),
        (np.zeros((4, 3)), np.array([[0, 1, 4]]), "index"),
        (np.full((4, 3), np.nan), np.array([[0, 1, 2]]), "finite"),
    ],
)
def test_malformed_meshes_are_refused(vertices, faces, rule):
    good_vertices, good_faces = _sphere(subdivisions=1)
    with pytest.raises(ParameterError, match=rule):
        hausdorff_distance(vertices, faces, good_vertices, good_faces)
    with pytest.raises(ParameterError, match=rule):
        hausdorff_distance(good_vertices, good_faces, vertices, faces)


def test_bad_sampling_settings_and_a_flat_first_mesh_are_refused():
    vertices, faces = _sphere(subdivisions=1)
    with pytest.raises(ParameterError, match="samples"):
        hausdorff_distance(vertices, faces, vertices, faces, samples=-1)
    with pytest.raises(ParameterError, match="levels"):
        hausdorff_distance(vertices, faces, vertices, faces, levels=-1)
    point = np.zeros((3, 3)), np.array([[0, 1, 2]])
    with pytest.raises(ParameterError, match="diagonal"):
        relative_hausdorff(*point, vertices, faces)
