"""Demolding by translation: clear paths read zero, blocked paths read the overlap."""

from __future__ import annotations

import manifold3d
import pytest

from kernel.demolding import FIRST_DISTANCES, demolding_trace


def _cup():
    """A 20 mm cube with a 10 mm blind hole from the top, and the peg that fills it."""
    cup = manifold3d.Manifold.cube((20.0, 20.0, 20.0), True) - manifold3d.Manifold.cube((10.0, 10.0, 10.0), True).translate((0, 0, 5.0))
    peg = manifold3d.Manifold.cube((10.0, 10.0, 10.0), True).translate((0, 0, 5.0))
    return cup, peg


def test_a_peg_leaves_its_hole_upwards():
    cup, peg = _cup()
    trace = demolding_trace(peg, cup, (0, 0, 1), step=0.5)
    assert trace.clear and trace.largest_interference == 0.0
    assert list(trace.distances[:2]) == list(FIRST_DISTANCES)
    assert trace.distances.max() == pytest.approx(10.0)  # stops once the boxes part: the cup's top is 10 mm above the peg's bottom


@pytest.mark.parametrize("direction, overlap_at_1mm", [((1, 0, 0), 10.0 * 10.0 * 1.0), ((0, 0, -1), 10.0 * 10.0 * 1.0)])
def test_blocked_paths_measure_the_overlap(direction, overlap_at_1mm):
    cup, peg = _cup()
    trace = demolding_trace(peg, cup, direction, step=0.5)
    assert not trace.clear
    at_1mm = trace.interference[list(trace.distances).index(1.0)]
    assert at_1mm == pytest.approx(overlap_at_1mm, rel=1e-9)
