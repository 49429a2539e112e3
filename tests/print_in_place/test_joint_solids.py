"""Joints of thesis ch. 2 as solids: validity, clearance, volumes, motion and the posed bodies.

Checks are the thesis' own invariants: two valid solids with positive
volume, no common volume, at least the clearance c apart (OCCT distance
query), body volumes against closed forms, and motion by interference at
sampled poses.
"""

from __future__ import annotations

import math

import build123d as bd
import numpy as np
import pytest
from hypothesis import given
from joint_strategies import ball_sockets, hinges, sliders

from kernel.core.parameters import ParameterError
from kernel.core.tolerances import TOLERANCES
from kernel.print_in_place.clearance import common_volume, interferes, minimum_distance
from kernel.print_in_place.motion import MotionKind
from kernel.print_in_place.parameters import BallSocket, Hinge, Slider


def assert_sound(joint) -> None:
    """Both bodies valid single solids, disjoint, at least c apart."""
    result = joint.build()
    for part in (result.part_a, result.part_b):
        assert part.is_valid
        assert len(part.solids()) == 1
        assert part.volume > 0
    assert common_volume(result.part_a, result.part_b) == 0.0
    assert minimum_distance(result.part_a, result.part_b) >= joint.clearance - TOLERANCES.distance


@given(hinges())
def test_hinge_is_sound(hinge):
    assert_sound(hinge)


@given(ball_sockets())
def test_ball_socket_is_sound(ball):
    assert_sound(ball)


@given(sliders())
def test_slider_is_sound(slider):
    assert_sound(slider)


# --- body volumes against closed forms


def _half_strip_in_disc(radius: float, half_thickness: float) -> float:
    """Area of {x >= 0, |y| <= h, x^2 + y^2 <= R^2}, mm^2."""
    h = half_thickness
    return h * math.sqrt(radius**2 - h**2) + radius**2 * math.asin(h / radius)


def _free_hinge_volumes(hinge: Hinge) -> tuple[float, float]:
    """Volumes of A and B of a hinge without notches, slice by slice along the axis."""
    r, c, n, knuckle = hinge.radius, hinge.clearance, hinge.knuckle_count, hinge.knuckle_length
    h, plate = hinge.leaf_thickness / 2, hinge.leaf_width * hinge.leaf_thickness
    count_a, count_b = (n + 1) // 2, n // 2
    near_b = count_b * (knuckle + 2 * c) - (c if n % 2 == 0 else 0.0)  # z-length of A's cut-back leaf
    near_a = hinge.length - count_b * knuckle  # z-length of B's cut-back leaf
    pin_area = math.pi * hinge.pin_radius**2
    cut_back = plate - _half_strip_in_disc(r + c, h)
    volume_a = count_a * knuckle * (math.pi * r**2 + plate - _half_strip_in_disc(r, h)) + near_b * (cut_back + pin_area) + 2 * c * pin_area
    knuckle_b = math.pi * (r**2 - hinge.bore_radius**2) + plate - _half_strip_in_disc(r, h)
    volume_b = count_b * knuckle * knuckle_b + near_a * cut_back
    return volume_a, volume_b


@pytest.mark.parametrize("radius, length, clearance", [(5, 40, 0.3), (2, 9, 0.1), (12, 30, 0.6), (3, 25, 0.25)])
def test_free_hinge_volumes_match_the_closed_form(radius, length, clearance):
    hinge = Hinge(radius=radius, length=length, clearance=clearance, leaf_width=3 * radius, leaf_thickness=0.6 * radius)
    result = hinge.build()
    expected_a, expected_b = _free_hinge_volumes(hinge)
    assert result.part_a.volume == pytest.approx(expected_a, rel=1e-7)
    assert result.part_b.volume == pytest.approx(expected_b, rel=1e-7)


