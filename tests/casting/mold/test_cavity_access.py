"""Every cavity poured: bodies of a cast, and the flood of a closed mold from outside.

Molds are built here by hand (a block minus a sphere, cut at z = 0, with or
without a channel), so the check is tried on molds the mold box would never
make: a sealed cavity must be found, an open one reached through its mouth,
whose area is the channel polygon's (closed form).
"""

from __future__ import annotations

import math

import manifold3d
import numpy as np
import pytest

from kernel.casting.mold.cavity_access import cast_bodies, cavity_access, check_reachable
from kernel.core.errors import GeometryError
from kernel.mesh.manifold import to_arrays, union
from kernel.mesh.primitives import signed_volume

BLOCK = manifold3d.Manifold.cube((60.0, 40.0, 40.0), True)
SPHERE = manifold3d.Manifold.sphere(8.0, 48)
SIDES = 16
RADIUS = 2.0


def _halves(block, cavities, channels=()):
    """The block minus the cavities and channels, cut at z = 0: two halves that close."""
    mold = block - union([*cavities, *channels])
    return [mold.trim_by_plane((0.0, 0.0, 1.0), 0.0), mold.trim_by_plane((0.0, 0.0, -1.0), 0.0)]


def _channel_up(x: float) -> manifold3d.Manifold:
    """A cylinder from the centre of a sphere at (x, 0, 0) out through the block's +y face."""
    return manifold3d.Manifold.cylinder(30.0, RADIUS, RADIUS, SIDES).rotate((-90.0, 0.0, 0.0)).translate((x, 0.0, 0.0))


def test_a_sealed_cavity_is_found_and_refused_naming_it():
    access = cavity_access(BLOCK, _halves(BLOCK, [SPHERE]), {"body 1": SPHERE})
    assert not access.reachable and access.pieces == 1
    (body,) = access.bodies
    assert body.opening_area == 0.0 and body.volume == pytest.approx(SPHERE.volume())
    with pytest.raises(GeometryError, match=r"sealed cavity: body 1 \(21\d\d mm\^3\) can.t be poured"):
        check_reachable(access)


def test_a_channel_reaches_the_cavity_through_a_mouth_of_its_polygon_area():
    access = cavity_access(BLOCK, _halves(BLOCK, [SPHERE], [_channel_up(0.0)]), {"body 1": SPHERE})
    assert access.reachable and access.pieces == 1 and access.sealed_volume == 0.0
    mouth = 0.5 * SIDES * RADIUS**2 * math.sin(2 * math.pi / SIDES)
    assert access.bodies[0].opening_area == pytest.approx(mouth, rel=1e-9)
    check_reachable(access)


def test_of_two_cavities_only_the_one_without_a_channel_is_sealed():
    left, right = SPHERE.translate((-15.0, 0.0, 0.0)), SPHERE.translate((15.0, 0.0, 0.0))
    access = cavity_access(BLOCK, _halves(BLOCK, [left, right], [_channel_up(-15.0)]), {"left": left, "right": right})
    assert access.pieces == 2 and [body.reachable for body in access.bodies] == [True, False]
    with pytest.raises(GeometryError, match="sealed cavity: right") as raised:
        check_reachable(access)
    assert "left" not in str(raised.value)


def test_a_closed_pocket_holding_no_body_is_a_sealed_gap():
    pocket = manifold3d.Manifold.cube((4.0, 3.0, 2.0), True).translate((20.0, -10.0, 0.0))
    halves = _halves(BLOCK, [SPHERE, pocket], [_channel_up(0.0)])
    access = cavity_access(BLOCK, halves, {"body 1": SPHERE})
    assert access.reachable and access.pieces == 2
    assert access.sealed_volume == pytest.approx(24.0, rel=1e-9)


def test_the_bodies_of_a_cast_are_its_connected_pieces_largest_first():
    small, large = manifold3d.Manifold.sphere(5.0, 32), manifold3d.Manifold.sphere(9.0, 32).translate((30.0, 0.0, 0.0))
    vertices, faces = to_arrays(small + large)
    bodies = cast_bodies(vertices, faces)
    assert len(bodies) == 2 and sum(map(len, bodies)) == len(faces)
    volumes = [signed_volume(vertices, faces[body]) for body in bodies]
    assert volumes == pytest.approx([large.volume(), small.volume()], rel=1e-12)


def test_a_hollow_shell_is_refused():
    outer, inner = (to_arrays(manifold3d.Manifold.sphere(radius, 32)) for radius in (15.0, 8.0))
    vertices = np.vstack([outer[0], inner[0]])
    faces = np.vstack([outer[1], inner[1][:, ::-1] + len(outer[0])])  # the inner surface faces into the void
    with pytest.raises(GeometryError, match="hollow: 1 of its 2 surface pieces .* 16 x 16 x 16 mm.*Fill the void"):
        cast_bodies(vertices, faces)


def test_signed_volume_of_a_box_and_of_it_inside_out():
    vertices, faces = to_arrays(manifold3d.Manifold.cube((2.0, 3.0, 5.0)).translate((100.0, -50.0, 7.0)))
    assert signed_volume(vertices, faces) == pytest.approx(30.0, rel=1e-12)
    assert signed_volume(vertices, faces[:, ::-1]) == pytest.approx(-30.0, rel=1e-12)
