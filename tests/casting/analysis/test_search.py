"""Optimal directions and optimal planes find the known optima."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kernel.casting.analysis.castability import CastState, castability_energy
from kernel.casting.analysis.search import optimal_directions, optimal_plane, sphere_directions
from kernel.mesh.io import read_mesh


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


# The closed meshes of ../shared/meshes (its README) at low resolution where there are two;
# its sphere and torus are built in code, at their size (radius 1; radii 1 and 0.25).
CLOSED_MESHES = [
    "fish/fish_low_resolution.obj",
    "goathead/goathead.obj",
    "hand/hand_closed.obj",
    "koala/koala_low_resolution.obj",
    "penguin/penguin.obj",
    "spot/spot_low_resolution.obj",
    "wingnut/wingnut.obj",
    "built sphere",
    "built torus",
]
BUILT_MESHES = {
    "built sphere": lambda: trimesh.creation.icosphere(subdivisions=3),
    "built torus": lambda: trimesh.creation.torus(major_radius=1.0, minor_radius=0.25, major_sections=48, minor_sections=48),
}


@pytest.mark.parametrize("name", CLOSED_MESHES)
def test_optimal_plane_of_every_shared_mesh_beats_the_axis_planes(name, shared_mesh):
    """On each closed shared mesh the search's energy is at most that of the three
    planes through the centroid normal to x, y and z with their optimal directions."""
    mesh = BUILT_MESHES[name]() if name in BUILT_MESHES else read_mesh(shared_mesh(*name.split("/")))
    result = optimal_plane(mesh.vertices, mesh.faces, samples=16)
    assert np.isfinite(result.energy) and result.energy >= 0.0
    assert 0.0 <= result.violating_area_fraction <= 1.0
    centre = mesh.vertices.mean(axis=0)
    for axis in np.eye(3):
        start = CastState(mesh.vertices, mesh.faces, axis, float(axis @ centre), axis, -axis)
        assert result.energy <= optimal_directions(start).energy * (1 + 1e-9) + 1e-12


def test_the_plane_search_is_scale_free_and_repeatable(shared_mesh):
    """The fish and the fish x1000 (a file in metres read as mm, the other way round):
    the same plane within a degree, the offset x1000, the energy x1e6; the same seed twice, the same plane."""
    from kernel.casting.analysis.search import best_state

    fish = read_mesh(shared_mesh("fish", "fish_low_resolution.obj"))
    small = optimal_plane(fish.vertices, fish.faces, samples=16)
    large = optimal_plane(fish.vertices * 1000.0, fish.faces, samples=16)
    angle = np.degrees(np.arccos(min(1.0, abs(float(small.state.plane_normal @ large.state.plane_normal)))))
    assert angle < 1.0 and small.energy > 0
    assert large.state.plane_offset == pytest.approx(1000.0 * small.state.plane_offset, rel=1e-6)
    assert large.energy == pytest.approx(1e6 * small.energy, rel=1e-6)
    again = optimal_plane(fish.vertices, fish.faces, samples=16)
    assert again.state.plane_normal.tolist() == small.state.plane_normal.tolist() and again.energy == small.energy
    plane = (*small.state.plane_normal, small.state.plane_offset)
    given = best_state(fish.vertices * 1000.0, fish.faces, (*plane[:3], 1000.0 * plane[3]))
    assert given.energy == pytest.approx(1e6 * best_state(fish.vertices, fish.faces, plane).energy, rel=1e-6)
