"""The a-priori lemma of seed 002 §4.2: kernel.casting.analysis.exact.lemma."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kernel.casting.analysis.exact.candidates import exact_castable_directions
from kernel.casting.analysis.exact.lemma import potentially_interacting_pairs
from kernel.mesh.primitives import face_normals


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
