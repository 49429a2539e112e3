"""Joining parts: keep-outs cover the clearance zone; joined parts are valid,
disjoint and at least c apart, whether the parts had a gap or touched."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest

from kernel.brep.tessellate import solid_to_mesh
from kernel.core.errors import GeometryError
from kernel.core.tolerances import TOLERANCES
from kernel.print_in_place.attach import join_parts, joined_part
from kernel.print_in_place.clearance import common_volume, minimum_distance
from kernel.print_in_place.parameters import BallSocket, Hinge, Slider

JOINTS = [Hinge(min_angle=-90, max_angle=90), Hinge(), BallSocket(), Slider()]


@pytest.mark.parametrize("joint", JOINTS, ids=["hinge-limited", "hinge", "ball", "slider"])
@pytest.mark.parametrize("side", ["A", "B"])
def test_keep_out_holds_every_point_within_c_of_the_body(joint, side):
    result = joint.build()
    body, keep_out = (result.part_a, result.keep_out_a) if side == "A" else (result.part_b, result.keep_out_b)
    mesh = solid_to_mesh(body, linear_deflection=0.05)
    rng = np.random.default_rng(7)
    chosen = rng.choice(len(mesh.vertices), size=min(150, len(mesh.vertices)), replace=False)
    pushed = mesh.vertices[chosen] + 0.9 * joint.clearance * mesh.vertex_normals[chosen]
    for point in pushed:
        vertex = bd.Vertex(*point)
        assert minimum_distance(vertex, body) < joint.clearance
        assert any(solid.is_inside(bd.Vector(*point)) for solid in keep_out), f"{point} within c of {side} not covered"


def _plates(gap: float) -> tuple[bd.Solid, bd.Solid]:
    """Two 3 mm plates in y = 0, either side of the z axis, ``gap`` apart (mm)."""
    left = bd.Solid.make_box(40 - gap / 2, 3, 40).moved(bd.Location((-40, -1.5, -20)))
    right = bd.Solid.make_box(40 - gap / 2, 3, 40).moved(bd.Location((gap / 2, -1.5, -20)))
    return left, right


def _assert_joined(joined_a, joined_b, result, clearance):
    for joined, body in ((joined_a, result.part_a), (joined_b, result.part_b)):
        assert joined.is_valid and len(joined.solids()) == 1
        assert common_volume(joined, body) == pytest.approx(body.volume, rel=1e-6)  # the joint half is all there
    assert common_volume(joined_a, joined_b) == 0.0
    assert minimum_distance(joined_a, joined_b) >= clearance - TOLERANCES.distance


@pytest.mark.parametrize("gap", [4.0, 0.0], ids=["with-gap", "touching"])
def test_hinge_joins_two_plates(gap):
    hinge = Hinge(radius=5, length=40, clearance=0.3, min_angle=-90, max_angle=90)
    result = hinge.build()
    left, right = _plates(gap)
    joined_a, joined_b = join_parts(result, left, right, hinge.clearance)
    _assert_joined(joined_a, joined_b, result, hinge.clearance)
    assert joined_a.volume < left.volume + result.part_a.volume


def test_ball_joins_a_base_and_an_arm():
    ball = BallSocket(radius=6, pin_length=14)
    result = ball.build()
    base = bd.Solid.make_box(30, 30, 10).moved(bd.Location((-15, -15, -15)))
    arm = bd.Solid.make_box(10, 10, 20).moved(bd.Location((-5, -5, 10)))
    joined_a, joined_b = join_parts(result, base, arm, ball.clearance)
    _assert_joined(joined_a, joined_b, result, ball.clearance)


def test_slider_joins_a_block_and_a_carriage():
    slider = Slider()
    result = slider.build()
    block = bd.Solid.make_box(60, 30, 10).moved(bd.Location((-30, -15, -12)))
    carriage = bd.Solid.make_box(12, 20, 6).moved(bd.Location((-11, -10, 6)))
    joined_a, joined_b = join_parts(result, block, carriage, slider.clearance)
    _assert_joined(joined_a, joined_b, result, slider.clearance)


def test_a_joint_half_away_from_its_part_is_refused():
    result = Hinge().build()
    far_left, right = _plates(4.0)
    with pytest.raises(GeometryError, match="reaches into part A"):
        joined_part(result, "A", far_left.moved(bd.Location((-100, 0, 0))), right, 0.3)


def test_unknown_side_is_refused():
    result = Slider().build()
    block, carriage = _plates(2.0)
    with pytest.raises(ValueError, match="side = 'C'"):
        joined_part(result, "C", block, carriage, 0.3)
