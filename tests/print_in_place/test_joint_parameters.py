"""Joint parameters of thesis ch. 2: the table formulas, the rules on bad input, and a light import.

Indirect parameters equal the formulas of Tables 2.2-2.4; every broken rule
is a ParameterError naming the parameter; and the parameters import without
build123d, so the command line can build its parser from them at once.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from joint_strategies import ball_sockets, hinges, sliders

from kernel.core.parameters import ParameterError
from kernel.core.tolerances import TOLERANCES
from kernel.print_in_place.parameters import JOINT_TYPES, BallSocket, Hinge, Slider

# --- indirect parameters equal the table formulas


@given(hinges())
def test_hinge_indirect_parameters_follow_table_2_2(hinge):
    r, length, c = hinge.radius, hinge.length, hinge.clearance
    n = math.ceil(length / (2 * r))
    assert hinge.pin_length == pytest.approx(length + 2 * c)
    assert hinge.pin_radius == pytest.approx(0.2 * r)
    assert hinge.bore_radius == pytest.approx(0.2 * r + c)
    assert hinge.knuckle_count == n
    assert hinge.knuckle_length == pytest.approx((length - c * (n - 1)) / n)
    assert hinge.rotation_limit_length == pytest.approx(0.1 * hinge.knuckle_length)


@given(ball_sockets())
def test_ball_socket_indirect_parameters_follow_table_2_3(ball):
    r, c = ball.radius, ball.clearance
    d = 2 * c
    assert ball.wall_thickness == pytest.approx(d)
    assert ball.socket_inner_radius == pytest.approx(r - d)
    assert ball.ball_radius == pytest.approx(r - d - c)
    assert ball.socket_inner_radius - ball.ball_radius == pytest.approx(c)
    assert ball.pin_radius == pytest.approx(0.1 * r)


@given(sliders())
def test_slider_indirect_parameters_follow_table_2_4(slider):
    width, height, c = slider.width, slider.height, slider.clearance
    d = 2 * c
    assert slider.wall_thickness == pytest.approx(d)
    assert slider.pin_width == pytest.approx(0.33 * width)
    assert slider.slider_width == pytest.approx(width - 2 * (c + d))
    assert slider.slider_height == pytest.approx(height - 2 * (c + d))


def test_user_overrides_replace_the_defaults():
    assert Hinge(notch_length=0.7, min_angle=-90, max_angle=90).rotation_limit_length == 0.7
    assert BallSocket(socket_thickness=1.0).wall_thickness == 1.0
    assert Slider(rail_thickness=1.2).wall_thickness == 1.2


# --- bad input: ValueError naming the parameter and the rule


BAD_INPUT = [
    (Hinge, dict(clearance=0.0), "clearance", "must be > 0"),
    (Hinge, dict(clearance=-0.2), "clearance", "must be > 0"),
    (Hinge, dict(radius=0.5, clearance=0.5), "radius", "too small for pin plus clearance"),
    (Hinge, dict(radius=1.0, clearance=0.5, length=10, leaf_thickness=1, leaf_width=5), "radius", "pin wall too thin"),
    (Hinge, dict(min_angle=40, max_angle=20), "max_angle", "must be > min_angle"),
    (Hinge, dict(min_angle=30, max_angle=30), "max_angle", "must be > min_angle"),
    (Hinge, dict(length=9.0), "length", "too short for one knuckle"),
    (Hinge, dict(radius=math.nan), "radius", "finite"),
    (Hinge, dict(length="40"), "length", "must be a number"),
    (Hinge, dict(min_angle=-90, max_angle=179), "max_angle", "where the leaves collide"),
    (Hinge, dict(min_angle=-90, max_angle=5), "max_angle", "printed pose keeps clearance"),
    (Hinge, dict(min_angle=-90, max_angle=90, notch_length=5.0), "notch_length", "must fit in a knuckle"),
    (Hinge, dict(leaf_thickness=12), "leaf_thickness", "barrel diameter"),
    (BallSocket, dict(clearance=0), "clearance", "must be > 0"),
    (BallSocket, dict(radius=1.5, clearance=0.5, pin_length=3), "radius", "too small for pin plus clearance"),
    (BallSocket, dict(socket_thickness=0.1), "socket_thickness", "pin wall too thin"),
    (BallSocket, dict(min_angle=10, max_angle=-10), "max_angle", "must be > min_angle"),
    (BallSocket, dict(min_angle=-70, max_angle=70), "max_angle", "releases the ball"),
    (BallSocket, dict(min_angle=5, max_angle=40), "min_angle", "printed pose"),
    (BallSocket, dict(pin_length=math.inf), "pin_length", "finite"),
    (BallSocket, dict(radius="5"), "radius", "must be a number"),
    (BallSocket, dict(pin_length=4), "pin_length", "leaves the socket"),
    (Slider, dict(clearance=-1), "clearance", "must be > 0"),
    (Slider, dict(width=3), "width", "too small for pin plus clearance"),
    (Slider, dict(rail_thickness=0.1), "rail_thickness", "pin wall too thin"),
    (Slider, dict(height=2), "height", "too small"),
    (Slider, dict(length=11), "length", "rail too short"),
    (Slider, dict(initial_translation=0.0), "initial_translation", "must be within"),
    (Slider, dict(width=math.nan), "width", "finite"),
    (Slider, dict(slider_length="ten"), "slider_length", "must be a number"),
    # limits on the work (kernel.core.limits, kernel.print_in_place.parameters.MAXIMUM_KNUCKLES) and huge or odd numbers
    (Hinge, dict(length=100000), "length", "must be <= 1000 mm"),
    (Hinge, dict(length=600), "length", "knuckles, more than the 50"),
    (Hinge, dict(radius=10**400), "radius", "finite"),
    (Hinge, dict(radius=2000.0), "radius", "MAXIMUM_PART_SIZE_MM"),
    (Hinge, dict(radius=np.bool_(True)), "radius", "must be a number"),
    (Hinge, dict(min_angle=-math.inf), "min_angle", "finite"),
    (BallSocket, dict(min_angle=-180, max_angle=180), "max_angle", "each tilt must stay within"),
    (BallSocket, dict(min_angle=-100, max_angle=20), "min_angle", "upper hemisphere"),
    (BallSocket, dict(radius=10**400), "radius", "finite"),
    (Slider, dict(length=1e9), "length", "MAXIMUM_PART_SIZE_MM"),
]


@pytest.mark.parametrize("joint_type, values, name, rule", BAD_INPUT, ids=lambda item: str(item) if isinstance(item, str) else None)
def test_bad_input_names_the_parameter_and_the_rule(joint_type, values, name, rule):
    with pytest.raises(ValueError) as caught:
        joint_type(**values)
    assert isinstance(caught.value, ParameterError)
    assert caught.value.name == name
    assert rule in str(caught.value)
    assert str(caught.value).startswith(f"{name} = ")


@pytest.mark.parametrize("joint_type, values", [
    (Hinge, dict(radius=np.int64(5), length=np.float32(40.0), clearance=np.float64(0.3), min_angle=np.int32(-90), max_angle=90)),
    (BallSocket, dict(radius=np.int64(5), min_angle=np.float32(-30.0))),
    (Slider, dict(width=np.int64(12), initial_translation=np.int16(5))),
])
def test_numpy_scalars_are_numbers_and_stored_as_floats(joint_type, values):
    joint, plain = joint_type(**values), joint_type(**{name: float(value) for name, value in values.items()})
    assert joint == plain
    assert all(type(getattr(joint, name)) is float for name in values)


def test_the_ball_socket_range_rule_names_the_tilt_it_needs():
    """The printed pose needs a margin on both sides: the message gives it, and the margin is the boundary."""
    ball = BallSocket()
    margin = ball.rest_margin_angle
    assert 0 < margin < 30
    with pytest.raises(ParameterError, match=f"min_angle must be <= -{margin:.4g} deg"):
        BallSocket(min_angle=-0.9 * margin, max_angle=30)
    assert BallSocket(min_angle=-1.01 * margin, max_angle=30).rest_clearance >= ball.clearance - TOLERANCES.distance


def test_parameters_import_no_b_rep_library():
    """The joints' parameters, JOINT_TYPES and the motion load without build123d or OCP (a fresh interpreter)."""
    probe = ("import sys; import kernel.print_in_place.motion; from kernel.print_in_place.parameters import JOINT_TYPES; "
             "JOINT_TYPES['hinge'](); "
             "print(sorted(name for name in ('build123d', 'OCP', 'trimesh', 'scipy') if name in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "[]"
    assert JOINT_TYPES == {"hinge": Hinge, "ball_socket": BallSocket, "slider": Slider}
