"""The arrangement of the regions' boundaries, folded onto the half cube, and its crossings (seed 002 §4.2.1).

One region per pair is kept (the arrangement is centrally symmetric) and its
arcs are folded onto the faces x = 1, y = 1, z = 1 of the circumscribing cube:
split where they cross from one cube face to another, pieces on a negative
face replaced by their antipodes (great circles stay straight lines there).
A uniform grid over each cube face buckets the pieces; every pair of pieces
sharing a cell is crossed exactly as great circles (n1 x n2) and kept if the
point lies on both within :attr:`ExactTolerances.angle`. Compiled with numba
where it loops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from kernel.casting.analysis.exact.sphere import (
    EXACT_TOLERANCES,
    FACE_PLANES,
    ExactTolerances,
    deduplicate,
    dot3,
    face_coordinates,
    grid_cell,
    unit_rows,
)
from kernel.core.tbb_order import prefer_bundled_tbb

prefer_bundled_tbb()  # lagrange's TBB before this module's parallel loops first run: see kernel.core.tbb_order


MAX_PAIR_TESTS = 2_000_000_000
"""Arc pairs sharing a grid cell that the crossing sweep may test: about 4 minutes on 2
cores (65 ns a test and pass, two passes). Beyond it the sweep refuses rather than hang."""

MAX_CROSSINGS = 100_000_000
"""Crossing points (before deduplication) the sweep may store: 2.4 GB of float64."""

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
        side_start, side_end = dot3(planes[plane], start), dot3(planes[plane], end)
        if (side_start > 1e-15 and side_end < -1e-15) or (side_start < -1e-15 and side_end > 1e-15):
            cut = abs(side_end) * start + abs(side_start) * end
            cuts[size] = cut / np.sqrt(dot3(cut, cut))
            keys[size] = dot3(cuts[size], start)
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
def _fold_all_arcs(starts, ends, normals, planes):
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

@njit(cache=True)
def _cover(u0, v0, u1, v1, cells, pad, face, out, offset, write):
    """Grid cells (ids) within ``pad`` of the segment (u0, v0)-(u1, v1) on one face,
    column by column; returns their count, writes them from ``offset`` if ``write``."""
    if u0 > u1:
        u0, v0, u1, v1 = u1, v1, u0, v0
    width = 2.0 / cells
    count = 0
    for column in range(grid_cell(u0 - pad, cells), grid_cell(u1 + pad, cells) + 1):
        low_u = max(u0, -1.0 + column * width - pad)
        high_u = min(u1, -1.0 + (column + 1) * width + pad)
        if u1 - u0 > 1e-300:
            v_low = v0 + (v1 - v0) * (low_u - u0) / (u1 - u0)
            v_high = v0 + (v1 - v0) * (high_u - u0) / (u1 - u0)
        else:
            v_low, v_high = v0, v1
        for row in range(grid_cell(min(v_low, v_high) - pad, cells), grid_cell(max(v_low, v_high) + pad, cells) + 1):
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
        u0, v0 = face_coordinates(starts[index], faces[index])
        u1, v1 = face_coordinates(ends[index], faces[index])
        per_piece[index] = _cover(u0, v0, u1, v1, cells, pad, faces[index], dummy, 0, False)
    registered = np.empty(per_piece.sum(), dtype=np.int64)
    owner = np.empty(per_piece.sum(), dtype=np.int64)
    offset = 0
    for index in range(faces.shape[0]):
        u0, v0 = face_coordinates(starts[index], faces[index])
        u1, v1 = face_coordinates(ends[index], faces[index])
        _cover(u0, v0, u1, v1, cells, pad, faces[index], registered, offset, True)
        owner[offset : offset + per_piece[index]] = index
        offset += per_piece[index]
    return _csr(registered, owner, 3 * cells * cells)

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
class Pieces:
    """Arc pieces folded onto the half cube (q of them)."""

    faces: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    normals: np.ndarray
    start_flags: np.ndarray
    end_flags: np.ndarray

    def subset(self, keep: np.ndarray) -> Pieces:
        return Pieces(*(values[keep] for values in self._fields()))

    def _fields(self) -> tuple:
        return (self.faces, self.starts, self.ends, self.normals, self.start_flags, self.end_flags)

    @staticmethod
    def concatenate(parts: list[Pieces]) -> Pieces:
        if not parts:
            return Pieces.empty()
        return Pieces(*(np.concatenate(fields) for fields in zip(*(part._fields() for part in parts))))

    @staticmethod
    def empty() -> Pieces:
        vectors = np.zeros((0, 3))
        return Pieces(np.zeros(0, dtype=np.int64), vectors, vectors, vectors, np.zeros(0, dtype=bool), np.zeros(0, dtype=bool))

    def __len__(self) -> int:
        return len(self.faces)


def fold_arcs(starts: np.ndarray, ends: np.ndarray, tolerances: ExactTolerances) -> Pieces:
    """Arcs (a, 3) -> pieces; arcs shorter than the co-circular threshold are dropped
    (their ends, hull vertices, are candidates anyway)."""
    normals = np.cross(starts, ends)
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > tolerances.parallel
    if not keep.any():
        return Pieces.empty()
    return Pieces(*_fold_all_arcs(starts[keep], ends[keep], normals[keep] / lengths[keep, None], FACE_PLANES))


def piece_crossings(pieces: Pieces, tolerances: ExactTolerances, skip_ends: bool) -> tuple[np.ndarray, dict]:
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
    starts = unit_rows(starts)
    ends = unit_rows(ends)
    if starts.shape != ends.shape:
        raise ValueError(f"starts {starts.shape} and ends {ends.shape}: must have the same shape")
    points, _ = piece_crossings(fold_arcs(starts, ends, tolerances), tolerances, skip_ends=False)
    return deduplicate(points, tolerances.merge)
