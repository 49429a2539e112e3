"""Inaccessibility regions of face pairs, as spherical convex hulls (seed 002 §4.2).

The directions along which facet A hides facet B (the inaccessibility region
of B due to A) are the spherical convex hull of the nine unit vectors from
B's vertices to A's vertices; the region of A due to B is its antipode. A
hull is found by gnomonic projection of the nine vectors to the plane tangent
at a pole of their hemisphere, a 2D convex hull (monotone chain, of the
sorted-scan family the seed found stable for near-collinear points), and
back to the sphere; compiled with numba, in parallel over the pairs.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from kernel.casting.analysis.exact.sphere import EXACT_TOLERANCES, ExactTolerances, cross3, dot3, unit3
from kernel.core.tbb_order import prefer_bundled_tbb
from kernel.core.tolerances import TOLERANCES

prefer_bundled_tbb()  # lagrange's TBB before this module's parallel loops first run: see kernel.core.tbb_order


@njit(cache=True)
def _pole(unit_vectors, count):
    """A unit c with c.u > 0 for all ``count`` unit vectors if one is found, and its
    smallest cosine min c.u (the caller compares it with the margin).

    Candidates: the sum of the supporting great-circle normals u_i x u_j
    (the generators of the dual cone; their sum lies inside it when the
    vectors span a pointed cone, also when two triangles touch at a vertex),
    the mean of the vectors (co-circular vectors), and their bisector.
    """
    candidates = np.zeros((3, 3))
    for first in range(count):
        for second in range(first + 1, count):
            a, b = unit_vectors[first], unit_vectors[second]
            normal_x, normal_y, normal_z = a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
            length = np.sqrt(normal_x * normal_x + normal_y * normal_y + normal_z * normal_z)
            if length < 1e-12:
                continue
            normal_x, normal_y, normal_z = normal_x / length, normal_y / length, normal_z / length
            low, high = np.inf, -np.inf
            for other in range(count):
                dot = normal_x * unit_vectors[other, 0] + normal_y * unit_vectors[other, 1] + normal_z * unit_vectors[other, 2]
                low, high = min(low, dot), max(high, dot)
            sign = (1.0 if low >= -1e-12 else 0.0) - (1.0 if high <= 1e-12 else 0.0)
            candidates[0, 0] += sign * normal_x
            candidates[0, 1] += sign * normal_y
            candidates[0, 2] += sign * normal_z
    for index in range(count):
        candidates[1] += unit_vectors[index]
    for row in range(2):
        length = np.sqrt(dot3(candidates[row], candidates[row]))
        if length > 0.0:
            candidates[row] /= length
    candidates[2] = candidates[0] + candidates[1]
    length = np.sqrt(dot3(candidates[2], candidates[2]))
    if length > 0.0:
        candidates[2] /= length
    best, best_cosine = 0, -np.inf
    for row in range(3):
        if dot3(candidates[row], candidates[row]) < 0.5:
            continue
        cosine = np.inf
        for index in range(count):
            cosine = min(cosine, dot3(candidates[row], unit_vectors[index]))
        if cosine > best_cosine:
            best, best_cosine = row, cosine
    return candidates[best].copy(), best_cosine


@njit(cache=True)
def _turn(origin_x, origin_y, a_x, a_y, b_x, b_y, tolerance):
    """+1 if o -> a -> b turns left by more than ``tolerance`` (sine), else 0 (right or collinear)."""
    first_x, first_y, second_x, second_y = a_x - origin_x, a_y - origin_y, b_x - origin_x, b_y - origin_y
    cross = first_x * second_y - first_y * second_x
    scale = np.sqrt((first_x**2 + first_y**2) * (second_x**2 + second_y**2))
    return 1 if cross > tolerance * scale else 0


@njit(cache=True)
def _region(triangle_a, triangle_b, out, shortest, angle, margin):
    """Spherical convex hull of the unit vectors b_j -> a_i into ``out`` (9, 3),
    counter-clockwise seen from outside; returns the vertex count (0: not in an
    open hemisphere, 1: a point, 2: an arc, >= 3: a polygon)."""
    vectors = np.empty((9, 3))
    count = 0
    for i in range(3):
        for j in range(3):
            x, y, z = triangle_a[i, 0] - triangle_b[j, 0], triangle_a[i, 1] - triangle_b[j, 1], triangle_a[i, 2] - triangle_b[j, 2]
            length = np.sqrt(x * x + y * y + z * z)
            if length > shortest:  # else a shared vertex: no direction
                vectors[count, 0], vectors[count, 1], vectors[count, 2] = x / length, y / length, z / length
                count += 1
    if count == 0:
        return 0
    pole, cosine = _pole(vectors, count)
    if cosine <= margin:
        return 0
    helper = np.zeros(3)
    helper[np.argmin(np.abs(pole))] = 1.0
    across = unit3(cross3(pole, helper))
    up = cross3(pole, across)
    planar = np.empty((count, 2))
    for index in range(count):
        height = dot3(vectors[index], pole)
        planar[index, 0] = dot3(vectors[index], across) / height
        planar[index, 1] = dot3(vectors[index], up) / height
    # Drop near-duplicates (a vertex shared by several of the nine vectors' directions).
    kept = np.empty(count, dtype=np.int64)
    distinct = 0
    for index in range(count):
        duplicate = False
        for earlier in range(distinct):
            other = kept[earlier]
            gap = np.hypot(planar[index, 0] - planar[other, 0], planar[index, 1] - planar[other, 1])
            if gap <= angle * (1.0 + np.hypot(planar[index, 0], planar[index, 1])):
                duplicate = True
                break
        if not duplicate:
            kept[distinct] = index
            distinct += 1
    if distinct == 1:
        out[0] = vectors[kept[0]]
        return 1
    # Sort by (x, y): insertion sort of at most nine points.
    order = kept[:distinct].copy()
    for index in range(1, distinct):
        current = order[index]
        position = index
        while position > 0 and (
            planar[order[position - 1], 0] > planar[current, 0]
            or (planar[order[position - 1], 0] == planar[current, 0] and planar[order[position - 1], 1] > planar[current, 1])
        ):
            order[position] = order[position - 1]
            position -= 1
        order[position] = current
    # Andrew's monotone chain: lower then upper chain, popping every point that is not a
    # strict left turn (collinear points within ``angle`` are dropped).
    chain = np.empty(2 * distinct, dtype=np.int64)
    size = 0
    for sweep in range(2):
        floor = 0 if sweep == 0 else size - 1
        for step in range(distinct):
            point = order[step] if sweep == 0 else order[distinct - 1 - step]
            if sweep == 1 and step == 0:
                continue  # the lower chain's last point starts the upper chain
            while size - floor >= 2 and _turn(
                planar[chain[size - 2], 0], planar[chain[size - 2], 1],
                planar[chain[size - 1], 0], planar[chain[size - 1], 1],
                planar[point, 0], planar[point, 1], angle,
            ) == 0:
                size -= 1
            chain[size] = point
            size += 1
    hull_size = size - 1  # the upper chain ends on the first point
    for index in range(hull_size):
        out[index] = vectors[chain[index]]  # back on the sphere: the hull point's own unit vector
    return hull_size


@njit(cache=True, parallel=True)
def pair_regions(vertices, faces, pairs, shortest, angle, margin):
    """:func:`_region` of (face i hides face j) for each pair (p, 2): hulls (p, 9, 3), counts (p,)."""
    hulls = np.zeros((pairs.shape[0], 9, 3))
    counts = np.zeros(pairs.shape[0], dtype=np.int64)
    for index in prange(pairs.shape[0]):
        triangle_a = vertices[faces[pairs[index, 0]]]
        triangle_b = vertices[faces[pairs[index, 1]]]
        counts[index] = _region(triangle_a, triangle_b, hulls[index], shortest, angle, margin)
    return hulls, counts


def _check_triangle(triangle, name: str) -> np.ndarray:
    triangle = np.asarray(triangle, dtype=np.float64)
    if triangle.shape != (3, 3) or not np.isfinite(triangle).all():
        raise ValueError(f"{name} has shape {triangle.shape}: must be three finite 3D corners (3, 3)")
    return triangle


def inaccessibility_region(triangle_a, triangle_b, tolerances: ExactTolerances = EXACT_TOLERANCES) -> np.ndarray:
    """The directions along which triangle A hides triangle B, as a spherical polygon (§4.2).

    The inaccessibility region of B due to A: the d for which a ray from a
    point of B along d hits A, i.e. the directions of the Minkowski
    difference A - B, the spherical convex hull of the nine unit vectors
    b_j -> a_i. The region of (B, A) is the antipode of the region of (A, B).
    Computed by projecting the vectors to the plane tangent at a pole of an
    open hemisphere holding them, taking their 2D convex hull and projecting
    its vertices back (great-circle arcs map to straight lines).

    Parameters
    ----------
    triangle_a, triangle_b : (3, 3) float, mm
        Corners. Shared corners (a vertex common to both, zero vector) give
        no direction and are left out.
    tolerances : ExactTolerances

    Returns
    -------
    (k, 3) float
        Unit hull vertices, counter-clockwise seen from outside the sphere
        (det(v_i, v_i+1, x) >= 0 for every x in the region). Degenerate
        cases: k = 2 when all vectors lie on one great circle (coplanar
        triangles: the region is the arc between the two vertices), k = 1
        when they all coincide.

    Raises
    ------
    ValueError
        If the vectors are not in an open hemisphere: the triangles share an
        edge, overlap or intersect, so no pole exists (the seed's vectors are
        co-hemispherical only for triangles with disjoint interiors that
        share at most a vertex).
    """
    triangle_a = _check_triangle(triangle_a, "triangle_a")
    triangle_b = _check_triangle(triangle_b, "triangle_b")
    out = np.zeros((9, 3))
    count = _region(triangle_a, triangle_b, out, TOLERANCES.distance, tolerances.angle, tolerances.pole)
    if count == 0:
        raise ValueError(
            "triangle_a and triangle_b share an edge or intersect: the vectors between their "
            "corners are not in an open hemisphere, so they have no inaccessibility region"
        )
    return out[:count].copy()


def region_contains(region: np.ndarray, directions: np.ndarray, tolerance: float = EXACT_TOLERANCES.angle) -> np.ndarray:
    """Whether each of the directions (k, 3) lies in the closed spherical polygon ``region``
    (h, 3) of :func:`inaccessibility_region`, (k,) bool. Arcs and points contain only
    directions on them (within ``tolerance``, radians)."""
    region = np.asarray(region, dtype=np.float64)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    if len(region) == 1:
        return np.linalg.norm(directions - region[0], axis=1) <= tolerance
    if len(region) == 2:
        normal = np.cross(region[0], region[1])
        normal /= np.linalg.norm(normal)
        on_circle = np.abs(directions @ normal) <= tolerance
        after_start = np.cross(region[0], directions) @ normal >= -tolerance
        before_end = np.cross(directions, region[1]) @ normal >= -tolerance
        return on_circle & after_start & before_end
    following = np.roll(region, -1, axis=0)
    edge_normals = np.cross(region, following)
    edge_normals /= np.linalg.norm(edge_normals, axis=1, keepdims=True)
    return (directions @ edge_normals.T >= -tolerance).all(axis=1)

def hull_arcs(hulls: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arcs v_k -> v_k+1 of every region (a polygon closes, a 2-vertex region is one arc)."""
    arc_counts = np.where(counts >= 3, counts, np.where(counts == 2, 1, 0))
    owner = np.repeat(np.arange(len(counts)), arc_counts)
    local = np.arange(arc_counts.sum()) - np.repeat(np.cumsum(arc_counts) - arc_counts, arc_counts)
    following = (local + 1) % counts[owner]
    return hulls[owner, local], hulls[owner, following]
