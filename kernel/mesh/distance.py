"""How far apart two surfaces are: the two-sided Hausdorff distance of triangle meshes.

Seed ``000_4a6205648933b786`` Appendix C reports the Hausdorff distance of every
design of Table C.2 to its original, "scaled by the original's bounding box
diagonal", with gptoolbox's ``hausdorff`` (the vertices of one mesh to the
triangles of the other, both ways) after upsampling both meshes twice: the
vertices become the barycentric lattice of step 1/4 on every face.
:func:`hausdorff_distance` does the same plus area-uniform random samples;
:func:`relative_hausdorff` divides by the first mesh's bounding-box diagonal.
Point-to-surface distances are exact: the closest triangle is looked up among
the nearest centroids (a KD-tree) and accepted once no other triangle can be
closer (``distance >= |p - centroid| - r``). Only the sampling of the query
surface approximates: ``h <= H <= h + sampling_error_bound``
(:func:`sampling_error_bound`). Meshes are (V, F) arrays in mm.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from kernel.core.parameters import require
from kernel.mesh.primitives import checked_mesh_arrays, face_areas

UPSAMPLE_LEVELS = 2
"""Midpoint subdivisions of the query surfaces: seed 000 App. C "upsampled twice"."""

SAMPLES = 20_000
"""Area-uniform random samples added to each mesh's query points (seeded, so repeatable)."""

_FIRST_CANDIDATES = 8
"""Nearest triangle centroids tried first; 8 settle almost every point of a fine mesh."""

_REFINED_PER_BATCH = 2048
"""Points made exact at a time while looking for the farthest one."""

_DEGENERATE_SINE_SQUARED = 1e-20
"""A triangle whose corner angle has sine below 1e-10 is treated as its three edges."""

_PAIRS_PER_CHUNK = 4_000_000
"""Candidate pairs looked up at once: bounds the KD-tree answers to ~100 MB."""


