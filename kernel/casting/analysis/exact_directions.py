"""Exact candidate parting directions: the convex hull intersection algorithm (seed 002 §4.2).

Implements seed ``002_4e287786d706f45e`` §4.2-§4.2.1. Two facets A and B
*potentially interact* if some direction makes both up-facets while their
projections overlap with positive area. The directions along which A hides
B (the *inaccessibility region* of B due to A) are the spherical convex hull
of the nine unit vectors from B's vertices to A's vertices; the region of A
due to B is its antipode. Castability changes only where the direction
crosses an arc bounding one of these regions, so the vertices of the
arrangement of all region boundaries -- the hull vertices and the crossings
of hull arcs -- include a castable direction whenever one exists. Testing
them with the visibility test of §3.1 (:class:`kernel.casting.analysis.visibility.DirectionTester`)
is the exact mode, next to the approximate candidate sets of
:func:`kernel.casting.analysis.report.candidate_directions`.

Pipeline, each stage compiled with numba where it loops:

1. :func:`potentially_interacting_pairs`: all face pairs minus those the
   a-priori lemma of §4.2 eliminates (vectorized half-space tests).
2. :func:`inaccessibility_region` for every remaining pair: gnomonic
   projection of the nine vectors to the plane tangent at a pole of their
   hemisphere, 2D convex hull (monotone chain, of the sorted-scan family the
   seed found stable for near-collinear points), back to the sphere.
3. The arrangement is centrally symmetric (the region of (B, A) is the
   antipode of the region of (A, B)), so one region per pair is kept and its
   arcs are folded onto one half of the sphere: the three faces x = 1,
   y = 1, z = 1 of the circumscribing cube (§4.2.1), arcs split where they
   cross from one cube face to another and pieces on a negative face
   replaced by their antipodes (great circles stay straight lines there).
4. Pruning (the seed's §5 proposal, on by default): the part of each region
   where both facets are up-facets (or both down-facets) is certainly not
   castable. Hull vertices, arc pieces and crossings lying strictly inside
   the union of these polygons are dropped: they bound no castable
   direction, so the guarantee stands. The folded polygons are rasterized
   into a per-face coverage bitmap (cells inside one polygon) and filed in
   a multi-level grid for the cells the bitmap leaves open. Arcs are folded
   and pruned in chunks of pairs, so only the kept pieces stay in memory.
5. Arc-arc crossings: a uniform grid over each cube face buckets the kept
   pieces; every pair of pieces sharing a cell is crossed exactly as great
   circles (n1 x n2) and kept if the point lies on both within
   :attr:`ExactTolerances.angle`, then pruned like the vertices.

Directions are unit vectors in the canonical half: the component of largest
magnitude is positive (d and -d test the same two-part mold).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from kernel.casting.analysis.visibility import DEFAULT_RESOLUTION, DirectionTester, face_normals
from kernel.core.tbb_order import prefer_bundled_tbb
from kernel.core.tolerances import TOLERANCES
from kernel.core.progress import Progress

prefer_bundled_tbb()  # lagrange's TBB before this module's parallel loops first run: see kernel.core.tbb_order


DEFAULT_MAX_FACES = 5000
"""Face count above which exact mode refuses: its pair count grows as m^2 and its arrangement up to m^4."""

MAX_PAIR_TESTS = 2_000_000_000
"""Arc pairs sharing a grid cell that the crossing sweep may test: about 4 minutes on 2
cores (65 ns a test and pass, two passes). Beyond it the sweep refuses rather than hang."""

MAX_CROSSINGS = 100_000_000
"""Crossing points (before deduplication) the sweep may store: 2.4 GB of float64."""


@dataclass(frozen=True)
class ExactTolerances:
    """Angular tolerances of the exact mode, radians (of unit vectors on the Gaussian sphere).

    Attributes
    ----------
    angle : float, radians
        A point within this of an arc counts as on it (arc-arc crossings at
        the arcs' ends are kept, not lost), and three hull points closer
        than this to one great circle are collinear (the middle one is
        dropped). Unit vectors normalized in float64 carry ~1e-16 of error
        and the great-circle crossing n1 x n2 amplifies it by 1/sin of the
        crossing angle, so 1e-10 leaves a margin of 1e4 at crossings as
        shallow as 1e-2 rad; over a 1 m part it moves a projected point by
        1e-7 mm, below ``TOLERANCES.distance``.
    parallel : float
        Arcs whose great circles' unit normals have a cross product shorter
        than this are co-circular: they overlap or miss, and the overlap's
        ends are hull vertices, so no crossing is computed.
    pole : float
        Smallest cosine between the tangent-plane pole and any of the nine
        vectors: below it the vectors are not in an open hemisphere (the
        triangles share an edge or intersect) and there is no region.
    merge : float, radians
        Candidate directions are deduplicated on a grid of this spacing.
    inside : float
        A direction (or arc piece) is pruned as certainly non-castable only
        if it lies deeper than this inside a non-castable region, measured in
        cube-face coordinates (at least the angle in radians, at most three
        times it). Ten times ``angle``, so a crossing kept by the on-arc slack
        at a region's boundary is never pruned by that region.
    """

    angle: float = 1e-10
    parallel: float = 1e-12
    pole: float = 1e-9
    merge: float = 1e-9
    inside: float = 1e-9


EXACT_TOLERANCES = ExactTolerances()


# ---------------------------------------------------------------------------
# 1. The lemma


def _check_mesh(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """Float64 (n, 3) vertices and int64 (m, 3) faces, or a ValueError naming the defect."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"vertices has shape {vertices.shape}: must be (n, 3)")
    if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
        raise ValueError(f"faces has shape {faces.shape} and dtype {faces.dtype}: must be (m, 3) integers")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError(f"faces index vertices {faces.min()}..{faces.max()}: must be in 0..{len(vertices) - 1}")
    if not np.isfinite(vertices).all():
        raise ValueError("vertices: must be finite")
    return vertices, faces.astype(np.int64)


def _half_space_codes(first: np.ndarray, second: np.ndarray, third: np.ndarray, tolerance: float) -> np.ndarray:
    """Signed distances of the faces' three corners to planes, each (b, m) -> bit 1: face in
    the closed positive half space, bit 2: in the closed negative half space (both: coplanar)."""
    positive = np.minimum(np.minimum(first, second), third) >= -tolerance
    negative = np.maximum(np.maximum(first, second), third) <= tolerance
    return positive.astype(np.uint8) | (negative.astype(np.uint8) << 1)


def potentially_interacting_pairs(
    vertices: np.ndarray,
    faces: np.ndarray,
    tolerance: float = TOLERANCES.distance,
    block: int = 256,
) -> np.ndarray:
    """Face pairs not eliminated a priori by the lemma of seed 002 §4.2, (p, 2) int, i < j.

    Lemma (§4.2): if facets A and B each lie entirely in one closed half
    space bounded by the plane of the other, and both half spaces have the
    same sign (A in the positive half space of B and B in the positive half
    space of A, or both negative), then A and B cannot interact: wherever
    both are up-facets, the projection of the planes' common line separates
    their projections. The positive half space is the side the outward
    normal points to.

    What the lemma prunes: every pair of a convex part (all facets lie in
    each other's negative half space); every coplanar pair; every pair of
    faces sharing an edge of a consistently oriented mesh (the apex of
    either face has the same signed distance sign to the other's plane, so
    edge-adjacent pairs are always eliminated, whether the edge is convex
    or reflex); degenerate (zero-area) faces, whose normal is zero. Left:
    pairs where one facet straddles the other's plane, and "stacked" pairs
    (A above B's plane, B below A's plane), the undercut configuration.
    The lemma removed 57-75 % of the pairs of the test parts (the seed
    reports 71-90 %); testing the definition itself (does the pair's region
    meet the directions where both face +d or both face -d?) removed no
    further pair among 63k sampled survivors on Spot, so it is not done.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward oriented
    tolerance : float, mm, default ``TOLERANCES.distance``
        A vertex within this of a plane lies in both its closed half spaces.
    block : int
        Faces per block of the vectorized test; memory is 2 m^2 bytes plus
        O(block * m) floats (a 5000-face part: 50 MB + 30 MB).

    Returns
    -------
    (p, 2) int64
        Pairs (i, j), i < j, sorted.
    """
    vertices, faces = _check_mesh(vertices, faces)
    if block < 1:
        raise ValueError(f"block = {block!r}: must be >= 1")
    normals = face_normals(vertices, faces)
    offsets = np.einsum("ij,ij->i", normals, vertices[faces[:, 0]])
    face_count = len(faces)
    corners = [vertices[faces[:, corner]].T for corner in range(3)]  # 3 x (3, m)
    # codes[i, j]: where face j lies relative to the plane of face i (m^2 bytes).
    codes = np.empty((face_count, face_count), dtype=np.uint8)
    for start in range(0, face_count, block):
        rows = slice(start, min(start + block, face_count))
        distances = [normals[rows] @ corner - offsets[rows, None] for corner in corners]
        codes[rows] = _half_space_codes(*distances, tolerance)
    transposed = np.ascontiguousarray(codes.T)
    found = []
    for start in range(0, face_count, block):
        rows = np.arange(start, min(start + block, face_count))
        eliminated = (codes[rows] & transposed[rows]) != 0  # same-sign half spaces both ways
        first, second = np.nonzero(~eliminated & (np.arange(face_count)[None, :] > rows[:, None]))
        found.append(np.column_stack([rows[first], second]))
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    return np.vstack(found).astype(np.int64)


# ---------------------------------------------------------------------------
# 2. Inaccessibility regions


@njit(cache=True)
def _dot(a, b):
    """Dot product of two 3-vectors (no BLAS call, no allocation)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def _unit(vector):
    length = np.sqrt(_dot(vector, vector))
    return vector / length if length > 0.0 else vector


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
        length = np.sqrt(_dot(candidates[row], candidates[row]))
        if length > 0.0:
            candidates[row] /= length
    candidates[2] = candidates[0] + candidates[1]
    length = np.sqrt(_dot(candidates[2], candidates[2]))
    if length > 0.0:
        candidates[2] /= length
    best, best_cosine = 0, -np.inf
    for row in range(3):
        if _dot(candidates[row], candidates[row]) < 0.5:
            continue
        cosine = np.inf
        for index in range(count):
            cosine = min(cosine, _dot(candidates[row], unit_vectors[index]))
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
    across = _unit(_cross(pole, helper))
    up = _cross(pole, across)
    planar = np.empty((count, 2))
    for index in range(count):
        height = _dot(vectors[index], pole)
        planar[index, 0] = _dot(vectors[index], across) / height
        planar[index, 1] = _dot(vectors[index], up) / height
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
def _regions(vertices, faces, pairs, shortest, angle, margin):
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


# ---------------------------------------------------------------------------
# 3. Folding onto the half cube x = 1, y = 1, z = 1


_FACE_PLANES = np.array(
    [[1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [0.0, 1.0, -1.0], [0.0, 1.0, 1.0]]
) / np.sqrt(2.0)
"""Great circles |x| = |y|, |x| = |z|, |y| = |z| bounding the six cube-face regions."""


def canonical(directions: np.ndarray) -> np.ndarray:
    """Unit directions (k, 3) flipped so that their component of largest magnitude is positive."""
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    largest = directions[np.arange(len(directions)), np.argmax(np.abs(directions), axis=1)]
    return directions * np.where(largest < 0, -1.0, 1.0)[:, None]


@njit(cache=True)
def _face_coordinates(point, face):
    """(u, v) of a direction on cube face ``face`` (x = 1, y = 1 or z = 1): central projection."""
    return point[(face + 1) % 3] / point[face], point[(face + 2) % 3] / point[face]


@njit(cache=True)
def _fold_arc(start, end, normal, planes, cuts, keys, out, slot, write):
    """Split the arc start -> end (shorter than pi) where it crosses a cube-face boundary
    and map each piece to the canonical half (its antipode if on a negative face).

    A great circle m.d = 0 crosses the arc iff its ends lie on opposite sides, at the
    positive combination |m.e| s + |m.s| e; cuts are ordered by their cosine to the
    start (no trigonometry). Returns the piece count; if ``write``, fills ``out`` =
    (faces, starts, ends, normals, start flags, end flags) from ``slot``; flags mark
    piece ends that are the arc's own ends (hull vertices).
    """
    cuts[0] = start
    keys[0] = 2.0
    size = 1
    for plane in range(planes.shape[0]):
        side_start, side_end = _dot(planes[plane], start), _dot(planes[plane], end)
        if (side_start > 1e-15 and side_end < -1e-15) or (side_start < -1e-15 and side_end > 1e-15):
            cut = abs(side_end) * start + abs(side_start) * end
            cuts[size] = cut / np.sqrt(_dot(cut, cut))
            keys[size] = _dot(cuts[size], start)
            size += 1
    cuts[size] = end
    keys[size] = -2.0
    size += 1
    # Insertion sort by decreasing cosine to the start (the order along the arc).
    for index in range(1, size):
        position = index
        while position > 0 and keys[position - 1] < keys[position]:
            keys[position - 1], keys[position] = keys[position], keys[position - 1]
            for axis in range(3):
                cuts[position - 1, axis], cuts[position, axis] = cuts[position, axis], cuts[position - 1, axis]
            position -= 1
    faces, starts, ends, normals, start_flags, end_flags = out
    pieces = 0
    for index in range(size - 1):
        low, high = cuts[index], cuts[index + 1]
        middle_x, middle_y, middle_z = low[0] + high[0], low[1] + high[1], low[2] + high[2]
        if index > 0 and index < size - 2 and abs(keys[index] - keys[index + 1]) < 1e-15:
            continue  # two boundaries cut at one point
        magnitudes = (abs(middle_x), abs(middle_y), abs(middle_z))
        axis = 0 if magnitudes[0] >= magnitudes[1] and magnitudes[0] >= magnitudes[2] else (1 if magnitudes[1] >= magnitudes[2] else 2)
        sign = 1.0 if (middle_x, middle_y, middle_z)[axis] > 0.0 else -1.0
        if write:
            faces[slot + pieces] = axis
            starts[slot + pieces] = sign * low
            ends[slot + pieces] = sign * high
            normals[slot + pieces] = normal  # (-a) x (-b) = a x b: the antipodal piece keeps the normal
            start_flags[slot + pieces] = index == 0
            end_flags[slot + pieces] = index == size - 2
        pieces += 1
    return pieces


@njit(cache=True, parallel=True)
def _fold_arcs(starts, ends, normals, planes):
    """:func:`_fold_arc` for every arc (a, 3): faces (q,), starts, ends, normals (q, 3),
    start and end flags (q,)."""
    arc_count = starts.shape[0]
    blocks = min(64, max(arc_count, 1))
    span = (arc_count + blocks - 1) // blocks
    counts = np.zeros(arc_count, dtype=np.int64)
    no_vectors = np.zeros((1, 3))
    dummy = (np.zeros(1, dtype=np.int64), no_vectors, no_vectors, no_vectors, np.zeros(1, dtype=np.bool_), np.zeros(1, dtype=np.bool_))
    for block in prange(blocks):
        cuts, keys = np.empty((8, 3)), np.empty(8)
        for index in range(block * span, min(arc_count, (block + 1) * span)):
            counts[index] = _fold_arc(starts[index], ends[index], normals[index], planes, cuts, keys, dummy, 0, False)
    offsets = np.zeros(arc_count + 1, dtype=np.int64)
    offsets[1:] = np.cumsum(counts)
    total = offsets[-1]
    out = (
        np.empty(total, dtype=np.int64), np.empty((total, 3)), np.empty((total, 3)), np.empty((total, 3)),
        np.empty(total, dtype=np.bool_), np.empty(total, dtype=np.bool_),
    )
    for block in prange(blocks):
        cuts, keys = np.empty((8, 3)), np.empty(8)
        for index in range(block * span, min(arc_count, (block + 1) * span)):
            _fold_arc(starts[index], ends[index], normals[index], planes, cuts, keys, out, offsets[index], True)
    return out


# ---------------------------------------------------------------------------
# 4. Where a pair certainly makes the part non-castable


@njit(cache=True)
def _clip(polygon, flags, count, normal, sign, out, out_flags, new_flag):
    """Sutherland-Hodgman clip of a spherical polygon (count, 3) by sign * normal . d >= 0
    into ``out``; returns the clipped vertex count. The crossing of an edge a -> b with
    the great circle is the positive combination |s_b| a + |s_a| b. ``flags[k]`` marks
    the edge leaving vertex k; the edge the clip adds gets ``new_flag``."""
    size = 0
    for index in range(count):
        current = polygon[index]
        following = polygon[(index + 1) % count]
        side_current = sign * _dot(normal, current)
        side_following = sign * _dot(normal, following)
        if side_current >= 0.0:
            out[size] = current
            out_flags[size] = flags[index]
            size += 1
        if (side_current >= 0.0) != (side_following >= 0.0):
            crossing = abs(side_following) * current + abs(side_current) * following
            out[size] = crossing / np.sqrt(_dot(crossing, crossing))
            out_flags[size] = new_flag if side_current >= 0.0 else flags[index]
            size += 1
    return size


@njit(cache=True)
def _regions_met(polygon, count):
    """Bit mask of the six cube face regions (+x, -x, +y, -y, +z, -z) the polygon can
    meet: if all vertices lie in one region, that one (a convex polygon stays inside a
    convex region), else all."""
    mask = 0
    for index in range(count):
        axis = np.argmax(np.abs(polygon[index]))
        mask |= 1 << (2 * axis + (0 if polygon[index, axis] > 0.0 else 1))
    return 63 if mask & (mask - 1) else mask


@njit(cache=True)
def _fold_polygon(polygon, flags, count, face_sign, scratch, scratch_flags, out, out_open):
    """The part of a spherical polygon on cube face region ``face_sign`` folded to the
    canonical face, counter-clockwise in face coordinates into ``out`` (16, 2); returns
    its vertex count (< 3: none). ``out_open[k]`` marks an edge on the face boundary:
    a cut, not a boundary of the polygon."""
    axis, sign = face_sign // 2, 1.0 if face_sign % 2 == 0 else -1.0
    size = count
    scratch[0, :count] = polygon[:count]
    scratch_flags[0, :count] = flags[:count]
    current = 0
    normal = np.zeros(3)
    for other in range(3):
        if other == axis:
            continue
        for side in (-1.0, 1.0):
            normal[:] = 0.0
            normal[axis], normal[other] = sign, side
            target = 1 - current
            size = _clip(scratch[current], scratch_flags[current], size, normal, 1.0, scratch[target], scratch_flags[target], True)
            current = target
            if size < 3:
                return 0
    for index in range(size):
        # The antipode reverses orientation: walking backwards, vertex k's outgoing edge
        # is the one entering the original vertex.
        if sign > 0:
            point, edge_open = scratch[current, index], scratch_flags[current, index]
        else:
            point = -scratch[current, size - 1 - index]
            edge_open = scratch_flags[current, (2 * size - 2 - index) % size]
        out[index, 0], out[index, 1] = _face_coordinates(point, axis)
        out_open[index] = edge_open
    return size


@njit(cache=True)
def _fold_pair(hull, count, normal_a, normal_b, buffers, out, polygon_slot, vertex_slot, write):
    """The pair's non-castable polygons -- its region where both facets face +d, and
    where both face -d -- folded onto the half cube. Returns (polygons, vertices);
    if ``write``, fills ``out`` = (faces, starts, coordinates, open edges) from the slots."""
    once, twice, scratch, no_flags, flags_once, flags_twice, scratch_flags, planar, planar_open = buffers
    faces, starts, coordinates, open_edges = out
    polygons = vertices = 0
    for side in range(2):
        sign = 1.0 if side == 0 else -1.0
        size = _clip(hull, no_flags, count, normal_a, sign, once, flags_once, False)
        if size < 3:
            continue
        size = _clip(once, flags_once, size, normal_b, sign, twice, flags_twice, False)
        if size < 3:
            continue
        mask = _regions_met(twice, size)
        for face_sign in range(6):
            if not mask & (1 << face_sign):
                continue
            folded = _fold_polygon(twice, flags_twice, size, face_sign, scratch, scratch_flags, planar, planar_open)
            if folded < 3:
                continue
            if write:
                faces[polygon_slot + polygons] = face_sign // 2
                starts[polygon_slot + polygons] = vertex_slot + vertices
                coordinates[vertex_slot + vertices : vertex_slot + vertices + folded] = planar[:folded]
                open_edges[vertex_slot + vertices : vertex_slot + vertices + folded] = planar_open[:folded]
            polygons += 1
            vertices += folded
    return polygons, vertices


@njit(cache=True)
def _pair_buffers():
    """Scratch arrays of :func:`_fold_pair`."""
    return (
        np.empty((16, 3)), np.empty((16, 3)), np.empty((2, 16, 3)),
        np.zeros(16, dtype=np.bool_), np.zeros(16, dtype=np.bool_), np.zeros(16, dtype=np.bool_), np.zeros((2, 16), dtype=np.bool_),
        np.empty((16, 2)), np.zeros(16, dtype=np.bool_),
    )


@njit(cache=True, parallel=True)
def _noncastable_polygons(hulls, counts, normals_a, normals_b):
    """All pairs' folded non-castable polygons, flat: faces (r,), vertex starts (r + 1,),
    face coordinates (t, 2) counter-clockwise, open-edge flags (t,)."""
    pair_count = hulls.shape[0]
    blocks = min(64, max(pair_count, 1))
    span = (pair_count + blocks - 1) // blocks
    polygon_counts = np.zeros(pair_count, dtype=np.int64)
    vertex_counts = np.zeros(pair_count, dtype=np.int64)
    dummy = (np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros((1, 2)), np.zeros(1, dtype=np.bool_))
    for block in prange(blocks):
        buffers = _pair_buffers()
        for index in range(block * span, min(pair_count, (block + 1) * span)):
            if counts[index] >= 3:
                polygon_counts[index], vertex_counts[index] = _fold_pair(
                    hulls[index], counts[index], normals_a[index], normals_b[index], buffers, dummy, 0, 0, False
                )
    polygon_offsets = np.zeros(pair_count + 1, dtype=np.int64)
    polygon_offsets[1:] = np.cumsum(polygon_counts)
    vertex_offsets = np.zeros(pair_count + 1, dtype=np.int64)
    vertex_offsets[1:] = np.cumsum(vertex_counts)
    out = (
        np.empty(polygon_offsets[-1], dtype=np.int64), np.empty(polygon_offsets[-1] + 1, dtype=np.int64),
        np.empty((vertex_offsets[-1], 2)), np.empty(vertex_offsets[-1], dtype=np.bool_),
    )
    out[1][-1] = vertex_offsets[-1]
    for block in prange(blocks):
        buffers = _pair_buffers()
        for index in range(block * span, min(pair_count, (block + 1) * span)):
            if polygon_counts[index]:
                _fold_pair(
                    hulls[index], counts[index], normals_a[index], normals_b[index], buffers, out,
                    polygon_offsets[index], vertex_offsets[index], True,
                )
    return out


# ---------------------------------------------------------------------------
# 5. Grids over the half cube


@njit(cache=True)
def _cell(coordinate, cells):
    index = int(np.floor((coordinate + 1.0) * 0.5 * cells))
    return min(max(index, 0), cells - 1)


@njit(cache=True)
def _cover(u0, v0, u1, v1, cells, pad, face, out, offset, write):
    """Grid cells (ids) within ``pad`` of the segment (u0, v0)-(u1, v1) on one face,
    column by column; returns their count, writes them from ``offset`` if ``write``."""
    if u0 > u1:
        u0, v0, u1, v1 = u1, v1, u0, v0
    width = 2.0 / cells
    count = 0
    for column in range(_cell(u0 - pad, cells), _cell(u1 + pad, cells) + 1):
        low_u = max(u0, -1.0 + column * width - pad)
        high_u = min(u1, -1.0 + (column + 1) * width + pad)
        if u1 - u0 > 1e-300:
            v_low = v0 + (v1 - v0) * (low_u - u0) / (u1 - u0)
            v_high = v0 + (v1 - v0) * (high_u - u0) / (u1 - u0)
        else:
            v_low, v_high = v0, v1
        for row in range(_cell(min(v_low, v_high) - pad, cells), _cell(max(v_low, v_high) + pad, cells) + 1):
            if write:
                out[offset + count] = (face * cells + row) * cells + column
            count += 1
    return count


@njit(cache=True)
def _csr(keys, values, key_count):
    """Values grouped by key: (key_count + 1,) starts and the values in key order."""
    order = np.argsort(keys, kind="mergesort")
    starts = np.zeros(key_count + 1, dtype=np.int64)
    for key in keys:
        starts[key + 1] += 1
    return np.cumsum(starts), values[order]


@njit(cache=True)
def _bucket_pieces(faces, starts, ends, cells, pad):
    """CSR lists of the pieces crossing each grid cell of the half cube (3 cells^2)."""
    per_piece = np.zeros(faces.shape[0], dtype=np.int64)
    dummy = np.zeros(1, dtype=np.int64)
    for index in range(faces.shape[0]):
        u0, v0 = _face_coordinates(starts[index], faces[index])
        u1, v1 = _face_coordinates(ends[index], faces[index])
        per_piece[index] = _cover(u0, v0, u1, v1, cells, pad, faces[index], dummy, 0, False)
    registered = np.empty(per_piece.sum(), dtype=np.int64)
    owner = np.empty(per_piece.sum(), dtype=np.int64)
    offset = 0
    for index in range(faces.shape[0]):
        u0, v0 = _face_coordinates(starts[index], faces[index])
        u1, v1 = _face_coordinates(ends[index], faces[index])
        _cover(u0, v0, u1, v1, cells, pad, faces[index], registered, offset, True)
        owner[offset : offset + per_piece[index]] = index
        offset += per_piece[index]
    return _csr(registered, owner, 3 * cells * cells)


_PAIR_CHUNK = 1 << 18
"""Pairs whose arcs are folded and pruned at once (memory: ~0.5 kB per pair in flight)."""

_LEVELS = np.array([64, 16, 4, 1])
"""Cells per face side of the polygon index's levels: a polygon is filed at the finest
level where its bounding box spans at most 3 x 3 cells, so it is filed at most 9 times."""

_PRUNE_TRIES = 1024
"""Cell-list entries examined per pruning query (largest polygons first) before the
direction or piece is kept unpruned: keeping is always safe, and it bounds the cost of
the directions no polygon covers (the castable ones), which would scan every nearby polygon."""

_BITMAP_CELLS = 256
"""Cells per face side of the coverage bitmap: a piece all of whose cells lie inside
non-castable polygons is inside their union and pruned without a polygon scan."""


@njit(cache=True)
def _level_offsets(levels):
    offsets = np.zeros(levels.shape[0] + 1, dtype=np.int64)
    for level in range(levels.shape[0]):
        offsets[level + 1] = offsets[level] + 3 * levels[level] * levels[level]
    return offsets


@njit(cache=True)
def _file_polygons(faces, starts, coordinates, levels):
    """(cell, polygon) filings in the multi-level grid, the polygons' bounding boxes
    (r, 4: low u, high u, low v, high v) and areas (r,)."""
    offsets = _level_offsets(levels)
    count = faces.shape[0]
    keys = np.empty(9 * count, dtype=np.int64)
    values = np.empty(9 * count, dtype=np.int64)
    boxes = np.empty((count, 4))
    areas = np.zeros(count)
    filed = 0
    for index in range(count):
        first, last = starts[index], starts[index + 1]
        low_u, high_u = coordinates[first:last, 0].min(), coordinates[first:last, 0].max()
        low_v, high_v = coordinates[first:last, 1].min(), coordinates[first:last, 1].max()
        boxes[index, 0], boxes[index, 1], boxes[index, 2], boxes[index, 3] = low_u, high_u, low_v, high_v
        for vertex in range(first, last):
            following = vertex + 1 if vertex + 1 < last else first
            areas[index] += coordinates[vertex, 0] * coordinates[following, 1] - coordinates[vertex, 1] * coordinates[following, 0]
        for level in range(levels.shape[0]):
            cells = levels[level]
            first_u, last_u, first_v, last_v = _cell(low_u, cells), _cell(high_u, cells), _cell(low_v, cells), _cell(high_v, cells)
            if last_u - first_u <= 2 and last_v - first_v <= 2:
                for row in range(first_v, last_v + 1):
                    for column in range(first_u, last_u + 1):
                        keys[filed] = offsets[level] + (faces[index] * cells + row) * cells + column
                        values[filed] = index
                        filed += 1
                break
    return keys[:filed], values[:filed], boxes, areas


def _polygon_index(polygons: tuple, margin: float) -> tuple:
    """The arguments of :func:`_covered` for the folded polygons: the coverage bitmap,
    CSR cell lists of the multi-level grid, the largest polygons first in each cell."""
    faces, starts, coordinates, open_edges = polygons
    keys, values, boxes, areas = _file_polygons(faces, starts, coordinates, _LEVELS)
    order = np.lexsort((-areas[values], keys))
    cell_start = np.zeros(int(_level_offsets(_LEVELS)[-1]) + 1, dtype=np.int64)
    cell_start[1:] = np.cumsum(np.bincount(keys, minlength=len(cell_start) - 1))
    bitmap = _coverage_bitmap(faces, starts, coordinates, open_edges, _BITMAP_CELLS, margin)
    return (bitmap, cell_start, values[order], starts, coordinates, open_edges, boxes, _LEVELS, margin, _PRUNE_TRIES)


@njit(cache=True)
def _strictly_inside(coordinates, open_edges, first, last, u, v, margin):
    """(u, v) inside the counter-clockwise convex polygon coordinates[first:last] by more
    than ``margin`` from its boundary edges, and within ``margin`` of its open (cut) edges."""
    for vertex in range(first, last):
        following = vertex + 1 if vertex + 1 < last else first
        a_u, a_v = coordinates[vertex, 0], coordinates[vertex, 1]
        edge_u, edge_v = coordinates[following, 0] - a_u, coordinates[following, 1] - a_v
        depth = edge_u * (v - a_v) - edge_v * (u - a_u)
        limit = margin * np.sqrt(edge_u * edge_u + edge_v * edge_v)
        if depth <= (-limit if open_edges[vertex] else limit):
            return False
    return True


@njit(cache=True)
def _covered(face, u0, v0, u1, v1, index):
    """Whether the segment (u0, v0)-(u1, v1) lies in covered bitmap cells only (inside the
    union of non-castable polygons), or one polygon holds both ends strictly inside (at
    most ``tries`` entries of the cell lists are examined); ``index`` from :func:`_polygon_index`."""
    bitmap, cell_start, members, starts, coordinates, open_edges, boxes, levels, margin, tries = index
    if _cells_covered(bitmap, face, u0, v0, u1, v1):
        return True
    offsets = _level_offsets(levels)
    tested = 0
    for level in range(levels.shape[0] - 1, -1, -1):  # coarse levels hold the large polygons
        cells = levels[level]
        cell = offsets[level] + (face * cells + _cell(v0, cells)) * cells + _cell(u0, cells)
        for position in range(cell_start[cell], cell_start[cell + 1]):
            tested += 1
            if tested > tries:
                return False
            polygon = members[position]
            box = boxes[polygon]
            if not (box[0] <= min(u0, u1) and max(u0, u1) <= box[1] and box[2] <= min(v0, v1) and max(v0, v1) <= box[3]):
                continue
            first, last = starts[polygon], starts[polygon + 1]
            if _strictly_inside(coordinates, open_edges, first, last, u0, v0, margin) and _strictly_inside(
                coordinates, open_edges, first, last, u1, v1, margin
            ):
                return True
    return False


@njit(cache=True)
def _line_interval(coordinates, first, last, v):
    """The u range where the horizontal line at ``v`` meets the convex polygon (low > high: none)."""
    low, high = np.inf, -np.inf
    for vertex in range(first, last):
        following = vertex + 1 if vertex + 1 < last else first
        a_u, a_v = coordinates[vertex, 0], coordinates[vertex, 1]
        b_u, b_v = coordinates[following, 0], coordinates[following, 1]
        if (a_v - v) * (b_v - v) <= 0.0:
            if a_v == b_v:
                low, high = min(low, a_u, b_u), max(high, a_u, b_u)
            else:
                u = a_u + (b_u - a_u) * (v - a_v) / (b_v - a_v)
                low, high = min(low, u), max(high, u)
    return low, high


@njit(cache=True)
def _coverage_bitmap(faces, starts, coordinates, open_edges, cells, margin):
    """(3, cells, cells) bool over the half cube: the grid cells lying inside one
    non-castable polygon (every corner deeper than ``margin``: the depth below a convex
    polygon's edges is concave, so the whole cell is). Row by row per polygon: the cells
    within the polygon's u ranges on both lines bounding the row, a difference array."""
    marks = np.zeros((3, cells, cells + 1), dtype=np.int32)
    width = 2.0 / cells
    for index in range(faces.shape[0]):
        first, last = starts[index], starts[index + 1]
        face = faces[index]
        low_v, high_v = coordinates[first:last, 1].min(), coordinates[first:last, 1].max()
        first_row = int(np.ceil((low_v + 1.0) / width))
        last_row = int(np.floor((high_v + 1.0) / width)) - 1
        for row in range(max(first_row, 0), min(last_row, cells - 1) + 1):
            bottom, top = -1.0 + row * width, -1.0 + (row + 1) * width
            low_bottom, high_bottom = _line_interval(coordinates, first, last, bottom)
            low_top, high_top = _line_interval(coordinates, first, last, top)
            left, right = max(low_bottom, low_top), min(high_bottom, high_top)
            first_column = max(int(np.ceil((left + 1.0) / width)), 0)
            last_column = min(int(np.floor((right + 1.0) / width)) - 1, cells - 1)
            while first_column <= last_column and not (
                _strictly_inside(coordinates, open_edges, first, last, -1.0 + first_column * width, bottom, margin)
                and _strictly_inside(coordinates, open_edges, first, last, -1.0 + first_column * width, top, margin)
            ):
                first_column += 1
            while first_column <= last_column and not (
                _strictly_inside(coordinates, open_edges, first, last, -1.0 + (last_column + 1) * width, bottom, margin)
                and _strictly_inside(coordinates, open_edges, first, last, -1.0 + (last_column + 1) * width, top, margin)
            ):
                last_column -= 1
            if first_column <= last_column:
                marks[face, row, first_column] += 1
                marks[face, row, last_column + 1] -= 1
    covered = np.zeros((3, cells, cells), dtype=np.bool_)
    for face in range(3):
        for row in range(cells):
            running = 0
            for column in range(cells):
                running += marks[face, row, column]
                covered[face, row, column] = running > 0
    return covered


@njit(cache=True)
def _cells_covered(bitmap, face, u0, v0, u1, v1):
    """Whether every bitmap cell the segment (u0, v0)-(u1, v1) touches is covered."""
    cells = bitmap.shape[1]
    if u0 > u1:
        u0, v0, u1, v1 = u1, v1, u0, v0
    width = 2.0 / cells
    for column in range(_cell(u0, cells), _cell(u1, cells) + 1):
        low_u = max(u0, -1.0 + column * width)
        high_u = min(u1, -1.0 + (column + 1) * width)
        if u1 - u0 > 1e-300:
            v_low = v0 + (v1 - v0) * (low_u - u0) / (u1 - u0)
            v_high = v0 + (v1 - v0) * (high_u - u0) / (u1 - u0)
        else:
            v_low, v_high = v0, v1
        for row in range(_cell(min(v_low, v_high), cells), _cell(max(v_low, v_high), cells) + 1):
            if not bitmap[face, row, column]:
                return False
    return True


@njit(cache=True, parallel=True)
def _covered_pieces(faces, piece_starts, piece_ends, index):
    """Pieces lying strictly inside one non-castable polygon, (q,) bool."""
    covered = np.zeros(faces.shape[0], dtype=np.bool_)
    for piece in prange(faces.shape[0]):
        u0, v0 = _face_coordinates(piece_starts[piece], faces[piece])
        u1, v1 = _face_coordinates(piece_ends[piece], faces[piece])
        covered[piece] = _covered(faces[piece], u0, v0, u1, v1, index)
    return covered


@njit(cache=True, parallel=True)
def _covered_points(points, index):
    """Canonical directions strictly inside a non-castable polygon, (k,) bool."""
    covered = np.zeros(points.shape[0], dtype=np.bool_)
    for point in prange(points.shape[0]):
        face = np.argmax(np.abs(points[point]))
        u, v = _face_coordinates(points[point], face)
        covered[point] = _covered(face, u, v, u, v, index)
    return covered


# ---------------------------------------------------------------------------
# 6. Arc-arc crossings


@njit(cache=True)
def _crossing(first, second, normals, starts, ends, after_start, before_end, start_flags, end_flags, parallel, tolerance, merge):
    """The crossing of two pieces: (found, x, y, z). A crossing at an arc's own end point
    (a hull vertex, a candidate already) is not reported when ``merge`` > 0."""
    x = normals[first, 1] * normals[second, 2] - normals[first, 2] * normals[second, 1]
    y = normals[first, 2] * normals[second, 0] - normals[first, 0] * normals[second, 2]
    z = normals[first, 0] * normals[second, 1] - normals[first, 1] * normals[second, 0]
    length = np.sqrt(x * x + y * y + z * z)
    if length < parallel:
        return False, 0.0, 0.0, 0.0
    x, y, z = x / length, y / length, z / length
    if x * (starts[first, 0] + ends[first, 0]) + y * (starts[first, 1] + ends[first, 1]) + z * (starts[first, 2] + ends[first, 2]) < 0.0:
        x, y, z = -x, -y, -z
    for piece in (first, second):
        from_start = x * after_start[piece, 0] + y * after_start[piece, 1] + z * after_start[piece, 2]
        to_end = x * before_end[piece, 0] + y * before_end[piece, 1] + z * before_end[piece, 2]
        if from_start < -tolerance or to_end < -tolerance:
            return False, 0.0, 0.0, 0.0
        if (start_flags[piece] and from_start <= merge) or (end_flags[piece] and to_end <= merge):
            return False, 0.0, 0.0, 0.0
    return True, x, y, z


@njit(cache=True)
def _in_cell(x, y, z, face, row, column, cells, pad):
    """Whether the direction (x, y, z) lies on cube face ``face`` in grid cell (row, column),
    within ``pad`` (the outer cells are open towards the face's edges)."""
    along = x if face == 0 else (y if face == 1 else z)
    if along <= 0.0:
        return False
    first = y if face == 0 else (z if face == 1 else x)
    second = z if face == 0 else (x if face == 1 else y)
    u, v = first / along, second / along
    width = 2.0 / cells
    low_u, low_v = -1.0 + column * width, -1.0 + row * width
    inside_u = (column == 0 or u >= low_u - pad) and (column == cells - 1 or u <= low_u + width + pad)
    inside_v = (row == 0 or v >= low_v - pad) and (row == cells - 1 or v <= low_v + width + pad)
    return inside_u and inside_v


@njit(cache=True, parallel=True)
def _cell_crossings(cell_start, members, pieces, cells, pad, parallel, tolerance, merge, write, offsets, out):
    """Per cell, the crossings of its pieces that lie in the cell: counts (cells,) and,
    if ``write``, the points from ``offsets`` into ``out`` (total, 3)."""
    normals, starts, ends, after_start, before_end, start_flags, end_flags = pieces
    cell_count = cell_start.shape[0] - 1
    counts = np.zeros(cell_count, dtype=np.int64)
    for cell in prange(cell_count):
        first, last = cell_start[cell], cell_start[cell + 1]
        if last - first < 2:
            continue
        face, rest = cell // (cells * cells), cell % (cells * cells)
        row, column = rest // cells, rest % cells
        found = 0
        for position in range(first, last):
            for other_position in range(position + 1, last):
                crosses, x, y, z = _crossing(
                    members[position], members[other_position], normals, starts, ends,
                    after_start, before_end, start_flags, end_flags, parallel, tolerance, merge,
                )
                if crosses and _in_cell(x, y, z, face, row, column, cells, pad):
                    if write:
                        out[offsets[cell] + found, 0] = x
                        out[offsets[cell] + found, 1] = y
                        out[offsets[cell] + found, 2] = z
                    found += 1
        counts[cell] = found
    return counts


def _grid_size(faces: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> int:
    """Cells per cube-face side for the crossing sweep: about eight pieces per cell, but
    cells no smaller than a sixteenth of the median piece (long pieces would otherwise be
    filed in many cells; the pairs sharing a cell then are mostly true crossings)."""
    if len(faces) == 0:
        return 1
    rows = np.arange(len(faces))
    axis_start, axis_end = starts[rows, faces], ends[rows, faces]
    lengths = np.hypot(
        starts[rows, (faces + 1) % 3] / axis_start - ends[rows, (faces + 1) % 3] / axis_end,
        starts[rows, (faces + 2) % 3] / axis_start - ends[rows, (faces + 2) % 3] / axis_end,
    )
    by_count = np.sqrt(len(faces) / 24.0)
    by_length = 16.0 / max(float(np.median(lengths)), 1e-6)
    return int(np.clip(min(by_count, by_length), 1, 2048))


@dataclass(frozen=True)
class _Pieces:
    """Arc pieces folded onto the half cube (q of them)."""

    faces: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    normals: np.ndarray
    start_flags: np.ndarray
    end_flags: np.ndarray

    def subset(self, keep: np.ndarray) -> _Pieces:
        return _Pieces(*(values[keep] for values in self._fields()))

    def _fields(self) -> tuple:
        return (self.faces, self.starts, self.ends, self.normals, self.start_flags, self.end_flags)

    @staticmethod
    def concatenate(parts: list[_Pieces]) -> _Pieces:
        if not parts:
            return _Pieces.empty()
        return _Pieces(*(np.concatenate(fields) for fields in zip(*(part._fields() for part in parts))))

    @staticmethod
    def empty() -> _Pieces:
        vectors = np.zeros((0, 3))
        return _Pieces(np.zeros(0, dtype=np.int64), vectors, vectors, vectors, np.zeros(0, dtype=bool), np.zeros(0, dtype=bool))

    def __len__(self) -> int:
        return len(self.faces)


def _fold(starts: np.ndarray, ends: np.ndarray, tolerances: ExactTolerances) -> _Pieces:
    """Arcs (a, 3) -> pieces; arcs shorter than the co-circular threshold are dropped
    (their ends, hull vertices, are candidates anyway)."""
    normals = np.cross(starts, ends)
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > tolerances.parallel
    if not keep.any():
        return _Pieces.empty()
    return _Pieces(*_fold_arcs(starts[keep], ends[keep], normals[keep] / lengths[keep, None], _FACE_PLANES))


def _piece_crossings(pieces: _Pieces, tolerances: ExactTolerances, skip_ends: bool) -> tuple[np.ndarray, dict]:
    """Crossing points of the pieces (not deduplicated) and the sweep's cost figures."""
    cells = _grid_size(pieces.faces, pieces.starts, pieces.ends)
    pad = 1e-9
    cell_start, members = _bucket_pieces(pieces.faces, pieces.starts, pieces.ends, cells, pad)
    occupancy = np.diff(cell_start)
    pair_tests = int((occupancy * (occupancy - 1) // 2).sum())
    if pair_tests > MAX_PAIR_TESTS:
        raise ValueError(
            f"the arrangement needs {pair_tests} arc pair tests, more than MAX_PAIR_TESTS = {MAX_PAIR_TESTS}: "
            "use prune=True, stop_at_first=True (the hull vertices are tested before any crossing), "
            "or a coarser mesh"
        )
    after_start = np.cross(pieces.normals, pieces.starts)  # x . (n x s) = (s x x) . n
    before_end = np.cross(pieces.ends, pieces.normals)  # x . (e x n) = (x x e) . n
    packed = (pieces.normals, pieces.starts, pieces.ends, after_start, before_end, pieces.start_flags, pieces.end_flags)
    merge = tolerances.merge if skip_ends else -1.0
    arguments = (cell_start, members, packed, cells, pad, tolerances.parallel, tolerances.angle, merge)
    counts = _cell_crossings(*arguments, False, np.zeros(1, dtype=np.int64), np.zeros((0, 3)))
    offsets = np.concatenate([[0], np.cumsum(counts)])
    if offsets[-1] > MAX_CROSSINGS:
        raise ValueError(
            f"the arrangement has {offsets[-1]} arc crossings, more than MAX_CROSSINGS = {MAX_CROSSINGS}: "
            "use prune=True, stop_at_first=True or a coarser mesh"
        )
    points = np.empty((int(offsets[-1]), 3))
    _cell_crossings(*arguments, True, offsets, points)
    cost = {"grid": cells, "filed": len(members), "pair_tests": pair_tests, "crossings": len(points)}
    return points, cost


def arc_crossings(starts: np.ndarray, ends: np.ndarray, tolerances: ExactTolerances = EXACT_TOLERANCES) -> np.ndarray:
    """Pairwise crossings of great-circle arcs and of their antipodes, (k, 3) canonical.

    The crossing of two great circles with unit normals n1, n2 is
    +-(n1 x n2) / |n1 x n2|; it is kept if it lies on both arcs, each end
    allowing ``tolerances.angle`` radians of slack (so crossings at an end
    are kept). Arcs whose circles' normals have a cross product shorter than
    ``tolerances.parallel`` are co-circular and not crossed. The arcs are
    folded onto the half cube x = 1, y = 1, z = 1 and bucketed on a grid
    there, so pairs of arcs far apart are never tested.

    Parameters
    ----------
    starts, ends : (a, 3) float
        End points of arcs shorter than pi (any length > 0, normalized here).
    tolerances : ExactTolerances

    Returns
    -------
    (k, 3) float
        Canonical unit directions, deduplicated to ``tolerances.merge``.
    """
    starts = _unit_rows(starts)
    ends = _unit_rows(ends)
    if starts.shape != ends.shape:
        raise ValueError(f"starts {starts.shape} and ends {ends.shape}: must have the same shape")
    points, _ = _piece_crossings(_fold(starts, ends, tolerances), tolerances, skip_ends=False)
    return _deduplicate(points, tolerances.merge)


def _unit_rows(directions) -> np.ndarray:
    """Unit rows (k, 3) of ``directions``, unflipped; ValueError for zero or non-finite rows."""
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    lengths = np.linalg.norm(directions, axis=1)
    if not (np.isfinite(lengths).all() and (lengths > 0).all()):
        raise ValueError("directions: every row must be a finite non-zero vector")
    return directions / lengths[:, None]


def _deduplicate(directions: np.ndarray, spacing: float) -> np.ndarray:
    """Canonical directions, the first of each ``spacing`` grid cell, in their order."""
    if len(directions) == 0:
        return np.zeros((0, 3))
    directions = canonical(directions)
    keys = np.round(directions / spacing).astype(np.int64)
    order = np.lexsort(keys.T)
    ordered = keys[order]
    starts = np.flatnonzero(np.concatenate([[True], (ordered[1:] != ordered[:-1]).any(axis=1)]))
    first = np.minimum.reduceat(order, starts)
    return directions[np.sort(first)]


# ---------------------------------------------------------------------------
# 7. The exact mode


@dataclass(frozen=True)
class ExactArrangement:
    """The region boundaries of a mesh's potentially interacting pairs, and what was pruned.

    Attributes
    ----------
    face_count : int
    pairs : (p, 2) int
        The pairs the lemma leaves (of face_count (face_count - 1) / 2).
    regions : int
        Pairs with a region of positive area (the rest are arcs or points).
    arcs : int
        Hull arcs (one region per pair, the antipode implied).
    pieces : int
        Arc pieces after folding onto the half cube.
    hull_vertices : int
        Distinct canonical hull vertices.
    vertices : (h, 3) float
        The hull vertices kept as candidates.
    kept_pieces : int
        Pieces kept for the crossing sweep.
    """

    face_count: int
    pairs: np.ndarray
    regions: int
    arcs: int
    pieces: int
    hull_vertices: int
    vertices: np.ndarray
    kept_pieces: int
    _pieces: _Pieces = field(repr=False)
    _index: tuple | None = field(repr=False)

    def crossings(self, tolerances: ExactTolerances = EXACT_TOLERANCES) -> tuple[np.ndarray, dict]:
        """Crossing candidates not among the vertices (k, 3), and the sweep's cost figures
        (grid size, pieces filed, pair tests, crossings before deduplication and pruning)."""
        points, cost = _piece_crossings(self._pieces, tolerances, skip_ends=True)
        points = _deduplicate(points, tolerances.merge)
        cost["distinct"] = len(points)
        if self._index is not None and len(points):
            points = points[~_covered_points(points, self._index)]
        # A crossing can fall on another arc's end: keep only those not among the vertices.
        points = _deduplicate(np.vstack([self.vertices, points]), tolerances.merge)[len(self.vertices) :]
        cost["kept"] = len(points)
        return points, cost


def _hull_arcs(hulls: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arcs v_k -> v_k+1 of every region (a polygon closes, a 2-vertex region is one arc)."""
    arc_counts = np.where(counts >= 3, counts, np.where(counts == 2, 1, 0))
    owner = np.repeat(np.arange(len(counts)), arc_counts)
    local = np.arange(arc_counts.sum()) - np.repeat(np.cumsum(arc_counts) - arc_counts, arc_counts)
    following = (local + 1) % counts[owner]
    return hulls[owner, local], hulls[owner, following]


def exact_arrangement(
    vertices: np.ndarray,
    faces: np.ndarray,
    max_faces: int = DEFAULT_MAX_FACES,
    prune: bool = True,
    tolerances: ExactTolerances = EXACT_TOLERANCES,
    progress: Progress | None = None,
) -> ExactArrangement:
    """The inaccessibility regions of a mesh's potentially interacting pairs (§4.2), folded
    onto one half of the sphere; parameters as for :func:`exact_candidate_directions`."""
    vertices, faces = _check_mesh(vertices, faces)
    if max_faces < 1:
        raise ValueError(f"max_faces = {max_faces!r}: must be >= 1")
    if len(faces) > max_faces:
        raise ValueError(
            f"the mesh has {len(faces)} faces, more than max_faces = {max_faces}: exact mode is for parts "
            "with up to a few thousand faces (its pairs grow as faces^2, its arc crossings up to faces^4); "
            "decimate the mesh, use the approximate candidate directions, or raise max_faces"
        )
    stages = 4

    def report(stage: int, message: str) -> None:
        if progress is not None:
            progress(stage, stages, message)

    pairs = potentially_interacting_pairs(vertices, faces)
    report(1, f"lemma: {len(pairs)} of {len(faces) * (len(faces) - 1) // 2} face pairs may interact")
    hulls, counts = _regions(vertices, faces, pairs, TOLERANCES.distance, tolerances.angle, tolerances.pole)
    # Pairs without a region (vectors not in an open hemisphere) intersect or share an edge
    # geometrically: an invalid mesh, which mesh validation reports; here they bound nothing.
    index = None
    if prune and len(pairs):
        normals = face_normals(vertices, faces)
        polygons = _noncastable_polygons(hulls, counts, normals[pairs[:, 0]], normals[pairs[:, 1]])
        index = _polygon_index(polygons, tolerances.inside)
        report(2, f"regions of {len(pairs)} pairs, {len(polygons[0])} non-castable polygons indexed")
    else:
        report(2, f"regions of {len(pairs)} pairs")
    # Arcs in chunks of pairs: only the kept pieces and vertices stay in memory.
    arcs = pieces = 0
    kept_pieces, kept_vertices, hull_vertices = [], [], []
    for first in range(0, len(pairs), _PAIR_CHUNK):
        chunk = slice(first, first + _PAIR_CHUNK)
        starts, ends = _hull_arcs(hulls[chunk], counts[chunk])
        folded = _fold(starts, ends, tolerances)
        arcs, pieces = arcs + len(starts), pieces + len(folded)
        corners = _deduplicate(hulls[chunk][np.arange(9)[None, :] < counts[chunk, None]], tolerances.merge)
        hull_vertices.append(corners)
        if index is not None:
            folded = folded.subset(~_covered_pieces(folded.faces, folded.starts, folded.ends, index))
            corners = corners[~_covered_points(corners, index)]
        kept_pieces.append(folded)
        kept_vertices.append(corners)
        report(3, f"{min(first + _PAIR_CHUNK, len(pairs))} of {len(pairs)} pairs: {arcs} arcs, {pieces} pieces")
    all_vertices = _deduplicate(np.vstack(hull_vertices), tolerances.merge) if hull_vertices else np.zeros((0, 3))
    vertex_candidates = _deduplicate(np.vstack(kept_vertices), tolerances.merge) if kept_vertices else np.zeros((0, 3))
    piece_candidates = _Pieces.concatenate(kept_pieces)
    report(4, f"kept {len(vertex_candidates)} of {len(all_vertices)} hull vertices and {len(piece_candidates)} of {pieces} arc pieces")
    return ExactArrangement(
        face_count=len(faces),
        pairs=pairs,
        regions=int((counts >= 3).sum()),
        arcs=arcs,
        pieces=pieces,
        hull_vertices=len(all_vertices),
        vertices=vertex_candidates,
        kept_pieces=len(piece_candidates),
        _pieces=piece_candidates,
        _index=index,
    )


def exact_candidate_directions(
    vertices: np.ndarray,
    faces: np.ndarray,
    max_faces: int = DEFAULT_MAX_FACES,
    progress: Progress | None = None,
    prune: bool = True,
    tolerances: ExactTolerances = EXACT_TOLERANCES,
) -> np.ndarray:
    """The candidate directions of the convex hull intersection algorithm (§4.2), (k, 3).

    The vertices of the potentially interacting pairs' inaccessibility
    regions, then the crossings of their arcs, folded onto one half of the
    sphere by the arrangement's antipodal symmetry and deduplicated;
    canonical unit vectors (largest component positive), hull vertices
    first. If any direction is castable, one of these is (up to round-off).
    A part without interacting pairs (convex) has no region: every
    direction is castable and the three coordinate axes stand for all.

    With ``prune`` (the seed's §5 proposal), candidates and arc pieces lying
    strictly inside the union of the regions' parts where both facets are
    up-facets (or both down-facets) are left out: those directions are
    certainly not castable, and an arc piece inside them bounds no castable
    direction, so the guarantee is kept; it assumes a closed mesh (d and -d
    then are equally castable). Without pruning the crossings grow as m^4:
    a 192-face torus has 0.66M distinct crossings unpruned, 289 candidates pruned.

    Cost, measured on 2 shared cores: a 1654-face mesh (Spot, low
    resolution) leaves 433k pairs and 2.6M arcs, and is proven not castable
    in ~15 s and 0.8 GB; a 4608-face torus (4.05M pairs, 24M arcs) takes
    ~85 s and 2.5 GB. The first call compiles the numba kernels (~45 s,
    cached on disk afterwards).

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward oriented
    max_faces : int, default 5000
        Larger meshes are refused.
    progress : callable, optional
        ``progress(done, total, message)``.
    prune : bool, default True
    tolerances : ExactTolerances

    Raises
    ------
    ValueError
        More than ``max_faces`` faces, malformed arrays, or an arrangement
        beyond ``MAX_PAIR_TESTS`` / ``MAX_CROSSINGS``.
    """
    found = exact_arrangement(vertices, faces, max_faces, prune, tolerances, progress)
    crossings, cost = found.crossings(tolerances)
    if progress is not None:
        progress(1, 1, f"{cost['pair_tests']} arc pairs tested, {len(crossings)} crossing candidates")
    if len(found.pairs) == 0:
        return np.eye(3)
    return np.vstack([found.vertices, crossings])


def exact_castable_directions(
    vertices: np.ndarray,
    faces: np.ndarray,
    resolution: int = DEFAULT_RESOLUTION,
    max_faces: int = DEFAULT_MAX_FACES,
    stop_at_first: bool = False,
    batch: int = 4096,
    progress: Progress | None = None,
    prune: bool = True,
    tolerances: ExactTolerances = EXACT_TOLERANCES,
) -> tuple[np.ndarray, np.ndarray]:
    """The exact candidates tested for castability with the visibility test of §3.1.

    The hull vertices are tested first, then the arc crossings (§4.2.1).
    A candidate on a region boundary is a direction where two up-facets'
    projections just touch (zero-area overlap); the raster test counts that
    as castable, because a pixel centre on an edge shared by two
    projections belongs to neither facet (``kernel.casting.analysis.visibility.INSET``). Like
    the seed's GPU test it can miss overlaps thinner than a pixel, so a
    verdict holds at ``resolution``.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward oriented
    resolution : int, default 256
        Pixels of the visibility test along the projection's larger side.
    max_faces : int, default 5000
    stop_at_first : bool, default False
        Stop after the first batch holding a castable direction (the
        crossings are not computed if a hull vertex is castable); the result
        then holds only the tested candidates.
    batch : int, default 4096
        Directions per call of the visibility test (progress granularity).
    progress : callable, optional
        ``progress(done, total, message)``.
    prune, tolerances
        As for :func:`exact_candidate_directions`.

    Returns
    -------
    candidates : (k, 3) float
        Canonical unit directions, in the order tested.
    castable : (k,) bool
    """
    if batch < 1:
        raise ValueError(f"batch = {batch!r}: must be >= 1")
    found = exact_arrangement(vertices, faces, max_faces, prune, tolerances, progress)
    tester = DirectionTester(vertices, faces, resolution)
    tested: list[np.ndarray] = []
    verdicts: list[np.ndarray] = []

    def test(directions: np.ndarray, stage: str) -> bool:
        for first in range(0, len(directions), batch):
            chunk = directions[first : first + batch]
            tested.append(chunk)
            verdicts.append(tester.castable_directions(chunk))
            if progress is not None:
                progress(min(first + batch, len(directions)), len(directions), f"testing {stage}")
            if stop_at_first and verdicts[-1].any():
                return True
        return False

    if len(found.pairs) == 0:
        test(np.eye(3), "coordinate axes (no interacting pairs)")
    elif not test(found.vertices, "hull vertices"):
        test(found.crossings(tolerances)[0], "arc crossings")
    if not tested:
        return np.zeros((0, 3)), np.zeros(0, dtype=bool)
    return np.vstack(tested), np.concatenate(verdicts)
