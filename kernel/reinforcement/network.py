"""Quad-dominant cell network on a shell surface, aligned with a cross-field.

Seed ``003_f7a2dd4ed5d9d5f1`` ch. 3: §3.6.4 builds a conforming quad-dominant
network of edge spacing about H along the optimal cross-field; §3.4.1 splits
its polygonal cells into triangular sub-cells, the added edges being
*diagonals*; §3.7 ("Handling polygonal cells", "Inflation") walks the
*streams* of aligned edges, one solid per stream.

Choice of method
----------------
The thesis uses mixed-integer quadrangulation (a seamless parametrization
rounded to integers, then an extraction of its integer iso-lines). That needs a
cut graph, a mixed-integer solve and a robust iso-line extraction (QEx), and
rounding failures fold cells. We build the network from **two families of
evenly spaced streamlines** instead (Jobard and Lefer's separation, on the
triangle mesh), intersected into a planar graph. It is conforming by
construction: every crossing is a vertex of both lines, a line that ends on
another makes a T-junction vertex shared by all cells around it, and the
cells are the faces of the graph. Alignment is exact along the lines (they
are integral curves of the field) rather than least-squares; spacing is H
within [seed, 1 + seed] H (see :class:`NetworkSettings`) instead of exactly
H; the irregular cells (triangles, pentagons) sit where lines stop, near
the boundary and where the field converges, besides the singularities.

Steps
-----
1. Streamlines of the piecewise-constant field, traced exactly face by face:
   a straight segment per face, unfolded across edges, continued along the
   representative of the neighbour's cross nearest to the current direction
   (families are local: a line is family 2 where it follows the field
   rotated by 90 degrees). A line stops at the boundary, on entering the
   faces around a field singularity, when it closes on itself (loops around
   a pipe), or closer than ``stop`` H to a parallel line (the other family's
   lines are crossed). Seeds, each kept when no parallel line lies within
   ``seed`` H: first the *separatrices* of every isolated +-1/4 singularity
   (the 3 or 5 field lines leaving it radially, so that it becomes a vertex
   of valence 3 or 5 as in a quad mesh), then points H inside the boundary
   for the family parallel to it, then offsets H either side of the lines
   already traced (breadth first), then face centroids left empty.
2. Crossings of every pair of line segments in each input face, the line
   ends on the boundary and the singular vertices become nodes. A line end
   elsewhere is cut back to its last node (a T-junction on the line it
   stopped by); lines left with fewer than two nodes (three when closed) are
   dropped. The boundary loops are cut at the line ends and the corners, and
   pieces longer than ``boundary_split`` H are split evenly.
3. The cells are the faces of this graph, found with its rotation system in
   the tangent plane of each node (the lines' own directions there, not the
   chords, so the order is exact).
4. Edges shorter than ``merge`` H are collapsed (keeping corners, singular
   vertices, then boundary nodes in place; never pinching the boundary or
   changing the topology), which drops the slivers near boundaries and
   converging lines. Where singularities cluster (a radial field's centre)
   the cell left around them, if it has more than ``hub_sides`` sides, is
   split into a fan about a hub vertex at the singularity.
5. Each cell is split into triangles from its own vertices, the split that
   maximizes the smallest angle (dynamic programming over the diagonals
   inside the cell); the added edges are diagonals.
6. Streams: at every vertex the non-diagonal edges that continue each other
   within ``straight_angle`` are paired (edges of the same traced line
   first); the chains of pairs are the streams, open or closed.

Every vertex is a point of an input face (crossings, boundary points, mesh
vertices), so it lies on the surface exactly; triangles are chords of it.
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numba import njit
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree
from kernel.core.progress import Progress



@dataclass(frozen=True)
class NetworkSettings:
    """Separations and angles of the streamline network, with their rationale.

    Lengths are shares of the spacing H; angles are in degrees.

    Attributes
    ----------
    seed : float
        A seed is kept when no parallel line is within ``seed`` H. Jobard and
        Lefer's d_sep: gaps between parallel lines end up in
        [seed, 1 + seed) H (a new line fits in a gap of 1 + seed); 0.8 keeps
        them within [0.8, 1.8) H.
    stop : float
        A line stops closer than ``stop`` H to a parallel line (d_test = d_sep / 2).
    boundary_seed : float
        No seed closer than this to a boundary within ``boundary_parallel_angle`` of its direction.
    boundary_stop : float
        A line running within ``boundary_parallel_angle`` of the boundary
        stops this close to it, instead of meeting it at a grazing angle (a sliver cell).
    sample : float
        Spacing of the samples the separation tests use (3 % error on ``stop`` H).
    merge : float
        Network edges shorter than this are collapsed (the brief's "merge
        vertices closer than a small fraction of H").
    closing : float
        A line coming back within this of its seed, in its direction, closes into a loop.
    boundary_split : float
        Boundary pieces between nodes longer than this are split evenly
        (their chords lose area on curved boundaries).
    family_angle : float, degrees
        Two lines are of the same family where their directions are within
        this of each other (the other family is 90 degrees away).
    boundary_parallel_angle : float, degrees
        A line or seed is parallel to the boundary within this angle (only
        then does the boundary stop it or reject it).
    corner_angle : float, degrees
        A boundary vertex whose boundary turns by more than this is a corner (always a network vertex).
    straight_angle : float, degrees
        Two edges at a vertex continue each other in a stream when they are
        within this of a straight line (the same traced line: 1.5 times this).
    singular : float
        Lines stop on entering a face at a singular vertex of the field or
        with its centroid within this of one (the field turns fast there);
        the converging lines around it stop on ``stop`` anyway.
    hub_sides : int
        A cell of more sides around a singular vertex is split into a fan
        about it (see :meth:`_Cells.add_hubs`).
    """

    seed: float = 0.8
    stop: float = 0.5
    boundary_seed: float = 0.5
    boundary_stop: float = 0.25
    sample: float = 0.25
    merge: float = 0.25
    closing: float = 0.25
    boundary_split: float = 1.5
    family_angle: float = 45.0
    boundary_parallel_angle: float = 20.0
    corner_angle: float = 30.0
    straight_angle: float = 35.0
    singular: float = 0.25
    hub_sides: int = 8

    def __post_init__(self) -> None:
        for name in ("seed", "stop", "boundary_seed", "boundary_stop", "sample", "merge", "closing", "singular"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 < value <= 2):
                raise ValueError(f"{name}: {value!r} (share of H) must lie in (0, 2]")
        if self.stop >= self.seed:
            raise ValueError(f"stop: {self.stop} must be below seed = {self.seed} (lines would stop where they may start)")
        if self.merge >= self.stop:
            raise ValueError(f"merge: {self.merge} must be below stop = {self.stop} (it would collapse whole cells)")
        if not self.boundary_split > 1:
            raise ValueError(f"boundary_split: {self.boundary_split} must exceed 1 (pieces are split into pieces of H)")
        for name in ("family_angle", "boundary_parallel_angle", "corner_angle", "straight_angle"):
            value = getattr(self, name)
            if not 0 < value < 90:
                raise ValueError(f"{name}: {value!r} degrees must lie in (0, 90)")
        if self.hub_sides < 4:
            raise ValueError(f"hub_sides: {self.hub_sides} must be at least 4")


SETTINGS = NetworkSettings()
"""The defaults :func:`build_cell_network` uses."""

DIRECTION_TANGENCY = 1e-3
"""Largest |direction . face normal| / |direction| accepted (0.06 degrees out of the face plane)."""
EDGE_CLAMP = 1e-7
"""Line exits closer than this share of an edge to its ends are moved off the corner (no vertex passages)."""

# Why a traced line stopped.
_BOUNDARY, _SEPARATION, _SINGULAR, _SINK, _CLOSED, _LIMIT = 0, 1, 2, 3, 4, 5


@dataclass(frozen=True)
class CellNetwork:
    """A conforming quad-dominant cell network, its cells split into triangles.

    Attributes
    ----------
    vertices : (p, 3) float64, mm
        On the input surface.
    source_face : (p,) int64
        The input face each vertex lies on.
    vertex_normals : (p, 3) float64, unit
        The normal of that face.
    triangles : (t, 3) int64
        Oriented like the input faces (their normals agree).
    triangle_cell : (t,) int64
        The polygonal cell each triangle belongs to.
    cell_offsets : (c + 1,) int64
    cell_vertices : (cell_offsets[-1],) int64
        CSR loops: cell i is ``cell_vertices[cell_offsets[i]:cell_offsets[i + 1]]``,
        counter-clockwise about the normal (see :attr:`cells`).
    edges : (e, 2) int64
        Unique undirected edges of the triangles (lower index first).
    is_diagonal : (e,) bool
        Added inside a cell to split it into triangles.
    is_boundary : (e,) bool
        On the boundary of the surface (one triangle).
    triangle_edges : (t, 3) int64
        Edge of side ``(triangles[:, k], triangles[:, (k + 1) % 3])``.
    streams : list of (k,) int64 arrays
        Ordered edge indices of each stream; every non-diagonal edge is in exactly one.
    stream_vertices : list of int64 arrays
        The stream's vertices in order (k + 1 of them; closed streams repeat the first at the end).
    stream_closed : (s,) bool
    spacing : float, mm
        H.
    """

    vertices: np.ndarray
    source_face: np.ndarray
    vertex_normals: np.ndarray
    triangles: np.ndarray
    triangle_cell: np.ndarray
    cell_offsets: np.ndarray
    cell_vertices: np.ndarray
    edges: np.ndarray
    is_diagonal: np.ndarray
    is_boundary: np.ndarray
    triangle_edges: np.ndarray
    streams: list = field(repr=False)
    stream_vertices: list = field(repr=False)
    stream_closed: np.ndarray = field(repr=False)
    spacing: float = 0.0

    @property
    def cells(self) -> list[np.ndarray]:
        """The cells as vertex loops, counter-clockwise about the normal."""
        return [self.cell_vertices[start:stop] for start, stop in zip(self.cell_offsets[:-1], self.cell_offsets[1:])]

    @property
    def cell_sizes(self) -> np.ndarray:
        """Number of vertices (sides) of each cell, (c,) int64."""
        return np.diff(self.cell_offsets)


# ---------------------------------------------------------------------------
# Input mesh: validation, adjacency, face frames, boundary loops


@dataclass(frozen=True)
class _Surface:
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


def _surface(vertices: np.ndarray, faces: np.ndarray, directions: np.ndarray) -> _Surface:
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
    return _Surface(
        vertices, faces, neighbor, neighbor_edge, origin, axis_u, axis_v, normal, corners,
        _transfers(corners, neighbor, neighbor_edge), field_angle, float(areas.sum()), euler,
        _boundary_loops(faces, neighbor),
    )


def _shell_size(surface: _Surface) -> float:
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
    surface = _surface(vertices, faces, directions)
    index = _vertex_indices(surface)
    singular = np.flatnonzero(np.abs(index) > 0.125)
    return singular, np.round(index[singular] * 4) / 4


def _vertex_indices(surface: _Surface) -> np.ndarray:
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


# ---------------------------------------------------------------------------
# Compiled tracing: exits, unfolding, separation samples in a hashed grid


@njit(cache=True)
def _exit_edge(corners, face, x, y, dx, dy, shortest):
    """Edge (k, t, s) through which the ray (x, y) + t (dx, dy) leaves the face; k = -1 if none."""
    best_edge, best_t, best_s = -1, np.inf, 0.0
    for edge in range(3):
        ax, ay = corners[face, edge, 0], corners[face, edge, 1]
        ex = corners[face, (edge + 1) % 3, 0] - ax
        ey = corners[face, (edge + 1) % 3, 1] - ay
        denominator = dx * ey - dy * ex
        if abs(denominator) <= 1e-14 * math.hypot(ex, ey):
            continue
        wx, wy = ax - x, ay - y
        t = (wx * ey - wy * ex) / denominator
        s = (wx * dy - wy * dx) / denominator
        if t > shortest and -1e-9 <= s <= 1.0 + 1e-9 and t < best_t:
            best_edge, best_t, best_s = edge, t, s
    return best_edge, best_t, best_s


@njit(cache=True)
def _edge_point(corners, face, edge, share):
    """Point at ``share`` along edge k of the face, kept off its corners."""
    share = min(max(share, EDGE_CLAMP), 1.0 - EDGE_CLAMP)
    ax, ay = corners[face, edge, 0], corners[face, edge, 1]
    bx, by = corners[face, (edge + 1) % 3, 0], corners[face, (edge + 1) % 3, 1]
    return ax + share * (bx - ax), ay + share * (by - ay), share


@njit(cache=True)
def _snap(field_angle, face, angle):
    """The representative of the face's cross nearest to ``angle`` (radians)."""
    quarter = 0.5 * np.pi
    base = field_angle[face]
    return base + quarter * np.floor((angle - base) / quarter + 0.5)


@njit(cache=True)
def _points_inward(corners, face, edge, angle):
    """Whether direction ``angle`` enters the face across edge k."""
    ex = corners[face, (edge + 1) % 3, 0] - corners[face, edge, 0]
    ey = corners[face, (edge + 1) % 3, 1] - corners[face, edge, 1]
    return (-ey * math.cos(angle) + ex * math.sin(angle)) > 1e-9 * math.hypot(ex, ey)


@njit(cache=True)
def _walk(corners, neighbor, neighbor_edge, transfer, face, x, y, heading, distance, carried, shortest):
    """Geodesic straight walk of ``distance`` mm; returns (face, x, y, carried angle) or face -1 at the boundary."""
    remaining = distance
    entry = -1
    for _ in range(100000):
        dx, dy = math.cos(heading), math.sin(heading)
        edge, t, share = _exit_edge(corners, face, x, y, dx, dy, shortest)
        if edge < 0:
            return -1, x, y, carried
        if t >= remaining:
            return face, x + remaining * dx, y + remaining * dy, carried
        remaining -= t
        x, y, share = _edge_point(corners, face, edge, share)
        other = neighbor[face, edge]
        if other < 0:
            return -1, x, y, carried
        cosine, sine, angle = transfer[face, edge, 0], transfer[face, edge, 1], transfer[face, edge, 2]
        x, y = cosine * x - sine * y + transfer[face, edge, 3], sine * x + cosine * y + transfer[face, edge, 4]
        heading += angle
        carried += angle
        entry = neighbor_edge[face, edge]
        face = other
        if not _points_inward(corners, face, entry, heading):
            return -1, x, y, carried
    return -1, x, y, carried


@njit(cache=True)
def _bucket(px, py, pz, cell, mask):
    ix, iy, iz = np.int64(math.floor(px / cell)), np.int64(math.floor(py / cell)), np.int64(math.floor(pz / cell))
    return ((ix * 73856093) ^ (iy * 19349663) ^ (iz * 83492791)) & mask


@njit(cache=True)
def _crowded(head, following, samples, cell, mask, point, tangent, line_radius, line_cosine,
             boundary_radius, boundary_cosine, own_line, own_arc, own_exclusion, seed_guard,
             guard_point, guard_radius, guard_line):
    """Whether a sample parallel to ``tangent`` lies near ``point``.

    Samples of other lines count within ``line_radius`` when |cos| >= line_cosine;
    boundary samples (line < 0) within ``boundary_radius`` when |cos| >= boundary_cosine;
    the line's own samples only farther than ``own_exclusion`` along it and
    ``seed_guard`` from its seed (a spiral, not its neighbourhood). Samples of
    lines numbered ``guard_line`` or more within ``guard_radius`` of
    ``guard_point`` are ignored (the separatrices of one singularity meet there).
    """
    radius = max(line_radius, boundary_radius)
    px, py, pz = point[0], point[1], point[2]
    low = np.floor((point - radius) / cell)
    high = np.floor((point + radius) / cell)
    for ix in range(np.int64(low[0]), np.int64(high[0]) + 1):
        for iy in range(np.int64(low[1]), np.int64(high[1]) + 1):
            for iz in range(np.int64(low[2]), np.int64(high[2]) + 1):
                sample = head[((ix * 73856093) ^ (iy * 19349663) ^ (iz * 83492791)) & mask]
                while sample >= 0:
                    dx, dy, dz = samples[sample, 0] - px, samples[sample, 1] - py, samples[sample, 2] - pz
                    squared = dx * dx + dy * dy + dz * dz
                    cosine = abs(samples[sample, 3] * tangent[0] + samples[sample, 4] * tangent[1] + samples[sample, 5] * tangent[2])
                    line = samples[sample, 6]
                    if line < 0:
                        if squared < boundary_radius * boundary_radius and cosine >= boundary_cosine:
                            return True
                    elif squared < line_radius * line_radius and cosine >= line_cosine:
                        arc = samples[sample, 7]
                        guarded = False
                        if line >= guard_line and guard_radius > 0:
                            gx, gy, gz = samples[sample, 0] - guard_point[0], samples[sample, 1] - guard_point[1], samples[sample, 2] - guard_point[2]
                            guarded = gx * gx + gy * gy + gz * gz < guard_radius * guard_radius
                        if not guarded and (line != own_line or (abs(arc - own_arc) > own_exclusion and abs(arc) > seed_guard)):
                            return True
                    sample = following[sample]
    return False


@njit(cache=True)
def _add_sample(head, following, samples, count, cell, mask, point, tangent, line, arc):
    index = count[0]
    samples[index, 0:3] = point
    samples[index, 3:6] = tangent
    samples[index, 6] = line
    samples[index, 7] = arc
    bucket = _bucket(point[0], point[1], point[2], cell, mask)
    following[index] = head[bucket]
    head[bucket] = index
    count[0] = index + 1


@njit(cache=True)
def _pop_samples(head, following, samples, count, cell, mask, keep):
    """Remove the samples added after the first ``keep`` (they head their buckets)."""
    for index in range(count[0] - 1, keep - 1, -1):
        bucket = _bucket(samples[index, 0], samples[index, 1], samples[index, 2], cell, mask)
        head[bucket] = following[index]
    count[0] = keep


@njit(cache=True)
def _to_space(origin, axis_u, axis_v, face, x, y):
    return origin[face] + x * axis_u[face] + y * axis_v[face]


@njit(cache=True)
def _trace(corners, neighbor, neighbor_edge, transfer, field_angle, singular, origin, axis_u, axis_v,
           head, following, samples, count, cell, mask, settings, face, x, y, angle, line, arc_sign,
           closing, seed_point, seed_tangent, max_steps, max_arc, guard_radius, guard_line, own_singular):
    """Trace one streamline from (face, x, y) along the field representative ``angle``.

    ``settings``: step, stop radius, family cosine, boundary stop radius, boundary
    cosine, own exclusion, seed guard, closing distance, shortest exit, first sample arc.
    Samples are added to the grid (arc signed by ``arc_sign``). ``singular``
    (m,) holds the singular vertex owning each face near one (-1 elsewhere):
    the line stops on entering such a face unless it is ``own_singular``'s
    (a separatrix leaving it, guarded around ``seed_point``).

    Returns
    -------
    segment_face : (k,) int64
    segments : (k, 7) float64
        x0, y0, x1, y1, angle, arc0, arc1 in the face frame (arcs from the seed, mm).
    reason : int
    end : (3,) float64
        Face, local edge and share of the boundary exit (reason == _BOUNDARY);
        face entered, -1 and the singular vertex (reason == _SINGULAR).
    """
    step, stop_radius, family_cosine = settings[0], settings[1], settings[2]
    boundary_radius, boundary_cosine, own_exclusion = settings[3], settings[4], settings[5]
    seed_guard, closing_distance, shortest = settings[6], settings[7], settings[8]
    segment_face = np.empty(max_steps, dtype=np.int64)
    segments = np.empty((max_steps, 7))
    end = np.full(3, -1.0)
    arc = 0.0
    next_sample = settings[9]
    entry = -1
    reason = _LIMIT
    steps = 0
    while steps < max_steps and arc < max_arc:
        dx, dy = math.cos(angle), math.sin(angle)
        edge, length, share = _exit_edge(corners, face, x, y, dx, dy, shortest)
        if edge < 0:
            reason = _SINK
            break
        stop_at = length
        closed = False
        tangent = math.cos(angle) * axis_u[face] + math.sin(angle) * axis_v[face]
        start_point = _to_space(origin, axis_u, axis_v, face, x, y)
        if closing and arc + length > own_exclusion:
            offset = seed_point - start_point
            along = offset[0] * tangent[0] + offset[1] * tangent[1] + offset[2] * tangent[2]
            if 0.0 <= along <= length:
                lateral = offset - along * tangent
                if math.sqrt((lateral * lateral).sum()) < closing_distance and (tangent * seed_tangent).sum() > 0.8:
                    stop_at, closed = along, True
        stopped = False
        while next_sample <= arc + stop_at:
            along = next_sample - arc
            point = start_point + along * tangent
            if _crowded(head, following, samples, cell, mask, point, tangent, stop_radius, family_cosine,
                        boundary_radius, boundary_cosine, line, arc_sign * next_sample, own_exclusion, seed_guard,
                        seed_point, guard_radius, guard_line):
                stop_at, stopped = along, True
                break
            _add_sample(head, following, samples, count, cell, mask, point, tangent, line, arc_sign * next_sample)
            next_sample += step
        segment_face[steps] = face
        segments[steps, 0], segments[steps, 1] = x, y
        segments[steps, 2], segments[steps, 3] = x + stop_at * dx, y + stop_at * dy
        segments[steps, 4], segments[steps, 5], segments[steps, 6] = angle, arc, arc + stop_at
        steps += 1
        if stopped or closed:
            reason = _SEPARATION if stopped else _CLOSED
            break
        arc += length
        x, y, share = _edge_point(corners, face, edge, share)
        segments[steps - 1, 2], segments[steps - 1, 3] = x, y
        other = neighbor[face, edge]
        if other < 0:
            reason = _BOUNDARY
            end[0], end[1], end[2] = face, edge, share
            break
        cosine, sine = transfer[face, edge, 0], transfer[face, edge, 1]
        x, y = cosine * x - sine * y + transfer[face, edge, 3], sine * x + cosine * y + transfer[face, edge, 4]
        entry = neighbor_edge[face, edge]
        face = other
        if singular[face] >= 0 and singular[face] != own_singular:
            reason = _SINGULAR
            end[0], end[2] = face, singular[face]
            break
        angle = _snap(field_angle, face, angle + transfer[segment_face[steps - 1], edge, 2])
        if not _points_inward(corners, face, entry, angle):
            reason = _SINK
            break
    return segment_face[:steps].copy(), segments[:steps].copy(), reason, end


@njit(cache=True)
def _seed_crowded(origin, axis_u, axis_v, head, following, samples, cell, mask, face, x, y, angle,
                  line_radius, line_cosine, boundary_radius, boundary_cosine):
    """Whether a seed at (face, x, y) along ``angle`` has a parallel line or boundary too near."""
    point = _to_space(origin, axis_u, axis_v, face, x, y)
    tangent = math.cos(angle) * axis_u[face] + math.sin(angle) * axis_v[face]
    return _crowded(head, following, samples, cell, mask, point, tangent, line_radius, line_cosine,
                    boundary_radius, boundary_cosine, -1.0, 0.0, 0.0, 0.0, point, 0.0, 0.0)


@njit(cache=True)
def _offset_seeds(corners, neighbor, neighbor_edge, transfer, field_angle, segment_face, segments, step, offset, shortest):
    """Seeds at ``offset`` mm either side of a line, every ``step`` mm along it: (k, 4) face, x, y, angle."""
    total = segments[-1, 6] - segments[0, 5]
    seeds = np.empty((2 * int(total / step) + 4, 4))
    count = 0
    next_arc = segments[0, 5] + 0.5 * step
    for index in range(len(segment_face)):
        face = segment_face[index]
        x0, y0, angle, arc0, arc1 = segments[index, 0], segments[index, 1], segments[index, 4], segments[index, 5], segments[index, 6]
        while next_arc <= arc1 and count + 2 <= len(seeds):
            along = next_arc - arc0
            x, y = x0 + along * math.cos(angle), y0 + along * math.sin(angle)
            for side in (1.0, -1.0):
                target, tx, ty, carried = _walk(corners, neighbor, neighbor_edge, transfer, face, x, y,
                                                angle + side * 0.5 * np.pi, offset, angle, shortest)
                if target >= 0:
                    seeds[count, 0], seeds[count, 1], seeds[count, 2] = target, tx, ty
                    seeds[count, 3] = _snap(field_angle, target, carried)
                    count += 1
            next_arc += step
    return seeds[:count].copy()


# ---------------------------------------------------------------------------
# Streamlines: seeding and tracing


@dataclass(frozen=True)
class _Line:
    """A traced streamline (internal): per-face segments, arcs from its start (mm)."""

    segment_face: np.ndarray  # (k,)
    segments: np.ndarray  # (k, 7) x0, y0, x1, y1, angle, arc0, arc1
    closed: bool
    start_exit: tuple | None  # (face, local edge, share) where it starts on the boundary
    end_exit: tuple | None
    start_singular: int = -1  # the singular vertex it leaves (a separatrix), else -1

    @property
    def length(self) -> float:
        return float(self.segments[-1, 6])


@dataclass(frozen=True)
class _Singularities:
    """Singular vertices of the field and the faces around them (internal)."""

    vertices: np.ndarray  # (k,) vertex ids
    index: np.ndarray  # (k,) multiples of 1/4
    isolated: np.ndarray  # (k,) bool: +-1/4, no other singular vertex within H, its faces within H / 2
    face_owner: np.ndarray  # (m,) the singular vertex a face near one belongs to, else -1
    reach: dict  # isolated vertex -> radius (mm) of its faces


def _singularities(surface: _Surface, spacing: float, radius: float) -> _Singularities:
    """Singular vertices, which of them are isolated, and the faces where lines stop near them.

    A face belongs to a singular vertex if it is incident to it or its centroid
    is within ``radius`` mm of it (the nearest one).
    """
    index = _vertex_indices(surface)
    vertices = np.flatnonzero(np.abs(index) > 0.125)
    owner = np.full(len(surface.faces), -1, dtype=np.int64)
    if not len(vertices):
        return _Singularities(vertices, index[vertices], np.zeros(0, dtype=bool), owner, {})
    points = surface.vertices[vertices]
    tree = cKDTree(points)
    distance, nearest = tree.query(surface.vertices[surface.faces].mean(axis=1))
    owner[distance < radius] = vertices[nearest[distance < radius]]
    for corner in range(3):
        at = np.isin(surface.faces[:, corner], vertices)
        owner[at] = surface.faces[at, corner]
    neighbours = tree.query_pairs(spacing, output_type="ndarray")
    crowded = np.zeros(len(vertices), dtype=bool)
    crowded[neighbours.reshape(-1)] = True
    rounded = np.round(index[vertices] * 4) / 4
    isolated = ~crowded & (np.abs(rounded) == 0.25)
    reach = {}
    for position in np.flatnonzero(isolated):
        vertex = int(vertices[position])
        corners = surface.vertices[surface.faces[owner == vertex]].reshape(-1, 3)
        reach[vertex] = float(np.linalg.norm(corners - surface.vertices[vertex], axis=1).max())
        isolated[position] = reach[vertex] <= 1.0 * spacing  # the mesh resolves it at the scale of H
        if not isolated[position]:
            del reach[vertex]
    return _Singularities(vertices, rounded, isolated, owner, reach)


def _separatrix_starts(surface: _Surface, vertex: int) -> list[tuple[int, float, float, float]]:
    """(face, x, y, angle) leaving a singular vertex along each cross direction pointing straight away from it.

    Around the vertex, with T the unfolded polar angle and B(T) the field
    angle (matched across edges, constant per face) measured the same way, a
    separatrix leaves where T - B(T) crosses a multiple of 90 degrees: inside
    a face (along the field there) or at the jump across an edge (along that
    edge, nudged into the face before it). T - B turns by 2 pi (1 - index) in
    all, so there are 3 at a +1/4 and 5 at a -1/4 singularity.
    """
    faces, neighbor = surface.faces, surface.neighbor
    quarter = 0.5 * math.pi
    wedges, face = [], int(np.flatnonzero((faces == vertex).any(axis=1))[0])
    while True:
        corner = int(np.flatnonzero(faces[face] == vertex)[0])
        at = surface.corners[face, corner]
        first = surface.corners[face, (corner + 1) % 3] - at
        second = surface.corners[face, (corner + 2) % 3] - at
        span = math.atan2(first[0] * second[1] - first[1] * second[0], first @ second)
        wedges.append((face, at, math.atan2(first[1], first[0]), span))
        face = int(neighbor[face, (corner + 2) % 3])  # the next face counter-clockwise
        if face < 0 or face == wedges[0][0]:
            break
    starts, polar, field_before = [], 0.0, None
    for position in range(len(wedges) + 1):
        face, at, start, span = wedges[position % len(wedges)]
        lap = 0.0 if position < len(wedges) else polar
        field = (polar if position < len(wedges) else lap) + surface.field_angle[face] - start
        if field_before is not None:
            field = field_before + ((field - field_before + quarter / 2) % quarter - quarter / 2)
            # The jump across the edge at ``polar``: T - B rises from polar - before to polar - field.
            low, high = polar - field_before, polar - field
            for level in np.arange(math.ceil(low / quarter), math.floor(high / quarter) + 1) * quarter:
                if low < level <= high:
                    previous_face, previous_at, previous_start, previous_span = wedges[position - 1]
                    nudge = min(math.radians(0.5), 0.25 * previous_span)
                    starts.append((polar, previous_face, previous_at, previous_start + previous_span - nudge))
        if position == len(wedges):
            break
        low, high = polar - field, polar + span - field
        for level in np.arange(math.ceil(low / quarter), math.floor(high / quarter) + 1) * quarter:
            if low < level <= high and level < high:
                starts.append((polar + level - low, face, at, start + level - low))
        field_before = field
        polar += span
    kept: list = []
    for item in sorted(starts, key=lambda entry: entry[0]):
        if kept and item[0] - kept[-1][0] < math.radians(10):
            continue
        kept.append(item)
    if len(kept) > 1 and kept[0][0] + polar - kept[-1][0] < math.radians(10):
        kept.pop()
    return [(face, float(at[0]), float(at[1]), float(angle)) for _, face, at, angle in kept]


class _Tracer:
    """The separation samples of the lines traced so far, and the tracing calls (internal, mutable)."""

    def __init__(self, surface: _Surface, spacing: float, settings: NetworkSettings, singularities: _Singularities):
        self.surface, self.spacing, self.settings = surface, spacing, settings
        self.singularities = singularities
        self.family_cosine = math.cos(math.radians(settings.family_angle))
        self.boundary_cosine = math.cos(math.radians(settings.boundary_parallel_angle))
        self.cell = max(settings.seed, settings.stop, settings.boundary_seed) * spacing
        self.step = settings.sample * spacing
        expected = int(8 * surface.area / (spacing * self.step)) + 1024
        buckets = 1 << int(math.ceil(math.log2(max(4 * expected, 1024))))
        self.mask = buckets - 1
        self.head = np.full(buckets, -1, dtype=np.int64)
        self.samples = np.empty((expected, 8))
        self.following = np.full(expected, -1, dtype=np.int64)
        self.count = np.zeros(1, dtype=np.int64)
        scale = float(np.linalg.norm(np.ptp(surface.vertices, axis=0)))
        self.shortest = 1e-12 * scale
        self.max_arc = 4.0 * surface.area / spacing + 4.0 * scale
        self.max_steps = 4 * len(surface.faces) + 1000
        self.line_count = 0

    def _reserve(self, extra: int) -> None:
        needed = int(self.count[0]) + extra
        if needed <= len(self.samples):
            return
        size = max(needed, 2 * len(self.samples))
        samples = np.empty((size, 8))
        samples[: len(self.samples)] = self.samples
        following = np.full(size, -1, dtype=np.int64)
        following[: len(self.following)] = self.following
        self.samples, self.following = samples, following

    def add_boundary_samples(self) -> None:
        """Samples along every boundary loop (line id -1 - loop), H / 8 apart."""
        vertices = self.surface.vertices
        for loop_index, (loop_vertices, _, _) in enumerate(self.surface.loops):
            start = vertices[loop_vertices]
            end = vertices[np.roll(loop_vertices, -1)]
            for first, second in zip(start, end):
                length = float(np.linalg.norm(second - first))
                pieces = max(1, int(math.ceil(length / (0.125 * self.spacing))))
                tangent = (second - first) / length
                self._reserve(pieces + 1)
                for share in np.arange(pieces) / pieces:
                    _add_sample(self.head, self.following, self.samples, self.count, self.cell, self.mask,
                                first + share * (second - first), tangent, -1.0 - loop_index, 0.0)

    def _space(self, face: int, x: float, y: float) -> np.ndarray:
        surface = self.surface
        return surface.origin[face] + x * surface.axis_u[face] + y * surface.axis_v[face]

    def _tangent(self, face: int, angle: float) -> np.ndarray:
        return math.cos(angle) * self.surface.axis_u[face] + math.sin(angle) * self.surface.axis_v[face]

    def seed_free(self, face: int, x: float, y: float, angle: float) -> bool:
        """Whether a line may start here: no parallel line within ``seed`` H, no parallel boundary within ``boundary_seed`` H."""
        if self.singularities.face_owner[face] >= 0:
            return False
        settings, spacing, surface = self.settings, self.spacing, self.surface
        return not _seed_crowded(surface.origin, surface.axis_u, surface.axis_v, self.head, self.following,
                                 self.samples, self.cell, self.mask, face, x, y, angle, settings.seed * spacing,
                                 self.family_cosine, settings.boundary_seed * spacing, self.boundary_cosine)

    def _trace_one(self, face, x, y, angle, line_id, sign, closing, first_sample, seed_point, seed_tangent,
                   guard_radius=0.0, guard_line=0, own_singular=-1):
        settings, spacing = self.settings, self.spacing
        parameters = np.array([
            self.step, settings.stop * spacing, self.family_cosine, settings.boundary_stop * spacing,
            self.boundary_cosine, 2.0 * spacing, spacing, settings.closing * spacing, self.shortest, first_sample,
        ])
        self._reserve(int(self.max_arc / self.step) + 4)
        surface = self.surface
        return _trace(surface.corners, surface.neighbor, surface.neighbor_edge, surface.transfer, surface.field_angle,
                      self.singularities.face_owner, surface.origin, surface.axis_u, surface.axis_v, self.head,
                      self.following, self.samples, self.count, self.cell, self.mask, parameters, face, x, y, angle,
                      float(line_id), sign, closing, seed_point, seed_tangent, self.max_steps, self.max_arc,
                      guard_radius, float(guard_line), own_singular)

    def trace_line(self, face: int, x: float, y: float, angle: float) -> _Line | None:
        """Trace both ways from a seed; None (and no samples kept) if shorter than H / 2."""
        keep = int(self.count[0])
        seed_point, seed_tangent = self._space(face, x, y), self._tangent(face, angle)
        line_id = self.line_count
        forward_faces, forward, forward_reason, forward_end = self._trace_one(
            face, x, y, angle, line_id, 1.0, True, 0.0, seed_point, seed_tangent)
        closed = forward_reason == _CLOSED
        backward_faces, backward, backward_reason, backward_end = np.empty(0, dtype=np.int64), np.empty((0, 7)), _LIMIT, None
        if not closed:
            backward_faces, backward, backward_reason, backward_end = self._trace_one(
                face, x, y, angle + math.pi, line_id, -1.0, False, self.step, seed_point, seed_tangent)
        back_length = float(backward[-1, 6]) if len(backward) else 0.0
        reversed_segments = backward[::-1][:, [2, 3, 0, 1, 4, 6, 5]].copy()
        reversed_segments[:, 4] += math.pi
        reversed_segments[:, 5:7] = back_length - reversed_segments[:, 5:7]
        forward = forward.copy()
        forward[:, 5:7] += back_length
        segments = np.concatenate([reversed_segments, forward])
        if segments[-1, 6] < 0.5 * self.spacing:
            _pop_samples(self.head, self.following, self.samples, self.count, self.cell, self.mask, keep)
            return None
        self.line_count += 1
        return _Line(np.concatenate([backward_faces[::-1], forward_faces]), segments, closed,
                     tuple(backward_end) if backward_reason == _BOUNDARY else None,
                     tuple(forward_end) if forward_reason == _BOUNDARY else None)

    def trace_separatrices(self, vertex: int) -> list[_Line]:
        """The lines leaving an isolated singular vertex, traced one way from it."""
        lines, first_line = [], self.line_count
        guard = max(0.5 * self.spacing, self.singularities.reach[vertex])
        point = self.surface.vertices[vertex]
        for face, x, y, angle in _separatrix_starts(self.surface, vertex):
            keep = int(self.count[0])
            faces, segments, reason, end = self._trace_one(
                face, x, y, angle, self.line_count, 1.0, False, 0.0, point, self._tangent(face, angle),
                guard, 0, vertex)
            if not len(segments) or segments[-1, 6] < 0.5 * self.spacing:
                _pop_samples(self.head, self.following, self.samples, self.count, self.cell, self.mask, keep)
                continue
            self.line_count += 1
            lines.append(_Line(faces, segments, False, None, tuple(end) if reason == _BOUNDARY else None, vertex))
        return lines

    def offset_seeds(self, line: _Line) -> np.ndarray:
        """Seeds (k, 4) at H either side of the line, every ``sample`` H, of the line's family."""
        surface = self.surface
        return _offset_seeds(surface.corners, surface.neighbor, surface.neighbor_edge, surface.transfer,
                             surface.field_angle, line.segment_face, line.segments, self.step, self.spacing, self.shortest)

    def boundary_seeds(self) -> np.ndarray:
        """Seeds (k, 4) at H inside the boundary, every ``sample`` H, of the family parallel to it."""
        surface, seeds = self.surface, []
        for loop_vertices, loop_faces, loop_edges in surface.loops:
            lengths = np.linalg.norm(surface.vertices[np.roll(loop_vertices, -1)] - surface.vertices[loop_vertices], axis=1)
            cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
            for arc in np.arange(0.5 * self.step, cumulative[-1], self.step):
                index = min(int(np.searchsorted(cumulative, arc, side="right")) - 1, len(lengths) - 1)
                face, edge = int(loop_faces[index]), int(loop_edges[index])
                share = min(max((arc - cumulative[index]) / lengths[index], 1e-3), 1 - 1e-3)
                start, end = surface.corners[face, edge], surface.corners[face, (edge + 1) % 3]
                point = start + share * (end - start)
                along = math.atan2(end[1] - start[1], end[0] - start[0])
                target, x, y, carried = _walk(surface.corners, surface.neighbor, surface.neighbor_edge, surface.transfer,
                                              face, point[0], point[1], along + 0.5 * math.pi, self.spacing, along, self.shortest)
                if target >= 0:
                    seeds.append((target, x, y, _snap(surface.field_angle, target, carried)))
        return np.array(seeds).reshape(-1, 4)

    def interior_seeds(self) -> np.ndarray:
        """Seeds (k, 4) at face centroids, one per cube of H / 2, along the face's representative."""
        surface = self.surface
        centroids = surface.vertices[surface.faces].mean(axis=1)
        _, first = np.unique(np.floor(centroids / (0.5 * self.spacing)).astype(np.int64), axis=0, return_index=True)
        first = np.sort(first)
        centre = surface.corners[first].mean(axis=1)
        return np.column_stack([first, centre, surface.field_angle[first]])


def _trace_streamlines(tracer: _Tracer) -> list[_Line]:
    """All streamlines: separatrices, boundary-parallel seeds, then either family from the boundary, the lines, the faces."""
    lines: list[_Line] = []
    singularities = tracer.singularities
    for vertex in singularities.vertices[singularities.isolated]:
        lines += tracer.trace_separatrices(int(vertex))

    def start(seed: np.ndarray, turn: float) -> _Line | None:
        face, x, y, angle = int(seed[0]), float(seed[1]), float(seed[2]), float(seed[3]) + turn
        if not tracer.seed_free(face, x, y, angle):
            return None
        line = tracer.trace_line(face, x, y, angle)
        if line is not None:
            lines.append(line)
        return line

    def grow(queue: deque, turns: tuple[float, ...]) -> None:
        while queue:
            seeds = tracer.offset_seeds(queue.popleft())
            for turn in turns:
                for seed in seeds:
                    line = start(seed, turn)
                    if line is not None:
                        queue.append(line)

    tracer.add_boundary_samples()
    boundary = tracer.boundary_seeds()
    for seed in boundary:
        line = start(seed, 0.0)
        if line is not None:
            grow(deque([line]), (0.0,))
    both = (0.0, 0.5 * math.pi)
    for seed in boundary:
        line = start(seed, 0.5 * math.pi)
        if line is not None:
            grow(deque([line]), both)
    grow(deque(lines), both)
    for seed in tracer.interior_seeds():
        for turn in both:
            line = start(seed, turn)
            if line is not None:
                grow(deque([line]), both)
    return lines


# ---------------------------------------------------------------------------
# The planar graph of the lines and the boundary


@dataclass
class _Graph:
    """Nodes and edges of the network before its faces are known (internal, built in place)."""

    position: list = field(default_factory=list)  # (3,) mm
    face: list = field(default_factory=list)  # input face
    kind: list = field(default_factory=list)  # 0 inside, 1 on the boundary, 2 corner, 3 singular vertex
    loop: list = field(default_factory=list)  # boundary loop of boundary nodes, else -1
    edge_nodes: list = field(default_factory=list)  # (u, v)
    edge_directions: list = field(default_factory=list)  # ((3,), (3,)) leaving u, leaving v
    edge_label: list = field(default_factory=list)  # line id, or -1 - loop on the boundary

    def add_node(self, position: np.ndarray, face: int, kind: int, loop: int = -1) -> int:
        self.position.append(np.asarray(position, dtype=np.float64))
        self.face.append(int(face))
        self.kind.append(kind)
        self.loop.append(loop)
        return len(self.position) - 1

    def add_edge(self, first: int, second: int, leaving_first: np.ndarray, leaving_second: np.ndarray, label: int) -> None:
        self.edge_nodes.append((first, second))
        self.edge_directions.append((leaving_first, leaving_second))
        self.edge_label.append(label)


def _line_crossings(lines: list[_Line], surface: _Surface, tolerance: float) -> np.ndarray:
    """Crossings of line segments inside each face: (k, 6) line a, arc a, line b, arc b, face, segment a."""
    line_of = np.concatenate([np.full(len(line.segment_face), index) for index, line in enumerate(lines)])
    segment_of = np.concatenate([np.arange(len(line.segment_face)) for line in lines])
    last_of = np.concatenate([np.full(len(line.segment_face), len(line.segment_face) - 1) for line in lines])
    closed_of = np.concatenate([np.full(len(line.segment_face), line.closed) for line in lines])
    face = np.concatenate([line.segment_face for line in lines])
    segments = np.concatenate([line.segments for line in lines])
    order = np.argsort(face, kind="stable")
    found = []
    largest = int(np.bincount(face).max())
    for offset in range(1, largest):
        first, second = order[:-offset], order[offset:]
        same = face[first] == face[second]
        first, second = first[same], second[same]
        same_line = line_of[first] == line_of[second]
        neighbours = np.abs(segment_of[first] - segment_of[second]) <= 1
        wrap = closed_of[first] & (np.abs(segment_of[first] - segment_of[second]) == last_of[first])
        keep = ~(same_line & (neighbours | wrap))
        first, second = first[keep], second[keep]
        start_a, end_a = segments[first, 0:2], segments[first, 2:4]
        start_b, end_b = segments[second, 0:2], segments[second, 2:4]
        along_a, along_b = end_a - start_a, end_b - start_b
        denominator = along_a[:, 0] * along_b[:, 1] - along_a[:, 1] * along_b[:, 0]
        lengths = np.linalg.norm(along_a, axis=1) * np.linalg.norm(along_b, axis=1)
        usable = np.abs(denominator) > 1e-9 * np.maximum(lengths, 1e-300)
        gap = start_b - start_a
        safe = np.where(usable, denominator, 1.0)
        share_a = (gap[:, 0] * along_b[:, 1] - gap[:, 1] * along_b[:, 0]) / safe
        share_b = (gap[:, 0] * along_a[:, 1] - gap[:, 1] * along_a[:, 0]) / safe
        margin = 1e-9
        hit = usable & (share_a >= -margin) & (share_a <= 1 + margin) & (share_b >= -margin) & (share_b <= 1 + margin)
        first, second = first[hit], second[hit]
        share_a, share_b = np.clip(share_a[hit], 0, 1), np.clip(share_b[hit], 0, 1)
        arc_a = segments[first, 5] + share_a * (segments[first, 6] - segments[first, 5])
        arc_b = segments[second, 5] + share_b * (segments[second, 6] - segments[second, 5])
        found.append(np.column_stack([line_of[first], arc_a, line_of[second], arc_b, face[first], first]))
    crossings = np.concatenate(found) if found else np.empty((0, 6))
    return _unique_crossings(crossings, lines, tolerance)


def _unique_crossings(crossings: np.ndarray, lines: list[_Line], tolerance: float) -> np.ndarray:
    """One row per crossing (those on a face edge are found in both faces), line a <= line b."""
    if not len(crossings):
        return crossings
    lengths = np.array([line.length for line in lines])
    closed = np.array([line.closed for line in lines])
    for column in (1, 3):
        line = crossings[:, column - 1].astype(np.int64)
        arc = crossings[:, column]
        wraps = closed[line] & (arc > lengths[line] - tolerance)
        crossings[wraps, column] = 0.0
    swap = (crossings[:, 0] > crossings[:, 2]) | ((crossings[:, 0] == crossings[:, 2]) & (crossings[:, 1] > crossings[:, 3]))
    crossings[swap] = crossings[swap][:, [2, 3, 0, 1, 4, 5]]
    order = np.lexsort((crossings[:, 3], crossings[:, 1], crossings[:, 2], crossings[:, 0]))
    crossings = crossings[order]
    keep = np.ones(len(crossings), dtype=bool)
    for index in range(1, len(crossings)):
        previous = crossings[index - 1]
        row = crossings[index]
        if row[0] == previous[0] and row[2] == previous[2] and abs(row[1] - previous[1]) < tolerance and abs(row[3] - previous[3]) < tolerance:
            keep[index] = False
    return crossings[keep]


def _surviving_lines(lines: list[_Line], crossings: np.ndarray) -> np.ndarray:
    """Lines (bool mask) with at least two nodes (three if closed) among the surviving lines' crossings."""
    alive = np.ones(len(lines), dtype=bool)
    first, second = crossings[:, 0].astype(np.int64), crossings[:, 2].astype(np.int64)
    ends = np.array([(line.start_exit is not None) + (line.end_exit is not None) + (line.start_singular >= 0)
                     for line in lines])
    needed = np.array([3 if line.closed else 2 for line in lines])
    while True:
        both = alive[first] & alive[second]
        count = ends + np.bincount(first[both], minlength=len(lines)) + np.bincount(second[both], minlength=len(lines))
        updated = alive & (count >= needed)
        if (updated == alive).all():
            return alive
        alive = updated


def _segment_tangent(line: _Line, surface: _Surface, arc: float, forward: bool) -> np.ndarray:
    """Unit 3-D direction of the line at ``arc``, forward (or backward: pointing back along it)."""
    segments = line.segments
    if forward:
        index = int(np.searchsorted(segments[:, 6], arc, side="right"))
        if index >= len(segments):
            index = 0 if line.closed else len(segments) - 1
        sign = 1.0
    else:
        index = int(np.searchsorted(segments[:, 5], arc, side="left")) - 1
        if index < 0:
            index = len(segments) - 1 if line.closed else 0
        sign = -1.0
    face, angle = int(line.segment_face[index]), float(segments[index, 4])
    return sign * (math.cos(angle) * surface.axis_u[face] + math.sin(angle) * surface.axis_v[face])


def _line_point(line: _Line, surface: _Surface, arc: float) -> tuple[np.ndarray, int]:
    """Point (3,) at ``arc`` along the line and the face it lies on."""
    segments = line.segments
    index = min(int(np.searchsorted(segments[:, 6], arc, side="left")), len(segments) - 1)
    span = segments[index, 6] - segments[index, 5]
    share = 0.0 if span <= 0 else min(max((arc - segments[index, 5]) / span, 0.0), 1.0)
    x = segments[index, 0] + share * (segments[index, 2] - segments[index, 0])
    y = segments[index, 1] + share * (segments[index, 3] - segments[index, 1])
    face = int(line.segment_face[index])
    return surface.origin[face] + x * surface.axis_u[face] + y * surface.axis_v[face], face


@dataclass(frozen=True)
class _Loop:
    """A boundary loop with arc positions (internal)."""

    vertices: np.ndarray  # (k,)
    faces: np.ndarray  # (k,) face of edge i (vertex i -> i + 1)
    edges: np.ndarray  # (k,) local edge in that face
    cumulative: np.ndarray  # (k + 1,) arc at vertex i, mm
    directions: np.ndarray  # (k, 3) unit

    @property
    def length(self) -> float:
        return float(self.cumulative[-1])

    def edge_at(self, arc: float, forward: bool) -> int:
        side = "right" if forward else "left"
        index = int(np.searchsorted(self.cumulative, arc, side=side)) - 1
        return index % len(self.vertices)

    def point(self, vertices: np.ndarray, arc: float) -> tuple[np.ndarray, int]:
        index = self.edge_at(arc, True)
        share = (arc - self.cumulative[index]) / (self.cumulative[index + 1] - self.cumulative[index])
        first, second = vertices[self.vertices[index]], vertices[self.vertices[(index + 1) % len(self.vertices)]]
        return first + share * (second - first), int(self.faces[index])


def _loops(surface: _Surface) -> list[_Loop]:
    loops = []
    for loop_vertices, loop_faces, loop_edges in surface.loops:
        sides = surface.vertices[np.roll(loop_vertices, -1)] - surface.vertices[loop_vertices]
        lengths = np.linalg.norm(sides, axis=1)
        loops.append(_Loop(loop_vertices, loop_faces, loop_edges, np.concatenate([[0.0], np.cumsum(lengths)]),
                           sides / lengths[:, None]))
    return loops


def _boundary_nodes(graph: _Graph, loops: list[_Loop], surface: _Surface, ends: list, spacing: float,
                    settings: NetworkSettings) -> None:
    """Add the boundary nodes (line ends, corners, even splits) and the boundary edges between them.

    ``ends`` holds (loop, arc, node) of the line ends on the boundary, their nodes already made.
    """
    corner_cosine = math.cos(math.radians(settings.corner_angle))
    for loop_index, loop in enumerate(loops):
        nodes = [(arc, node) for index, arc, node in ends if index == loop_index]
        turning = np.einsum("ij,ij->i", np.roll(loop.directions, 1, axis=0), loop.directions)
        for vertex in np.flatnonzero(turning < corner_cosine):
            nodes.append((float(loop.cumulative[vertex]),
                          graph.add_node(surface.vertices[loop.vertices[vertex]], loop.faces[vertex], 2, loop_index)))
        nodes.sort()
        nodes = _split_boundary(graph, loop, loop_index, nodes, surface, settings.boundary_split * spacing, spacing)
        for (arc, node), (next_arc, next_node) in zip(nodes, nodes[1:] + nodes[:1]):
            leaving = loop.directions[loop.edge_at(arc, True)]
            arriving = -loop.directions[loop.edge_at(next_arc, False)]
            graph.add_edge(node, next_node, leaving, arriving, -1 - loop_index)


def _split_boundary(graph: _Graph, loop: _Loop, loop_index: int, nodes: list, surface: _Surface, longest: float,
                    spacing: float) -> list:
    """The loop's nodes in order, pieces longer than ``longest`` split evenly into pieces of at most H.

    A loop keeps at least three nodes (fewer would make two edges join the same pair).
    """
    if not nodes:
        count = max(3, int(math.ceil(loop.length / spacing)))
        arcs = loop.length * np.arange(count) / count
        return [(float(arc), graph.add_node(*loop.point(surface.vertices, arc), 1, loop_index)) for arc in arcs]
    fewest = {1: 3, 2: 2}.get(len(nodes), 1)
    result = []
    for position, (arc, node) in enumerate(nodes):
        result.append((arc, node))
        span = (nodes[(position + 1) % len(nodes)][0] - arc) % loop.length or loop.length
        pieces = max(int(math.ceil(span / spacing)) if span > longest else 1, fewest)
        for piece in range(1, pieces):
            split = (arc + span * piece / pieces) % loop.length
            result.append((split, graph.add_node(*loop.point(surface.vertices, split), 1, loop_index)))
    return result


def _network_graph(lines: list[_Line], surface: _Surface, spacing: float, settings: NetworkSettings) -> _Graph:
    """The planar graph: crossings and boundary ends of the surviving lines, the lines' pieces and the boundary."""
    tolerance = 1e-6 * spacing
    crossings = _line_crossings(lines, surface, tolerance) if lines else np.empty((0, 6))
    alive = _surviving_lines(lines, crossings) if lines else np.zeros(0, dtype=bool)
    graph = _Graph()
    on_line: list[list] = [[] for _ in lines]
    for line_a, arc_a, line_b, arc_b, face, segment in crossings:
        line_a, line_b = int(line_a), int(line_b)
        if not (alive[line_a] and alive[line_b]):
            continue
        point, face = _line_point(lines[line_a], surface, arc_a)
        node = graph.add_node(point, face, 0)
        on_line[line_a].append((arc_a, node))
        on_line[line_b].append((arc_b, node))
    loops = _loops(surface)
    where = {(int(face), int(edge)): (index, position) for index, loop in enumerate(loops)
             for position, (face, edge) in enumerate(zip(loop.faces, loop.edges))}
    ends = []
    for index, line in enumerate(lines):
        if not alive[index]:
            continue
        for exit_, arc in ((line.start_exit, 0.0), (line.end_exit, line.length)):
            if exit_ is None:
                continue
            loop_index, position = where[(int(exit_[0]), int(exit_[1]))]
            loop = loops[loop_index]
            loop_arc = loop.cumulative[position] + exit_[2] * (loop.cumulative[position + 1] - loop.cumulative[position])
            point, face = _line_point(line, surface, arc)
            node = graph.add_node(point, face, 1, loop_index)
            on_line[index].append((arc, node))
            ends.append((loop_index, float(loop_arc), node))
    singular_node: dict[int, int] = {}
    for index, line in enumerate(lines):
        vertex = line.start_singular
        if alive[index] and vertex >= 0:  # a separatrix: it starts at the singular vertex
            if vertex not in singular_node:
                singular_node[vertex] = graph.add_node(surface.vertices[vertex], line.segment_face[0], 3)
            on_line[index].append((0.0, singular_node[vertex]))
    for index, nodes in enumerate(on_line):
        if alive[index]:
            _line_edges(graph, lines[index], index, sorted(nodes), surface)
    _boundary_nodes(graph, loops, surface, ends, spacing, settings)
    return graph


def _line_edges(graph: _Graph, line: _Line, label: int, nodes: list, surface: _Surface) -> None:
    """Edges between consecutive nodes of a line (and from the last to the first on a loop)."""
    pairs = list(zip(nodes, nodes[1:]))
    if line.closed:
        pairs.append((nodes[-1], nodes[0]))
    for (arc, node), (next_arc, next_node) in pairs:
        leaving = _segment_tangent(line, surface, arc, True)
        arriving = _segment_tangent(line, surface, next_arc if next_arc > 0 or not line.closed else line.length, False)
        graph.add_edge(node, next_node, leaving, arriving, label)


def _clean_edges(graph: _Graph) -> np.ndarray:
    """Indices of the edges kept: no loops, no repeated pairs, no dangling trees, one connected network."""
    edges = np.array(graph.edge_nodes, dtype=np.int64).reshape(-1, 2)
    label = np.array(graph.edge_label, dtype=np.int64)
    node_count = len(graph.position)
    order = np.argsort(label >= 0, kind="stable")  # boundary edges first: they win repeated pairs
    kept, seen = [], set()
    for index in order.tolist():
        first, second = edges[index]
        pair = (min(first, second), max(first, second))
        if first == second or pair in seen:
            continue
        seen.add(pair)
        kept.append(index)
    kept = np.array(sorted(kept), dtype=np.int64)
    while len(kept):
        degree = np.bincount(edges[kept].reshape(-1), minlength=node_count)
        dangling = (degree[edges[kept, 0]] < 2) | (degree[edges[kept, 1]] < 2)
        if not dangling.any():
            break
        kept = kept[~dangling]
    if not len(kept):
        return kept
    adjacency = coo_matrix((np.ones(len(kept)), (edges[kept, 0], edges[kept, 1])), shape=(node_count, node_count))
    _, component = connected_components(adjacency, directed=False)
    edge_component = component[edges[kept, 0]]
    on_boundary = label[kept] < 0
    wanted = np.unique(edge_component[on_boundary]) if on_boundary.any() else [np.bincount(edge_component).argmax()]
    return kept[np.isin(edge_component, wanted)]


def _graph_faces(graph: _Graph, kept: np.ndarray, surface: _Surface) -> list[list[int]]:
    """Half-edge cycles (faces on their left, counter-clockwise about the normal) of the kept edges.

    Half-edge 2 i runs along kept edge i, 2 i + 1 against it.
    """
    edges = np.array(graph.edge_nodes, dtype=np.int64)[kept]
    directions = np.array(graph.edge_directions, dtype=np.float64)[kept]  # (e, 2, 3)
    origin = edges.reshape(-1)
    leaving = directions.reshape(-1, 3)
    node_face = np.array(graph.face, dtype=np.int64)[origin]
    angle = np.arctan2(np.einsum("ij,ij->i", leaving, surface.axis_v[node_face]),
                       np.einsum("ij,ij->i", leaving, surface.axis_u[node_face]))
    order = np.lexsort((angle, origin))
    slot = np.empty_like(order)
    slot[order] = np.arange(len(order))
    node_count = len(graph.position)
    degree = np.bincount(origin, minlength=node_count)
    first = np.concatenate([[0], np.cumsum(degree)[:-1]])
    twin = np.arange(len(origin)) ^ 1
    target = origin[twin]
    local = slot[twin] - first[target]
    following = order[first[target] + (local - 1) % degree[target]]
    faces, visited = [], np.zeros(len(origin), dtype=bool)
    for start in range(len(origin)):
        if visited[start]:
            continue
        cycle, current = [], start
        while not visited[current]:
            visited[current] = True
            cycle.append(current)
            current = following[current]
        faces.append(cycle)
    return faces


# ---------------------------------------------------------------------------
# Cells: a polygon mesh, its short edges collapsed


class _Cells:
    """Polygonal cells as vertex loops, with the incidences the collapses need (internal, mutable)."""

    def __init__(self, graph: _Graph, kept: np.ndarray, faces: list[list[int]], surface: _Surface):
        edges = np.array(graph.edge_nodes, dtype=np.int64)[kept]
        labels = np.array(graph.edge_label, dtype=np.int64)[kept]
        origin = edges.reshape(-1)
        outer = set((2 * np.flatnonzero(labels < 0) + 1).tolist())
        self.position = np.array(graph.position, dtype=np.float64)
        self.face = np.array(graph.face, dtype=np.int64)
        self.normal = surface.normal[self.face]
        self.kind = np.array(graph.kind, dtype=np.int64)
        self.loop = np.array(graph.loop, dtype=np.int64)
        self.loops: list[list[int] | None] = []
        for cycle in faces:
            if not outer.intersection(cycle):
                self.loops.append([int(origin[half]) for half in cycle])
        self.label = {(min(a, b), max(a, b)): int(label) for (a, b), label in zip(edges.tolist(), labels.tolist())}
        self.vertex_cells: list[set] = [set() for _ in range(len(self.position))]
        for index, loop in enumerate(self.loops):
            for vertex in loop:
                self.vertex_cells[vertex].add(index)
        self.alive = np.zeros(len(self.position), dtype=bool)
        self.alive[[vertex for loop in self.loops for vertex in loop]] = True
        self.loop_size = np.bincount(self.loop[self.alive & (self.loop >= 0)], minlength=max(len(surface.loops), 1))

    def neighbours(self, vertex: int) -> set:
        result = set()
        for cell in self.vertex_cells[vertex]:
            loop = self.loops[cell]
            at = loop.index(vertex)
            result.add(loop[at - 1])
            result.add(loop[(at + 1) % len(loop)])
        return result

    def edges(self) -> set:
        return {(min(a, b), max(a, b)) for loop in self.loops if loop for a, b in zip(loop, loop[1:] + loop[:1])}

    def _keeper(self, first: int, second: int) -> tuple[int, int] | None:
        """(kept, removed) vertices of a collapse, or None where it would move a pinned vertex or pinch the boundary.

        Corners and singular vertices are pinned; boundary vertices stay on the boundary.
        """
        boundary_first, boundary_second = self.kind[first] in (1, 2), self.kind[second] in (1, 2)
        pinned_first, pinned_second = self.kind[first] in (2, 3), self.kind[second] in (2, 3)
        if pinned_first and pinned_second:
            return None
        if boundary_first and boundary_second:
            on_boundary = self.label.get((min(first, second), max(first, second)), 0) < 0
            if not on_boundary or self.loop_size[self.loop[first]] <= 3:
                return None
        elif boundary_first or boundary_second:
            inner = second if boundary_first else first
            if self.kind[inner] == 3:
                return None
            return (first, second) if boundary_first else (second, first)
        if pinned_first or pinned_second:
            return (first, second) if pinned_first else (second, first)
        if len(self.neighbours(second)) > len(self.neighbours(first)):
            return second, first
        return first, second

    def _merged_loop(self, loop: list[int], kept: int, removed: int) -> list[int]:
        merged = [kept if vertex == removed else vertex for vertex in loop]
        return [vertex for index, vertex in enumerate(merged) if vertex != merged[index - 1]] if len(merged) > 1 else merged

    def collapse(self, first: int, second: int) -> bool:
        """Merge the vertices of edge (first, second) if the result is still a valid cell mesh."""
        roles = self._keeper(first, second)
        if roles is None:
            return False
        kept, removed = roles
        shared = self.vertex_cells[kept] & self.vertex_cells[removed]
        thirds = set()
        for cell in shared:
            loop = self.loops[cell]
            at = loop.index(kept)
            if removed not in (loop[at - 1], loop[(at + 1) % len(loop)]):
                return False
            if len(loop) == 3:
                thirds.update(loop)
        if (self.neighbours(kept) & self.neighbours(removed)) - thirds - {kept, removed}:
            return False
        new_loops = {cell: self._merged_loop(self.loops[cell], kept, removed) for cell in self.vertex_cells[removed]}
        for cell, loop in new_loops.items():
            if len(loop) >= 3 and _newell(self.position[loop]) @ self.normal[kept] <= 0:
                return False
        for cell, loop in new_loops.items():
            for vertex in self.loops[cell]:
                self.vertex_cells[vertex].discard(cell)
            self.loops[cell] = loop if len(loop) >= 3 else None
            if len(loop) >= 3:
                for vertex in loop:
                    self.vertex_cells[vertex].add(cell)
        for neighbour in list(self.label):
            if removed in neighbour:
                other = neighbour[0] if neighbour[1] == removed else neighbour[1]
                label = self.label.pop(neighbour)
                if other != kept:
                    self.label.setdefault((min(kept, other), max(kept, other)), label)
        self.alive[removed] = False
        if self.loop[removed] >= 0:
            self.loop_size[self.loop[removed]] -= 1
        return True

    def collapse_short_edges(self, shortest: float) -> None:
        """Collapse edges shorter than ``shortest`` mm, shortest first."""
        def length(pair):
            return float(np.linalg.norm(self.position[pair[0]] - self.position[pair[1]]))

        heap = [(length(pair), pair) for pair in self.edges() if length(pair) < shortest]
        heapq.heapify(heap)
        while heap:
            size, (first, second) = heapq.heappop(heap)
            if not (self.alive[first] and self.alive[second]) or second not in self.neighbours(first):
                continue
            if abs(length((first, second)) - size) > 1e-12 * shortest:
                continue
            if self.collapse(first, second):
                kept = first if self.alive[first] else second
                for other in self.neighbours(kept):
                    pair = (min(kept, other), max(kept, other))
                    if length(pair) < shortest:
                        heapq.heappush(heap, (length(pair), pair))

    def live_loops(self) -> list[list[int]]:
        return [loop for loop in self.loops if loop]

    def add_hubs(self, surface: _Surface, singular_vertices: np.ndarray, settings: NetworkSettings) -> None:
        """Split every cell of more than ``hub_sides`` sides around a singular vertex into a fan about it.

        Where singularities cluster (a radial field's centre: index +1 spread
        over a vertex ring) no line reaches the middle and one large cell is
        left. A *hub* vertex at the mesh vertex nearest to the mean of the
        singular vertices in the cell gets spokes to the cell's vertices where
        a line ends pointing at it (their streams go on through the spoke),
        then to more vertices until no gap between spokes spans more than
        three sides.
        """
        if not len(singular_vertices):
            return
        mesh_tree = cKDTree(surface.vertices)
        straight = math.cos(math.radians(settings.straight_angle))
        for cell, loop in enumerate(list(self.loops)):
            if not loop or len(loop) <= settings.hub_sides:
                continue
            points = self.position[loop]
            normal = _newell(points)
            normal /= np.linalg.norm(normal)
            centre = points.mean(axis=0)
            radius = float(np.linalg.norm(points - centre, axis=1).max())
            inside = [vertex for vertex in singular_vertices
                      if np.linalg.norm(surface.vertices[vertex] - centre) < radius
                      and _inside_polygon(points, normal, surface.vertices[vertex])]
            if not inside:
                continue
            # The hub: the mesh vertex nearest to the middle of the singular vertices in the cell.
            _, vertex = mesh_tree.query(surface.vertices[inside].mean(axis=0))
            hub_point = surface.vertices[vertex]
            if not _inside_polygon(points, normal, hub_point):
                hub_point, vertex = surface.vertices[inside[0]], inside[0]
            visible = _visible_from(points, normal, hub_point)
            spokes = self._spoke_positions(loop, hub_point, straight, visible)
            pieces = _hub_pieces(len(loop), spokes)
            flat = _project(np.vstack([points, hub_point]), normal)
            if len(spokes) >= 3 and all(_simple_ccw(flat[piece]) for piece in pieces):
                self._split_at_hub(cell, pieces, hub_point, int(np.flatnonzero((surface.faces == vertex).any(axis=1))[0]),
                                   surface.normal)

    def _spoke_positions(self, loop: list[int], hub_point: np.ndarray, straight: float, visible: np.ndarray) -> list[int]:
        """Positions in the loop that get a spoke: line ends aimed at the hub, then fill-ins (gaps of at most 3).

        Only vertices the hub sees inside the cell (``visible``) get one; a gap
        no visible vertex can split stays as it is.
        """
        count, chosen = len(loop), []
        self.spoke_label: dict[int, int] = {}
        for position, vertex in enumerate(loop):
            if not visible[position]:
                continue
            inward = hub_point - self.position[vertex]
            inward /= max(np.linalg.norm(inward), 1e-300)
            for other in self.neighbours(vertex) - {loop[position - 1], loop[(position + 1) % count]}:
                arriving = self.position[vertex] - self.position[other]
                if arriving @ inward >= straight * np.linalg.norm(arriving):
                    chosen.append(position)
                    self.spoke_label[vertex] = self.label.get((min(vertex, other), max(vertex, other)), -1)
                    break
        if not chosen:
            chosen = [int(np.argmax(visible))] if visible.any() else []
        filled = []
        for index, position in enumerate(chosen):
            following = chosen[(index + 1) % len(chosen)]
            gap = (following - position) % count or count
            pieces = max(1, math.ceil(gap / 3))
            for piece in range(pieces):
                target = position + round(gap * piece / pieces)
                # The visible vertex nearest to the even split, strictly inside the gap (or its start).
                options = [step for step in range(gap) if visible[(position + step) % count]]
                best = min(options, key=lambda step: abs(position + step - target))
                filled.append((position + best) % count)
        return sorted(set(filled))

    def _split_at_hub(self, cell: int, pieces: list[list[int]], hub_point: np.ndarray, hub_face: int,
                      normals: np.ndarray) -> None:
        """Replace the cell by the pieces (positions in its loop, the hub as position len(loop))."""
        loop = self.loops[cell]
        hub = len(self.position)
        self.position = np.vstack([self.position, hub_point])
        self.face = np.append(self.face, hub_face)
        self.normal = np.vstack([self.normal, normals[hub_face]])
        self.kind = np.append(self.kind, 3)
        self.loop = np.append(self.loop, -1)
        self.alive = np.append(self.alive, True)
        self.vertex_cells.append(set())
        for vertex in loop:
            self.vertex_cells[vertex].discard(cell)
        self.loops[cell] = None
        corners = loop + [hub]
        for positions in pieces:
            piece = [corners[position] for position in positions]
            self.loops.append(piece)
            for vertex in piece:
                self.vertex_cells[vertex].add(len(self.loops) - 1)
            start = piece[1]
            # A spoke continues the line ending at its vertex (one stream); fill-ins get a label of their own.
            self.label[(min(hub, start), max(hub, start))] = self.spoke_label.get(start, -(10**9) - start)


def _hub_pieces(count: int, spokes: list[int]) -> list[list[int]]:
    """The fan of a cell of ``count`` corners about a hub (position ``count``) with spokes at these positions."""
    pieces = []
    for index, position in enumerate(spokes):
        following = spokes[(index + 1) % len(spokes)]
        span = (following - position) % count or count
        pieces.append([count] + [(position + step) % count for step in range(span + 1)])
    return pieces


def _project(points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Coordinates (k, 2) of points in a plane of the given unit normal."""
    axis_u = np.cross(normal, [1.0, 0.0, 0.0])
    if np.linalg.norm(axis_u) < 0.5:
        axis_u = np.cross(normal, [0.0, 1.0, 0.0])
    axis_u /= np.linalg.norm(axis_u)
    return np.column_stack([points @ axis_u, points @ np.cross(normal, axis_u)])


def _simple_ccw(flat: np.ndarray) -> bool:
    """Whether the polygon (k, 2) is counter-clockwise and no two of its sides cross or touch."""
    count = len(flat)
    following = np.roll(flat, -1, axis=0)
    if (flat[:, 0] * following[:, 1] - flat[:, 1] * following[:, 0]).sum() <= 0:
        return False

    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    for first in range(count):
        a, b = flat[first], following[first]
        for second in range(first + 2, count):
            if first == 0 and second == count - 1:
                continue
            c, d = flat[second], following[second]
            if cross(a, b, c) * cross(a, b, d) <= 0 and cross(c, d, a) * cross(c, d, b) <= 0:
                return False
    return True


def _inside_polygon(points: np.ndarray, normal: np.ndarray, point: np.ndarray) -> bool:
    """Whether ``point`` projects inside the polygon (k, 3) seen along ``normal`` (winding number)."""
    axis_u = np.cross(normal, [1.0, 0.0, 0.0])
    if np.linalg.norm(axis_u) < 0.5:
        axis_u = np.cross(normal, [0.0, 1.0, 0.0])
    axis_u /= np.linalg.norm(axis_u)
    axis_v = np.cross(normal, axis_u)
    flat = np.column_stack([(points - point) @ axis_u, (points - point) @ axis_v])
    angles = np.arctan2(flat[:, 1], flat[:, 0])
    turning = (np.roll(angles, -1) - angles + np.pi) % (2 * np.pi) - np.pi
    return abs(turning.sum()) > np.pi


def _visible_from(points: np.ndarray, normal: np.ndarray, point: np.ndarray, margin: float = math.radians(15)) -> np.ndarray:
    """Which polygon corners (k,) bool the point sees inside the polygon (k, 3), seen along ``normal``.

    A corner is seen when the segment to it crosses no side and enters the
    corner's angle at least ``margin`` (radians) from both its sides (no needle pieces).
    """
    flat = _project(points - point, normal)
    count = len(flat)

    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    origin = np.zeros(2)
    visible = np.ones(count, dtype=bool)
    for corner in range(count):
        target = flat[corner]
        for start in range(count):
            end = (start + 1) % count
            if corner in (start, end):
                continue
            p, q = flat[start], flat[end]
            if cross(origin, target, p) * cross(origin, target, q) <= 0 and cross(p, q, origin) * cross(p, q, target) <= 0:
                visible[corner] = False
                break
        # Counter-clockwise, the corner's angle runs from the side to the next corner to the side to the previous one.
        to_next = math.atan2(*(flat[(corner + 1) % count] - target)[::-1])
        to_previous = math.atan2(*(flat[corner - 1] - target)[::-1])
        inward = math.atan2(-target[1], -target[0])
        opening = (to_previous - to_next) % (2 * math.pi)
        if not margin <= (inward - to_next) % (2 * math.pi) <= opening - margin:
            visible[corner] = False
    return visible


def _newell(points: np.ndarray) -> np.ndarray:
    """Newell's area vector (3,) of a polygon (its normal times twice its area)."""
    following = np.roll(points, -1, axis=0)
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    nx, ny, nz = following[:, 0], following[:, 1], following[:, 2]
    return np.array([(y * nz - z * ny).sum(), (z * nx - x * nz).sum(), (x * ny - y * nx).sum()])


# ---------------------------------------------------------------------------
# Triangles of a cell


def _corner_angle_min(points: np.ndarray, first: int, second: int, third: int) -> float:
    """Smallest angle (radians) of the triangle; -1 if it is not counter-clockwise."""
    a, b, c = points[first], points[second], points[third]
    if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= 0:
        return -1.0
    smallest = math.pi
    for p, q, r in ((a, b, c), (b, c, a), (c, a, b)):
        u, v = q - p, r - p
        smallest = min(smallest, math.atan2(abs(u[0] * v[1] - u[1] * v[0]), u[0] * v[0] + u[1] * v[1]))
    return smallest


def _inside_diagonal(points: np.ndarray, first: int, second: int) -> bool:
    """Whether the chord between two polygon vertices lies inside the (counter-clockwise) polygon."""
    count = len(points)
    a, b = points[first], points[second]

    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    previous, following = points[first - 1], points[(first + 1) % count]
    if cross(previous, a, following) >= 0:  # convex corner: b strictly inside the cone
        if not (cross(a, b, previous) > 0 and cross(b, a, following) > 0):
            return False
    elif cross(a, b, following) >= 0 and cross(b, a, previous) >= 0:
        return False
    for index in range(count):
        other = (index + 1) % count
        if index in (first, second) or other in (first, second):
            continue
        p, q = points[index], points[other]
        if cross(a, b, p) * cross(a, b, q) < 0 and cross(p, q, a) * cross(p, q, b) < 0:
            return False
    return True


def _triangulate_cell(points: np.ndarray, normal: np.ndarray) -> list[tuple[int, int, int]]:
    """Split a cell (k, 3) into k - 2 triangles of its own corners maximizing the smallest angle.

    Dynamic programming over the chords (i, j) of the polygon projected on the
    plane of ``normal``; chords outside the polygon are used only if no
    triangulation avoids them.
    """
    count = len(points)
    if count == 3:
        return [(0, 1, 2)]
    axis_u = np.cross(normal, [1.0, 0.0, 0.0])
    if np.linalg.norm(axis_u) < 0.5:
        axis_u = np.cross(normal, [0.0, 1.0, 0.0])
    axis_u /= np.linalg.norm(axis_u)
    axis_v = np.cross(normal, axis_u)
    flat = np.column_stack([points @ axis_u, points @ axis_v])
    usable = np.ones((count, count), dtype=bool)
    for first in range(count):
        for second in range(first + 2, count):
            if not (first == 0 and second == count - 1):
                usable[first, second] = usable[second, first] = _inside_diagonal(flat, first, second)
    best = np.full((count, count), -np.inf)
    choice = np.zeros((count, count), dtype=np.int64)
    for first in range(count - 1):
        best[first, first + 1] = np.inf
    for span in range(2, count):
        for first in range(count - span):
            last = first + span
            for middle in range(first + 1, last):
                score = _corner_angle_min(flat, first, middle, last)
                if not (usable[first, middle] and usable[middle, last]):
                    score = min(score, -2.0)
                score = min(score, best[first, middle], best[middle, last])
                if score > best[first, last]:
                    best[first, last], choice[first, last] = score, middle
    triangles, stack = [], [(0, count - 1)]
    while stack:
        first, last = stack.pop()
        if last - first < 2:
            continue
        middle = int(choice[first, last])
        triangles.append((first, middle, last))
        stack += [(first, middle), (middle, last)]
    return triangles


# ---------------------------------------------------------------------------
# Streams


def _streams(vertices: np.ndarray, normals: np.ndarray, edges: np.ndarray, straight: np.ndarray,
             labels: np.ndarray, settings: NetworkSettings) -> tuple[list, list, np.ndarray]:
    """Chains of non-diagonal edges continuing each other straight through vertices.

    ``straight`` marks the non-diagonal edges; ``labels`` the traced line of each (or -1 - loop).
    """
    limit = math.radians(settings.straight_angle)
    link = np.full((len(edges), 2), -1, dtype=np.int64)  # the edge continuing each edge at its end 0 / 1
    incident: list[list[int]] = [[] for _ in range(len(vertices))]
    for index in np.flatnonzero(straight):
        incident[edges[index, 0]].append(index)
        incident[edges[index, 1]].append(index)
    for vertex, around in enumerate(incident):
        if len(around) < 2:
            continue
        others = np.array([edges[index, 1] if edges[index, 0] == vertex else edges[index, 0] for index in around])
        leaving = vertices[others] - vertices[vertex]
        leaving -= np.outer(leaving @ normals[vertex], normals[vertex])
        leaving /= np.maximum(np.linalg.norm(leaving, axis=1), 1e-300)[:, None]
        pairs = []
        for i in range(len(around)):
            for j in range(i + 1, len(around)):
                bend = math.acos(min(1.0, max(-1.0, -float(leaving[i] @ leaving[j]))))
                same = labels[around[i]] == labels[around[j]]
                if bend < (1.5 * limit if same else limit):
                    pairs.append((bend - (limit if same else 0.0), around[i], around[j]))
        used = set()
        for _, first, second in sorted(pairs):
            if first in used or second in used:
                continue
            used.update((first, second))
            link[first, 0 if edges[first, 0] == vertex else 1] = second
            link[second, 0 if edges[second, 0] == vertex else 1] = first
    return _chains(edges, link, straight)


def _chains(edges: np.ndarray, link: np.ndarray, straight: np.ndarray) -> tuple[list, list, np.ndarray]:
    """Walk the links into ordered chains: open ones from their free ends, then the cycles."""
    done = ~straight.copy()
    streams, stream_vertices, closed = [], [], []

    def walk(start: int, start_vertex: int) -> tuple[list, list, bool]:
        chain, vertices, current, vertex = [], [start_vertex], start, start_vertex
        while True:
            done[current] = True
            chain.append(current)
            end = 1 if edges[current, 0] == vertex else 0
            vertex = int(edges[current, end])
            vertices.append(vertex)
            following = link[current, end]
            if following < 0 or done[following]:
                return chain, vertices, following == start
            current = following

    for index in np.flatnonzero(straight):
        for end in (0, 1):
            if not done[index] and link[index, end] < 0:
                chain, vertices, _ = walk(index, int(edges[index, end]))
                streams.append(np.array(chain, dtype=np.int64))
                stream_vertices.append(np.array(vertices, dtype=np.int64))
                closed.append(False)
    for index in np.flatnonzero(straight):
        if not done[index]:
            chain, vertices, is_closed = walk(index, int(edges[index, 0]))
            streams.append(np.array(chain, dtype=np.int64))
            stream_vertices.append(np.array(vertices, dtype=np.int64))
            closed.append(bool(is_closed))
    return streams, stream_vertices, np.array(closed, dtype=bool)


# ---------------------------------------------------------------------------
# The public entry point


def build_cell_network(
    vertices: np.ndarray,
    faces: np.ndarray,
    directions: np.ndarray,
    spacing: float,
    *,
    progress: Progress | None = None,
    settings: NetworkSettings = SETTINGS,
) -> CellNetwork:
    """Conforming quad-dominant cell network of spacing about H along a cross-field (seed 003 §3.6.4).

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        An edge-manifold, consistently oriented triangle mesh (open or closed).
    directions : (m, 3) float
        One unit tangent representative of the cross-field per face; the other
        is ``normal x direction``.
    spacing : float, mm
        H, the target edge length of the cells.
    progress : callable, optional
        ``progress(done, total, message)``.
    settings : NetworkSettings
        Separations and angles (shares of H, degrees).

    Returns
    -------
    CellNetwork

    Raises
    ------
    ValueError
        On a non-manifold or inconsistently oriented mesh, degenerate faces,
        directions of the wrong shape or not tangent, or an H that is not
        positive or larger than the shell (no interior cell possible).
    RuntimeError
        If the streamline graph does not decompose the surface into disks
        (a kernel failure; a different H usually avoids it).
    """
    def report(done: int, message: str) -> None:
        if progress is not None:
            progress(done, 5, message)

    surface = _surface(vertices, faces, directions)
    spacing = float(spacing)
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing: H = {spacing!r} mm, must be a positive finite length")
    size = _shell_size(surface)
    if spacing > size:
        raise ValueError(
            f"spacing: H = {spacing:g} mm is larger than the shell (size {size:.3g} mm: twice the largest "
            "distance to its boundary): no interior cell is possible; choose H below that"
        )
    singularities = _singularities(surface, spacing, settings.singular * spacing)
    report(0, "tracing streamlines")
    lines = _trace_streamlines(_Tracer(surface, spacing, settings, singularities))
    report(1, f"intersecting {len(lines)} streamlines")
    graph = _network_graph(lines, surface, spacing, settings)
    kept = _clean_edges(graph)
    report(2, "extracting cells")
    cells = _Cells(graph, kept, _graph_faces(graph, kept, surface), surface)
    cells.collapse_short_edges(settings.merge * spacing)
    cells.add_hubs(surface, singularities.vertices, settings)
    report(3, "splitting cells into triangles")
    network = _assemble(cells, surface, spacing, settings)
    _check_decomposition(network, surface)
    report(5, f"{len(network.cell_offsets) - 1} cells, {len(network.streams)} streams")
    return network


def _assemble(cells: _Cells, surface: _Surface, spacing: float, settings: NetworkSettings) -> CellNetwork:
    """Compact the cells, split them into triangles, find edges and streams."""
    loops = cells.live_loops()
    used = np.unique(np.concatenate([np.array(loop) for loop in loops])) if loops else np.empty(0, dtype=np.int64)
    renumber = np.full(len(cells.position), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    vertices, source_face, normals = cells.position[used], cells.face[used], cells.normal[used]
    triangles, triangle_cell, diagonals = [], [], set()
    for cell_index, loop in enumerate(loops):
        corners = renumber[np.array(loop)]
        for triangle in _triangulate_cell(vertices[corners], _newell(vertices[corners])
                                          / max(np.linalg.norm(_newell(vertices[corners])), 1e-300)):
            triangles.append(corners[list(triangle)])
            triangle_cell.append(cell_index)
            for a, b in ((triangle[0], triangle[1]), (triangle[1], triangle[2]), (triangle[2], triangle[0])):
                if (b - a) % len(loop) not in (1, len(loop) - 1):
                    diagonals.add((min(corners[a], corners[b]), max(corners[a], corners[b])))
    triangles = np.array(triangles, dtype=np.int64).reshape(-1, 3)
    sides = np.stack([triangles, np.roll(triangles, -1, axis=1)], axis=2).reshape(-1, 2)
    edges, side_edge, side_count = np.unique(np.sort(sides, axis=1), axis=0, return_inverse=True, return_counts=True)
    side_edge = side_edge.reshape(-1)
    is_diagonal = np.array([(int(a), int(b)) in diagonals for a, b in edges], dtype=bool)
    is_boundary = side_count == 1
    labels = np.array([cells.label.get((min(used[a], used[b]), max(used[a], used[b])), -1 - len(cells.label))
                       for a, b in edges], dtype=np.int64)
    streams, stream_vertices, closed = _streams(vertices, normals, edges, ~is_diagonal, labels, settings)
    offsets = np.concatenate([[0], np.cumsum([len(loop) for loop in loops])]).astype(np.int64)
    streams = [_frozen(stream) for stream in streams]
    stream_vertices = [_frozen(stream) for stream in stream_vertices]
    cell_vertices = renumber[np.concatenate([np.array(loop) for loop in loops])] if loops else np.empty(0, dtype=np.int64)
    return CellNetwork(
        vertices=_frozen(vertices), source_face=_frozen(source_face), vertex_normals=_frozen(normals),
        triangles=_frozen(triangles), triangle_cell=_frozen(np.array(triangle_cell, dtype=np.int64)),
        cell_offsets=_frozen(offsets), cell_vertices=_frozen(cell_vertices), edges=_frozen(edges.astype(np.int64)),
        is_diagonal=_frozen(is_diagonal), is_boundary=_frozen(is_boundary),
        triangle_edges=_frozen(side_edge.reshape(-1, 3).astype(np.int64)), streams=streams,
        stream_vertices=stream_vertices, stream_closed=_frozen(closed), spacing=spacing,
    )


def _frozen(array: np.ndarray) -> np.ndarray:
    """A read-only copy (the network is immutable)."""
    value = np.array(array)
    value.setflags(write=False)
    return value


def _check_decomposition(network: CellNetwork, surface: _Surface) -> None:
    """RuntimeError unless the triangles form an edge-manifold surface of the input's Euler characteristic."""
    side_count = np.bincount(network.triangle_edges.reshape(-1), minlength=len(network.edges))
    euler = len(network.vertices) - len(network.edges) + len(network.triangles)
    if side_count.max(initial=0) > 2 or euler != surface.euler or not len(network.triangles):
        raise RuntimeError(
            f"cell network: the streamlines did not decompose the surface into cells (Euler characteristic "
            f"{euler}, surface {surface.euler}; an edge in {int(side_count.max(initial=0))} triangles); "
            f"try a slightly different spacing H = {network.spacing:g} mm"
        )
