"""Optimal directions and optimal planes find the known optima."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kernel.castability import CastState, castability_energy
from kernel.castability_search import optimal_directions, optimal_plane, sphere_directions


def _ellipsoid(axes) -> trimesh.Trimesh:
    sphere = trimesh.creation.icosphere(subdivisions=3)
    return trimesh.Trimesh(sphere.vertices * np.asarray(axes), sphere.faces, process=False)


def test_sphere_directions_are_unit_and_spread():
    directions = sphere_directions(200)
    assert np.linalg.norm(directions, axis=1) == pytest.approx(np.ones(200))
    assert np.abs(directions.mean(axis=0)).max() < 0.01


def test_optimal_directions_of_a_cut_cube_turn_to_the_plane_normal():
    cube = trimesh.creation.box()
    tilted = CastState(cube.vertices, cube.faces, (0, 0, 1), 0.0, (0.4, 0.3, 1.0), (-0.5, 0.2, -1.0))
    assert castability_energy(tilted) > 0
    result = optimal_directions(tilted)
    assert result.energy == pytest.approx(0.0, abs=1e-12)
    assert result.state.direction_1 == pytest.approx([0, 0, 1], abs=1e-4)
    assert result.state.direction_2 == pytest.approx([0, 0, -1], abs=1e-4)
    assert result.violating_area_fraction == 0.0


@pytest.mark.parametrize("axes", [(1, 1, 1), (3, 2, 1)], ids=["sphere", "ellipsoid"])
def test_optimal_plane_of_a_centred_quadric_passes_through_its_centre(axes):
    mesh = _ellipsoid(axes)
    result = optimal_plane(mesh.vertices, mesh.faces, samples=16)
    state = result.state
    assert abs(state.plane_normal @ mesh.vertices.mean(axis=0) - state.plane_offset) < 1e-3 * max(axes)
    assert result.energy < 1e-4 * mesh.area  # a faceted quadric: only sliver violations at the cut
    assert result.violating_area_fraction < 0.05


def test_optimal_plane_of_a_torus_is_its_equatorial_plane():
    torus = trimesh.creation.torus(major_radius=2.0, minor_radius=0.6, major_sections=48, minor_sections=24)
    axis = np.array([0.0, 0.0, 1.0])
    result = optimal_plane(torus.vertices, torus.faces, samples=16)
    assert abs(result.state.plane_normal @ axis) > 0.999
    assert abs(result.state.plane_offset) < 1e-3
    assert result.energy < 1e-4 * torus.area
    away = CastState(torus.vertices, torus.faces, (1, 0, 0), 0.0, (1, 0, 0), (-1, 0, 0))
    assert optimal_directions(away).energy > 100 * result.energy  # a vertical cut can't compete
