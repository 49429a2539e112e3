"""BREP text round trips keep geometry and placement."""

from __future__ import annotations

import build123d as bd
import pytest

from kernel.brep.occt_text import from_brep_text, to_brep_text
from kernel.core.errors import GeometryError
from kernel.print_in_place.parameters import Hinge


def test_a_moved_solid_round_trips_with_its_location():
    solid = bd.Solid.make_box(1, 2, 3).moved(bd.Location((5, 0, 0), (0, 0, 1), 30))
    back = from_brep_text(to_brep_text(solid))
    assert back.volume == pytest.approx(6.0, rel=1e-12)
    assert (back.center() - solid.center()).length < 1e-9


def test_a_joint_compound_round_trips_as_two_solids():
    result = Hinge(min_angle=-90, max_angle=90).build()
    back = from_brep_text(to_brep_text(bd.Compound([result.part_a, result.part_b])))
    volumes = [solid.volume for solid in back.solids()]
    assert volumes == pytest.approx([result.part_a.volume, result.part_b.volume], rel=1e-12)


@pytest.mark.parametrize("text", ["", "not a brep"])
def test_garbage_is_refused(text):
    with pytest.raises(GeometryError):
        from_brep_text(text)
