"""Stage 3 of the cell network: the cells as polygons, short edges collapsed, hubs, triangles.

Edges shorter than ``merge`` H are collapsed (keeping corners, singular
vertices, then boundary nodes in place; never pinching the boundary or
changing the topology), which drops the slivers near boundaries and
converging lines. Where singularities cluster (a radial field's centre) the
cell left around them, if it has more than ``hub_sides`` sides, is split
into a fan about a hub vertex at the singularity. Each cell is then split
into triangles from its own vertices, the split that maximizes the smallest
angle (dynamic programming over the diagonals inside the cell); the added
edges are the thesis's *diagonals* (§3.4.1).
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from scipy.spatial import cKDTree

from kernel.reinforcement.network.cell_network import NetworkSettings
from kernel.reinforcement.network.graph import Graph
from kernel.reinforcement.network.surface import Surface


class Cells:
    """Polygonal cells as vertex loops, with the incidences the collapses need (internal, mutable)."""

    def __init__(self, graph: Graph, kept: np.ndarray, faces: list[list[int]], surface: Surface):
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
            if len(loop) >= 3 and newell(self.position[loop]) @ self.normal[kept] <= 0:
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

    def add_hubs(self, surface: Surface, singular_vertices: np.ndarray, settings: NetworkSettings) -> None:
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
            normal = newell(points)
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


def newell(points: np.ndarray) -> np.ndarray:
    """Newell's area vector (3,) of a polygon (its normal times twice its area)."""
    following = np.roll(points, -1, axis=0)
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    nx, ny, nz = following[:, 0], following[:, 1], following[:, 2]
    return np.array([(y * nz - z * ny).sum(), (z * nx - x * nz).sum(), (x * ny - y * nx).sum()])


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


def triangulate_cell(points: np.ndarray, normal: np.ndarray) -> list[tuple[int, int, int]]:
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
