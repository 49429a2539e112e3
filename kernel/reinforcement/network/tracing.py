"""Stage 1 of the cell network: two families of evenly spaced streamlines along the cross-field.

Jobard and Lefer's separation on the triangle mesh. A line stops at the
boundary, on entering the faces around a field singularity, when it closes on
itself (loops around a pipe), or closer than ``stop`` H to a parallel line
(the other family's lines are crossed). Seeds, each kept when no parallel
line lies within ``seed`` H: first the *separatrices* of every isolated
+-1/4 singularity (the 3 or 5 field lines leaving it radially, so that it
becomes a vertex of valence 3 or 5 as in a quad mesh), then points H inside
the boundary for the family parallel to it, then offsets H either side of
the lines already traced (breadth first), then face centroids left empty.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from kernel.reinforcement.network.cell_network import NetworkSettings
from kernel.reinforcement.network.surface import Surface, vertex_indices
from kernel.reinforcement.network.walking import (
    BOUNDARY,
    CLOSED,
    LIMIT,
    add_sample,
    offset_seed_points,
    pop_samples,
    seed_crowded,
    snap,
    trace_one_way,
    walk,
)


@dataclass(frozen=True)
class Line:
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
class Singularities:
    """Singular vertices of the field and the faces around them (internal)."""

    vertices: np.ndarray  # (k,) vertex ids
    index: np.ndarray  # (k,) multiples of 1/4
    isolated: np.ndarray  # (k,) bool: +-1/4, no other singular vertex within H, its faces within H / 2
    face_owner: np.ndarray  # (m,) the singular vertex a face near one belongs to, else -1
    reach: dict  # isolated vertex -> radius (mm) of its faces


def find_singularities(surface: Surface, spacing: float, radius: float) -> Singularities:
    """Singular vertices, which of them are isolated, and the faces where lines stop near them.

    A face belongs to a singular vertex if it is incident to it or its centroid
    is within ``radius`` mm of it (the nearest one).
    """
    index = vertex_indices(surface)
    vertices = np.flatnonzero(np.abs(index) > 0.125)
    owner = np.full(len(surface.faces), -1, dtype=np.int64)
    if not len(vertices):
        return Singularities(vertices, index[vertices], np.zeros(0, dtype=bool), owner, {})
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
    return Singularities(vertices, rounded, isolated, owner, reach)


def _separatrix_starts(surface: Surface, vertex: int) -> list[tuple[int, float, float, float]]:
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


class Tracer:
    """The separation samples of the lines traced so far, and the tracing calls (internal, mutable)."""

    def __init__(self, surface: Surface, spacing: float, settings: NetworkSettings, singularities: Singularities):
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
                    add_sample(self.head, self.following, self.samples, self.count, self.cell, self.mask,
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
        return not seed_crowded(surface.origin, surface.axis_u, surface.axis_v, self.head, self.following,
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
        return trace_one_way(surface.corners, surface.neighbor, surface.neighbor_edge, surface.transfer, surface.field_angle,
                      self.singularities.face_owner, surface.origin, surface.axis_u, surface.axis_v, self.head,
                      self.following, self.samples, self.count, self.cell, self.mask, parameters, face, x, y, angle,
                      float(line_id), sign, closing, seed_point, seed_tangent, self.max_steps, self.max_arc,
                      guard_radius, float(guard_line), own_singular)

    def trace_line(self, face: int, x: float, y: float, angle: float) -> Line | None:
        """Trace both ways from a seed; None (and no samples kept) if shorter than H / 2."""
        keep = int(self.count[0])
        seed_point, seed_tangent = self._space(face, x, y), self._tangent(face, angle)
        line_id = self.line_count
        forward_faces, forward, forward_reason, forward_end = self._trace_one(
            face, x, y, angle, line_id, 1.0, True, 0.0, seed_point, seed_tangent)
        closed = forward_reason == CLOSED
        backward_faces, backward, backward_reason, backward_end = np.empty(0, dtype=np.int64), np.empty((0, 7)), LIMIT, None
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
            pop_samples(self.head, self.following, self.samples, self.count, self.cell, self.mask, keep)
            return None
        self.line_count += 1
        return Line(np.concatenate([backward_faces[::-1], forward_faces]), segments, closed,
                     tuple(backward_end) if backward_reason == BOUNDARY else None,
                     tuple(forward_end) if forward_reason == BOUNDARY else None)

    def trace_separatrices(self, vertex: int) -> list[Line]:
        """The lines leaving an isolated singular vertex, traced one way from it."""
        lines = []
        guard = max(0.5 * self.spacing, self.singularities.reach[vertex])
        point = self.surface.vertices[vertex]
        for face, x, y, angle in _separatrix_starts(self.surface, vertex):
            keep = int(self.count[0])
            faces, segments, reason, end = self._trace_one(
                face, x, y, angle, self.line_count, 1.0, False, 0.0, point, self._tangent(face, angle),
                guard, 0, vertex)
            if not len(segments) or segments[-1, 6] < 0.5 * self.spacing:
                pop_samples(self.head, self.following, self.samples, self.count, self.cell, self.mask, keep)
                continue
            self.line_count += 1
            lines.append(Line(faces, segments, False, None, tuple(end) if reason == BOUNDARY else None, vertex))
        return lines

    def offset_seeds(self, line: Line) -> np.ndarray:
        """Seeds (k, 4) at H either side of the line, every ``sample`` H, of the line's family."""
        surface = self.surface
        return offset_seed_points(surface.corners, surface.neighbor, surface.neighbor_edge, surface.transfer,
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
                target, x, y, carried = walk(surface.corners, surface.neighbor, surface.neighbor_edge, surface.transfer,
                                              face, point[0], point[1], along + 0.5 * math.pi, self.spacing, along, self.shortest)
                if target >= 0:
                    seeds.append((target, x, y, snap(surface.field_angle, target, carried)))
        return np.array(seeds).reshape(-1, 4)

    def interior_seeds(self) -> np.ndarray:
        """Seeds (k, 4) at face centroids, one per cube of H / 2, along the face's representative."""
        surface = self.surface
        centroids = surface.vertices[surface.faces].mean(axis=1)
        _, first = np.unique(np.floor(centroids / (0.5 * self.spacing)).astype(np.int64), axis=0, return_index=True)
        first = np.sort(first)
        centre = surface.corners[first].mean(axis=1)
        return np.column_stack([first, centre, surface.field_angle[first]])


def trace_streamlines(tracer: Tracer) -> list[Line]:
    """All streamlines: separatrices, boundary-parallel seeds, then either family from the boundary, the lines, the faces."""
    lines: list[Line] = []
    singularities = tracer.singularities
    for vertex in singularities.vertices[singularities.isolated]:
        lines += tracer.trace_separatrices(int(vertex))

    def start(seed: np.ndarray, turn: float) -> Line | None:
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
