"""Fill the holes of a scanned surface: triangulate, refine, fair (Liepa 2003).

P. Liepa, "Filling holes in meshes" (SGP 2003). Each boundary loop is
triangulated by the minimum-area triangulation of its polygon (dynamic
programming over the loop, Barequet and Sharir 1995), never reusing an edge
the surface already has; refined by splitting triangles at their centroids
until they are as fine as the edges around the hole (Liepa's density
factor), with Delaunay edge flips between the splits; and faired: the new
vertices minimize a discrete thin-plate energy (squared cotangent
Laplacian), whose minimizer solves the bi-Laplacian equation and meets the
surrounding surface tangentially: one sparse linear solve (scipy).
trimesh fills only one-triangle and quad holes and manifold3d none; the
maintained fillers (PyMeshFix, PyMeshLab) are GPL, hence this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, diags
from scipy.sparse.linalg import spsolve

from kernel.mesh.primitives import boundary_loops

DENSITY = math.sqrt(2.0)
"""Liepa's density factor: a patch triangle is split while this times the distance
from its centroid to each corner exceeds the corners' local edge length."""

ALWAYS_FILLED_EDGES = 4
"""Holes of at most this many edges (a missing triangle or quad) are filled whatever
their length: their corners alone determine the fill (trimesh's ``fill_holes`` too)."""

MAXIMUM_LOOP_EDGES = 600
"""Largest hole (boundary edges) triangulated: the minimum-area triangulation costs
edges^3 / 6 triangle areas (measured: 1.2 s at 300 edges, 10 s at 600)."""

COTANGENT_RANGE = (1e-2, 1e2)
"""Clamp of the fairing's cotangent weights: positive (an obtuse angle's negative
cotangent would make the energy indefinite) and bounded (a needle's huge one would
make the solve ill-conditioned); angles between 0.6 and 89.4 degrees keep theirs."""

MAXIMUM_FLIP_ROUNDS = 50
"""Rounds of Delaunay flips after each split pass; on a patch they settle in a few."""


@dataclass(frozen=True)
class Hole:
    """A boundary loop of a surface.

    Attributes
    ----------
    vertices : (k,) int64
        The loop's vertices in the order of its faces' boundary half-edges.
    length : float, mm
        The loop's length.
    """

    vertices: np.ndarray
    length: float


@dataclass(frozen=True)
class Patch:
    """The faces and new vertices that close one hole.

    Attributes
    ----------
    hole : Hole
    faces : (p, 3) int64
        Indices into the surface's vertices followed by ``new_vertices``.
    new_vertices : (q, 3) float64, mm
        Interior vertices, before fairing.
    """

    hole: Hole
    faces: np.ndarray
    new_vertices: np.ndarray


def holes(vertices: np.ndarray, faces: np.ndarray) -> list[Hole]:
    """The holes of a surface: its closed boundary loops (:func:`kernel.mesh.primitives.boundary_loops`)
    with their lengths.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    """
    loops = []
    for indices in boundary_loops(faces):
        length = float(np.linalg.norm(vertices[indices] - vertices[np.roll(indices, -1)], axis=1).sum())
        loops.append(Hole(indices, length))
    return loops


def _triangle_areas(first: np.ndarray, second: np.ndarray, third: np.ndarray) -> np.ndarray:
    return 0.5 * np.linalg.norm(np.cross(second - first, third - first), axis=-1)


