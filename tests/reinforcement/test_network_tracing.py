"""Tests of the cell network's streamlines: alignment, spacing, separatrices (kernel.reinforcement.network.tracing)."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.reinforcement.network.surface import field_singularities

from network_cases import CASES, SPACING, boundary_vertices, surface_area

LENGTH_SHARE = 0.9
"""Share of the non-diagonal edges away from the boundary with length in [0.5 H, 1.5 H]."""


def test_constant_field_on_a_plate_gives_the_square_grid(network_case):
    vertices, faces, _, network = network_case("plate")
    assert len(network.cell_sizes) == round(surface_area(vertices, faces) / SPACING**2)
    assert (network.cell_sizes == 4).all()
    straight = ~network.is_diagonal
    valence = np.bincount(network.edges[straight].reshape(-1), minlength=len(network.vertices))
    inner = ~boundary_vertices(network)
    assert (valence[inner] == 4).all()
    length = np.linalg.norm(np.diff(network.vertices[network.edges[straight]], axis=1)[:, 0], axis=1)
    assert np.allclose(length, SPACING, rtol=1e-6)
    # Streams: the 5 inner lines along x and 19 along y, plus the 4 sides.
    assert len(network.streams) == 5 + 19 + 4


def test_edges_follow_the_rotated_field(network_case):
    """Edges between interior vertices lie along the field (mod 90 degrees) within 0.5 degrees; all
    non-boundary edges (those merged onto the boundary bend) within 3 degrees on 90 % of them."""
    _, _, _, network = network_case("plate rotated 30")

    def deviation(mask):
        along = np.diff(network.vertices[network.edges[mask]], axis=1)[:, 0]
        turned = (np.degrees(np.arctan2(along[:, 1], along[:, 0])) - 30.0) % 90.0
        return np.minimum(turned, 90.0 - turned)

    inner = ~network.is_diagonal & ~boundary_vertices(network)[network.edges].any(axis=1)
    assert inner.sum() > 100 and deviation(inner).max() <= 0.5
    assert (deviation(~network.is_diagonal & ~network.is_boundary) <= 3.0).mean() >= 0.9


def test_isolated_singularities_become_irregular_vertices(network_case):
    """A +1/4 singularity is a network vertex of valence 3 and a -1/4 one of valence 5 (their separatrices)."""
    vertices, faces, directions, network = network_case("plate with singularities")
    singular, index = field_singularities(vertices, faces, directions)
    valence = np.bincount(network.edges[~network.is_diagonal].reshape(-1), minlength=len(network.vertices))
    for vertex, quarter in zip(singular, index):
        distance = np.linalg.norm(network.vertices - vertices[vertex], axis=1)
        assert distance.min() <= 1e-9 * SPACING
        assert valence[distance.argmin()] == round(4 - 4 * quarter)


@pytest.mark.parametrize("name", CASES)
def test_edge_lengths_near_the_spacing_away_from_the_boundary(name, network_case):
    _, _, _, network = network_case(name)
    on_boundary = boundary_vertices(network)
    inner = ~network.is_diagonal & ~on_boundary[network.edges].any(axis=1)
    length = np.linalg.norm(np.diff(network.vertices[network.edges[inner]], axis=1)[:, 0], axis=1)
    within = (length >= 0.5 * SPACING) & (length <= 1.5 * SPACING)
    assert inner.sum() > 50
    assert within.mean() >= LENGTH_SHARE
