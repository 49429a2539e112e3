"""Stage 2 of the cell network: the planar graph of the streamlines and the boundary, and its faces.

Crossings of every pair of line segments in each input face, the line ends on
the boundary and the singular vertices become nodes. A line end elsewhere is
cut back to its last node (a T-junction on the line it stopped by); lines
left with fewer than two nodes (three when closed) are dropped. The boundary
loops are cut at the line ends and the corners, and pieces longer than
``boundary_split`` H are split evenly. The faces are found with the graph's
rotation system in the tangent plane of each node (the lines' own directions
there, not the chords, so the order is exact). The network is conforming by
construction: every crossing is a vertex of both lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from kernel.reinforcement.network.cell_network import NetworkSettings
from kernel.reinforcement.network.surface import Surface
from kernel.reinforcement.network.tracing import Line


@dataclass
class Graph:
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


def _line_crossings(lines: list[Line], surface: Surface, tolerance: float) -> np.ndarray:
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


def _unique_crossings(crossings: np.ndarray, lines: list[Line], tolerance: float) -> np.ndarray:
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


def _surviving_lines(lines: list[Line], crossings: np.ndarray) -> np.ndarray:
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


def _segment_tangent(line: Line, surface: Surface, arc: float, forward: bool) -> np.ndarray:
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


def _line_point(line: Line, surface: Surface, arc: float) -> tuple[np.ndarray, int]:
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


def _loops(surface: Surface) -> list[_Loop]:
    loops = []
    for loop_vertices, loop_faces, loop_edges in surface.loops:
        sides = surface.vertices[np.roll(loop_vertices, -1)] - surface.vertices[loop_vertices]
        lengths = np.linalg.norm(sides, axis=1)
        loops.append(_Loop(loop_vertices, loop_faces, loop_edges, np.concatenate([[0.0], np.cumsum(lengths)]),
                           sides / lengths[:, None]))
    return loops


def _boundary_nodes(graph: Graph, loops: list[_Loop], surface: Surface, ends: list, spacing: float,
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


def _split_boundary(graph: Graph, loop: _Loop, loop_index: int, nodes: list, surface: Surface, longest: float,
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


def network_graph(lines: list[Line], surface: Surface, spacing: float, settings: NetworkSettings) -> Graph:
    """The planar graph: crossings and boundary ends of the surviving lines, the lines' pieces and the boundary."""
    tolerance = 1e-6 * spacing
    crossings = _line_crossings(lines, surface, tolerance) if lines else np.empty((0, 6))
    alive = _surviving_lines(lines, crossings) if lines else np.zeros(0, dtype=bool)
    graph = Graph()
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


def _line_edges(graph: Graph, line: Line, label: int, nodes: list, surface: Surface) -> None:
    """Edges between consecutive nodes of a line (and from the last to the first on a loop)."""
    pairs = list(zip(nodes, nodes[1:]))
    if line.closed:
        pairs.append((nodes[-1], nodes[0]))
    for (arc, node), (next_arc, next_node) in pairs:
        leaving = _segment_tangent(line, surface, arc, True)
        arriving = _segment_tangent(line, surface, next_arc if next_arc > 0 or not line.closed else line.length, False)
        graph.add_edge(node, next_node, leaving, arriving, label)


def clean_edges(graph: Graph) -> np.ndarray:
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


def graph_faces(graph: Graph, kept: np.ndarray, surface: Surface) -> list[list[int]]:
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
