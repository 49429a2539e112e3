"""Mesh primitives against closed forms: kernel.mesh.primitives."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kernel.core.parameters import ParameterError
from kernel.mesh.primitives import (
    boundary_edges,
    boundary_loops,
    checked_mesh_arrays,
    face_areas,
    face_normals,
    signed_volume,
    tet_volumes,
)


def _unit_cube() -> trimesh.Trimesh:
    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    cube.apply_translation((0.5, 0.5, 0.5))
    return cube


def _disk(sections: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A flat fan of ``sections`` triangles around the origin, radius 1, facing +z."""
    angles = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    vertices = np.vstack([[0.0, 0.0, 0.0], np.column_stack([np.cos(angles), np.sin(angles), np.zeros(sections)])])
    rim = np.arange(1, sections + 1)
    return vertices, np.column_stack([np.zeros(sections, dtype=int), rim, np.roll(rim, -1)])


def test_unit_cube_encloses_volume_one_and_its_inverse_minus_one():
    cube = _unit_cube()
    assert signed_volume(cube.vertices, cube.faces) == pytest.approx(1.0, abs=1e-14)
    assert signed_volume(cube.vertices, cube.faces[:, ::-1]) == pytest.approx(-1.0, abs=1e-14)
    far = cube.vertices + 1e6  # the same cube a kilometre away: the centred sum keeps its digits
    assert signed_volume(far, cube.faces) == pytest.approx(1.0, abs=1e-9)
    assert signed_volume(cube.vertices, np.zeros((0, 3), dtype=int)) == 0.0


def test_corner_tetrahedron_has_volume_one_sixth_positive_when_positively_oriented():
    vertices = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    assert tet_volumes(vertices, np.array([[0, 1, 2, 3]])) == pytest.approx([1.0 / 6.0], abs=1e-15)
    assert tet_volumes(vertices, np.array([[0, 2, 1, 3]])) == pytest.approx([-1.0 / 6.0], abs=1e-15)
    assert tet_volumes(vertices * 2.0, np.array([[0, 1, 2, 3]])) == pytest.approx([8.0 / 6.0])


def test_axis_aligned_box_has_axis_normals_outward_and_its_face_areas():
    box = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    normals = face_normals(box.vertices, box.faces)
    centres = box.vertices[box.faces].mean(axis=1)
    assert np.abs(normals).max(axis=1) == pytest.approx(1.0, abs=1e-15)  # each along one axis
    assert np.count_nonzero(np.abs(normals) > 0.5, axis=0).tolist() == [4, 4, 4]  # two triangles on each of two faces
    assert (np.einsum("ij,ij->i", normals, centres) > 0).all()  # outward
    areas = face_areas(box.vertices, box.faces)
    assert areas.sum() == pytest.approx(2 * (1 * 2 + 2 * 3 + 1 * 3))
    along = np.argmax(np.abs(normals), axis=1)
    assert areas[along == 2] == pytest.approx(np.full(4, 1.0))  # the 1 x 2 faces, in two triangles each


def test_a_degenerate_face_has_a_zero_normal_and_area():
    vertices = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    assert (face_normals(vertices, np.array([[0, 1, 2]])) == 0).all()
    assert face_areas(vertices, np.array([[0, 1, 2]])) == pytest.approx([0.0])


def test_a_disk_has_one_boundary_loop_its_rim_in_winding_order():
    vertices, faces = _disk(12)
    edges = boundary_edges(faces)
    assert len(edges) == 12 and set(edges[:, 0].tolist()) == set(range(1, 13))
    [loop] = boundary_loops(faces)
    assert sorted(loop.tolist()) == list(range(1, 13))
    turning = np.cross(vertices[loop] - vertices[np.roll(loop, 1)], vertices[np.roll(loop, -1)] - vertices[loop])[:, 2]
    assert (turning > 0).all()  # counter-clockwise seen from +z: the disk on the loop's left


def test_a_closed_surface_has_no_boundary_and_an_annulus_two_loops():
    cube = _unit_cube()
    assert len(boundary_edges(cube.faces)) == 0 and boundary_loops(cube.faces) == []
    annulus = trimesh.creation.annulus(r_min=1.0, r_max=2.0, height=1.0)
    top = annulus.faces[(annulus.vertices[annulus.faces][:, :, 2] > 0.49).all(axis=1)]
    assert len(boundary_loops(top)) == 2


def test_checked_mesh_arrays_returns_float_and_int64_arrays():
    vertices, faces = checked_mesh_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.array([[0, 1, 2]], dtype=np.int32))
    assert vertices.dtype == np.float64 and faces.dtype == np.int64 and faces.shape == (1, 3)


@pytest.mark.parametrize(
    "vertices, faces, settings, message",
    [
        (np.zeros((3, 2)), [[0, 1, 2]], {}, r"vertices = \(3, 2\): must have shape \(n, 3\)"),
        (np.zeros((3, 3)), [[0, 1, 2, 0]], {}, r"faces = \(1, 4\): must have shape \(m, 3\)"),
        (np.zeros((3, 3)), np.zeros((0, 3), dtype=int), {"min_faces": 1}, r"m >= 1"),
        (np.zeros((3, 3)), [[0.0, 1.0, 2.0]], {}, "faces = dtype.*must be integers"),
        (np.full((3, 3), np.inf), [[0, 1, 2]], {}, "vertices = 'non-finite': must be finite"),
        (np.zeros((3, 3)), [[0, 1, 3]], {}, r"faces = \(0, 3\): must index the 3 vertices"),
        (np.zeros((3, 3)), [[-1, 1, 2]], {"name": "first mesh"}, r"first mesh faces = \(-1, 2\): must index"),
    ],
)
def test_bad_arrays_are_refused_with_a_value_error_naming_the_defect(vertices, faces, settings, message):
    with pytest.raises(ParameterError, match=message) as raised:
        checked_mesh_arrays(vertices, faces, **settings)
    assert isinstance(raised.value, ValueError)
