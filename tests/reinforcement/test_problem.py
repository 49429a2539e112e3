"""Tests of the rib-reinforcement problem and its samples (thesis 003 §3.4.1, Table 3.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from kernel.samples import shells as shell_samples
from kernel.core.parameters import ParameterError
from kernel.reinforcement.problem import (
    MAXIMUM_RIB_CELLS,
    ShellProblem,
    area_load,
    boundary_loop_vertices,
    boundary_loops,
    gravity_load,
    point_load,
    vertices_near_plane,
)
from kernel.reinforcement.settings import Material
from kernel.samples.shells import cylinder, grid_plate, spherical_cap

SAMPLES = {
    "shelf": shell_samples.shelf,
    "cantilever": shell_samples.cantilever_plate,
    "bowl": shell_samples.bowl,
    "pipe": shell_samples.pipe,
}


@pytest.mark.parametrize("name", SAMPLES)
def test_samples_are_valid_oriented_shells(name):
    problem = SAMPLES[name](resolution=0.25)
    mesh = trimesh.Trimesh(problem.vertices, problem.faces, process=False)
    assert mesh.is_winding_consistent
    assert mesh.area_faces.min() > 0
    assert len(problem.supports) >= 3
    assert np.linalg.norm(problem.loads.sum(axis=0)) > 0 or name == "pipe"


def test_sample_sizes_follow_table_3_1():
    """Diagonals (mm) and triangle counts at resolution 1 near the thesis's (shelf 88.54 / 2,400, bowl 117.77 /
    4,779, pipe 159.48 / 10,409)."""
    for sample, diagonal, triangles in ((shell_samples.shelf, 88.54, 2400), (shell_samples.bowl, 117.77, 4779),
                                        (shell_samples.pipe, 159.48, 10409)):
        problem = sample()
        extent = np.linalg.norm(np.ptp(problem.vertices, axis=0))
        assert extent == pytest.approx(diagonal, rel=0.05)
        assert len(problem.faces) == pytest.approx(triangles, rel=0.05)


def test_generated_surfaces_have_their_closed_form_areas():
    plate = trimesh.Trimesh(*grid_plate(80, 38, 8, 5), process=False)
    assert plate.area == pytest.approx(80 * 38)
    assert np.allclose(plate.face_normals, [0, 0, 1])
    cap = trimesh.Trimesh(*spherical_cap(40.0, 90.0, 20), process=False)
    assert cap.area == pytest.approx(2 * np.pi * 40 ** 2, rel=2e-3)
    assert len(cap.faces) == 6 * 20 ** 2
    assert cap.euler_number == 1
    tube = trimesh.Trimesh(*cylinder(22.0, 145.0, 64, 10), process=False)
    assert tube.area == pytest.approx(2 * np.pi * 22 * 145, rel=2e-3)
    assert tube.euler_number == 0
    centred = tube.triangles_center - np.array([0, 0, 1]) * tube.triangles_center[:, 2:3]
    assert np.all(np.sum(tube.face_normals * centred, axis=1) > 0)  # normals point out


def test_load_helpers_keep_their_totals():
    vertices, faces = grid_plate(80, 38, 8, 5)
    uniform = area_load(vertices, faces, 0.01, (0, 0, -1))
    np.testing.assert_allclose(uniform.sum(axis=0), [0, 0, -0.01 * 80 * 38])
    weight = gravity_load(vertices, faces, density=1240.0, thickness=2.0)
    assert weight.sum(axis=0)[2] == pytest.approx(-1240 * 1e-9 * 2.0 * 80 * 38 * 9.80665)
    pressure = area_load(*cylinder(22.0, 145.0, 64, 10), 0.05)
    assert np.abs(pressure.sum(axis=0)).max() < 1e-9  # a closed ring of pressure has no resultant
    single = point_load(vertices, (80, 19, 0), (0, -5, 0))
    assert np.count_nonzero(np.any(single, axis=1)) == 1
    assert single.sum(axis=0)[1] == -5


def test_support_selectors():
    vertices, faces = grid_plate(80, 38, 8, 5)
    assert len(boundary_loops(faces)) == 1
    assert len(boundary_loop_vertices(vertices, faces)) == 2 * (8 + 5)
    end = vertices_near_plane(vertices, (0, 0, 0), (1, 0, 0), 1e-6)
    assert np.allclose(vertices[end, 0], 0) and len(end) == 6
    tube_vertices, tube_faces = cylinder(22.0, 145.0, 16, 4)
    bottom = boundary_loop_vertices(tube_vertices, tube_faces, near=(0, 0, -5))
    assert np.allclose(tube_vertices[bottom, 2], 0) and len(bottom) == 16
    sphere = trimesh.creation.icosphere(2)
    with pytest.raises(ValueError, match="closed"):
        boundary_loop_vertices(sphere.vertices, sphere.faces)
    with pytest.raises(ValueError, match="nearest"):
        vertices_near_plane(vertices, (0, 0, 5), (0, 0, 1), 1e-3)


def _problem(**changes):
    vertices, faces = grid_plate(80, 38, 8, 5)
    fields = dict(vertices=vertices, faces=faces, shell_thickness=0.5, max_thickness=4.0,
                  supports=np.flatnonzero(vertices[:, 0] == 0), loads=np.zeros_like(vertices), cell_size=8.0)
    fields.update(changes)
    return ShellProblem(**fields)


@pytest.mark.parametrize("changes, message", [
    (dict(supports=np.array([], dtype=int)), "supports are missing"),
    (dict(cell_size=100.0), "cell_size"),
    (dict(cell_size=-1.0), "cell_size"),
    (dict(max_thickness=0.0), "max_thickness"),
    (dict(min_thickness=5.0), "min_thickness"),
    (dict(shell_thickness=-1.0), "shell_thickness"),
    (dict(loads=np.zeros((3, 3))), "loads"),
    (dict(faces=np.array([[0, 1, 99]])), "faces"),
])
def test_bad_problems_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        _problem(**changes)


def test_non_manifold_shells_are_refused():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(ValueError, match="non-manifold"):
        ShellProblem(vertices, faces, 0.5, 4.0, np.array([0, 1, 2]), np.zeros((5, 3)), 0.5)


def test_material_checks_and_strain_bound():
    assert Material(2000.0, 40.0).strain_bound == pytest.approx(0.02)
    with pytest.raises(ValueError, match="allowed_stress"):
        Material(2000.0, 0.0)


def test_loads_on_supports_are_carried_by_them():
    vertices, _ = grid_plate(80, 38, 8, 5)
    loads = np.ones_like(vertices)
    problem = _problem(loads=loads)
    assert np.all(problem.free_loads[problem.supports] == 0)
    assert np.all(problem.free_loads[np.setdiff1d(np.arange(len(vertices)), problem.supports)] == 1)


# --- what a shell needs, and limits on the work


def test_a_closed_surface_is_refused_naming_what_a_shell_needs():
    box = trimesh.creation.box(extents=(80.0, 60.0, 40.0)).subdivide_to_size(10.0)
    with pytest.raises(ValueError, match="the shell is closed .*needs an open surface with a boundary"):
        ShellProblem(box.vertices, box.faces, 0.5, 4.0, np.arange(3), np.zeros((len(box.vertices), 3)), 8.0)


@pytest.mark.parametrize("fold_degrees, refused", [(90.0, True), (45.0, True), (20.0, False)])
def test_a_shell_folded_past_the_crease_limit_is_refused(fold_degrees, refused):
    """A plate folded along x = 40 by ``fold_degrees``: its normals turn by that much across the fold's edges."""
    vertices, faces = grid_plate(80, 40, 4, 4)
    beyond = vertices[:, 0] > 40.0
    angle = np.radians(fold_degrees)
    run = vertices[beyond, 0] - 40.0
    vertices[beyond, 0] = 40.0 + run * np.cos(angle)
    vertices[beyond, 2] = run * np.sin(angle)
    turns = np.degrees(trimesh.Trimesh(vertices, faces, process=False).face_adjacency_angles)
    assert turns.max() == pytest.approx(fold_degrees, abs=1e-6)
    arguments = (vertices, faces, 0.5, 4.0, np.flatnonzero(vertices[:, 0] == 0), np.zeros_like(vertices), 8.0)
    if refused:
        with pytest.raises(ValueError, match=rf"turns by up to {fold_degrees:.0f} degrees .*MAXIMUM_CREASE_DEGREES.*Round the creases"):
            ShellProblem(*arguments)
    else:
        assert ShellProblem(*arguments).cell_size == 8.0


