"""Cutting a surface along a plane: closed, same volume, nothing straddles."""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest

from kernel.mesh.io import check_mesh
from kernel.mesh.manifold import to_arrays
from kernel.mesh.plane_split import split_at_plane


@pytest.mark.parametrize("solid", [manifold3d.Manifold.cube((40.0, 8.0, 8.0), True).rotate((0.0, 30.0, 0.0)), manifold3d.Manifold.sphere(10.0, 40).rotate((10.0, 20.0, 0.0))])
@pytest.mark.parametrize("offset", [0.0, 1.3])
def test_split_keeps_the_surface_and_leaves_no_straddling_face(solid, offset):
    vertices, faces = to_arrays(solid)
    normal = np.array([0.0, 0.0, 1.0])
    cut_vertices, cut_faces, on_plane = split_at_plane(vertices, faces, normal, offset)
    check = check_mesh(cut_vertices, cut_faces)
    assert check.problems() == [] and check.volume == pytest.approx(solid.volume(), rel=1e-12)
    heights = cut_vertices[cut_faces] @ normal - offset
    assert not ((heights > 1e-12).any(axis=1) & (heights < -1e-12).any(axis=1)).any()
    assert cut_vertices[on_plane] @ normal == pytest.approx(np.full(on_plane.sum(), offset), abs=1e-12)
    assert on_plane.sum() > 0
