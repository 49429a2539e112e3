"""Tests of the cell network's streams of aligned edges (kernel.reinforcement.network.streams)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from network_cases import CASES, SPACING


@pytest.mark.parametrize("name", CASES)
def test_streams_partition_the_non_diagonal_edges(name, network_case):
    _, _, _, network = network_case(name)
    owner = np.full(len(network.edges), -1)
    for index, (stream, stream_vertices) in enumerate(zip(network.streams, network.stream_vertices)):
        assert len(stream) >= 1
        assert (owner[stream] == -1).all(), "an edge in two streams"
        owner[stream] = index
        assert len(stream_vertices) == len(stream) + 1
        for position, edge in enumerate(stream):
            assert set(network.edges[edge].tolist()) == {stream_vertices[position], stream_vertices[position + 1]}
        if network.stream_closed[index]:
            assert stream_vertices[0] == stream_vertices[-1]
    assert np.array_equal(owner >= 0, ~network.is_diagonal)


@pytest.mark.parametrize("name", CASES)
def test_streams_run_straight(name, network_case):
    """Consecutive edges of a stream continue each other within the straight angle (35 degrees, 52 on one line)."""
    _, _, _, network = network_case(name)
    points = network.vertices
    for stream_vertices in network.stream_vertices:
        for before, at, after in zip(stream_vertices, stream_vertices[1:], stream_vertices[2:]):
            incoming, outgoing = points[at] - points[before], points[after] - points[at]
            cosine = np.dot(incoming, outgoing) / np.linalg.norm(incoming) / np.linalg.norm(outgoing)
            assert cosine >= math.cos(math.radians(52.5))


def test_pipe_has_closed_streams_around_it(network_case):
    vertices, faces, _, network = network_case("pipe")
    closed = [stream for stream, is_closed in zip(network.streams, network.stream_closed) if is_closed]
    inner_rings = [stream for stream in closed if not network.is_boundary[stream].any()]
    assert len(closed) - len(inner_rings) == 2, "the two boundary loops"
    assert len(inner_rings) >= round(120 / SPACING) - 2
    for stream in inner_rings:
        heights = network.vertices[network.edges[stream].reshape(-1), 2]
        assert np.ptp(heights) < 0.5 * SPACING, "a ring runs around the pipe at one height"
