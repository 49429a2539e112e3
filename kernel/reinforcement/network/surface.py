"""The input mesh of the cell network: validation, adjacency, face frames, boundary loops, singularities.

Tracing works face by face in each face's own 2-D frame, so the surface keeps
per face its frame, its corners in that frame and the rigid maps that unfold
it onto its neighbours across each edge; the field is one angle per face.
The index of a vertex is the turning of the cross around it plus its angle
defect, over 2 pi (a multiple of 1/4: +1/4 becomes a valence-3 vertex of the
network, -1/4 a valence-5 one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


DIRECTION_TANGENCY = 1e-3
"""Largest |direction . face normal| / |direction| accepted (0.06 degrees out of the face plane)."""


@dataclass(frozen=True)
class Surface:
    """The input mesh with what tracing needs (internal)."""

    vertices: np.ndarray  # (n, 3)
    faces: np.ndarray  # (m, 3)
    neighbor: np.ndarray  # (m, 3) face across edge k (corner k -> k + 1), -1 on the boundary
    neighbor_edge: np.ndarray  # (m, 3) that edge's index in the neighbour
    origin: np.ndarray  # (m, 3) corner 0
    axis_u: np.ndarray  # (m, 3) unit, along edge 0
    axis_v: np.ndarray  # (m, 3) unit, normal x axis_u
    normal: np.ndarray  # (m, 3) unit
    corners: np.ndarray  # (m, 3, 2) corners in the face frame
    transfer: np.ndarray  # (m, 3, 5) cos, sin, angle, tx, ty: unfolding into the neighbour's frame
    field_angle: np.ndarray  # (m,) radians, one representative in the face frame
    area: float  # mm^2
    euler: int
    loops: list  # boundary loops, each (vertex ids (k,), face (k,), local edge (k,))


def _half_edge_adjacency(faces: np.ndarray, vertex_count: int) -> tuple[np.ndarray, np.ndarray]:
    """Face across each edge and its local index; ValueError on non-manifold or misoriented meshes."""
    first = faces.reshape(-1)
    second = faces[:, [1, 2, 0]].reshape(-1)
    undirected = np.minimum(first, second) * vertex_count + np.maximum(first, second)
    keys, counts = np.unique(undirected, return_counts=True)
    if counts.max(initial=0) > 2:
        bad = int(keys[np.argmax(counts)])
        raise ValueError(
            f"faces: the mesh is non-manifold: edge ({bad // vertex_count}, {bad % vertex_count}) "
            f"is shared by {int(counts.max())} faces (at most 2 allowed)"
        )
    directed = first * vertex_count + second
    order = np.argsort(directed, kind="stable")
    sorted_keys = directed[order]
    repeated = np.flatnonzero(sorted_keys[1:] == sorted_keys[:-1])
    if len(repeated):
        bad = int(sorted_keys[repeated[0]])
        raise ValueError(
            f"faces: inconsistently oriented: edge ({bad // vertex_count}, {bad % vertex_count}) "
            "runs the same way in both its faces"
        )
    reverse = second * vertex_count + first
    slot = np.clip(np.searchsorted(sorted_keys, reverse), 0, len(sorted_keys) - 1)
    found = sorted_keys[slot] == reverse
    twin = np.where(found, order[slot], -1)
    neighbor = np.where(found, twin // 3, -1).reshape(-1, 3)
    neighbor_edge = np.where(found, twin % 3, -1).reshape(-1, 3)
    return neighbor, neighbor_edge


def _boundary_loops(faces: np.ndarray, neighbor: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Boundary loops, each (vertices, faces, local edges), the surface on the left of every edge."""
    boundary_face, boundary_edge = np.nonzero(neighbor < 0)
    start = faces[boundary_face, boundary_edge]
    end = faces[boundary_face, (boundary_edge + 1) % 3]
    following: dict[int, int] = {}
    for index, vertex in enumerate(start.tolist()):
        if vertex in following:
            raise ValueError(f"faces: the mesh is non-manifold at vertex {vertex} (two boundary loops touch there)")
        following[vertex] = index
    loops, used = [], np.zeros(len(start), dtype=bool)
    for first in range(len(start)):
        if used[first]:
            continue
        chain, current = [], first
        while not used[current]:
            used[current] = True
            chain.append(current)
            current = following[int(end[current])]
        chain = np.array(chain)
        loops.append((start[chain], boundary_face[chain], boundary_edge[chain]))
    return loops


