"""Castability of a direction, undercuts and draft (seed 002 §3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from kernel.casting.analysis.search import sphere_directions
from kernel.casting.analysis.visibility import DirectionTester, draft_angles, insufficient_draft, is_castable, undercut_faces
from kernel.mesh.io import read_mesh
from kernel.mesh.primitives import face_normals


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


def _castable_by_ray_crossings(vertices: np.ndarray, faces: np.ndarray, direction: np.ndarray, resolution: int) -> bool:
    """Reference, independent of kernel.casting.analysis.visibility: cast a ray along d through every pixel
    centre of a grid over the part's projection and count the faces it crosses (all of
    them, both orientations); the part is monotone along d iff no ray crosses the surface
    more than twice. Brute force: every face against every pixel centre of its bounding box."""
    d = direction / np.linalg.norm(direction)
    helper = np.eye(3)[int(np.argmin(np.abs(d)))]
    across = np.cross(d, helper)
    across /= np.linalg.norm(across)
    flat = np.stack([vertices @ across, vertices @ np.cross(d, across)], axis=1)
    low = flat.min(axis=0)
    corners = (flat[faces] - low) / ((flat.max(axis=0) - low).max() / resolution)
    first = np.clip(np.floor(corners.min(axis=1) - 0.5).astype(int) + 1, 0, resolution - 1)
    last = np.clip(np.floor(corners.max(axis=1) - 0.5).astype(int), 0, resolution - 1)
    width, height = np.maximum(last[:, 0] - first[:, 0] + 1, 0), np.maximum(last[:, 1] - first[:, 1] + 1, 0)
    counts = width * height
    owner = np.repeat(np.arange(len(faces)), counts)
    local = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    x = first[owner, 0] + local % np.maximum(width[owner], 1) + 0.5
    y = first[owner, 1] + local // np.maximum(width[owner], 1) + 0.5
    a, b, c = corners[owner, 0], corners[owner, 1], corners[owner, 2]

    def edge(start, end):
        return (end[:, 0] - start[:, 0]) * (y - start[:, 1]) - (end[:, 1] - start[:, 1]) * (x - start[:, 0])

    e0, e1, e2 = edge(a, b), edge(b, c), edge(c, a)
    total = e0 + e1 + e2
    sign = np.sign(total)
    inside = (np.sign(e0) == sign) & (np.sign(e1) == sign) & (np.sign(e2) == sign) & (total != 0)
    inside &= np.minimum(np.minimum(np.abs(e0), np.abs(e1)), np.abs(e2)) > 1e-9 * np.abs(total)
    pixel = (y[inside] - 0.5).astype(int) * resolution + (x[inside] - 0.5).astype(int)
    return bool(np.bincount(pixel, minlength=resolution * resolution).max() <= 2)


@pytest.mark.parametrize("name, castable_at_least", [("wingnut/wingnut.obj", 1), ("spot/spot_low_resolution.obj", 0)])
def test_fast_test_agrees_with_ray_crossings_on_1000_random_directions(name, castable_at_least, shared_mesh):
    mesh = read_mesh(shared_mesh(*name.split("/")))
    tester = DirectionTester(mesh.vertices, mesh.faces, resolution=256)
    directions = np.random.default_rng(2026).normal(size=(1000, 3))
    fast = tester.castable_directions(directions)
    assert (fast[:50] == [tester.is_castable(direction) for direction in directions[:50]]).all()  # batch = one by one
    reference = np.array([_castable_by_ray_crossings(mesh.vertices, mesh.faces, direction, 256) for direction in directions])
    assert (fast == reference).all(), f"{(fast != reference).sum()} disagreements"
    assert fast.sum() >= castable_at_least


def test_resolution_below_two_is_refused():
    box = trimesh.creation.box()
    with pytest.raises(ValueError, match="resolution"):
        DirectionTester(box.vertices, box.faces, resolution=1)
