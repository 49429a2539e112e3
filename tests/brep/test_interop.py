"""CadQuery interop. The ``cadquery`` tests run in the second environment
(.venv-cadquery: build123d 0.12 + CadQuery 2.8); the others where CadQuery is absent."""

from __future__ import annotations

import importlib.util
import math

import pytest

from kernel.brep.interop import to_cadquery
from kernel.print_in_place.parameters import BallSocket, Hinge, Slider

HAS_CADQUERY = importlib.util.find_spec("cadquery") is not None


@pytest.mark.cadquery
@pytest.mark.skipif(not HAS_CADQUERY, reason="runs in .venv-cadquery (scripts/test.sh)")
@pytest.mark.parametrize("joint", [Hinge(min_angle=-90, max_angle=90), BallSocket(), Slider()], ids=["hinge", "ball", "slider"])
def test_joint_bodies_cross_to_cadquery_unchanged(joint):
    import cadquery

    result = joint.build()
    for body in (result.part_a, result.part_b):
        shape = to_cadquery(body)
        assert isinstance(shape, cadquery.Solid)
        assert shape.isValid()
        assert shape.Volume() == pytest.approx(body.volume, rel=1e-12)
        assert shape.wrapped.IsSame(body.wrapped)
    if isinstance(joint, Hinge):  # CadQuery keeps modelling with it: a screw hole through leaf A
        hole = cadquery.Workplane("XZ").center(-10, 0).circle(1.0).extrude(10, both=True).val()
        drilled = to_cadquery(result.part_a).cut(hole)
        assert drilled.isValid()
        assert drilled.Volume() == pytest.approx(result.part_a.volume - math.pi * 1.0**2 * joint.leaf_thickness, rel=1e-6)


@pytest.mark.skipif(HAS_CADQUERY, reason="checks the message shown where CadQuery is missing")
def test_missing_cadquery_says_how_to_install_it():
    with pytest.raises(ImportError, match=r"pip install 'fabkernel\[cadquery\]'"):
        to_cadquery(Slider().build().part_a)


@pytest.mark.cadquery
@pytest.mark.parametrize("value", [None, 3.0, "solid"])
def test_non_shapes_are_refused(value):
    with pytest.raises(TypeError, match="build123d shape"):
        to_cadquery(value)