def minimum_area_triangulation(points: np.ndarray, blocked: np.ndarray) -> np.ndarray | None:
    """The triangulation of a closed polygon of least total area, or None if every one is blocked.

    Parameters
    ----------
    points : (k, 3) float, mm
        The polygon's corners in order (the edge k-1 -> 0 closes it).
    blocked : (k, k) bool
        Pairs of corners that must not be joined by a new edge.

    Returns
    -------
    (k - 2, 3) int64
        Corner indices, each triangle in the polygon's order (i < m < j).
    """
    count = len(points)
    cost = np.full((count, count), np.inf)
    cost[np.arange(count - 1), np.arange(1, count)] = 0.0
    choice = np.zeros((count, count), dtype=np.int64)
    for span in range(2, count):
        first = np.arange(count - span)
        last = first + span
        middle = first[:, None] + np.arange(1, span)[None, :]
        total = cost[first[:, None], middle] + cost[middle, last[:, None]]
        total = total + _triangle_areas(points[first][:, None], points[middle], points[last][:, None])
        closing = (first == 0) & (last == count - 1)  # the polygon's own edge, not a new one
        forbidden = blocked[first[:, None], middle] | blocked[middle, last[:, None]]
        forbidden |= (blocked[first, last] & ~closing)[:, None]
        total[forbidden] = np.inf
        best = np.argmin(total, axis=1)
        rows = np.arange(len(first))
        cost[first, last] = total[rows, best]
        choice[first, last] = middle[rows, best]
    if not np.isfinite(cost[0, count - 1]):
        return None
    triangles, pending = [], [(0, count - 1)]
    while pending:
        first, last = pending.pop()
        if last - first < 2:
            continue
        middle = int(choice[first, last])
        triangles.append((first, middle, last))
        pending.extend([(first, middle), (middle, last)])
    return np.asarray(triangles, dtype=np.int64)


def _opposite_angle(apex: np.ndarray, first: np.ndarray, second: np.ndarray) -> float:
    along, across = first - apex, second - apex
    cosine = along @ across / max(float(np.linalg.norm(along) * np.linalg.norm(across)), 1e-300)
    return math.acos(min(1.0, max(-1.0, cosine)))


class _Refinement:
    """A patch being refined: faces as vertex triples, the faces of each edge, positions and local edge lengths."""

    def __init__(self, positions: list, scales: list, faces: list, fixed_edges: set):
        self.positions, self.scales, self.fixed_edges = positions, scales, fixed_edges
        self.faces: dict[int, tuple[int, int, int]] = {}
        self.edge_faces: dict[tuple[int, int], set[int]] = {}
        self._next = 0
        for face in faces:
            self.add(tuple(int(corner) for corner in face))

    def add(self, face: tuple[int, int, int]) -> None:
        self.faces[self._next] = face
        for edge in _edges(face):
            self.edge_faces.setdefault(edge, set()).add(self._next)
        self._next += 1

    def remove(self, index: int) -> None:
        for edge in _edges(self.faces.pop(index)):
            self.edge_faces[edge].discard(index)
            if not self.edge_faces[edge]:
                del self.edge_faces[edge]

    def split_large(self) -> int:
        """Split at its centroid every triangle coarser than its corners' scale; the count split."""
        split = 0
        for index, face in list(self.faces.items()):
            corners = np.array([self.positions[corner] for corner in face])
            centroid = corners.mean(axis=0)
            scale = sum(self.scales[corner] for corner in face) / 3.0
            reach = DENSITY * np.linalg.norm(corners - centroid, axis=1)
            if all(reach[k] > scale and reach[k] > self.scales[face[k]] for k in range(3)):
                centre = len(self.positions)
                self.positions.append(centroid)
                self.scales.append(scale)
                self.remove(index)
                first, second, third = face
                for new in ((first, second, centre), (second, third, centre), (third, first, centre)):
                    self.add(new)
                split += 1
        return split

    def relax(self) -> None:
        """Flip interior edges whose opposite angles sum to more than pi, until none does."""
        for _ in range(MAXIMUM_FLIP_ROUNDS):
            flipped = 0
            for edge in list(self.edge_faces):
                flipped += self._flip_if_not_delaunay(edge)
            if not flipped:
                return

    def _flip_if_not_delaunay(self, edge: tuple[int, int]) -> int:
        owners = self.edge_faces.get(edge)
        if owners is None or len(owners) != 2 or edge in self.fixed_edges:
            return 0
        one, other = owners
        apex = _apex(self.faces[one], edge)
        far = _apex(self.faces[other], edge)
        if apex == far or _key(apex, far) in self.edge_faces or _key(apex, far) in self.fixed_edges:
            return 0
        start, end = edge
        points = [np.asarray(self.positions[vertex]) for vertex in (start, end, apex, far)]
        if _opposite_angle(points[2], points[0], points[1]) + _opposite_angle(points[3], points[0], points[1]) <= math.pi + 1e-9:
            return 0
        first_face = self.faces[one]
        # keep the winding: (start, end, apex) in first_face's order becomes (start, far, apex) and (far, end, apex)
        ordered = _rotated_to(first_face, apex)  # (apex, a, b) with a -> b the shared edge in this face's direction
        self.remove(one)
        self.remove(other)
        self.add((apex, ordered[1], far))
        self.add((apex, far, ordered[2]))
        return 1


