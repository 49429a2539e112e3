"""Tests of the cell network's planar graph: coverage, conformity, vertices on the surface (kernel.reinforcement.network.graph)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from network_cases import CASES, SPACING, euler_characteristic, face_normals, point_triangle_distance, surface_area

AREA_SHARE = 0.03
"""Largest relative area lost by the network's flat triangles (chords of curved surfaces)."""


@pytest.mark.parametrize("name", CASES)
def test_network_covers_the_surface(name, network_case):
    vertices, faces, _, network = network_case(name)
    area = surface_area(vertices, faces)
    assert abs(surface_area(network.vertices, network.triangles) - area) <= AREA_SHARE * area
    assert euler_characteristic(network.triangles) == euler_characteristic(faces)


@pytest.mark.parametrize("name", CASES)
def test_vertices_lie_on_their_source_faces(name, network_case):
    vertices, faces, _, network = network_case(name)
    size = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    corners = vertices[faces[network.source_face]]
    distance = point_triangle_distance(network.vertices, corners[:, 0], corners[:, 1], corners[:, 2])
    assert distance.max() <= 1e-6 * size
    assert np.allclose(network.vertex_normals, face_normals(vertices, faces)[network.source_face])


@pytest.mark.parametrize("name", CASES)
def test_cells_are_conforming(name, network_case):
    """No vertex lies inside another cell's side: a T-junction vertex belongs to every cell it touches."""
    _, _, _, network = network_case(name)
    points = network.vertices
    tree = cKDTree(points)
    for cell in network.cells:
        for a, b in zip(cell, np.roll(cell, -1)):
            start, end = points[a], points[b]
            length = np.linalg.norm(end - start)
            for vertex in tree.query_ball_point(0.5 * (start + end), 0.5 * length):
                if vertex in (a, b):
                    continue
                share = np.dot(points[vertex] - start, end - start) / length**2
                gap = np.linalg.norm(points[vertex] - start - share * (end - start))
                assert not (0 < share < 1 and gap < 1e-3 * SPACING), f"vertex {vertex} inside side ({a}, {b})"


@pytest.mark.parametrize("name", CASES)
def test_cell_count_near_area_over_spacing_squared(name, network_case):
    vertices, faces, _, network = network_case(name)
    expected = surface_area(vertices, faces) / SPACING**2
    assert 0.8 * expected <= len(network.cell_sizes) <= 1.3 * expected
    assert (network.cell_sizes == 4).mean() >= 0.65, "quad-dominant"
