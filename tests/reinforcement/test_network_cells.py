"""Tests of the cell network's cells: triangles, diagonals, hubs (kernel.reinforcement.network.cells)."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.reinforcement.network.build import build_cell_network
from kernel.reinforcement.network.surface import field_singularities

from network_cases import CASES, SPACING, around_z, face_normals, spherical_cap, triangle_angles

SMALLEST_ANGLE = 10.0
"""Degrees: no network triangle has a smaller angle (the optimal split of the cells)."""


@pytest.mark.parametrize("name", CASES)
def test_triangles_form_an_oriented_edge_manifold_surface(name, network_case):
    vertices, faces, _, network = network_case(name)
    sides = np.stack([network.triangles, np.roll(network.triangles, -1, axis=1)], axis=2).reshape(-1, 2)
    directed, count = np.unique(sides, axis=0, return_counts=True)
    assert count.max() == 1, "a directed side twice: inconsistent orientation or a non-manifold edge"
    undirected = np.bincount(network.triangle_edges.reshape(-1), minlength=len(network.edges))
    assert undirected.min() >= 1 and undirected.max() <= 2
    assert np.array_equal(undirected == 1, network.is_boundary)
    assert np.array_equal(np.sort(network.edges[network.triangle_edges], axis=2), np.sort(sides.reshape(-1, 3, 2), axis=2))
    normal = face_normals(network.vertices, network.triangles)
    source = face_normals(vertices, faces)[network.source_face[network.triangles]].mean(axis=1)
    assert (np.einsum("ij,ij->i", normal, source) > 0.5).all(), "network triangles turned against the input"


@pytest.mark.parametrize("name", CASES)
def test_no_degenerate_triangles(name, network_case):
    _, _, _, network = network_case(name)
    angles = triangle_angles(network.vertices, network.triangles)
    assert angles.min() >= SMALLEST_ANGLE
    doubled = np.linalg.norm(np.cross(*(network.vertices[network.triangles[:, 1:]] - network.vertices[network.triangles[:, :1]]).transpose(1, 0, 2)), axis=1)
    assert doubled.min() >= 1e-2 * SPACING**2


@pytest.mark.parametrize("name", CASES)
def test_cells_are_split_by_diagonals_inside_them(name, network_case):
    _, _, _, network = network_case(name)
    cells = network.cells
    sides = {tuple(sorted((int(a), int(b)))) for cell in cells for a, b in zip(cell, np.roll(cell, -1))}
    edge_pairs = [tuple(pair) for pair in network.edges.tolist()]
    assert {pair for pair, diagonal in zip(edge_pairs, network.is_diagonal) if not diagonal} == sides
    for cell_index, cell in enumerate(cells):
        mine = network.triangle_cell == cell_index
        assert mine.sum() == len(cell) - 2
        assert set(network.triangles[mine].reshape(-1).tolist()) <= set(cell.tolist())
    diagonal_edges = np.flatnonzero(network.is_diagonal)
    assert not network.is_boundary[diagonal_edges].any()
    # Both triangles at a diagonal belong to one cell, and its ends are not neighbours on that cell.
    for edge in diagonal_edges:
        triangles = np.flatnonzero((network.triangle_edges == edge).any(axis=1))
        assert len(triangles) == 2 and network.triangle_cell[triangles[0]] == network.triangle_cell[triangles[1]]
        cell = cells[network.triangle_cell[triangles[0]]].tolist()
        a, b = cell.index(network.edges[edge, 0]), cell.index(network.edges[edge, 1])
        assert (a - b) % len(cell) not in (1, len(cell) - 1)


def test_clustered_singularities_get_a_hub():
    """The radial field's centre (index +1 over a vertex ring) becomes a hub where the radial lines meet."""
    vertices, faces = spherical_cap()
    network = build_cell_network(vertices, faces, around_z(vertices, faces), 8.0)
    singular, index = field_singularities(vertices, faces, around_z(vertices, faces))
    assert index.sum() == pytest.approx(1.0)
    distance = np.linalg.norm(network.vertices - vertices[0], axis=1)  # the cap's pole, where the field is radial
    hub = int(distance.argmin())
    assert distance[hub] <= 1e-9 and network.source_face[hub] in np.flatnonzero((faces == 0).any(axis=1))
    valence = np.bincount(network.edges[~network.is_diagonal].reshape(-1), minlength=len(network.vertices))
    assert valence[hub] >= 8
    assert network.cell_sizes.max() <= 8
    # Each spoke that continues a radial line is in the same stream as that line.
    through = [vertices_ for vertices_ in network.stream_vertices if hub in vertices_[1:-1]]
    assert len(through) >= 4