def _key(first: int, second: int) -> tuple[int, int]:
    return (first, second) if first < second else (second, first)


def _edges(face) -> list[tuple[int, int]]:
    return [_key(face[0], face[1]), _key(face[1], face[2]), _key(face[2], face[0])]


def _apex(face, edge) -> int:
    return next(corner for corner in face if corner not in edge)


def _rotated_to(face, corner) -> tuple[int, int, int]:
    position = face.index(corner)
    return face[position], face[(position + 1) % 3], face[(position + 2) % 3]


def _mean_edge_lengths(vertices: np.ndarray, faces: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """Average length (k,) of the surface edges at each loop vertex, mm."""
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
    lengths = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    total = np.bincount(edges.ravel(), np.repeat(lengths, 2), minlength=len(vertices))
    count = np.bincount(edges.ravel(), minlength=len(vertices))
    return total[loop] / np.maximum(count[loop], 1)


def patch_for(vertices: np.ndarray, faces: np.ndarray, hole: Hole) -> Patch | None:
    """Triangulate and refine one hole (not yet faired); None when no triangulation avoids the surface's edges.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        The surface, consistently wound; the patch is wound to match it.
    hole : Hole
        One of :func:`holes`.
    """
    loop = hole.vertices[::-1]  # the patch runs each boundary half-edge the other way
    count = len(loop)
    position = {int(vertex): index for index, vertex in enumerate(loop)}
    blocked = loop[:, None] == loop[None, :]  # a vertex twice in the loop can't be joined to itself
    existing = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    for start, end in existing[np.isin(existing[:, 0], loop) & np.isin(existing[:, 1], loop)].tolist():
        blocked[position[start], position[end]] = blocked[position[end], position[start]] = True
    rim = np.arange(count)
    blocked[rim, (rim + 1) % count] = blocked[(rim + 1) % count, rim] = False  # the loop's own edges
    triangles = minimum_area_triangulation(vertices[loop], blocked)
    if triangles is None:
        return None
    scales = _mean_edge_lengths(vertices, faces, loop).tolist()
    fixed = {_key(int(first), int(second)) for first, second in zip(*np.nonzero(np.triu(blocked, 1)))}
    patch = _Refinement(list(vertices[loop]), scales, triangles.tolist(), fixed)
    patch.relax()
    while patch.split_large():
        patch.relax()
    local = np.array(list(patch.faces.values()), dtype=np.int64)
    global_index = np.concatenate([loop, len(vertices) + np.arange(len(patch.positions) - count)])
    new_vertices = np.array(patch.positions[count:], dtype=np.float64).reshape(-1, 3)
    return Patch(hole, global_index[local], new_vertices)


def cotangent_laplacian(vertices: np.ndarray, faces: np.ndarray):
    """The symmetric cotangent Laplacian ``W - diag(W 1)`` (n, n), with the weights clamped to
    ``COTANGENT_RANGE`` (scipy CSR); ``W`` sums half the cotangents opposite each edge."""
    rows, columns, weights = [], [], []
    for corner in range(3):
        apex, first, second = faces[:, corner], faces[:, (corner + 1) % 3], faces[:, (corner + 2) % 3]
        along, across = vertices[first] - vertices[apex], vertices[second] - vertices[apex]
        sine = np.linalg.norm(np.cross(along, across), axis=1)
        cotangent = np.einsum("ij,ij->i", along, across) / np.maximum(sine, 1e-300)
        half = 0.5 * np.clip(cotangent, *COTANGENT_RANGE)
        rows += [first, second]
        columns += [second, first]
        weights += [half, half]
    count = len(vertices)
    weight = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(columns))), shape=(count, count))
    weight = weight.tocsr()
    return weight - diags(np.asarray(weight.sum(axis=1)).ravel())


