"""Directions on the Gaussian sphere for the exact mode: kernel.casting.analysis.exact.sphere."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.casting.analysis.exact.sphere import canonical, deduplicate, face_coordinates, grid_cell, unit_rows


def test_canonical_directions_are_unit_with_their_largest_component_positive():
    directions = np.array([[0.0, 0.0, -2.0], [3.0, -4.0, 0.0], [-1.0, 0.5, 0.2]])
    found = canonical(directions)
    assert np.linalg.norm(found, axis=1) == pytest.approx(1.0, abs=1e-15)
    assert found[0] == pytest.approx([0.0, 0.0, 1.0])
    assert found[1] == pytest.approx([-0.6, 0.8, 0.0])  # -y is the largest: flipped
    assert (found[np.arange(3), np.argmax(np.abs(found), axis=1)] > 0).all()
    assert (canonical(found) == found).all()


def test_deduplicate_keeps_the_first_of_each_cell_in_order_and_merges_antipodes():
    directions = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [1.0, 1e-12, 0.0]])
    assert deduplicate(directions, 1e-9) == pytest.approx(np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]))
    assert deduplicate(np.zeros((0, 3)), 1e-9).shape == (0, 3)


def test_face_coordinates_are_the_central_projection_onto_the_cube_face():
    point = np.array([2.0, 1.0, -0.5])  # on face x = 1 at (y, z) = (0.5, -0.25)
    assert face_coordinates(point, 0) == pytest.approx((0.5, -0.25))
    assert face_coordinates(np.array([0.3, 0.6, 1.5]), 2) == pytest.approx((0.2, 0.4))  # z = 1: (x, y)


@pytest.mark.parametrize("coordinate, cell", [(-1.0, 0), (-0.51, 0), (0.0, 2), (0.99, 3), (1.0, 3), (5.0, 3), (-5.0, 0)])
def test_grid_cells_split_a_face_side_evenly_and_clamp_outside(coordinate, cell):
    assert grid_cell(coordinate, 4) == cell


def test_unit_rows_normalize_and_refuse_zero_or_non_finite_rows():
    assert unit_rows([[3.0, 0.0, 4.0]]) == pytest.approx(np.array([[0.6, 0.0, 0.8]]))
    for bad in ([[0.0, 0.0, 0.0]], [[np.nan, 1.0, 0.0]]):
        with pytest.raises(ValueError, match="finite non-zero"):
            unit_rows(bad)
