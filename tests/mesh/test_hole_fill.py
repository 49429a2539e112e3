"""Hole filling (Liepa 2003): loops, the minimum-area triangulation, refinement and a fair patch on a sphere."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kernel.mesh.hole_fill import fill_holes, holes, minimum_area_triangulation
from kernel.mesh.io import check_mesh
from kernel.mesh.self_intersection import self_intersections

RADIUS = 10.0
RING_DEGREES = 180.0 / 19.0
"""Latitude step of ``trimesh.creation.uv_sphere(count=[20, 10])``: 20 vertices a ring."""


def capped_sphere(rings: int = 4) -> tuple[trimesh.Trimesh, np.ndarray]:
    """A 20-segment UV sphere (radius 10 mm) and its faces without the cap above ring ``rings``:
    a hole of 20 edges at polar angle ``rings * RING_DEGREES``."""
    sphere = trimesh.creation.uv_sphere(radius=RADIUS, count=[20, 10])
    height = RADIUS * np.cos(np.radians(RING_DEGREES * rings))
    cap = (sphere.vertices[sphere.faces][:, :, 2] >= height - 1e-6).all(axis=1)
    return sphere, sphere.faces[~cap]


def test_the_loops_of_a_sphere_with_two_caps_are_found_with_their_lengths():
    sphere, faces = capped_sphere(3)
    bottom = (sphere.vertices[faces][:, :, 2] <= -RADIUS * np.cos(np.radians(2 * RING_DEGREES)) + 1e-6).all(axis=1)
    loops = holes(sphere.vertices, faces[~bottom])
    assert sorted(len(loop.vertices) for loop in loops) == [20, 20]
    for loop in loops:
        ring_radius = np.linalg.norm(sphere.vertices[loop.vertices[0], :2])
        assert loop.length == pytest.approx(20 * 2 * ring_radius * np.sin(np.pi / 20), rel=1e-9)  # 20 chords


def test_the_minimum_area_triangulation_of_a_regular_polygon_covers_exactly_its_area():
    corners = 12
    angles = 2 * np.pi * np.arange(corners) / corners
    polygon = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(corners)])
    triangles = minimum_area_triangulation(polygon, np.zeros((corners, corners), dtype=bool))
    assert len(triangles) == corners - 2 and np.all(triangles[:, 0] < triangles[:, 1]) and np.all(triangles[:, 1] < triangles[:, 2])
    area = 0.5 * np.linalg.norm(np.cross(polygon[triangles[:, 1]] - polygon[triangles[:, 0]],
                                         polygon[triangles[:, 2]] - polygon[triangles[:, 0]]), axis=1).sum()
    assert area == pytest.approx(corners / 2 * np.sin(2 * np.pi / corners), rel=1e-12)


def test_a_blocked_diagonal_is_never_used_and_all_blocked_is_none():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])
    blocked = np.zeros((4, 4), dtype=bool)
    blocked[0, 2] = blocked[2, 0] = True
    triangles = minimum_area_triangulation(square, blocked)
    assert {tuple(triangle) for triangle in triangles.tolist()} == {(0, 1, 3), (1, 2, 3)}
    blocked[1, 3] = blocked[3, 1] = True
    assert minimum_area_triangulation(square, blocked) is None


def test_a_spherical_cap_hole_is_closed_by_a_fair_patch():
    """The 20-edge hole at 37.9 degrees: a flat fill would lose the cap, 3.2 % of the volume; the
    faired patch keeps the volume within 1 % (a thin-plate surface is flatter than the sphere it
    continues, so it is not exact) and stays within 10 % of the hole's radius of the sphere."""
    sphere, faces = capped_sphere(4)
    filled = fill_holes(sphere.vertices, faces, max_length=50.0)
    check = check_mesh(filled.vertices, filled.faces)
    assert check.problems() == [] and len(filled.patches) == 1 and not filled.too_long
    assert len(self_intersections(filled.vertices, filled.faces)) == 0
    hole = filled.patches[0].hole
    rim = sphere.vertices[hole.vertices]
    flat = _flat_fill_volume(sphere.vertices, faces, hole.vertices)
    closed = check_mesh(sphere.vertices, sphere.faces).volume
    assert (closed - flat) / closed > 0.03  # what a flat fill would lose
    assert check.volume == pytest.approx(closed, rel=0.01)
    new = filled.vertices[len(sphere.vertices):]
    hole_radius = float(np.linalg.norm(rim[:, :2], axis=1).mean())
    assert len(new) > 0 and np.abs(np.linalg.norm(new, axis=1) - RADIUS).max() < 0.1 * hole_radius
    # refined to the surrounding size: the patch's edges are about as long as the rim's
    patch_faces = filled.faces[filled.new_faces]
    edges = np.concatenate([patch_faces[:, [0, 1]], patch_faces[:, [1, 2]], patch_faces[:, [2, 0]]])
    patch_edge = np.linalg.norm(filled.vertices[edges[:, 0]] - filled.vertices[edges[:, 1]], axis=1).mean()
    assert 0.5 < patch_edge / (hole.length / len(hole.vertices)) < 1.5


def _flat_fill_volume(vertices: np.ndarray, faces: np.ndarray, loop: np.ndarray) -> float:
    """The volume with the hole closed by a fan from its centroid (wound against the loop)."""
    centre = len(vertices)
    ring = loop[::-1]
    fan = np.column_stack([ring, np.roll(ring, -1), np.full(len(ring), centre)])
    return check_mesh(np.vstack([vertices, vertices[loop].mean(axis=0)]), np.vstack([faces, fan])).volume


def test_holes_over_the_limit_are_left_and_listed_and_small_ones_always_filled():
    sphere, faces = capped_sphere(4)
    filled = fill_holes(sphere.vertices, faces, max_length=10.0)
    assert not filled.patches and [len(hole.vertices) for hole in filled.too_long] == [20]
    box = trimesh.creation.box((10.0, 10.0, 10.0))
    quad = fill_holes(box.vertices, box.faces[2:], max_length=1e-3)  # a missing square: 4 edges, 40 mm
    assert check_mesh(quad.vertices, quad.faces).problems() == [] and len(quad.patches) == 1
