"""B-rep to mesh: closed, outward, and volumes within the deflection."""

from __future__ import annotations

import math

import build123d as bd
import pytest

from kernel.brep.tessellate import solid_to_mesh


def test_box_mesh_is_exact():
    mesh = solid_to_mesh(bd.Solid.make_box(3, 4, 5))
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(60.0, rel=1e-12)


@pytest.mark.parametrize("radius", [0.5, 4.0, 25.0])
def test_sphere_mesh_is_closed_at_the_poles_and_close_in_volume(radius):
    mesh = solid_to_mesh(bd.Solid.make_sphere(radius), linear_deflection=0.01)
    assert mesh.is_watertight and mesh.volume > 0
    # The mesh is inscribed, and OCCT keeps its chordal error near the 0.01 mm
    # deflection (not strictly: up to about 1.5x measured), so it loses less
    # than a shell 0.02 mm thick.
    exact = 4 / 3 * math.pi * radius**3
    shell = 4 * math.pi * radius**2 * 0.02
    assert exact - shell <= mesh.volume <= exact
