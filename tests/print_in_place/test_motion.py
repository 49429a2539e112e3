"""A joint's motion: its unit by kind, and the rigid motion of part B for a value."""

from __future__ import annotations

import math

import build123d as bd
import pytest

from kernel.core.parameters import ParameterError
from kernel.print_in_place.motion import Motion, MotionKind


@pytest.mark.parametrize("kind, unit", [(MotionKind.REVOLUTE, "deg"), (MotionKind.SPHERICAL, "deg"), (MotionKind.PRISMATIC, "mm")])
def test_the_unit_follows_the_kind(kind, unit):
    assert Motion(kind, -1.0, 1.0, (0.0, 0.0, 1.0)).unit == unit


def test_a_prismatic_motion_translates_along_its_axis():
    position = Motion(MotionKind.PRISMATIC, 0.0, 10.0, (1.0, 0.0, 0.0)).location(2.5).position
    assert (position.X, position.Y, position.Z) == pytest.approx((2.5, 0.0, 0.0))


def test_a_revolute_motion_turns_about_its_axis_through_the_origin():
    location = Motion(MotionKind.REVOLUTE, -90.0, 90.0, (0.0, 0.0, 1.0)).location(90.0)
    turned = location * bd.Location((1.0, 0.0, 0.0))
    assert (turned.position.X, turned.position.Y, turned.position.Z) == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)
    assert tuple(location.position) == pytest.approx((0.0, 0.0, 0.0))


def test_a_value_that_is_not_a_finite_number_is_refused():
    with pytest.raises(ParameterError, match="finite"):
        Motion(MotionKind.PRISMATIC, 0.0, 1.0, (1.0, 0.0, 0.0)).location(math.nan)
