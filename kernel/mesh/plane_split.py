"""Cutting a triangle surface along a plane, so that no triangle straddles it.

The castability energy splits straddling faces exactly without changing the
mesh (seed 000 App. A), but a *castable* surface at tau > 0 can't keep them:
the part of a straddling face on each side would need N.d1 >= tau and
N.d2 >= tau at once. The post-processing (:func:`kernel.casting.deformation.deform.postprocess`)
therefore cuts the surface along the plane first: every edge that crosses
the plane gets a vertex on it (shared by both faces of the edge), every
straddling triangle becomes three, and vertices within
``TOLERANCES.distance`` of the plane, or ends of edges the plane crosses
within :data:`SNAP_SHARE` of them, are moved onto it (no sliver triangles). The parting line is
then a chain of mesh edges whose vertices can be held on the plane.
"""

from __future__ import annotations

import numpy as np

from kernel.core.tolerances import TOLERANCES

SNAP_SHARE = 1e-3
"""A crossing this close (share of the edge) to an end of an edge moves that end onto the plane."""


def split_at_plane(vertices: np.ndarray, faces: np.ndarray, normal: np.ndarray, offset: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The surface cut along ``normal . x = offset``.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward
    normal : (3,) float, unit
    offset : float, mm

    Returns
    -------
    vertices : (n', 3) float, mm
        The old vertices (moved onto the plane when within tolerance), then one per crossing edge.
    faces : (m', 3) int
        Same orientation; none straddles the plane.
    on_plane : (n',) bool
        Vertices that lie on the plane.
    """
    vertices = np.array(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    heights = vertices @ normal - offset
    near = np.abs(heights) <= TOLERANCES.distance
    # An edge the plane crosses within SNAP_SHARE of an end would leave a sliver
    # triangle (which single-precision files collapse): that end goes onto the plane.
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    first, second = heights[edges[:, 0]], heights[edges[:, 1]]
    crossing = first * second < 0
    along = np.where(crossing, first / np.where(crossing, first - second, 1.0), 0.5)
    near[edges[crossing & (along < SNAP_SHARE), 0]] = True
    near[edges[crossing & (along > 1 - SNAP_SHARE), 1]] = True
    vertices[near] -= np.outer(heights[near], normal)
    heights[near] = 0.0
    sides = np.sign(heights)
    crossing_vertex: dict[tuple[int, int], int] = {}
    added: list[np.ndarray] = []

    def on_edge(first: int, second: int) -> int:
        key = (min(first, second), max(first, second))
        if key not in crossing_vertex:
            low, high = key
            along = heights[low] / (heights[low] - heights[high])
            point = vertices[low] + along * (vertices[high] - vertices[low])
            crossing_vertex[key] = len(vertices) + len(added)
            added.append(point - normal * (point @ normal - offset))
        return crossing_vertex[key]

    kept, new_faces = [], []
    for face in faces:
        face_sides = sides[face]
        if not ((face_sides > 0).any() and (face_sides < 0).any()):
            kept.append(face)
            continue
        # Rotate the corners so the lone corner (alone on its side, or the one on the plane) comes first.
        for turn in range(3):
            a, b, c = np.roll(face, -turn)
            if sides[a] == 0 or (sides[b] == sides[c] and sides[b] != 0):
                break
        if sides[a] == 0:  # the plane runs through a and crosses bc
            middle = on_edge(b, c)
            new_faces += [(a, b, middle), (a, middle, c)]
        else:  # a alone on its side: the plane crosses ab and ac
            ab, ac = on_edge(a, b), on_edge(a, c)
            new_faces += [(a, ab, ac), (ab, b, c), (ab, c, ac)]
    all_vertices = np.vstack([vertices, np.array(added).reshape(-1, 3)])
    all_faces = np.vstack([np.array(kept, dtype=np.int64).reshape(-1, 3), np.array(new_faces, dtype=np.int64).reshape(-1, 3)])
    on_plane = np.concatenate([heights == 0.0, np.ones(len(added), dtype=bool)])
    return all_vertices, all_faces, on_plane
