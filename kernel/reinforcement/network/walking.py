"""Compiled tracing of streamlines: exits from a face, unfolding across edges, separation samples.

A streamline of the piecewise-constant field is a straight segment per face,
unfolded across each edge and continued along the neighbour's cross
representative nearest to the current direction (families are local: a line
is family 2 where it follows the field rotated by 90 degrees). These loops run per step
and per sample, so they are compiled with numba (``cache=True``); the
separation test looks samples up in a hashed grid of cubes. The Python side
(:mod:`kernel.reinforcement.network.tracing`) only seeds and collects lines.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


EDGE_CLAMP = 1e-7
"""Line exits closer than this share of an edge to its ends are moved off the corner (no vertex passages)."""

# Why a traced line stopped.
BOUNDARY, SEPARATION, SINGULAR, SINK, CLOSED, LIMIT = 0, 1, 2, 3, 4, 5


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
def snap(field_angle, face, angle):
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
def walk(corners, neighbor, neighbor_edge, transfer, face, x, y, heading, distance, carried, shortest):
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
def add_sample(head, following, samples, count, cell, mask, point, tangent, line, arc):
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
def pop_samples(head, following, samples, count, cell, mask, keep):
    """Remove the samples added after the first ``keep`` (they head their buckets)."""
    for index in range(count[0] - 1, keep - 1, -1):
        bucket = _bucket(samples[index, 0], samples[index, 1], samples[index, 2], cell, mask)
        head[bucket] = following[index]
    count[0] = keep


@njit(cache=True)
def _to_space(origin, axis_u, axis_v, face, x, y):
    return origin[face] + x * axis_u[face] + y * axis_v[face]


@njit(cache=True)
def trace_one_way(corners, neighbor, neighbor_edge, transfer, field_angle, singular, origin, axis_u, axis_v,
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
        Face, local edge and share of the boundary exit (reason == BOUNDARY);
        face entered, -1 and the singular vertex (reason == SINGULAR).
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
    reason = LIMIT
    steps = 0
    while steps < max_steps and arc < max_arc:
        dx, dy = math.cos(angle), math.sin(angle)
        edge, length, share = _exit_edge(corners, face, x, y, dx, dy, shortest)
        if edge < 0:
            reason = SINK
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
            add_sample(head, following, samples, count, cell, mask, point, tangent, line, arc_sign * next_sample)
            next_sample += step
        segment_face[steps] = face
        segments[steps, 0], segments[steps, 1] = x, y
        segments[steps, 2], segments[steps, 3] = x + stop_at * dx, y + stop_at * dy
        segments[steps, 4], segments[steps, 5], segments[steps, 6] = angle, arc, arc + stop_at
        steps += 1
        if stopped or closed:
            reason = SEPARATION if stopped else CLOSED
            break
        arc += length
        x, y, share = _edge_point(corners, face, edge, share)
        segments[steps - 1, 2], segments[steps - 1, 3] = x, y
        other = neighbor[face, edge]
        if other < 0:
            reason = BOUNDARY
            end[0], end[1], end[2] = face, edge, share
            break
        cosine, sine = transfer[face, edge, 0], transfer[face, edge, 1]
        x, y = cosine * x - sine * y + transfer[face, edge, 3], sine * x + cosine * y + transfer[face, edge, 4]
        entry = neighbor_edge[face, edge]
        face = other
        if singular[face] >= 0 and singular[face] != own_singular:
            reason = SINGULAR
            end[0], end[2] = face, singular[face]
            break
        angle = snap(field_angle, face, angle + transfer[segment_face[steps - 1], edge, 2])
        if not _points_inward(corners, face, entry, angle):
            reason = SINK
            break
    return segment_face[:steps].copy(), segments[:steps].copy(), reason, end


@njit(cache=True)
def seed_crowded(origin, axis_u, axis_v, head, following, samples, cell, mask, face, x, y, angle,
                  line_radius, line_cosine, boundary_radius, boundary_cosine):
    """Whether a seed at (face, x, y) along ``angle`` has a parallel line or boundary too near."""
    point = _to_space(origin, axis_u, axis_v, face, x, y)
    tangent = math.cos(angle) * axis_u[face] + math.sin(angle) * axis_v[face]
    return _crowded(head, following, samples, cell, mask, point, tangent, line_radius, line_cosine,
                    boundary_radius, boundary_cosine, -1.0, 0.0, 0.0, 0.0, point, 0.0, 0.0)


@njit(cache=True)
def offset_seed_points(corners, neighbor, neighbor_edge, transfer, field_angle, segment_face, segments, step, offset, shortest):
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
                target, tx, ty, carried = walk(corners, neighbor, neighbor_edge, transfer, face, x, y,
                                                angle + side * 0.5 * np.pi, offset, angle, shortest)
                if target >= 0:
                    seeds[count, 0], seeds[count, 1], seeds[count, 2] = target, tx, ty
                    seeds[count, 3] = snap(field_angle, target, carried)
                    count += 1
            next_arc += step
    return seeds[:count].copy()
