"""Arc crossings of the folded arrangement (seed 002 §4.2.1): kernel.casting.analysis.exact.arrangement."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.casting.analysis.exact.arrangement import arc_crossings
from kernel.casting.analysis.exact.sphere import canonical


def _unit(vectors) -> np.ndarray:
    vectors = np.asarray(vectors, dtype=np.float64)
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)

def _arc_through(point: np.ndarray, normal: np.ndarray, before: float, after: float) -> tuple[np.ndarray, np.ndarray]:
    """The arc of the great circle with unit ``normal`` from ``before`` rad behind ``point`` to ``after`` ahead."""
    ahead = np.cross(normal, point)
    return np.cos(before) * point - np.sin(before) * ahead, np.cos(after) * point + np.sin(after) * ahead


@pytest.mark.parametrize("seed", range(8))
def test_two_great_circle_arcs_cross_where_their_normals_cross(seed):
    rng = np.random.default_rng(300 + seed)
    first_normal, second_normal = _unit(rng.normal(size=(2, 3)))
    crossing = _unit(np.cross(first_normal, second_normal)) * rng.choice([-1.0, 1.0])
    first = _arc_through(crossing, first_normal, 0.3, 0.5)
    second = _arc_through(crossing, second_normal, 0.4, 0.2)
    found = arc_crossings(np.array([first[0], second[0]]), np.array([first[1], second[1]]))
    assert found == pytest.approx(canonical(crossing), abs=1e-12)
    # Short of the crossing: none; ending exactly on it: kept (the on-arc slack).
    short = _arc_through(crossing, second_normal, -0.1, 0.3)
    assert len(arc_crossings(np.array([first[0], short[0]]), np.array([first[1], short[1]]))) == 0
    ending = _arc_through(crossing, second_normal, 0.4, 0.0)
    found = arc_crossings(np.array([first[0], ending[0]]), np.array([first[1], ending[1]]))
    assert found == pytest.approx(canonical(crossing), abs=1e-10)


def test_equator_and_meridian_arcs_cross_on_the_x_axis_also_through_their_antipodes():
    equator = (_unit([1.0, -1.0, 0.0]), _unit([1.0, 1.0, 0.0]))
    meridian = (_unit([1.0, 0.0, -1.0]), _unit([1.0, 0.0, 1.0]))
    antipodal_meridian = (-meridian[0], -meridian[1])  # crosses the equator's antipode at -x
    for second in (meridian, antipodal_meridian):
        found = arc_crossings(np.array([equator[0], second[0]]), np.array([equator[1], second[1]]))
        assert found == pytest.approx(np.array([[1.0, 0.0, 0.0]]), abs=1e-15)
