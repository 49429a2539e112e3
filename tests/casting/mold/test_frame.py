"""The mold frame and the parting line: closed forms on spheres, boxes and polylines."""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest

from kernel.casting.mold.frame import default_up, first_crossing_above, highest_in_strip, highest_point, local_maxima, mold_frame, nearest_point, parting_segments
from kernel.core.errors import GeometryError
from kernel.mesh.manifold import to_arrays


def _sphere(radius=10.0, segments=64):
    return to_arrays(manifold3d.Manifold.sphere(radius, segments))


@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 0, 0), (0.3, -0.5, 0.8), (0, 0, -1)])
def test_frame_is_orthonormal_right_handed_and_on_the_plane(normal):
    vertices, _ = _sphere()
    frame = mold_frame(vertices + (1.0, 2.0, 3.0), normal, 2.5)
    rotation = frame.rotation
    assert rotation @ rotation.T == pytest.approx(np.eye(3), abs=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    assert frame.normal @ frame.origin == pytest.approx(2.5)
    points = np.random.default_rng(1).normal(size=(5, 3))
    assert frame.to_world(frame.to_local(points)) == pytest.approx(points)


def test_default_pour_direction_is_up_unless_the_plane_is_horizontal():
    vertices = to_arrays(manifold3d.Manifold.cube((40.0, 5.0, 1.0), True))[0]
    assert default_up(vertices, (1, 0, 0)) == pytest.approx([0, 0, 1])
    assert default_up(vertices, (0, 0, 1)) == pytest.approx([1, 0, 0])  # longest in-plane extent
    with pytest.raises(ValueError, match="pour direction .* must not be along the plane normal"):
        mold_frame(vertices, (0, 0, 1), 0.0, up=(0, 0, 1))


@pytest.mark.parametrize("height", [0.0, 4.0, -7.5])
def test_section_of_a_sphere_is_its_circle(height):
    vertices, faces = _sphere(10.0, 128)
    frame = mold_frame(vertices, (0, 0, 1), height, up=(0, 1, 0))
    segments = parting_segments(vertices, faces, frame)
    radius = np.sqrt(100.0 - height**2)
    distances = np.linalg.norm(segments.reshape(-1, 2) - frame.to_local(np.zeros((1, 3)))[0, :2], axis=1)
    assert distances.max() == pytest.approx(radius, rel=1e-3) and distances.min() > 0.99 * radius * np.cos(np.pi / 64)
    centre = frame.to_local(np.zeros((1, 3)))[0, :2]
    assert highest_point(segments) == pytest.approx(centre + (0.0, radius), abs=1e-3 * radius)


def test_a_flat_face_in_the_plane_gives_its_rim():
    box = manifold3d.Manifold.cube((40.0, 20.0, 8.0)).translate((-20.0, -10.0, 0.0))
    vertices, faces = to_arrays(box)
    frame = mold_frame(vertices, (0, 0, 1), 8.0, up=(0, 1, 0))
    points = parting_segments(vertices, faces, frame).reshape(-1, 2) + frame.to_local(np.zeros((1, 3)))[0, :2]
    assert np.abs(points).max(axis=0) == pytest.approx([20.0, 10.0])
    on_rim = np.isclose(np.abs(points[:, 0]), 20.0) | np.isclose(np.abs(points[:, 1]), 10.0)
    assert on_rim.all()


def test_a_plane_that_misses_the_cast_is_refused():
    vertices, faces = _sphere()
    with pytest.raises(GeometryError, match="does not meet the cast"):
        parting_segments(vertices, faces, mold_frame(vertices, (0, 0, 1), 11.0))


def test_crossing_above_and_local_maxima_of_a_two_peaked_outline():
    # A closed "M": peaks at (-1, 3) and (1, 2), a valley at (0, 1), base from -2 to 2.
    outline = np.array([(-2, 0), (-1, 3), (0, 1), (1, 2), (2, 0), (-2, 0)], dtype=float)
    segments = np.stack([outline[:-1], outline[1:]], axis=1)
    assert first_crossing_above(segments, np.array([0.0, 0.0])) == pytest.approx(1.0)
    assert first_crossing_above(segments, np.array([0.5, 0.0])) == pytest.approx(1.5)
    assert first_crossing_above(segments, np.array([-1.0, 3.0])) is None
    assert highest_point(segments) == pytest.approx([-1, 3])
    assert nearest_point(segments, np.array([0.9, 2.5])) == pytest.approx([1, 2])
    maxima = local_maxima(segments, radius=1.2)
    assert maxima.tolist() == [[-1.0, 3.0], [1.0, 2.0]]
    assert local_maxima(segments, radius=3.0).tolist() == [[-1.0, 3.0]]


def test_highest_point_in_a_strip_of_a_two_peaked_outline():
    outline = np.array([(-2, 0), (-1, 3), (0, 1), (1, 2), (2, 0), (-2, 0)], dtype=float)
    segments = np.stack([outline[:-1], outline[1:]], axis=1)
    assert highest_in_strip(segments, -0.5, 0.5) == pytest.approx(2.0)  # (-1, 3)-(0, 1) at -0.5
    assert highest_in_strip(segments, 1.5, 3.0) == pytest.approx(1.0)  # (1, 2)-(2, 0) at 1.5
    assert highest_in_strip(segments, -3.0, 3.0) == pytest.approx(3.0)
    assert highest_in_strip(segments, 2.5, 4.0) == -np.inf


def test_local_maxima_lie_on_the_upper_rim_only():
    """A flat bottom far from the sides is as high as everything near it, but the
    section lies above it: no air is trapped there. Edges listed twice (an edge in
    the plane comes from both its faces) change nothing."""
    outline = np.array([(0, 0), (5, 0), (10, 0), (10, 1), (0, 1), (0, 0)], dtype=float)
    segments = np.stack([outline[:-1], outline[1:]], axis=1)
    for twice in (segments, np.concatenate([segments, segments[:, ::-1]])):
        maxima = local_maxima(twice, radius=2.0)
        assert maxima.tolist() == [[0.0, 1.0], [10.0, 1.0]]
