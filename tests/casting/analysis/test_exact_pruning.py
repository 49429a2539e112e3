"""Pruning the certainly non-castable directions (seed 002 §5): kernel.casting.analysis.exact.pruning."""

from __future__ import annotations

import numpy as np

from kernel.casting.analysis.exact.arrangement import fold_arcs
from kernel.casting.analysis.exact.candidates import exact_castable_directions
from kernel.casting.analysis.exact.pruning import covered_pieces, covered_points, noncastable_polygons, polygon_index
from kernel.casting.analysis.exact.regions import pair_regions
from kernel.casting.analysis.exact.sphere import EXACT_TOLERANCES, canonical
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.primitives import face_normals


def _same_directions(first: np.ndarray, second: np.ndarray, tolerance: float = 1e-12) -> bool:
    """Equal as sets of unit vectors (each of one within ``tolerance`` of one of the other)."""
    gaps = np.linalg.norm(first[:, None, :] - second[None, :, :], axis=2)
    return len(first) == len(second) and (gaps.min(axis=1) <= tolerance).all() and (gaps.min(axis=0) <= tolerance).all()

def test_pruning_drops_only_directions_that_are_not_castable(notched_cube):
    vertices, faces = notched_cube.vertices, notched_cube.faces
    pruned, pruned_castable = exact_castable_directions(vertices, faces, prune=True)
    full, full_castable = exact_castable_directions(vertices, faces, prune=False)
    assert len(pruned) < len(full)
    assert _same_directions(pruned[pruned_castable], full[full_castable], tolerance=1e-9)


def _stacked_pair_index(height: float) -> tuple:
    """Two parallel triangles facing +z, one ``height`` mm above the other: their non-castable
    polygons (where both face +d, or both -d, and the upper hides the lower) and its index."""
    below = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    vertices = np.vstack([below + (0.0, 0.0, height), below])
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    pairs = np.array([[0, 1]])
    hulls, counts = pair_regions(vertices, faces, pairs, TOLERANCES.distance, EXACT_TOLERANCES.angle, EXACT_TOLERANCES.pole)
    normals = face_normals(vertices, faces)
    polygons = noncastable_polygons(hulls, counts, normals[pairs[:, 0]], normals[pairs[:, 1]])
    return polygons, polygon_index(polygons, EXACT_TOLERANCES.inside)


def test_the_direction_joining_stacked_triangles_is_pruned_and_one_across_them_is_not():
    polygons, index = _stacked_pair_index(2.0)
    assert len(polygons[0]) >= 1  # at least one folded polygon
    up, across = np.array([[0.0, 0.0, 1.0]]), canonical(np.array([[1.0, 0.0, 0.0]]))
    assert covered_points(up, index).all()  # the lower face is hidden along +z: not castable
    assert not covered_points(across, index).any()  # outside the region


def test_an_arc_piece_inside_the_pruned_polygon_is_covered_and_one_crossing_out_is_not():
    _, index = _stacked_pair_index(2.0)
    inside = fold_arcs(np.array([[0.01, 0.0, 1.0]]), np.array([[0.0, 0.01, 1.0]]), EXACT_TOLERANCES)
    leaving = fold_arcs(np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.2]]), EXACT_TOLERANCES)
    assert covered_pieces(inside.faces, inside.starts, inside.ends, index).all()
    assert not covered_pieces(leaving.faces, leaving.starts, leaving.ends, index).any()
