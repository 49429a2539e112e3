"""Stage 4 of the cell network: streams, the chains of aligned edges that become one rib each (§3.7).

At every vertex the non-diagonal edges that continue each other within
``straight_angle`` are paired, edges of the same traced line first (they may
bend 1.5 times as much); the chains of pairs are the streams, open or closed.
"""

from __future__ import annotations

import math

import numpy as np

from kernel.reinforcement.network.cell_network import NetworkSettings


def find_streams(vertices: np.ndarray, normals: np.ndarray, edges: np.ndarray, straight: np.ndarray,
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
