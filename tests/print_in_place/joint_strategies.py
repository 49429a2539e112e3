"""Hypothesis strategies over realistic joints (clearance 0.1-0.6 mm, radius 2-20 mm), shared by the joint tests."""

from __future__ import annotations

import math

from hypothesis import strategies as st

from kernel.print_in_place.parameters import BallSocket, Hinge, Slider

clearances = st.floats(0.1, 0.6)


# --- strategies over realistic ranges (clearance 0.1-0.6 mm, radius 2-20 mm)


@st.composite
def hinges(draw) -> Hinge:
    clearance = draw(clearances)
    radius = draw(st.floats(max(2.0, 2.6 * clearance), 20.0))
    length = radius * draw(st.floats(2.05, 8.0))
    leaf = dict(
        leaf_width=radius * draw(st.floats(1.5, 4.0)) + 2 * clearance,
        leaf_thickness=radius * draw(st.floats(0.2, 1.2)),
    )
    free = Hinge(radius=radius, length=length, clearance=clearance, **leaf)
    if not draw(st.booleans()):
        return free
    margin, leaf_limit = free.rest_margin_angle, free.leaf_limit_angle
    lower = -draw(st.floats(margin + 0.5, leaf_limit))
    upper = draw(st.floats(margin + 0.5, leaf_limit))
    return Hinge(radius=radius, length=length, clearance=clearance, min_angle=lower, max_angle=upper, **leaf)


@st.composite
def ball_sockets(draw) -> BallSocket:
    clearance = draw(clearances)
    radius = draw(st.floats(max(2.0, 5 * clearance), 20.0))
    pin_length = radius * draw(st.floats(1.3, 3.0))
    socket_inner = radius - 2 * clearance
    pin_radius = 0.1 * radius
    rim = math.degrees(math.asin(pin_radius / socket_inner))
    widest = math.degrees(math.acos(0.5 + 0.75 * clearance / socket_inner))
    rest_min = math.degrees(math.asin((pin_radius + clearance) / socket_inner)) - rim
    widest_range = 2 * (widest - rim) - 0.5
    total = draw(st.floats(2 * rest_min + 0.5, max(2 * rest_min + 0.5, widest_range)))
    reach = 89.5 - rim  # the opening stays in the upper hemisphere
    lowest, highest = max(rest_min + 0.25, total - reach), min(total - rest_min - 0.25, reach)
    upper = lowest + draw(st.floats(0.0, 1.0)) * (highest - lowest)
    return BallSocket(radius=radius, pin_length=pin_length, clearance=clearance, min_angle=upper - total, max_angle=upper)


@st.composite
def sliders(draw) -> Slider:
    clearance = draw(clearances)
    width = draw(st.floats(12 * clearance + 1.0, 40.0))
    height = draw(st.floats(7 * clearance + 1.0, 30.0))
    slider_length = draw(st.floats(2.0, 30.0))
    room = draw(st.floats(2 * clearance + 0.5, 60.0))
    length = slider_length + 4 * clearance + room
    room = length - 4 * clearance - slider_length  # as the slider computes it, rounding included
    start = min(clearance + draw(st.floats(0.0, 1.0)) * (room - 2 * clearance), room - clearance)
    return Slider(
        width=width, height=height, length=length, slider_length=slider_length, clearance=clearance, initial_translation=start
    )