def test_notches_add_tabs_to_a_and_pockets_to_b():
    """Limits -90..90: each interface adds a 60 deg tab to A and cuts a 240 deg pocket from B."""
    free = Hinge(radius=5, length=40, clearance=0.3)
    limited = Hinge(radius=5, length=40, clearance=0.3, min_angle=-90, max_angle=90)
    free_a, free_b = _free_hinge_volumes(free)
    r, c, l_k = limited.radius, limited.clearance, limited.rotation_limit_length
    interfaces = limited.knuckle_count - 1
    tab = 60 / 360 * math.pi * (r**2 - limited.pin_radius**2) * (c + l_k)
    pocket = 240 / 360 * math.pi * (r**2 - limited.bore_radius**2) * (l_k + c)
    result = limited.build()
    assert result.part_a.volume == pytest.approx(free_a + interfaces * tab, rel=1e-7)
    assert result.part_b.volume == pytest.approx(free_b - interfaces * pocket, rel=1e-7)


@given(ball_sockets())
def test_ball_socket_volumes_match_the_closed_form(ball):
    r, inner, ball_r, pin_r = ball.radius, ball.socket_inner_radius, ball.ball_radius, ball.pin_radius
    alpha = math.radians(ball.opening_half_angle)
    socket = math.pi * r**2 * (r + ball.base_height) + 2 / 3 * math.pi * r**3 - 4 / 3 * math.pi * inner**3
    opening = 2 / 3 * math.pi * (1 - math.cos(alpha)) * (r**3 - inner**3)
    pin_in_ball = 2 / 3 * math.pi * (ball_r**3 - (ball_r**2 - pin_r**2) ** 1.5)
    stem = 4 / 3 * math.pi * ball_r**3 + math.pi * pin_r**2 * ball.pin_length - pin_in_ball
    result = ball.build()
    assert result.part_a.volume == pytest.approx(socket - opening, rel=1e-6)
    assert result.part_b.volume == pytest.approx(stem, rel=1e-6)


@given(sliders())
def test_slider_volumes_match_the_closed_form(slider):
    width, height, length, d, c = slider.width, slider.height, slider.length, slider.wall_thickness, slider.clearance
    rail = width * height * length - (length - 2 * d) * ((width - 2 * d) * (height - 2 * d) + (slider.pin_width + 2 * c) * d)
    body = slider.slider_width * slider.slider_height + slider.pin_width * (d + 2 * c) + width * slider.plate_thickness
    result = slider.build()
    assert result.part_a.volume == pytest.approx(rail, rel=1e-9)
    assert result.part_b.volume == pytest.approx(body * slider.slider_length, rel=1e-9)


# --- motion by interference at sampled poses


def _inside(lower: float, upper: float, count: int = 20) -> np.ndarray:
    """``count`` values strictly inside [lower, upper]."""
    return np.linspace(lower, upper, count + 2)[1:-1]


LIMITED_HINGES = [
    Hinge(radius=5, length=40, clearance=0.3, min_angle=-90, max_angle=90),
    Hinge(radius=4, length=30, clearance=0.2, min_angle=-30, max_angle=130),
    Hinge(radius=2, length=10, clearance=0.6, min_angle=-120, max_angle=40, leaf_thickness=1.5, leaf_width=8),
    Hinge(radius=15, length=70, clearance=0.4, min_angle=-10, max_angle=10, leaf_width=30, leaf_thickness=6),
]


def _beyond(result, value: float) -> bd.Solid:
    """Part B moved past the motion's range (``pose_b`` refuses it: the bodies collide there)."""
    return result.part_b.moved(result.motion.location(value))


@pytest.mark.parametrize("hinge", LIMITED_HINGES, ids=lambda hinge: f"r{hinge.radius}-{hinge.min_angle}..{hinge.max_angle}")
def test_hinge_turns_freely_inside_its_limits_and_stops_two_degrees_beyond(hinge):
    result = hinge.build()
    lower, upper = hinge.min_angle, hinge.max_angle
    assert (result.motion.kind, result.motion.lower, result.motion.upper) == (MotionKind.REVOLUTE, lower, upper)
    for angle in _inside(lower, upper):
        assert not interferes(result.part_a, result.pose_b(angle)), f"interference at {angle:.2f} deg"
    assert interferes(result.part_a, _beyond(result, upper + 2))
    assert interferes(result.part_a, _beyond(result, lower - 2))