def _plate(length: float = 80.0, cells: int = 8):
    grid = np.linspace(0.0, length, cells + 1)
    vertices = np.array([(x, y, 0.0) for x in grid for y in grid])
    faces = []
    for i in range(cells):
        for j in range(cells):
            a = i * (cells + 1) + j
            faces += [(a, a + cells + 1, a + 1), (a + 1, a + cells + 1, a + cells + 2)]
    return vertices, np.array(faces)


@pytest.mark.parametrize("cell_size, words", [(1e-3, "cells on"), (0.5, "more than 20,000"), (math.nan, "finite"),
                                              (0.0, "> 0"), (80.0, "not smaller than the shell")])
def test_cell_sizes_far_below_or_above_the_part_are_refused(cell_size, words):
    vertices, faces = _plate()
    with pytest.raises(ParameterError, match=words) as caught:
        ShellProblem(vertices, faces, 0.5, 4.0, np.arange(3), np.zeros_like(vertices), cell_size)
    assert caught.value.name == "cell_size"


def test_the_cell_limit_is_the_area_over_the_square_of_h():
    vertices, faces = _plate()
    smallest = math.sqrt(80.0 * 80.0 / MAXIMUM_RIB_CELLS)
    ShellProblem(vertices, faces, 0.5, 4.0, np.arange(3), np.zeros_like(vertices), smallest * 1.01)
    with pytest.raises(ParameterError, match=f"at least {smallest:.3g} mm"):
        ShellProblem(vertices, faces, 0.5, 4.0, np.arange(3), np.zeros_like(vertices), smallest * 0.99)


def test_a_part_at_a_kilometre_is_refused_before_its_cells_are_counted():
    vertices, faces = _plate()
    with pytest.raises(ParameterError, match="MAXIMUM_PART_SIZE_MM"):
        ShellProblem(vertices * 1e5, faces, 0.5, 4.0, np.arange(3), np.zeros_like(vertices), 8.0)


@pytest.mark.parametrize("density, thickness, name", [(-1000.0, 1.0, "density"), (math.inf, 1.0, "density"),
                                                      (1240.0, -1.0, "thickness"), (math.nan, 1.0, "density")])
def test_gravity_refuses_negative_or_non_finite_density_and_thickness(density, thickness, name):
    vertices, faces = _plate()
    with pytest.raises(ParameterError) as caught:
        gravity_load(vertices, faces, density, thickness)
    assert caught.value.name == name and f"{name} = " in str(caught.value)
