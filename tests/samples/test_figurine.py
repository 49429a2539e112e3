"""The built-in figurine: a valid closed cast, castable exactly at z = 0, and only there."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.casting.analysis.castability import CastState, castability_energy
from kernel.casting.analysis.search import optimal_plane
from kernel.mesh.io import check_mesh
from kernel.samples.figurine import FIGURINE_PLANE, figurine


def test_figurine_is_a_valid_cast():
    vertices, faces = figurine()
    assert check_mesh(vertices, faces).problems() == []
    size = np.ptp(vertices, axis=0)
    assert size == pytest.approx([57.0, 74.8, 22.0], abs=0.5)


def test_figurine_is_castable_at_its_plane_and_the_search_finds_it():
    vertices, faces = figurine(segments=32)
    normal, offset = np.array(FIGURINE_PLANE[:3]), FIGURINE_PLANE[3]
    assert castability_energy(CastState(vertices, faces, normal, offset, normal, -normal)) == 0.0
    result = optimal_plane(vertices, faces)
    assert result.energy == 0.0 and not result.violating.any()
    assert abs(result.state.plane_normal @ normal) == pytest.approx(1.0, abs=1e-9)
    assert result.state.plane_offset == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("normal", [(1, 0, 0), (0, 1, 0), (0.6, 0, 0.8)])
def test_other_planes_leave_undercuts(normal):
    """The ears and limbs make the plane matter: across them the energy is positive."""
    vertices, faces = figurine(segments=32)
    normal = np.array(normal, dtype=float)
    assert castability_energy(CastState(vertices, faces, normal, 0.0, normal, -normal)) > 1.0
