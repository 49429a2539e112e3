"""Distance and interference queries against closed forms."""

from __future__ import annotations

import build123d as bd
import pytest

from kernel.print_in_place.clearance import common_volume, interferes, minimum_distance


def _box_at(x: float) -> bd.Solid:
    return bd.Solid.make_box(2, 2, 2).moved(bd.Location((x, 0, 0)))


@pytest.mark.parametrize("gap", [0.1, 0.3, 1.7])
def test_distance_between_boxes_is_the_gap(gap):
    assert minimum_distance(_box_at(0), _box_at(2 + gap)) == pytest.approx(gap, abs=1e-9)


@pytest.mark.parametrize("overlap", [0.25, 1.0, 1.5])
def test_common_volume_of_shifted_boxes(overlap):
    assert common_volume(_box_at(0), _box_at(2 - overlap)) == pytest.approx(overlap * 4, rel=1e-9)
    assert interferes(_box_at(0), _box_at(2 - overlap))


def test_touching_and_disjoint_boxes_do_not_interfere():
    assert common_volume(_box_at(0), _box_at(3)) == 0.0
    assert not interferes(_box_at(0), _box_at(2))


def test_sphere_distance_closed_form():
    first = bd.Solid.make_sphere(1.5)
    second = bd.Solid.make_sphere(2.0).moved(bd.Location((5, 0, 0)))
    assert minimum_distance(first, second) == pytest.approx(1.5, abs=1e-6)