def bounding_box_diagonal(vertices) -> float:
    """Length of the axis-aligned bounding box diagonal, mm, of ``vertices`` (n, 3)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    return float(np.linalg.norm(np.ptp(vertices, axis=0)))


def point_triangle_distance(points, a, b, c) -> np.ndarray:
    """Distance from each point to its triangle.

    Parameters
    ----------
    points, a, b, c : (..., 3) float, mm
        Query points and the three corners of their triangles, broadcast
        against each other.

    Returns
    -------
    (...,) float, mm
        Euclidean distance to the closest point of the (closed) triangle.
        Degenerate triangles (collinear or repeated corners) count as the
        union of their three edges.
    """
    arrays = np.broadcast_arrays(*(np.asarray(array, dtype=np.float64) for array in (points, a, b, c)))
    shape = arrays[0].shape[:-1]
    flat = [np.ascontiguousarray(array.reshape(-1, 3)) for array in arrays]
    return _paired_distances(*flat).reshape(shape)


@njit(cache=True)
def _segment_distance_squared(p, start, end) -> float:
    along0, along1, along2 = end[0] - start[0], end[1] - start[1], end[2] - start[2]
    offset0, offset1, offset2 = p[0] - start[0], p[1] - start[1], p[2] - start[2]
    length_squared = along0 * along0 + along1 * along1 + along2 * along2
    t = 0.0
    if length_squared > 0.0:
        t = min(max((offset0 * along0 + offset1 * along1 + offset2 * along2) / length_squared, 0.0), 1.0)
    x, y, z = offset0 - t * along0, offset1 - t * along1, offset2 - t * along2
    return x * x + y * y + z * z


@njit(cache=True)
def _triangle_distance_squared(p, a, b, c) -> float:
    """Squared distance from p to triangle abc: the Voronoi-region test of
    Ericson, Real-Time Collision Detection §5.1.5."""
    ab0, ab1, ab2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    ac0, ac1, ac2 = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    ab_ab = ab0 * ab0 + ab1 * ab1 + ab2 * ab2
    ac_ac = ac0 * ac0 + ac1 * ac1 + ac2 * ac2
    ab_ac = ab0 * ac0 + ab1 * ac1 + ab2 * ac2
    # |ab x ac|^2 by Lagrange's identity; near zero the regions are
    # meaningless, and a collinear triangle is exactly its edges.
    if ab_ab * ac_ac - ab_ac * ab_ac <= _DEGENERATE_SINE_SQUARED * ab_ab * ac_ac:
        return min(
            _segment_distance_squared(p, a, b), _segment_distance_squared(p, b, c), _segment_distance_squared(p, c, a)
        )
    ap0, ap1, ap2 = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    d1 = ab0 * ap0 + ab1 * ap1 + ab2 * ap2
    d2 = ac0 * ap0 + ac1 * ap1 + ac2 * ap2
    d3 = d1 - ab_ab  # ab . (p - b)
    d4 = d2 - ab_ac  # ac . (p - b)
    d5 = d1 - ab_ac  # ab . (p - c)
    d6 = d2 - ac_ac  # ac . (p - c)
    if d1 <= 0.0 and d2 <= 0.0:
        s, t = 0.0, 0.0
    elif d3 >= 0.0 and d4 <= d3:
        s, t = 1.0, 0.0
    else:
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            s, t = d1 / (d1 - d3), 0.0
        elif d6 >= 0.0 and d5 <= d6:
            s, t = 0.0, 1.0
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            s, t = 0.0, d2 / (d2 - d6)
        elif va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
            t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
            s = 1.0 - t
        else:
            denominator = va + vb + vc
            s, t = vb / denominator, vc / denominator
    x = ap0 - s * ab0 - t * ac0
    y = ap1 - s * ab1 - t * ac1
    z = ap2 - s * ab2 - t * ac2
    return x * x + y * y + z * z


@njit(cache=True)
def _paired_distances(points, a, b, c):
    result = np.empty(len(points))
    for index in range(len(points)):
        result[index] = np.sqrt(_triangle_distance_squared(points[index], a[index], b[index], c[index]))
    return result


@njit(cache=True)
def _nearest_candidate_distances(points, corners, candidates):
    """Distance from each point to the nearest of its candidate triangles.

    points (n, 3), corners (m, 3, 3), candidates (n, k) indexing corners.
    """
    result = np.empty(len(points))
    for index in range(len(points)):
        best = np.inf
        for candidate in candidates[index]:
            triangle = corners[candidate]
            best = min(best, _triangle_distance_squared(points[index], triangle[0], triangle[1], triangle[2]))
        result[index] = np.sqrt(best)
    return result


class _SurfaceLocator:
    """Exact point-to-surface distances through a KD-tree over triangle centroids."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        self.corners = np.ascontiguousarray(vertices[faces])
        centroids = self.corners.mean(axis=1)
        self.radius = float(np.linalg.norm(self.corners - centroids[:, None], axis=2).max())
        self.tree = cKDTree(centroids)
        self.face_count = len(faces)

    def bounds(self, points: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
        """Upper and lower bounds (k,) on the distance of each point, from its ``count`` nearest triangles.

        The upper bound is the exact distance to the nearest of those
        triangles; the lower bound also covers every other triangle. They are
        equal when the candidates provably hold the closest triangle.
        """
        count = self.face_count if 2 * count >= self.face_count else count
        upper = np.empty(len(points))
        lower = np.empty(len(points))
        chunk = max(1, _PAIRS_PER_CHUNK // count)
        for start in range(0, len(points), chunk):
            block = points[start : start + chunk]
            if count == self.face_count:  # every triangle: no search, and exact
                everything = np.broadcast_to(np.arange(count), (len(block), count))
                best = _nearest_candidate_distances(block, self.corners, everything)
                upper[start : start + chunk] = lower[start : start + chunk] = best
                continue
            centroid_distance, nearest = self.tree.query(block, k=count)
            centroid_distance = centroid_distance.reshape(len(block), count)
            nearest = nearest.reshape(len(block), count).astype(np.int64)
            best = _nearest_candidate_distances(block, self.corners, nearest)
            upper[start : start + chunk] = best
            outside = np.maximum(centroid_distance[:, -1] - self.radius, 0.0)
            lower[start : start + chunk] = np.minimum(best, outside)
        return upper, lower

    def distances(self, points: np.ndarray, count: int = _FIRST_CANDIDATES) -> np.ndarray:
        """Exact distance (k,) of every point to the surface, from ``count`` candidates up."""
        result = np.empty(len(points))
        pending = np.arange(len(points))
        while pending.size:
            upper, lower = self.bounds(points[pending], count)
            settled = upper <= lower
            result[pending[settled]] = upper[settled]
            pending = pending[~settled]
            count *= 8
        return result

    def farthest(self, points: np.ndarray) -> float:
        """Largest distance from ``points`` to the surface (the directed Hausdorff distance).

        One cheap pass bounds every point; then the unsettled points are made
        exact in batches, largest upper bound first, and every point whose
        upper bound falls below the largest proven distance drops out, so
        only the few that can still be the farthest are refined.
        """
        upper, lower = self.bounds(points, _FIRST_CANDIDATES)
        proven = float(lower.max())
        order = np.argsort(-upper, kind="stable")
        live = order[(upper[order] > lower[order]) & (upper[order] > proven)]
        while live.size:
            batch, live = live[:_REFINED_PER_BATCH], live[_REFINED_PER_BATCH:]
            proven = max(proven, float(self.distances(points[batch], 8 * _FIRST_CANDIDATES).max()))
            live = live[upper[live] > proven]
        return proven


def surface_distance(points, vertices, faces) -> np.ndarray:
    """Exact distance of each point to a triangle surface.

    Parameters
    ----------
    points : (k, 3) float, mm
    vertices : (n, 3) float, mm
    faces : (m, 3) int

    Returns
    -------
    (k,) float, mm
    """
    vertices, faces = checked_mesh_arrays(vertices, faces, "surface", min_faces=1)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return _SurfaceLocator(vertices, faces).distances(points)


def upsampled_points(vertices, faces, levels: int = UPSAMPLE_LEVELS) -> np.ndarray:
    """The vertices of the mesh after ``levels`` midpoint subdivisions, without building it.

    They are the barycentric lattice of step ``1 / 2**levels`` on every face:
    each original vertex once, each edge's interior lattice points once, each
    face's interior points once (gptoolbox ``upsample`` applied ``levels`` times).

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    levels : int, default 2

    Returns
    -------
    (n + (2**levels - 1) * edges + interior * m, 3) float, mm
    """
    require(isinstance(levels, (int, np.integer)) and levels >= 0, "levels", levels, "must be a whole number >= 0")
    vertices, faces = checked_mesh_arrays(vertices, faces, "mesh", min_faces=1)
    steps = 2**levels
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
    along = np.arange(1, steps) / steps
    edge_points = vertices[edges[:, 0], None] * (1 - along)[:, None] + vertices[edges[:, 1], None] * along[:, None]
    lattice = np.array([(i, j, steps - i - j) for i in range(1, steps) for j in range(1, steps - i)], dtype=np.float64)
    lattice = lattice.reshape(-1, 3) / steps
    interior = np.einsum("lk,mkd->mld", lattice, vertices[faces])
    used = np.unique(faces)
    return np.concatenate([vertices[used], edge_points.reshape(-1, 3), interior.reshape(-1, 3)])


def surface_samples(vertices, faces, count: int, seed: int = 0) -> np.ndarray:
    """``count`` points drawn uniformly by area from the surface, repeatable for a seed.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    count : int
    seed : int, default 0

    Returns
    -------
    (count, 3) float, mm
    """
    require(isinstance(count, (int, np.integer)) and count >= 0, "samples", count, "must be a whole number >= 0")
    vertices, faces = checked_mesh_arrays(vertices, faces, "mesh", min_faces=1)
    corners = vertices[faces]
    areas = face_areas(vertices, faces)
    if count == 0 or not areas.sum() > 0:
        return np.empty((0, 3))
    generator = np.random.default_rng(seed)
    chosen = generator.choice(len(faces), size=count, p=areas / areas.sum())
    u, v = generator.random(count), generator.random(count)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    chosen_corners = corners[chosen]
    return (
        chosen_corners[:, 0]
        + (chosen_corners[:, 1] - chosen_corners[:, 0]) * u[:, None]
        + (chosen_corners[:, 2] - chosen_corners[:, 0]) * v[:, None]
    )


def sampling_error_bound(vertices, faces, levels: int = UPSAMPLE_LEVELS) -> float:
    """How much the sampled directed distance from this surface can fall short, mm.

    Every point of a triangle with longest edge ``L`` lies within ``L / sqrt(3)``
    of one of its corners (the circumradius of an acute triangle, at most
    ``L / 2`` for an obtuse one), and distance to a surface is 1-Lipschitz,
    so the directed Hausdorff distance from the whole surface exceeds its
    maximum over the upsampled vertices by at most
    ``longest edge / (2**levels * sqrt(3))``.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    levels : int, default 2
        Midpoint subdivisions used for the query points.
    """
    vertices, faces = checked_mesh_arrays(vertices, faces, "mesh", min_faces=1)
    corners = vertices[faces]
    longest = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max()
    return float(longest / (2**levels * np.sqrt(3.0)))


def _query_points(vertices, faces, levels: int, samples: int, seed: int) -> np.ndarray:
    return np.concatenate([upsampled_points(vertices, faces, levels), surface_samples(vertices, faces, samples, seed)])


def directed_hausdorff(
    vertices_a,
    faces_a,
    vertices_b,
    faces_b,
    samples: int = SAMPLES,
    levels: int = UPSAMPLE_LEVELS,
    seed: int = 0,
) -> float:
    """Largest distance from surface A to surface B, mm (one side of :func:`hausdorff_distance`).

    The maximum, over the vertices of A upsampled ``levels`` times and
    ``samples`` area-uniform points of A, of the exact distance to the
    triangles of B; at most ``sampling_error_bound(A, levels)`` below the
    continuous value.

    Parameters
    ----------
    Same as :func:`hausdorff_distance`.

    Returns
    -------
    float, mm
    """
    vertices_a, faces_a = checked_mesh_arrays(vertices_a, faces_a, "first mesh", min_faces=1)
    vertices_b, faces_b = checked_mesh_arrays(vertices_b, faces_b, "second mesh", min_faces=1)
    return _SurfaceLocator(vertices_b, faces_b).farthest(_query_points(vertices_a, faces_a, levels, samples, seed))


def hausdorff_distance(
    vertices_a,
    faces_a,
    vertices_b,
    faces_b,
    samples: int = SAMPLES,
    levels: int = UPSAMPLE_LEVELS,
    seed: int = 0,
) -> float:
    """Two-sided Hausdorff distance between two triangle surfaces, mm.

    ``max(max over a of d(a, B), max over b of d(b, A))`` where ``a`` runs
    over the vertices of mesh A upsampled ``levels`` times plus ``samples``
    area-uniform points of A (and likewise ``b``), and ``d(., B)`` is the
    exact distance to the triangles of B. Symmetric up to the random samples;
    at most :func:`sampling_error_bound` below the continuous value.

    Parameters
    ----------
    vertices_a : (n, 3) float, mm
    faces_a : (m, 3) int
    vertices_b : (p, 3) float, mm
    faces_b : (q, 3) int
    samples : int, default 20,000
        Random area-uniform points added per mesh (0: the upsampled vertices only,
        exactly gptoolbox ``hausdorff`` of the upsampled meshes).
    levels : int, default 2
        Midpoint subdivisions of both meshes (seed 000 App. C: twice).
    seed : int, default 0
        Seed of the random samples.

    Returns
    -------
    float, mm
    """
    from_a = directed_hausdorff(vertices_a, faces_a, vertices_b, faces_b, samples, levels, seed)
    from_b = directed_hausdorff(vertices_b, faces_b, vertices_a, faces_a, samples, levels, seed + 1)
    return max(from_a, from_b)


def relative_hausdorff(
    vertices_a,
    faces_a,
    vertices_b,
    faces_b,
    samples: int = SAMPLES,
    levels: int = UPSAMPLE_LEVELS,
    seed: int = 0,
) -> float:
    """:func:`hausdorff_distance` divided by the bounding-box diagonal of the first mesh.

    Seed 000 Table C.2's measure when A is the original and B the result
    ("scaled by the original's bounding box diagonal"), a plain ratio
    (0.01 is 1 % of the diagonal).

    Parameters
    ----------
    Same as :func:`hausdorff_distance`.

    Returns
    -------
    float, dimensionless
    """
    vertices_a, faces_a = checked_mesh_arrays(vertices_a, faces_a, "first mesh", min_faces=1)
    diagonal = bounding_box_diagonal(vertices_a[np.unique(faces_a)])
    require(diagonal > 0, "first mesh", diagonal, "needs a bounding box of non-zero diagonal")
    return hausdorff_distance(vertices_a, faces_a, vertices_b, faces_b, samples, levels, seed) / diagonal
