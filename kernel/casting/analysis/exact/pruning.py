"""Pruning what is certainly not castable from the exact mode's candidates (the seed 002 §5 proposal).

The part of a pair's region where both facets are up-facets (or both
down-facets) is certainly not castable. Hull vertices, arc pieces and
crossings lying strictly inside the union of these polygons bound no castable
direction and are dropped, so the exact mode's guarantee stands. The polygons
are folded onto the half cube, rasterized into a per-face coverage bitmap
(cells inside one polygon) and filed in a multi-level grid for the cells the
bitmap leaves open. Compiled with numba.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from kernel.casting.analysis.exact.sphere import dot3, face_coordinates, grid_cell
from kernel.core.tbb_order import prefer_bundled_tbb

prefer_bundled_tbb()  # lagrange's TBB before this module's parallel loops first run: see kernel.core.tbb_order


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
        side_current = sign * dot3(normal, current)
        side_following = sign * dot3(normal, following)
        if side_current >= 0.0:
            out[size] = current
            out_flags[size] = flags[index]
            size += 1
        if (side_current >= 0.0) != (side_following >= 0.0):
            crossing = abs(side_following) * current + abs(side_current) * following
            out[size] = crossing / np.sqrt(dot3(crossing, crossing))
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
        out[index, 0], out[index, 1] = face_coordinates(point, axis)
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
def noncastable_polygons(hulls, counts, normals_a, normals_b):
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
            first_u, last_u, first_v, last_v = grid_cell(low_u, cells), grid_cell(high_u, cells), grid_cell(low_v, cells), grid_cell(high_v, cells)
            if last_u - first_u <= 2 and last_v - first_v <= 2:
                for row in range(first_v, last_v + 1):
                    for column in range(first_u, last_u + 1):
                        keys[filed] = offsets[level] + (faces[index] * cells + row) * cells + column
                        values[filed] = index
                        filed += 1
                break
    return keys[:filed], values[:filed], boxes, areas


def polygon_index(polygons: tuple, margin: float) -> tuple:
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
    most ``tries`` entries of the cell lists are examined); ``index`` from :func:`polygon_index`."""
    bitmap, cell_start, members, starts, coordinates, open_edges, boxes, levels, margin, tries = index
    if _cells_covered(bitmap, face, u0, v0, u1, v1):
        return True
    offsets = _level_offsets(levels)
    tested = 0
    for level in range(levels.shape[0] - 1, -1, -1):  # coarse levels hold the large polygons
        cells = levels[level]
        cell = offsets[level] + (face * cells + grid_cell(v0, cells)) * cells + grid_cell(u0, cells)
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
    for column in range(grid_cell(u0, cells), grid_cell(u1, cells) + 1):
        low_u = max(u0, -1.0 + column * width)
        high_u = min(u1, -1.0 + (column + 1) * width)
        if u1 - u0 > 1e-300:
            v_low = v0 + (v1 - v0) * (low_u - u0) / (u1 - u0)
            v_high = v0 + (v1 - v0) * (high_u - u0) / (u1 - u0)
        else:
            v_low, v_high = v0, v1
        for row in range(grid_cell(min(v_low, v_high), cells), grid_cell(max(v_low, v_high), cells) + 1):
            if not bitmap[face, row, column]:
                return False
    return True


@njit(cache=True, parallel=True)
def covered_pieces(faces, piece_starts, piece_ends, index):
    """Pieces lying strictly inside one non-castable polygon, (q,) bool."""
    covered = np.zeros(faces.shape[0], dtype=np.bool_)
    for piece in prange(faces.shape[0]):
        u0, v0 = face_coordinates(piece_starts[piece], faces[piece])
        u1, v1 = face_coordinates(piece_ends[piece], faces[piece])
        covered[piece] = _covered(faces[piece], u0, v0, u1, v1, index)
    return covered


@njit(cache=True, parallel=True)
def covered_points(points, index):
    """Canonical directions strictly inside a non-castable polygon, (k,) bool."""
    covered = np.zeros(points.shape[0], dtype=np.bool_)
    for point in prange(points.shape[0]):
        face = np.argmax(np.abs(points[point]))
        u, v = face_coordinates(points[point], face)
        covered[point] = _covered(face, u, v, u, v, index)
    return covered
