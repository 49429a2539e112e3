"""Inaccessibility regions of face pairs (seed 002 §4.2): kernel.casting.analysis.exact.regions."""

from __future__ import annotations

import numpy as np
import pytest

from kernel.casting.analysis.exact.regions import inaccessibility_region, region_contains
from kernel.mesh.primitives import face_normals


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