def test_free_hinge_is_stopped_by_its_leaves():
    hinge = Hinge(radius=5, length=40, clearance=0.3)
    result = hinge.build()
    limit = hinge.leaf_limit_angle
    assert (result.motion.lower, result.motion.upper) == (-limit, limit)
    for angle in _inside(-limit, limit):
        assert not interferes(result.part_a, result.pose_b(angle))
    assert interferes(result.part_a, _beyond(result, limit + 2))
    assert interferes(result.part_a, _beyond(result, -limit - 2))


BALLS = [BallSocket(), BallSocket(radius=8, clearance=0.4, min_angle=-10, max_angle=45, pin_length=20)]


@pytest.mark.parametrize("ball", BALLS, ids=lambda ball: f"r{ball.radius}")
def test_ball_tilts_freely_inside_its_cone(ball):
    result = ball.build()
    for angle in _inside(ball.min_angle, ball.max_angle, 10):
        assert not interferes(result.part_a, result.pose_b(angle)), f"interference at tilt {angle:.2f}"
    assert interferes(result.part_a, _beyond(result, ball.max_angle + 2))
    assert interferes(result.part_a, _beyond(result, ball.min_angle - 2))
    # Other planes: tilt the pin about the cone's own axis at 90% of the free angle.
    free = 0.9 * (ball.opening_half_angle - ball.pin_rim_angle)
    cone_tilt = bd.Location((0, 0, 0), (0, 1, 0), ball.opening_axis_angle)
    for azimuth in (45.0, 90.0, 180.0, 270.0):
        moved = result.part_b.moved(cone_tilt * _tilt_towards(free, azimuth))
        assert not interferes(result.part_a, moved), f"interference at azimuth {azimuth}"


def _tilt_towards(angle: float, azimuth: float) -> bd.Location:
    """Rotation tilting +z by ``angle`` (deg) towards the azimuth ``azimuth`` (deg, from +x)."""
    phi = math.radians(azimuth)
    return bd.Location((0, 0, 0), (-math.sin(phi), math.cos(phi), 0), angle)


@pytest.mark.parametrize("ball", BALLS, ids=lambda ball: f"r{ball.radius}")
def test_ball_cannot_be_pulled_out(ball):
    result = ball.build()
    pull = 2 * ball.clearance
    assert interferes(result.part_a, result.part_b.moved(bd.Location((0, 0, pull))))
    assert interferes(result.part_a, result.part_b.moved(bd.Location((0, 0, -pull))))


SLIDERS = [Slider(), Slider(width=20, height=10, length=80, slider_length=25, clearance=0.5, initial_translation=30)]


@pytest.mark.parametrize("slider", SLIDERS, ids=lambda slider: f"L{slider.length}")
def test_slider_travels_between_its_end_walls_and_is_captured(slider):
    result = slider.build()
    lower, upper = slider.travel_range
    assert (result.motion.kind, result.motion.lower, result.motion.upper) == (MotionKind.PRISMATIC, lower, upper)
    for shift in _inside(lower, upper, 10):
        assert not interferes(result.part_a, result.pose_b(shift))
    gap = 2 * slider.clearance
    assert interferes(result.part_a, _beyond(result, upper + gap))
    assert interferes(result.part_a, _beyond(result, lower - gap))
    for vector in ((0, gap, 0), (0, -gap, 0), (0, 0, gap), (0, 0, -gap)):
        assert interferes(result.part_a, result.part_b.moved(bd.Location(vector))), f"not captured along {vector}"


@pytest.fixture(scope="module")
def hinge_result():
    return Hinge().build()


@pytest.mark.parametrize("value, rule", [(math.nan, "finite"), (math.inf, "finite"), ("10", "must be a number"),
                                         (1000.0, "motion range"), (-1000.0, "motion range")])
def test_pose_b_refuses_nan_and_poses_outside_the_motion_range(hinge_result, value, rule):
    with pytest.raises(ParameterError, match=rule) as caught:
        hinge_result.pose_b(value)
    assert caught.value.name == "value"


def test_pose_b_takes_both_ends_of_the_range_and_numpy_values(hinge_result):
    lower, upper = hinge_result.motion.lower, hinge_result.motion.upper
    for value in (lower, upper, np.float64(upper / 2), np.int64(10)):
        assert hinge_result.pose_b(value).is_valid
    with pytest.raises(ParameterError, match="finite"):
        hinge_result.motion.location(math.nan)
