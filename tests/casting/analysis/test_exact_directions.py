"""Exact candidate parting directions: the convex hull intersection algorithm (seed 002 §4.2)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from conftest import shared_mesh_path
from kernel.mesh.io import read_mesh
from kernel.casting.analysis.visibility import DirectionTester, face_normals
from kernel.casting.analysis.exact_directions import (
    arc_crossings,
    canonical,
    exact_arrangement,
    exact_candidate_directions,
    exact_castable_directions,
    inaccessibility_region,
    potentially_interacting_pairs,
    region_contains,
)


def _unit(vectors) -> np.ndarray:
    vectors = np.asarray(vectors, dtype=np.float64)
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def _corner_directions(triangle_a: np.ndarray, triangle_b: np.ndarray) -> np.ndarray:
    """The nine (fewer if corners are shared) unit vectors b_j -> a_i."""
    differences = (triangle_a[:, None, :] - triangle_b[None, :, :]).reshape(-1, 3)
    return _unit(differences[np.linalg.norm(differences, axis=1) > 1e-12])


def _random_triangle(rng: np.random.Generator, centre) -> np.ndarray:
    return np.asarray(centre, dtype=np.float64) + rng.normal(size=(3, 3))


def _same_directions(first: np.ndarray, second: np.ndarray, tolerance: float = 1e-12) -> bool:
    """Equal as sets of unit vectors (each of one within ``tolerance`` of one of the other)."""
    gaps = np.linalg.norm(first[:, None, :] - second[None, :, :], axis=2)
    return len(first) == len(second) and (gaps.min(axis=1) <= tolerance).all() and (gaps.min(axis=0) <= tolerance).all()


@pytest.fixture(scope="module")
def linked_rings() -> trimesh.Trimesh:
    """Two interlocked rings (major radius 2, tube radius 0.5, 1 mm apart): each is castable
    only near its own axis and the axes are square, so no direction casts both."""
    first = trimesh.creation.torus(2.0, 0.5, 12, 6)
    second = trimesh.creation.torus(2.0, 0.5, 12, 6)
    second.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    second.apply_translation((2.0, 0.0, 0.0))
    assert np.linalg.norm(first.vertices[:, None] - second.vertices[None], axis=2).min() > 0.9
    return trimesh.util.concatenate([first, second])


# --- inaccessibility regions ----------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_region_of_stacked_triangles_holds_the_centroid_direction_and_not_its_orthogonal(seed):
    rng = np.random.default_rng(seed)
    below = _random_triangle(rng, (0, 0, 0))
    normal = face_normals(below, np.array([[0, 1, 2]]))[0]
    above = below + (0.2 + rng.random()) * normal  # parallel, stacked along the normal
    region = inaccessibility_region(above, below)
    joining = _unit(above.mean(axis=0) - below.mean(axis=0))
    orthogonal = _unit(np.cross(joining, below[1] - below[0]))
    assert region_contains(region, [joining]).all()
    assert not region_contains(region, [orthogonal, -joining]).any()


@pytest.mark.parametrize("seed", range(6))
def test_region_of_b_due_to_a_is_the_antipode_of_a_due_to_b(seed):
    rng = np.random.default_rng(100 + seed)
    triangle_a = _random_triangle(rng, (0, 0, 0))
    triangle_b = _random_triangle(rng, 6.0 * _unit(rng.normal(size=3)))  # apart: disjoint
    assert _same_directions(inaccessibility_region(triangle_b, triangle_a), -inaccessibility_region(triangle_a, triangle_b))


@pytest.mark.parametrize("seed", range(6))
def test_region_is_the_spherical_convex_hull_of_the_nine_corner_directions(seed):
    rng = np.random.default_rng(200 + seed)
    triangle_a = _random_triangle(rng, (0, 0, 0))
    triangle_b = _random_triangle(rng, 5.0 * _unit(rng.normal(size=3)))
    region = inaccessibility_region(triangle_a, triangle_b)
    directions = _corner_directions(triangle_a, triangle_b)
    assert 3 <= len(region) <= 9
    assert np.linalg.norm(region, axis=1) == pytest.approx(1.0, abs=1e-14)
    # Counter-clockwise and convex: every hull vertex lies left of every edge, strictly for the non-adjacent ones.
    turns = np.linalg.det(np.stack([region, np.roll(region, -1, axis=0), np.roll(region, -2, axis=0)], axis=1))
    assert (turns > 0).all()
    assert region_contains(region, directions).all()  # the hull holds all nine
    assert (np.linalg.norm(region[:, None] - directions[None], axis=2).min(axis=1) < 1e-12).all()  # made of them


def test_coplanar_triangles_give_an_arc_and_triangles_sharing_a_corner_a_polygon():
    triangle = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    beside = triangle + (3.0, 0.5, 0.0)
    arc = inaccessibility_region(triangle, beside)
    assert len(arc) == 2  # all nine directions on the great circle of the common plane
    assert region_contains(arc, _corner_directions(triangle, beside)).all()
    fan = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 2.0], [0.0, -1.0, 2.0]])  # shares the corner (0, 0, 1)
    polygon = inaccessibility_region(triangle, fan)
    assert len(polygon) >= 3
    assert region_contains(polygon, _corner_directions(triangle, fan)).all()  # the eight non-zero ones


def test_triangles_sharing_an_edge_or_malformed_have_no_region():
    triangle = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    hinged = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.5, -1.0, 0.5]])
    with pytest.raises(ValueError, match="share an edge or intersect"):
        inaccessibility_region(triangle, hinged)
    with pytest.raises(ValueError, match="triangle_b"):
        inaccessibility_region(triangle, triangle[:2])


# --- arc crossings ------------------------------------------------------------------------


def _arc_through(point: np.ndarray, normal: np.ndarray, before: float, after: float) -> tuple[np.ndarray, np.ndarray]:
    """The arc of the great circle with unit ``normal`` from ``before`` rad behind ``point`` to ``after`` ahead."""
    ahead = np.cross(normal, point)
    return np.cos(before) * point - np.sin(before) * ahead, np.cos(after) * point + np.sin(after) * ahead


@pytest.mark.parametrize("seed", range(8))
def test_two_great_circle_arcs_cross_where_their_normals_cross(seed):
    rng = np.random.default_rng(300 + seed)
    first_normal, second_normal = _unit(rng.normal(size=(2, 3)))
    crossing = _unit(np.cross(first_normal, second_normal)) * rng.choice([-1.0, 1.0])
    first = _arc_through(crossing, first_normal, 0.3, 0.5)
    second = _arc_through(crossing, second_normal, 0.4, 0.2)
    found = arc_crossings(np.array([first[0], second[0]]), np.array([first[1], second[1]]))
    assert found == pytest.approx(canonical(crossing), abs=1e-12)
    # Short of the crossing: none; ending exactly on it: kept (the on-arc slack).
    short = _arc_through(crossing, second_normal, -0.1, 0.3)
    assert len(arc_crossings(np.array([first[0], short[0]]), np.array([first[1], short[1]]))) == 0
    ending = _arc_through(crossing, second_normal, 0.4, 0.0)
    found = arc_crossings(np.array([first[0], ending[0]]), np.array([first[1], ending[1]]))
    assert found == pytest.approx(canonical(crossing), abs=1e-10)


def test_equator_and_meridian_arcs_cross_on_the_x_axis_also_through_their_antipodes():
    equator = (_unit([1.0, -1.0, 0.0]), _unit([1.0, 1.0, 0.0]))
    meridian = (_unit([1.0, 0.0, -1.0]), _unit([1.0, 0.0, 1.0]))
    antipodal_meridian = (-meridian[0], -meridian[1])  # crosses the equator's antipode at -x
    for second in (meridian, antipodal_meridian):
        found = arc_crossings(np.array([equator[0], second[0]]), np.array([equator[1], second[1]]))
        assert found == pytest.approx(np.array([[1.0, 0.0, 0.0]]), abs=1e-15)


# --- the lemma --------------------------------------------------------------------------


def _pairs_one_by_one(vertices: np.ndarray, faces: np.ndarray, tolerance: float = 1e-6) -> set[tuple[int, int]]:
    """Reference: the lemma pair by pair, with plain Python loops."""
    normals = face_normals(vertices, faces)
    kept = set()
    for first in range(len(faces)):
        for second in range(first + 1, len(faces)):
            second_to_first = (vertices[faces[second]] - vertices[faces[first][0]]) @ normals[first]
            first_to_second = (vertices[faces[first]] - vertices[faces[second][0]]) @ normals[second]
            both_positive = second_to_first.min() >= -tolerance and first_to_second.min() >= -tolerance
            both_negative = second_to_first.max() <= tolerance and first_to_second.max() <= tolerance
            if not (both_positive or both_negative):
                kept.add((first, second))
    return kept


def test_lemma_matches_a_pair_by_pair_check_and_never_keeps_faces_sharing_an_edge(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    pairs = potentially_interacting_pairs(vertices, faces, block=7)
    assert {tuple(pair) for pair in pairs.tolist()} == _pairs_one_by_one(vertices, faces)
    assert (pairs[:, 0] < pairs[:, 1]).all() and len(np.unique(pairs, axis=0)) == len(pairs)
    adjacent = {tuple(sorted(pair)) for pair in notched_cube.face_adjacency.tolist()}
    assert not adjacent & {tuple(pair) for pair in pairs.tolist()}
    assert 0 < len(pairs) < len(faces) * (len(faces) - 1) // 2


def _convex_parts() -> list:
    points = np.random.default_rng(0).normal(size=(200, 3)) * (3.0, 1.0, 2.0)
    parts = [pytest.param(trimesh.convex.convex_hull(points), id="random hull")]
    # ../shared/meshes' sphere.obj (CC BY, not shipped) is this icosphere: 642 vertices, 1280 faces, radius 1
    parts.append(pytest.param(trimesh.creation.icosphere(subdivisions=3), id="icosphere"))
    return parts


@pytest.mark.parametrize("part", _convex_parts())
def test_convex_part_has_no_interacting_pair_and_every_candidate_is_castable(part):
    assert len(potentially_interacting_pairs(part.vertices, part.faces)) == 0
    candidates, castable = exact_castable_directions(part.vertices, part.faces)
    assert len(candidates) > 0 and castable.all()


# --- the exact mode on parts ----------------------------------------------------------


def test_side_undercut_exact_mode_finds_the_slot_directions_and_not_the_vertical(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    candidates, castable = exact_castable_directions(vertices, faces)
    assert castable.any()
    assert not DirectionTester(vertices, faces).is_castable((0, 0, 1))
    found = candidates[castable]
    assert np.abs(found[:, 2]).max() < 0.5  # nothing near the vertical
    # Castable pulls are horizontal, or run along the slot (x = 0) rising at most its
    # height over the cube's depth, 1 in 3; the exact mode finds that limit exactly.
    horizontal, along_slot = np.abs(found[:, 2]) < 1e-9, np.abs(found[:, 0]) < 1e-9
    assert (horizontal | along_slot).all()
    assert np.max(np.abs(found[along_slot, 2] / found[along_slot, 1])) == pytest.approx(1 / 3, abs=1e-9)


def test_pruning_drops_only_directions_that_are_not_castable(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    pruned, pruned_castable = exact_castable_directions(vertices, faces, prune=True)
    full, full_castable = exact_castable_directions(vertices, faces, prune=False)
    assert len(pruned) < len(full)
    assert _same_directions(pruned[pruned_castable], full[full_castable], tolerance=1e-9)


def test_linked_rings_have_no_castable_candidate(linked_rings):
    vertices, faces = linked_rings.vertices, linked_rings.faces
    candidates, castable = exact_castable_directions(vertices, faces)
    assert not castable.any()
    # Without pruning, no vertex of any region is castable either.
    unpruned = exact_arrangement(vertices, faces, prune=False)
    assert len(unpruned.vertices) > 100
    assert not DirectionTester(vertices, faces).castable_directions(unpruned.vertices).any()


def _parts_to_sample() -> list:
    torus = trimesh.creation.torus(1.0, 0.5, 12, 8)  # castable near its axis
    parts = [pytest.param(torus, 1, id="low-poly torus")]
    # 1654 faces, not castable in any sampled direction (test_parting); exact mode proves it.
    parts.append(pytest.param(read_mesh(shared_mesh_path("spot", "spot_low_resolution.obj")), 0, id="spot_low_resolution.obj"))
    return parts


@pytest.mark.parametrize("part, sampled_at_least", _parts_to_sample())
def test_exact_mode_finds_a_castable_direction_whenever_random_sampling_does(part, sampled_at_least):
    vertices, faces = part.vertices, part.faces
    sampled = DirectionTester(vertices, faces).castable_directions(np.random.default_rng(2026).normal(size=(1000, 3)))
    assert sampled.sum() >= sampled_at_least
    candidates, castable = exact_castable_directions(vertices, faces)
    assert castable.any() == sampled.any()
    assert np.linalg.norm(candidates, axis=1) == pytest.approx(1.0, abs=1e-12)
    assert (canonical(candidates) == candidates).all()


def test_candidates_are_distinct_canonical_directions_hull_vertices_first(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    candidates = exact_candidate_directions(vertices, faces)
    arrangement = exact_arrangement(vertices, faces)
    assert candidates[: len(arrangement.vertices)] == pytest.approx(arrangement.vertices)
    gaps = np.linalg.norm(candidates[:, None] - candidates[None], axis=2) + np.eye(len(candidates))
    assert gaps.min() > 1e-9
    assert (canonical(candidates) == candidates).all()


def test_stop_at_first_stops_after_the_first_castable_batch(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    candidates, castable = exact_castable_directions(vertices, faces, stop_at_first=True, batch=1)
    assert castable[-1] and not castable[:-1].any()


def test_progress_reports_done_total_and_message(notched_cube):
    calls = []
    exact_castable_directions(notched_cube.vertices, notched_cube.faces, progress=lambda *call: calls.append(call))
    assert calls
    for done, total, message in calls:
        assert isinstance(done, int) and isinstance(total, int) and 0 <= done <= total and isinstance(message, str)


# --- refusals ----------------------------------------------------------------------------


def test_more_faces_than_max_faces_is_refused(notched_cube):
    with pytest.raises(ValueError, match=f"{len(notched_cube.faces)} faces"):
        exact_candidate_directions(notched_cube.vertices, notched_cube.faces, max_faces=10)
    dense = trimesh.creation.icosphere(subdivisions=5)  # 20480 faces, over the default 5000
    with pytest.raises(ValueError, match="20480 faces.*up to a few thousand faces"):
        exact_castable_directions(dense.vertices, dense.faces)


@pytest.mark.parametrize(
    "arguments, match",
    [
        ({"faces": np.zeros((2, 4), dtype=int)}, "faces"),
        ({"faces": np.array([[0, 1, 99]])}, "faces index"),
        ({"max_faces": 0}, "max_faces"),
        ({"batch": 0}, "batch"),
    ],
)
def test_malformed_arguments_are_refused(notched_cube, arguments, match):
    call = {"vertices": notched_cube.vertices, "faces": notched_cube.faces, **arguments}
    with pytest.raises(ValueError, match=match):
        exact_castable_directions(**call)