def faired(vertices: np.ndarray, faces: np.ndarray, free: np.ndarray) -> np.ndarray:
    """The vertices with ``free`` ones placed to minimize the discrete thin-plate energy.

    The energy is ``sum_i |(L x)_i|^2 / d_i`` over all vertices, ``L`` the
    cotangent Laplacian (:func:`cotangent_laplacian`, weights from the given
    positions) and ``d_i`` its diagonal; the other vertices are fixed. Its
    minimizer solves the bi-Laplacian equation at the free vertices: one
    sparse symmetric positive definite solve.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        The closed surface, patches included.
    free : (q,) int
        The vertices to move (the patches' interiors).

    Returns
    -------
    (n, 3) float64
    """
    if not len(free):
        return vertices
    laplacian = cotangent_laplacian(vertices, faces)
    degree = -laplacian.diagonal()
    energy = (laplacian @ diags(1.0 / np.where(degree > 0, degree, 1.0)) @ laplacian).tocsr()
    is_free = np.zeros(len(vertices), dtype=bool)
    is_free[free] = True
    block = energy[free]
    right = -(block[:, np.flatnonzero(~is_free)] @ vertices[~is_free])
    result = vertices.copy()
    result[free] = np.asarray(spsolve(block[:, free].tocsc(), right)).reshape(-1, 3)
    return result


@dataclass(frozen=True)
class FilledSurface:
    """A surface with its short holes closed.

    Attributes
    ----------
    vertices : (n + q, 3) float64, mm
        The surface's vertices, then the patches' faired interior vertices.
    faces : (m + p, 3) int64
        The surface's faces, then the patches'.
    patches : list of Patch
        The holes filled (``faces`` as in the input's numbering plus the patch's own new vertices).
    too_long : list of Hole
        Holes left open: boundary longer than the limit.
    untriangulable : list of Hole
        Holes left open: more than ``MAXIMUM_LOOP_EDGES`` edges, or every triangulation
        would repeat an edge the surface has.
    """

    vertices: np.ndarray
    faces: np.ndarray
    patches: list
    too_long: list
    untriangulable: list

    @property
    def new_faces(self) -> np.ndarray:
        """Indices (p,) of the patch faces in ``faces``."""
        return np.arange(len(self.faces) - sum(len(patch.faces) for patch in self.patches), len(self.faces))


def fill_holes(vertices: np.ndarray, faces: np.ndarray, max_length: float) -> FilledSurface:
    """Close every hole whose boundary is at most ``max_length`` with a refined, faired patch.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        A consistently wound surface.
    max_length : float, mm
        Longest boundary loop filled (besides those of up to ``ALWAYS_FILLED_EDGES`` edges).
    """
    vertices, faces = np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    found = holes(vertices, faces)
    short = [hole.length <= max_length or len(hole.vertices) <= ALWAYS_FILLED_EDGES for hole in found]
    too_long = [hole for hole, fills in zip(found, short) if not fills]
    patches, untriangulable = [], []
    for hole, fills in zip(found, short):
        if not fills:
            continue
        patch = patch_for(vertices, faces, hole) if len(hole.vertices) <= MAXIMUM_LOOP_EDGES else None
        (untriangulable if patch is None else patches).append(hole if patch is None else patch)
    new_vertices, new_faces, offset = [vertices], [faces], 0
    for patch in patches:
        shifted = patch.faces.copy()
        shifted[shifted >= len(vertices)] += offset
        new_vertices.append(patch.new_vertices)
        new_faces.append(shifted)
        offset += len(patch.new_vertices)
    all_vertices, all_faces = np.concatenate(new_vertices), np.concatenate(new_faces)
    free = np.arange(len(vertices), len(all_vertices))
    return FilledSurface(faired(all_vertices, all_faces, free), all_faces, patches, too_long, untriangulable)


