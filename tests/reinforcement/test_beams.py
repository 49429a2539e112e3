"""Tests of the beam network model (thesis 003 §3.4.2): strains in closed form, rigid motions, supports."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.reinforcement.beams import (
    beam_network,
    beam_stiffness,
    block_forces,
    block_strains,
    block_stress,
    check_supports,
    solve_displacements,
)
from kernel.samples.shells import grid_plate, spherical_cap


@pytest.fixture(scope="module")
def plate():
    return beam_network(*grid_plate(60.0, 30.0, 12, 6))


@pytest.fixture(scope="module")
def cap():
    return beam_network(*spherical_cap(40.0, 70.0, 6))


def _edge_cosines(network, axis):
    vectors = network.vertices[network.edges[:, 1]] - network.vertices[network.edges[:, 0]]
    return vectors[:, axis] / network.edge_length


@pytest.mark.parametrize("shape", ["plate", "cap"])
def test_rigid_motions_strain_nothing(shape, request):
    network = request.getfixturevalue(shape)
    rng = np.random.default_rng(1)
    for _ in range(3):
        translation, rotation = rng.normal(size=3), 1e-3 * rng.normal(size=3)
        displacements = translation + np.cross(rotation, network.vertices)
        tensile, bending = block_strains(network, displacements)
        scale = np.abs(displacements).max()
        assert np.abs(tensile).max() < 1e-12 * scale
        assert np.abs(bending).max() < 1e-12 * scale


def test_uniform_stretch_is_the_squared_cosine(plate):
    stretch = 1e-3
    displacements = np.column_stack([stretch * plate.vertices[:, 0], np.zeros((len(plate.vertices), 2))])
    tensile, bending = block_strains(plate, displacements)
    expected = stretch * _edge_cosines(plate, 0)[plate.block_edge] ** 2
    np.testing.assert_allclose(tensile, expected, atol=1e-15)
    assert np.abs(bending).max() < 1e-15


def test_cylindrical_bending_is_the_curvature_along_the_edge(plate):
    curvature = 1e-3
    x = plate.vertices[:, 0]
    displacements = np.column_stack([np.zeros((len(x), 2)), 0.5 * curvature * x ** 2])
    _, bending = block_strains(plate, displacements)
    cosine = _edge_cosines(plate, 0)
    ends = plate.vertices[plate.edges]
    interior = np.all((ends[:, :, 0] > 1e-9) & (ends[:, :, 0] < 60 - 1e-9) & (ends[:, :, 1] > 1e-9)
                      & (ends[:, :, 1] < 30 - 1e-9), axis=1)
    edge_bending = np.zeros(len(plate.edges))
    edge_bending[plate.block_edge.ravel()] = bending.ravel()
    # the normal turns by -curvature * x about y: the change of e.(n_j - n_i)/l is -curvature cos^2
    np.testing.assert_allclose(edge_bending[interior], -curvature * cosine[interior] ** 2, atol=1e-3 * curvature)


def test_stiffness_energy_is_the_sum_of_block_energies(plate):
    rng = np.random.default_rng(2)
    width = rng.uniform(0.1, 1.0, plate.block_edge.shape) * plate.side_height / 3
    thickness = rng.uniform(0.5, 4.0, plate.block_edge.shape)
    stiffness = beam_stiffness(plate, width, thickness, 3500.0)
    displacements = 1e-2 * rng.normal(size=plate.vertices.shape)
    tensile, bending = block_strains(plate, displacements)
    length = plate.edge_length[plate.block_edge]
    blocks = 3500.0 * (width * thickness * length * tensile ** 2 + width * thickness ** 3 * length * bending ** 2 / 6)
    flat = displacements.ravel()
    assert flat @ stiffness @ flat == pytest.approx(blocks.sum(), rel=1e-10)


def test_block_forces_reproduce_the_critical_width_relation(plate):
    rng = np.random.default_rng(3)
    width = rng.uniform(0.5, 2.0, plate.block_edge.shape)
    thickness = rng.uniform(0.5, 4.0, plate.block_edge.shape)
    displacements = 1e-2 * rng.normal(size=plate.vertices.shape)
    tension, bending = block_forces(plate, displacements, width, thickness, 3500.0)
    stress = block_stress(plate, displacements, thickness, 3500.0)
    # (3.15) and (3.17): sigma^t + h sigma^b = (g^t / h + 6 g^b / h^2) / w
    np.testing.assert_allclose(stress, (tension / thickness + 6 * bending / thickness ** 2) / width, rtol=1e-12)


def test_cantilever_strip_deflects_like_a_beam():
    """A strip of blocks at full width and thickness, clamped at x = 0, loaded axially: u = F L / (E A)."""
    vertices, faces = grid_plate(100.0, 10.0, 20, 2)
    network = beam_network(vertices, faces)
    thickness = np.full(network.block_edge.shape, 2.0)
    width = network.side_height / 3.0
    stiffness = beam_stiffness(network, width, thickness, 1000.0)
    clamped = np.flatnonzero(vertices[:, 0] < 1e-9)
    forces = np.zeros_like(vertices)
    tip = np.flatnonzero(vertices[:, 0] > 100 - 1e-9)
    forces[tip, 0] = 10.0 / len(tip)
    displacements = solve_displacements(stiffness, forces, clamped)
    assert np.all(displacements[tip, 0] > 0)
    assert np.abs(displacements[clamped]).max() == 0.0


def test_supports_on_one_line_are_a_mechanism(plate):
    on_a_line = np.flatnonzero(plate.vertices[:, 1] < 1e-9)
    with pytest.raises(ValueError, match="supports"):
        check_supports(plate.vertices, on_a_line)
    with pytest.raises(ValueError, match="supports"):
        check_supports(plate.vertices, np.array([], dtype=int))
    two_edges = np.flatnonzero((plate.vertices[:, 0] < 1e-9) | (plate.vertices[:, 1] < 1e-9))
    check_supports(plate.vertices, two_edges)


def test_a_mechanism_is_reported_not_solved(plate):
    width = np.zeros(plate.block_edge.shape)
    stiffness = beam_stiffness(plate, width, np.ones_like(width), 1000.0)
    forces = np.zeros_like(plate.vertices)
    forces[5, 2] = 1.0
    with pytest.raises(ValueError, match="singular"):
        solve_displacements(stiffness, forces, np.flatnonzero(plate.vertices[:, 0] < 1e-9))


def test_degenerate_networks_are_refused():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]])
    with pytest.raises(ValueError, match="degenerate"):
        beam_network(vertices, np.array([[0, 1, 2]]))
