"""Castability of a direction, undercuts and draft (seed 002 §3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from kernel.castability_search import sphere_directions
from kernel.parting import draft_angles, face_normals, insufficient_draft, is_castable, undercut_faces


@pytest.fixture(scope="module")
def notched_cube() -> trimesh.Trimesh:
    """A 3 mm cube with a 1 mm slot through one side (seed 002 Fig. 1a)."""
    cube = trimesh.creation.box(extents=(3, 3, 3))
    cube.apply_translation((1.5, 1.5, 1.5))
    slot = trimesh.creation.box(extents=(1, 4, 1))
    slot.apply_translation((3, 1.5, 1.5))
    part = cube.difference(slot)
    assert part.is_watertight
    return part


def test_side_undercut_is_not_castable_vertically_but_is_horizontally(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    assert not is_castable(vertices, faces, (0, 0, 1))
    assert is_castable(vertices, faces, (1, 0, 0))
    assert is_castable(vertices, faces, (0, 1, 0))


def test_undercut_faces_are_the_slot_walls(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    undercut = undercut_faces(vertices, faces, (0, 0, 1))
    assert undercut.any()
    centres = vertices[faces[undercut]].mean(axis=1)
    assert (centres[:, 0] >= 2.5 - 1e-9).all() and (np.abs(centres[:, 2] - 1.5) <= 0.5 + 1e-9).all()
    assert not undercut_faces(vertices, faces, (1, 0, 0)).any()


@pytest.mark.parametrize("seed", [0, 1])
def test_convex_parts_are_castable_in_every_sampled_direction(seed):
    points = np.random.default_rng(seed).normal(size=(300, 3)) * (3.0, 1.0, 2.0)
    hull = trimesh.convex.convex_hull(points)
    for direction in sphere_directions(100):
        assert is_castable(hull.vertices, hull.faces, direction), direction


def test_draft_of_a_box_and_a_cone():
    box = trimesh.creation.box()
    angles = draft_angles(box.vertices, box.faces, (0, 0, 1))
    vertical = np.abs(face_normals(box.vertices, box.faces)[:, 2]) < 0.5
    assert angles[vertical] == pytest.approx(0.0, abs=1e-9)
    assert angles[~vertical] == pytest.approx(90.0)
    assert (insufficient_draft(box.vertices, box.faces, (0, 0, 1), 1.0) == vertical).all()
    cone = trimesh.creation.cone(radius=1.0, height=5.0, sections=64)
    sides = np.abs(face_normals(cone.vertices, cone.faces)[:, 2]) < 0.99
    # A facet's base edge is the chord at distance R cos(pi / 64) from the axis.
    expected = math.degrees(math.atan(math.cos(math.pi / 64) / 5))
    assert draft_angles(cone.vertices, cone.faces, (0, 0, 1))[sides] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("angle", [-1.0, 90.0, math.nan])
def test_bad_minimum_draft_is_refused(angle):
    box = trimesh.creation.box()
    with pytest.raises(ValueError, match="minimum_draft"):
        insufficient_draft(box.vertices, box.faces, (0, 0, 1), angle)