def _face_frames(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per-face origin, unit axes u and v, unit normal and 2-D corners; ValueError on degenerate faces."""
    origin = vertices[faces[:, 0]]
    first_side = vertices[faces[:, 1]] - origin
    second_side = vertices[faces[:, 2]] - origin
    normal = np.cross(first_side, second_side)
    double_area = np.linalg.norm(normal, axis=1)
    scale = np.linalg.norm(first_side, axis=1) * np.linalg.norm(second_side, axis=1)
    degenerate = double_area <= 1e-12 * np.maximum(scale, 1e-300)
    if degenerate.any():
        raise ValueError(f"faces: face {int(np.argmax(degenerate))} has zero area (degenerate triangle)")
    normal = normal / double_area[:, None]
    axis_u = first_side / np.linalg.norm(first_side, axis=1)[:, None]
    axis_v = np.cross(normal, axis_u)
    corners = np.zeros((len(faces), 3, 2))
    corners[:, 1, 0] = np.linalg.norm(first_side, axis=1)
    corners[:, 2, 0] = np.einsum("ij,ij->i", second_side, axis_u)
    corners[:, 2, 1] = np.einsum("ij,ij->i", second_side, axis_v)
    return origin, axis_u, axis_v, normal, corners, 0.5 * double_area


def _transfers(corners: np.ndarray, neighbor: np.ndarray, neighbor_edge: np.ndarray) -> np.ndarray:
    """Rigid maps (m, 3, 5) unfolding face f's frame onto its neighbour's across each edge."""
    count = len(corners)
    transfer = np.zeros((count, 3, 5))
    transfer[:, :, 0] = 1.0
    face_index, edge_index = np.nonzero(neighbor >= 0)
    other, other_edge = neighbor[face_index, edge_index], neighbor_edge[face_index, edge_index]
    start = corners[face_index, edge_index]
    end = corners[face_index, (edge_index + 1) % 3]
    # The shared edge runs the other way in the neighbour: our start is its corner other_edge + 1.
    other_start = corners[other, (other_edge + 1) % 3]
    other_end = corners[other, other_edge]
    angle = np.arctan2(*(other_end - other_start)[:, ::-1].T) - np.arctan2(*(end - start)[:, ::-1].T)
    cosine, sine = np.cos(angle), np.sin(angle)
    rotated = np.stack([cosine * start[:, 0] - sine * start[:, 1], sine * start[:, 0] + cosine * start[:, 1]], axis=1)
    translation = other_start - rotated
    transfer[face_index, edge_index] = np.stack([cosine, sine, angle, translation[:, 0], translation[:, 1]], axis=1)
    return transfer


def _validated_directions(directions: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Unit tangent directions (m, 3); ValueError on a wrong shape, zero or non-tangent rows."""
    directions = np.asarray(directions, dtype=np.float64)
    if directions.shape != normal.shape:
        raise ValueError(f"directions: shape {directions.shape}, expected {normal.shape} (one tangent per face)")
    if not np.isfinite(directions).all():
        raise ValueError("directions: not finite")
    length = np.linalg.norm(directions, axis=1)
    if (length <= 1e-12).any():
        raise ValueError(f"directions: row {int(np.argmax(length <= 1e-12))} is zero (a unit tangent is needed)")
    off_plane = np.abs(np.einsum("ij,ij->i", directions, normal)) / length
    if off_plane.max() > DIRECTION_TANGENCY:
        worst = int(np.argmax(off_plane))
        raise ValueError(
            f"directions: row {worst} is not tangent to its face: |d . n| / |d| = {off_plane[worst]:.3g} "
            f"> {DIRECTION_TANGENCY:g}"
        )
    tangent = directions - np.einsum("ij,ij->i", directions, normal)[:, None] * normal
    return tangent / np.linalg.norm(tangent, axis=1)[:, None]


def tracing_surface(vertices: np.ndarray, faces: np.ndarray, directions: np.ndarray) -> Surface:
    """Validate the input and build the tracing data."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.isfinite(vertices).all():
        raise ValueError(f"vertices: shape {vertices.shape} of finite values expected (n, 3)")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise ValueError(f"faces: shape {faces.shape}, expected (m, 3) with m > 0")
    if not np.issubdtype(faces.dtype, np.integer):
        raise ValueError(f"faces: integer indices expected, got {faces.dtype}")
    faces = faces.astype(np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError(f"faces: indices must lie in [0, {len(vertices) - 1}], got [{faces.min()}, {faces.max()}]")
    if (faces[:, 0] == faces[:, 1]).any() or (faces[:, 1] == faces[:, 2]).any() or (faces[:, 0] == faces[:, 2]).any():
        raise ValueError("faces: a face repeats a vertex")
    neighbor, neighbor_edge = _half_edge_adjacency(faces, len(vertices))
    origin, axis_u, axis_v, normal, corners, areas = _face_frames(vertices, faces)
    tangent = _validated_directions(directions, normal)
    field_angle = np.arctan2(np.einsum("ij,ij->i", tangent, axis_v), np.einsum("ij,ij->i", tangent, axis_u))
    edge_count = (3 * len(faces) + int((neighbor < 0).sum())) // 2
    euler = len(np.unique(faces)) - edge_count + len(faces)
    return Surface(
        vertices, faces, neighbor, neighbor_edge, origin, axis_u, axis_v, normal, corners,
        _transfers(corners, neighbor, neighbor_edge), field_angle, float(areas.sum()), euler,
        _boundary_loops(faces, neighbor),
    )


def shell_size(surface: Surface) -> float:
    """Twice the largest distance from the surface to its boundary (mm), at most sqrt(area).

    Measured at the vertices and face centroids, so it is short of the exact
    value by at most a face size.
    """
    size = math.sqrt(surface.area)
    if not surface.loops:
        return size
    points = []
    for loop_vertices, _, _ in surface.loops:
        start = surface.vertices[loop_vertices]
        end = np.roll(start, -1, axis=0)
        for share in np.linspace(0.0, 1.0, 8, endpoint=False):
            points.append(start + share * (end - start))
    probes = np.concatenate([surface.vertices[np.unique(surface.faces)], surface.vertices[surface.faces].mean(axis=1)])
    distance, _ = cKDTree(np.concatenate(points)).query(probes)
    return min(size, 2.0 * float(distance.max()))

# ---------------------------------------------------------------------------
# Field singularities


def field_singularities(vertices: np.ndarray, faces: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interior vertices where the cross-field is singular, and their indices.

    The index of a vertex is the turning of the cross (matched to the nearest
    representative across every edge) around it, plus its angle defect, over
    2 pi; it is a multiple of 1/4 (+1/4: a valence-3 vertex of a quad mesh,
    -1/4: valence 5).

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    directions : (m, 3) float
        One unit tangent representative of the cross per face.

    Returns
    -------
    singular : (k,) int64
        Vertex indices with a non-zero index.
    index : (k,) float64
        Their indices (multiples of 0.25).
    """
    surface = tracing_surface(vertices, faces, directions)
    index = vertex_indices(surface)
    singular = np.flatnonzero(np.abs(index) > 0.125)
    return singular, np.round(index[singular] * 4) / 4


def vertex_indices(surface: Surface) -> np.ndarray:
    """Index (n,) of every vertex (0 on the boundary), multiples of 1/4 up to rounding."""
    faces, neighbor = surface.faces, surface.neighbor
    vertex_count = len(surface.vertices)
    turning = np.zeros(vertex_count)
    defect = np.full(vertex_count, 2 * np.pi)
    on_boundary = np.zeros(vertex_count, dtype=bool)
    quarter = np.pi / 2
    for corner in range(3):
        vertex = faces[:, corner]
        # The next face counter-clockwise about this corner is across edge (corner - 1 -> corner).
        edge = (corner + 2) % 3
        other = neighbor[:, edge]
        on_boundary[vertex[other < 0]] = True
        inside = other >= 0
        carried = surface.field_angle[inside] + surface.transfer[inside, edge, 2]
        jump = surface.field_angle[other[inside]] - carried
        jump = (jump + quarter / 2) % quarter - quarter / 2
        np.add.at(turning, vertex[inside], jump)
        side_a = surface.corners[:, (corner + 1) % 3] - surface.corners[:, corner]
        side_b = surface.corners[:, (corner + 2) % 3] - surface.corners[:, corner]
        angle = np.arctan2(side_a[:, 0] * side_b[:, 1] - side_a[:, 1] * side_b[:, 0], np.einsum("ij,ij->i", side_a, side_b))
        np.add.at(defect, vertex, -angle)
    index = (turning + defect) / (2 * np.pi)
    index[on_boundary] = 0.0
    return index
