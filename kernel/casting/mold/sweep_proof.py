"""The volume a solid sweeps along a segment, and what it shares with another.

A closed mesh A moved by t d, t in [0, L], sweeps S = A + [0, L d] (a
Minkowski sum). A point x of S outside A is a + t d with a in A; walking back
from x along -d one first meets A where the line along d leaves A, on a
*front* face (outward normal n, n . d > 0), so x = p + s d, s in (0, L].
Hence S is A and the prisms T + [0, L d] of the front faces T; the end pose
and the back faces add nothing. The front faces go in *layers* that don't
overlap seen along d (patches, split by height where they fold over), so a
layer's prisms are one embedded closed mesh (its faces, their translate and
walls along its boundary) and manifold3d unions the layers. Faces with a
prism below :data:`PRISM_VOLUME_FLOOR` (faces along d) are counted, not
swept, so the interference found is an upper bound on every pose's.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from kernel.core.parameters import unit_vector
from kernel.mesh.manifold import checked, to_arrays, union

PRISM_VOLUME_FLOOR = 1e-10
"""mm^3: a front face whose prism (area * (n . d) * L) is smaller is not swept
but its prism's volume is added to the interference (if it may reach the
fixed solid): faces along the direction (a cavity's walls along d) carry
n . d of rounding noise, ~1e-16, and as prisms they would be degenerate."""

PROJECTION_OVERLAP = 1e-9
"""mm^2 per mm^2 of projected area: a patch's faces, seen along d, may overlap
by this share (Clipper2's rounding of the projected outlines) and still count
as one-to-one; a real fold overlaps by far more (0.3 mm^2 in 30 on Spot)."""

RETREAT = 1e-5
"""mm: the prisms start this far behind the moving faces, inside the moving
solid, so that their bottoms don't lie on the fixed solid's faces they touch
(coincident faces made the booleans 2x slower). The prisms only grow: a
moving wall thinner than this could count as interference, never hide it."""

REACH_CELLS = 128
"""Cells across the grid of :func:`reaching` (a prism is kept when a fixed
face turned against the path shares a cell with it): on Spot (90 mm, 1 mm
faces) 128 keeps 35 of half 1's 2,237 front faces off half 2 in 30 ms; 256
kept 30 in 75 ms (more faces span more cells than one pass fills)."""

SMALL_SPAN = 2
"""Cells of a face's bounding box beyond its first, per axis, filled in one
vectorized pass by :func:`reaching`; larger faces are filled one by one."""


@dataclass(frozen=True)
class SweptInterference:
    """What a solid moving along a segment shares with a fixed one.

    Attributes
    ----------
    travel : float, mm
        Length of the segment (where the bounding boxes part).
    swept : float, mm^3
        Volume shared by the fixed solid and the front prisms (everything
        swept beyond the start pose).
    unswept : float, mm^3
        Volume of the prisms below :data:`PRISM_VOLUME_FLOOR` that may reach
        the fixed solid, not swept.
    """

    travel: float
    swept: float
    unswept: float

    @property
    def total(self) -> float:
        """mm^3: an upper bound on what any pose of the path shares beyond the
        start pose's share (swept + unswept)."""
        return self.swept + self.unswept


def removal_travel(moving: manifold3d.Manifold, fixed: manifold3d.Manifold, direction) -> float:
    """mm: the travel along ``direction`` (unit (3,)) after which ``moving``'s
    bounding box is beyond ``fixed``'s on some axis, and stays so (0 when
    they are apart already)."""
    low_m, high_m = np.split(np.array(moving.bounding_box()), 2)
    low_f, high_f = np.split(np.array(fixed.bounding_box()), 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        ahead = np.where(direction > 0, (high_f - low_m) / direction, np.where(direction < 0, (low_f - high_m) / direction, np.inf))
    return float(max(ahead.min(), 0.0))


def _projection(direction: np.ndarray) -> np.ndarray:
    """(3, 2): columns u, w with (u, w, direction) orthonormal and right-handed."""
    axis = np.eye(3)[np.argmin(np.abs(direction))]
    u = np.cross(direction, axis)
    u /= np.linalg.norm(u)
    return np.column_stack([u, np.cross(direction, u)])


def front_faces(vertices: np.ndarray, faces: np.ndarray, direction: np.ndarray, travel: float) -> tuple[np.ndarray, np.ndarray]:
    """The front faces along ``direction`` and their prisms' volumes: (k,) face
    indices and (k,) mm^3 (area * (n . d) * ``travel``), those over
    :data:`PRISM_VOLUME_FLOOR` and those under it.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward
    direction : (3,) unit float
    travel : float, mm
    """
    corners = vertices[faces]
    prisms = 0.5 * np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]) @ direction * travel
    front = np.flatnonzero(prisms > 0)
    return front, prisms[front]


def _outline(triangles: np.ndarray) -> manifold3d.CrossSection:
    """The union of (k, 3, 2) counter-clockwise triangles."""
    return manifold3d.CrossSection(list(triangles))


def _one_to_one(triangles: np.ndarray, outline: manifold3d.CrossSection) -> bool:
    """True when (k, 3, 2) counter-clockwise triangles don't overlap (up to
    :data:`PROJECTION_OVERLAP`): their areas add up to their union's."""
    edges = triangles[:, 1:] - triangles[:, :1]
    total = 0.5 * float(np.sum(edges[:, 0, 0] * edges[:, 1, 1] - edges[:, 0, 1] * edges[:, 1, 0]))
    return total - outline.area() <= PROJECTION_OVERLAP * total


def _split(flat: np.ndarray, heights: np.ndarray, chosen: np.ndarray) -> list[np.ndarray]:
    """``chosen`` face indices split in two by height until each part projects one to one."""
    if len(chosen) == 1 or _one_to_one(flat[chosen], _outline(flat[chosen])):
        return [chosen]
    order = chosen[np.argsort(heights[chosen], kind="stable")]
    half = len(order) // 2
    return _split(flat, heights, order[:half]) + _split(flat, heights, order[half:])


def _patches(faces: np.ndarray) -> list[np.ndarray]:
    """Indices of ``faces`` (k, 3) by patch: faces joined across shared edges."""
    edges = np.sort(np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    _, edge = np.unique(edges, axis=0, return_inverse=True)
    edge = edge.ravel()
    order = np.argsort(edge, kind="stable")
    shared = np.flatnonzero(edge[order][1:] == edge[order][:-1])
    first, second = order[shared] // 3, order[shared + 1] // 3
    graph = coo_matrix((np.ones(len(first)), (first, second)), shape=(len(faces), len(faces)))
    _, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")
    return np.split(order, np.flatnonzero(np.diff(labels[order])) + 1)


def layers(faces: np.ndarray, flat: np.ndarray, heights: np.ndarray) -> list[np.ndarray]:
    """Indices of front ``faces`` (k, 3) in layers that don't overlap seen along
    the path. Pieces: the patches (faces joined across edges; their boundaries
    are where the surface turns away from the path), each split by ``heights``
    (k,) until its projected triangles ``flat`` (k, 3, 2) don't overlap. Each
    piece goes to the first layer none of whose pieces' bounding boxes meet
    its own (largest first)."""
    pieces = sorted((part for patch in _patches(faces) for part in _split(flat, heights, patch)), key=len, reverse=True)
    boxes = [np.concatenate([flat[piece].min(axis=(0, 1)), flat[piece].max(axis=(0, 1))]) for piece in pieces]
    members: list[list[np.ndarray]] = []
    covered: list[np.ndarray] = []
    for piece, box in zip(pieces, boxes):
        for index, others in enumerate(covered):
            if not np.any(np.all((others[:, :2] <= box[2:]) & (others[:, 2:] >= box[:2]), axis=1)):
                members[index].append(piece)
                covered[index] = np.vstack([others, box])
                break
        else:
            members.append([piece])
            covered.append(box[None])
    return [np.concatenate(group) for group in members]


def _corner_vertices(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each vertex of ``faces`` (k, 3) split into one per fan of faces joined
    across shared edges, so that a vertex where two fans pinch gives a
    manifold sweep. Returns the faces (k, 3) in new vertex ids, the old vertex
    of each new id, and (3k,) bool: the half-edges (corner to next corner)
    on the boundary, with no twin."""
    count = len(faces)
    starts = faces.ravel()
    ends = np.roll(faces, -1, axis=1).ravel()
    corner = np.arange(3 * count)
    next_corner = (corner // 3) * 3 + (corner + 1) % 3
    size = int(faces.max()) + 1
    forward = starts * size + ends
    order = np.argsort(forward)
    position = np.searchsorted(forward[order], ends * size + starts)
    position = np.minimum(position, len(order) - 1)
    twin = order[position]
    paired = forward[twin] == ends * size + starts
    # Across the edge a->b of corner c, its twin b->a: c's a is the twin's end, c's b the twin's start.
    rows = np.concatenate([corner[paired], next_corner[paired]])
    columns = np.concatenate([next_corner[twin[paired]], twin[paired]])
    graph = coo_matrix((np.ones(len(rows)), (rows, columns)), shape=(3 * count, 3 * count))
    _, labels = connected_components(graph, directed=False)
    old = np.zeros(labels.max() + 1, dtype=np.int64)
    old[labels] = starts
    return labels.reshape(-1, 3), old, ~paired


def layer_sweep(vertices: np.ndarray, faces: np.ndarray, offset: np.ndarray) -> manifold3d.Manifold:
    """The union of the prisms of ``faces`` (k, 3) along ``offset`` (3,) mm, as
    one closed mesh: the faces reversed, their translate, and a wall along
    each boundary edge. The faces must face ``offset`` and not overlap seen
    along it (:func:`layers`)."""
    new, old, boundary = _corner_vertices(faces)
    points = vertices[old]
    top = len(points)
    starts, ends = new.ravel()[boundary], np.roll(new, -1, axis=1).ravel()[boundary]
    triangles = np.concatenate([
        new[:, ::-1], new + top,
        np.column_stack([starts, ends, ends + top]), np.column_stack([starts, ends + top, starts + top]),
    ])
    mesh = manifold3d.Mesh64(vert_properties=np.ascontiguousarray(np.concatenate([points, points + offset])),
                             tri_verts=np.ascontiguousarray(triangles, dtype=np.uint64))
    return checked(manifold3d.Manifold(mesh), f"the sweep of {len(faces)} front faces")


def _along_z(direction: np.ndarray) -> np.ndarray:
    """(3, 4) rotation (manifold3d's transform) taking ``direction`` to +z: the
    prisms' long walls then stand upright and their bounding boxes stay thin
    (a sweep along an oblique direction made the booleans 4x slower)."""
    return np.column_stack([np.vstack([_projection(direction).T, direction]), np.zeros(3)])


def _prisms(vertices: np.ndarray, faces: np.ndarray, direction: np.ndarray, travel: float, retreat: float = 0.0) -> manifold3d.Manifold:
    """The union of the prisms of ``faces`` (k, 3), front faces along ``direction``
    (unit (3,)), from ``retreat`` mm behind them to ``travel`` mm ahead."""
    if travel <= 0 or not len(faces):
        return manifold3d.Manifold()
    corners = vertices[faces]
    groups = layers(faces, corners @ _projection(direction), corners.mean(axis=1) @ direction)
    start = vertices - retreat * direction
    return union([layer_sweep(start, faces[group], (travel + retreat) * direction) for group in groups])


def swept_solid(moving: manifold3d.Manifold, direction, travel: float) -> manifold3d.Manifold:
    """The volume ``moving`` sweeps along ``travel`` mm of ``direction``:
    ``moving`` and its front prisms (those below the floor left out)."""
    direction = unit_vector(direction, "direction")
    vertices, faces = to_arrays(moving)
    front, prisms = front_faces(vertices, faces, direction, travel)
    chosen = front[prisms > PRISM_VOLUME_FLOOR]
    return union([moving, _prisms(vertices, faces[chosen], direction, travel)])


def _ceiling(corners: np.ndarray, low: np.ndarray, cell: float, shape: tuple) -> np.ndarray:
    """(shape) grid: per cell, the highest z of the (k, 3, 3) triangles whose
    bounding box covers it (-inf where none)."""
    first = np.clip(((corners[:, :, :2].min(axis=1) - low) // cell).astype(np.int64), 0, np.array(shape) - 1)
    last = np.clip(((corners[:, :, :2].max(axis=1) - low) // cell).astype(np.int64), 0, np.array(shape) - 1)
    top = corners[:, :, 2].max(axis=1)
    span = last - first
    small = np.all(span <= SMALL_SPAN, axis=1)
    cells, tops = [], []
    for di in range(SMALL_SPAN + 1):
        for dj in range(SMALL_SPAN + 1):
            covers = small & (span[:, 0] >= di) & (span[:, 1] >= dj)
            cells.append((first[covers, 0] + di) * shape[1] + first[covers, 1] + dj)
            tops.append(top[covers])
    cells, tops = np.concatenate(cells), np.concatenate(tops)
    order = np.lexsort((tops, cells))
    cells, tops = cells[order], tops[order]
    highest = np.ones(len(cells), dtype=bool)  # the last of each cell's run, sorted by top
    highest[:-1] = cells[1:] != cells[:-1]
    grid = np.full(shape, -np.inf)
    grid.flat[cells[highest]] = tops[highest]
    for index in np.flatnonzero(~small):
        block = grid[first[index, 0]:last[index, 0] + 1, first[index, 1]:last[index, 1] + 1]
        np.maximum(block, top[index], out=block)
    return grid


def reaching(corners: np.ndarray, fixed_corners: np.ndarray) -> np.ndarray:
    """(k,) bool: which of the front faces ``corners`` (k, 3, 3), swept up (+z),
    may meet the solid whose faces are ``fixed_corners`` (m, 3, 3).

    A line up through a prism enters the fixed solid, if at all, through a
    face turned down (n_z < 0) above the moving face. So a prism can meet it
    only if such a face's bounding box, seen from above, shares a cell of a
    :data:`REACH_CELLS`-wide grid with the face's and reaches above the
    face's lowest point. Conservative: a face kept may still miss.
    """
    normals = np.cross(fixed_corners[:, 1] - fixed_corners[:, 0], fixed_corners[:, 2] - fixed_corners[:, 0])
    entries = fixed_corners[normals[:, 2] < 0]
    if not len(entries) or not len(corners):
        return np.zeros(len(corners), dtype=bool)
    low = entries[:, :, :2].min(axis=(0, 1))
    cell = max(float(np.ptp(entries[:, :, :2].reshape(-1, 2), axis=0).max()) / REACH_CELLS, 1e-9)
    shape = tuple(int(size) for size in np.ceil((entries[:, :, :2].max(axis=(0, 1)) - low) / cell) + 1)
    grid = _ceiling(entries, low, cell, shape)
    first = np.floor((corners[:, :, :2].min(axis=1) - low) / cell).astype(np.int64)
    last = np.floor((corners[:, :, :2].max(axis=1) - low) / cell).astype(np.int64)
    outside = np.any((last < 0) | (first >= np.array(shape)), axis=1)
    first, last = np.clip(first, 0, np.array(shape) - 1), np.clip(last, 0, np.array(shape) - 1)
    bottom = corners[:, :, 2].min(axis=1)
    span = last - first
    small = np.all(span <= SMALL_SPAN, axis=1)
    highest = np.full(len(corners), -np.inf)
    for di in range(SMALL_SPAN + 1):
        for dj in range(SMALL_SPAN + 1):
            covers = small & (span[:, 0] >= di) & (span[:, 1] >= dj)
            highest[covers] = np.maximum(highest[covers], grid[first[covers, 0] + di, first[covers, 1] + dj])
    for index in np.flatnonzero(~small):
        highest[index] = grid[first[index, 0]:last[index, 0] + 1, first[index, 1]:last[index, 1] + 1].max()
    kept = ~outside & (highest >= bottom)
    return kept


def swept_interference(moving: manifold3d.Manifold, fixed: manifold3d.Manifold, direction) -> SweptInterference:
    """What ``moving`` reaches of ``fixed`` on its way along ``direction``
    until the bounding boxes part (:func:`removal_travel`), beyond what the
    start pose shares: the volume of the front prisms inside ``fixed``.

    The solids are turned so the path runs up (+z); the prisms that can't
    reach ``fixed`` (:func:`reaching`) are left out, the others start :data:`RETREAT` inside ``moving``. The start pose is not measured (a
    mold's halves and casting are disjoint by construction and touch on the
    whole cavity: that boolean alone cost 0.25 s on Spot). Any pose then
    shares at most ``total`` mm^3 more than the start.

    Parameters
    ----------
    moving, fixed : manifold3d.Manifold
        In their start (assembled) positions.
    direction : (3,) float
        Travel direction (normalized here; finite and non-zero).
    """
    turn = _along_z(unit_vector(direction, "direction"))
    moving, fixed = moving.transform(turn), fixed.transform(turn)
    up = np.array([0.0, 0.0, 1.0])
    travel = removal_travel(moving, fixed, up)
    vertices, faces = to_arrays(moving)
    front, volumes = front_faces(vertices, faces, up, travel)
    fixed_vertices, fixed_faces = to_arrays(fixed)
    reaches = reaching(vertices[faces[front]], fixed_vertices[fixed_faces])
    thick = volumes > PRISM_VOLUME_FLOOR
    chosen = front[reaches & thick]
    prisms = _prisms(vertices, faces[chosen], up, travel, RETREAT)
    swept = (prisms ^ fixed).volume() if not prisms.is_empty() else 0.0
    return SweptInterference(travel, swept, float(volumes[reaches & ~thick].sum()))
