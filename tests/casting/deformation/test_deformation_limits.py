"""The limitations of seed 000 §7.1: linked parts and air pockets, found in closed form."""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest

from kernel.casting.analysis.castability import CastState
from kernel.casting.deformation.limits import air_pockets, limitations, linked_parts, linking_number
from kernel.mesh.manifold import to_arrays, union

UP, DOWN = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)


def _torus(major=10.0, minor=3.0):
    return manifold3d.Manifold.revolve(manifold3d.CrossSection.circle(minor, 20).translate((major, 0.0)), 40)


def test_linking_number_of_square_loops():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    through = np.array([[0.5, 0.5, -1], [0.5, 0.5, 1], [0.5, 3, 1], [0.5, 3, -1]], dtype=float)
    beside = through + (3.0, 0.0, 0.0)
    assert linking_number(square, through) == pytest.approx(1.0, abs=1e-9)
    assert linking_number(square, through[::-1]) == pytest.approx(-1.0, abs=1e-9)
    assert linking_number(square, beside) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(
    "second, linked",
    [
        (_torus().rotate((90, 0, 0)).translate((10.0, 0.0, 0.0)), True),  # Hopf link
        (_torus().translate((40.0, 0.0, 0.0)), False),  # side by side
        (manifold3d.Manifold.sphere(4.0, 24), False),  # a ball in the hole, not linked
    ],
)
def test_linked_parts(second, linked):
    vertices, faces = to_arrays(union([_torus(), second]))
    assert bool(linked_parts(vertices, faces)) is linked


def test_an_upturned_cup_on_the_plane_holds_an_air_pocket():
    cup = (manifold3d.Manifold.sphere(10.0, 48) - manifold3d.Manifold.sphere(8.0, 48)).trim_by_plane((0, 0, 1), -2.0)
    vertices, faces = to_arrays(cup)
    state = CastState(vertices, faces, UP, 0.0, UP, DOWN)
    (side, volume), = air_pockets(state)
    inner = manifold3d.Manifold.sphere(8.0, 48).trim_by_plane((0, 0, 1), 0.0).volume()
    assert side == 1 and volume == pytest.approx(inner, rel=1e-9)
    assert "air pockets" in limitations(state)[0]
    sphere = to_arrays(manifold3d.Manifold.sphere(10.0, 32))
    assert limitations(CastState(*sphere, UP, 0.0, UP, DOWN)) == []
