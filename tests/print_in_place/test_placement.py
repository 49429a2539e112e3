"""Joint frames from picked axes: right-handed, B side towards part B."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from kernel.print_in_place.parameters import Hinge, Slider
from kernel.print_in_place.placement import place_joint

vectors = st.tuples(*[st.floats(-10, 10)] * 3)


def _orthonormal(placement) -> np.ndarray:
    frame = np.array([placement.x_dir, placement.y_dir, placement.z_dir])
    assert frame @ frame.T == pytest.approx(np.eye(3), abs=1e-9)
    assert np.linalg.det(frame) == pytest.approx(1.0)
    return frame


@given(vectors, vectors, vectors)
def test_hinge_frame_has_its_axis_on_the_edge_and_leaf_b_towards_part_b(origin, axis, centre):
    axis, offset = np.array(axis), np.array(centre) - np.array(origin)
    assume(np.linalg.norm(axis) > 1e-3 and np.linalg.norm(np.cross(axis, offset)) > 1e-3)
    placement = place_joint("hinge", origin, tuple(axis), centre)
    frame = _orthonormal(placement)
    assert abs(frame[2] @ axis) == pytest.approx(np.linalg.norm(axis))
    assert frame[0] @ offset > 0


@given(vectors, vectors, vectors)
def test_slider_frame_travels_along_the_edge_with_its_plate_towards_part_b(origin, axis, centre):
    axis, offset = np.array(axis), np.array(centre) - np.array(origin)
    assume(np.linalg.norm(axis) > 1e-3 and np.linalg.norm(np.cross(axis, offset)) > 1e-3)
    frame = _orthonormal(place_joint("slider", origin, tuple(axis), centre))
    assert abs(frame[0] @ axis) == pytest.approx(np.linalg.norm(axis))
    assert frame[2] @ offset > 0


def test_ball_pin_points_at_part_b():
    frame = _orthonormal(place_joint("ball_socket", (1, 1, 1), None, (1, 1, 11)))
    assert frame[2] == pytest.approx([0, 0, 1])


def test_placed_joint_moves_with_its_location():
    placement = place_joint("hinge", (5, 0, 0), (0, 1, 0), (5, 0, 30))
    result = Hinge().build().moved(placement.location())
    assert result.frame.origin == pytest.approx((5, 0, 0))
    assert result.frame.axis == pytest.approx((0, 1, 0))
    # B's leaf lies on part B's side (+z here), A's on the other.
    assert result.part_b.center().Z > 0 > result.part_a.center().Z
    assert np.array(placement.matrix())[:3, 3] == pytest.approx([5, 0, 0])


@pytest.mark.parametrize(
    "joint_name, axis, centre, message",
    [("hinge", None, (1, 0, 0), "needs an axis"), ("slider", (0, 0, 0), (1, 0, 0), "axis"), ("ball_socket", None, (0, 0, 0), "ball centre"), ("gear", (0, 0, 1), (1, 0, 0), "gear")],
)
def test_bad_picks_are_refused(joint_name, axis, centre, message):
    with pytest.raises(ValueError, match=message):
        place_joint(joint_name, (0, 0, 0), axis, centre)


def test_slider_moved_keeps_travel_along_the_edge():
    placement = place_joint("slider", (0, 0, 0), (0, 0, 1), (10, 0, 0))
    result = Slider().build().moved(placement.location())
    assert result.motion.axis == pytest.approx((0, 0, 1))
