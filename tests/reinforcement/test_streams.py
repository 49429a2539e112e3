"""Tests of the rib streams of a cell design (thesis 003 §3.7 "Inflation"), on the shelf and a coarse bowl."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from kernel.samples import shells as shell_samples
from kernel.core.parameters import ParameterError
from kernel.reinforcement.streams import MIN_FEATURE_CELL_SHARE, TRACE_SLACK, RibStream, check_min_feature, rib_streams, section_at
from kernel.reinforcement.settings import CellSettings
from kernel.reinforcement.pipeline import reinforce


@pytest.fixture(scope="module", params=["shelf", "bowl"])
def sample(request):
    problem = shell_samples.shelf(resolution=0.5) if request.param == "shelf" else shell_samples.bowl(resolution=0.3)
    result = reinforce(problem)
    return result.network, result.design


def _edge_of_blocks(network, design):
    """(t, 3) network edge of every block, matched by sorted vertex pair (the two edge orders may differ)."""
    beams = design.beams
    count = len(network.vertices)
    network_keys = np.sort(network.edges, axis=1) @ np.array([count, 1])
    beam_keys = np.sort(beams.edges, axis=1) @ np.array([count, 1])
    order = np.argsort(network_keys)
    return order[np.searchsorted(network_keys[order], beam_keys)][beams.block_edge]


def _trace_edges(network, design):
    """(e,) bool: every block of the edge is within TRACE_SLACK of the width floor."""
    floor = CellSettings().min_width * design.beams.side_height * (1 + TRACE_SLACK)
    loaded = np.zeros(len(network.edges), dtype=bool)
    np.logical_or.at(loaded, _edge_of_blocks(network, design).ravel(), (design.width > floor).ravel())
    return ~loaded


def _rib_edges(ribs, diagonal):
    return np.concatenate([rib.edges for rib in ribs if rib.diagonal == diagonal] or [np.empty(0, dtype=int)])


def test_every_edge_is_in_exactly_one_rib(sample):
    network, design = sample
    ribs = rib_streams(network, design)
    streams = _rib_edges(ribs, False)
    diagonals = _rib_edges(ribs, True)
    assert np.array_equal(np.sort(streams), np.flatnonzero(~network.is_diagonal))
    assert np.array_equal(np.sort(diagonals), np.flatnonzero(network.is_diagonal))
    assert sum(not rib.diagonal for rib in ribs) == len(network.streams)
    assert all(rib.segment_count == 1 and not rib.closed for rib in ribs if rib.diagonal)


def test_ribs_follow_their_streams(sample):
    network, design = sample
    ribs = [rib for rib in rib_streams(network, design) if not rib.diagonal]
    for rib, vertices, closed in zip(ribs, network.stream_vertices, network.stream_closed):
        assert rib.closed == bool(closed)
        if closed:
            assert vertices[0] == vertices[-1] and len(rib.points) == len(vertices) - 1 == len(rib.edges)
            vertices = vertices[:-1]
        assert np.array_equal(rib.points, network.vertices[vertices])
        assert np.array_equal(rib.normals, network.vertex_normals[vertices])
        following = np.roll(vertices, -1)[: rib.segment_count]
        assert np.array_equal(np.sort(network.edges[rib.edges], axis=1),
                              np.sort(np.column_stack([vertices[: rib.segment_count], following]), axis=1))


def test_frames_are_unit_tangent_and_point_left(sample):
    network, design = sample
    for rib in rib_streams(network, design):
        assert np.allclose(np.linalg.norm(rib.across, axis=1), 1.0)
        assert np.allclose(np.sum(rib.across * rib.normals, axis=1), 0.0, atol=1e-12)
        chords = np.roll(rib.points, -1, axis=0)[: rib.segment_count] - rib.points[: rib.segment_count]
        left = np.cross(rib.normals[: rib.segment_count], chords)
        assert np.all(np.sum(left * rib.across[: rib.segment_count], axis=1) > 0)


def test_left_width_comes_from_the_triangle_on_the_left(sample):
    """A diagonal's rib is one edge, so its widths are its blocks' own: the block whose triangle lies on the
    side ``across`` points to gives the left width (checked by where the triangle's centroid is)."""
    network, design = sample
    edge_of_block = _edge_of_blocks(network, design)
    centroids = network.vertices[network.triangles].mean(axis=1)
    for rib in (rib for rib in rib_streams(network, design) if rib.diagonal):
        triangle, side = np.nonzero(edge_of_block == rib.edges[0])
        middle = rib.points.mean(axis=0)
        on_left = (centroids[triangle] - middle) @ rib.across[0] > 0
        assert on_left.sum() == 1 and len(triangle) == 2
        assert rib.width_left == pytest.approx(np.full(2, design.width[triangle[on_left], side[on_left]][0]))
        assert rib.width_right == pytest.approx(np.full(2, design.width[triangle[~on_left], side[~on_left]][0]))


def test_section_areas_integrate_to_the_blocks_first_order_volume(sample):
    """With ``w h`` linear along each edge, the ribs hold ``sum_e l_e (w_l h_l + w_r h_r)`` exactly (telescoping
    of the length-weighted vertex values), the first-order part of (3.1)."""
    network, design = sample
    beams = design.beams
    blocks = float(np.sum(design.width * design.thickness * beams.edge_length[beams.block_edge]))
    ribs = rib_streams(network, design)
    total = 0.0
    for rib in ribs:
        area = (rib.width_left + rib.width_right) * rib.thickness
        following = np.roll(np.arange(len(rib.points)), -1)[: rib.segment_count]
        lengths = np.linalg.norm(rib.points[following] - rib.points[: rib.segment_count], axis=1)
        total += float(np.sum(lengths * (area[: rib.segment_count] + area[following]) / 2))
    assert total == pytest.approx(blocks, rel=1e-9)
    assert blocks >= design.volume  # (3.1) takes the corners off


def test_values_are_positive_and_bounded_by_the_blocks(sample):
    network, design = sample
    for rib in rib_streams(network, design):
        assert np.all(rib.thickness > 0) and np.all(rib.width_left + rib.width_right > 0)
        assert np.all(rib.thickness <= design.thickness.max() * (1 + 1e-12))
        assert np.all(np.maximum(rib.width_left, rib.width_right) <= design.width.max() * (1 + 1e-12))


@pytest.mark.parametrize("min_feature", [0.2, 0.4])
def test_min_feature_raises_walls_and_drops_only_traces(sample, min_feature):
    network, design = sample
    ribs = rib_streams(network, design, min_feature=min_feature)
    for rib in ribs:
        assert np.all(rib.thickness >= min_feature)
        assert np.all(rib.width_left + rib.width_right >= min_feature * (1 - 1e-12))
    kept = np.concatenate([rib.edges for rib in ribs] or [np.empty(0, dtype=int)])
    trace = _trace_edges(network, design)
    assert np.array_equal(np.sort(kept), np.flatnonzero(~trace))  # every loaded edge once, no trace edge
    assert np.any(trace)  # both samples have edges that carry only the trace


def test_min_feature_keeps_the_section_area_where_it_can(sample):
    """Raised to ``min_feature``, a loaded section keeps its area ``(w_l + w_r) h`` unless that would make it
    narrower than ``min_feature``; its sides keep their proportion."""
    network, design = sample
    min_feature = 0.1  # some sections of both samples are larger, some narrower
    small = 1e-4  # below every width and thickness of both samples: the same runs, nothing raised
    trace = _trace_edges(network, design)
    raised = rib_streams(network, design, min_feature=min_feature, drop_traces=False)
    plain = rib_streams(network, design, min_feature=small, drop_traces=False)
    assert [tuple(rib.edges) for rib in raised] == [tuple(rib.edges) for rib in plain]
    kept = raised_sections = 0
    for before, after in zip(plain, raised):
        if np.all(trace[before.edges]):
            continue
        width = before.width_left + before.width_right
        assert np.allclose(after.thickness, np.maximum(before.thickness, min_feature), rtol=1e-12)
        expected = np.maximum(width * before.thickness / after.thickness, min_feature)
        assert np.allclose(after.width_left + after.width_right, expected, rtol=1e-12)
        assert np.allclose(after.width_left * width, before.width_left * expected, rtol=1e-9, atol=1e-15)
        kept += int(np.sum(width * before.thickness >= min_feature ** 2))
        raised_sections += int(np.sum(width < min_feature))
    assert kept > 0 and raised_sections > 0


def test_kept_traces_are_the_smallest_wall(sample):
    network, design = sample
    min_feature = 0.4
    ribs = rib_streams(network, design, min_feature=min_feature, drop_traces=False)
    assert np.array_equal(np.sort(np.concatenate([rib.edges for rib in ribs])), np.arange(len(network.edges)))
    trace = _trace_edges(network, design)
    trace_ribs = [rib for rib in ribs if np.all(trace[rib.edges])]
    assert trace_ribs and all(np.all(trace[rib.edges]) or not np.any(trace[rib.edges]) for rib in ribs)
    for rib in trace_ribs:
        assert np.allclose(rib.thickness, min_feature, rtol=1e-12)
        assert np.allclose(rib.width_left + rib.width_right, min_feature, rtol=1e-12)


def _stream_positions(network):
    """{network edge: (stream, position along it)} for the edges of streams."""
    return {int(edge): (stream, position) for stream, edges in enumerate(network.streams)
            for position, edge in enumerate(edges)}


def test_runs_are_consecutive_parts_of_their_streams_with_their_values(sample):
    """Split at the traces, a stream's loaded runs are unbroken stretches of it, and inside a run each vertex
    keeps the values it has in the whole stream (only a run's end vertices lose the trace edge's share)."""
    network, design = sample
    positions = _stream_positions(network)
    whole = [rib for rib in rib_streams(network, design) if not rib.diagonal]
    small = 1e-4  # below every width and thickness of both samples: nothing is raised
    runs = [rib for rib in rib_streams(network, design, min_feature=small) if not rib.diagonal]
    assert len(runs) > 0
    split = 0
    for run in runs:
        stream, first = positions[int(run.edges[0])]
        length = len(network.streams[stream])
        steps = [positions[int(edge)] for edge in run.edges]
        assert all(s == stream and p == (first + k) % length for k, (s, p) in enumerate(steps))
        source = whole[stream]
        if run.segment_count == source.segment_count:
            for name in ("thickness", "width_left", "width_right"):
                assert np.array_equal(getattr(run, name), getattr(source, name))
            continue
        split += 1
        assert not run.closed
        inside = (first + np.arange(1, run.segment_count)) % len(source.points)
        assert np.allclose(run.thickness[1:-1], source.thickness[inside], rtol=1e-12)
        assert np.allclose(run.width_left[1:-1], source.width_left[inside], rtol=1e-12)
        assert np.allclose(run.width_right[1:-1], source.width_right[inside], rtol=1e-12)
    assert split > 0  # both samples have streams of loaded and trace edges


@pytest.mark.parametrize("ends", [((1.0, 1.0), (2.0, 0.5)), ((4.0, 0.01), (0.02, 5.0)), ((0.0, 2.0), (3.0, 1.0))])
def test_section_at_keeps_the_area_linear(ends):
    thickness, width = ends
    parameter = np.linspace(0.0, 1.0, 11)
    height, along = section_at(thickness, width, parameter)
    assert height == pytest.approx((1 - parameter) * thickness[0] + parameter * thickness[1])
    area = (1 - parameter) * thickness[0] * width[0] + parameter * thickness[1] * width[1]
    assert height * along == pytest.approx(area)
    assert np.all(along >= min(width) - 1e-12) and np.all(along <= max(width) + 1e-12)
    assert along[0] == pytest.approx(width[0]) and along[-1] == pytest.approx(width[1])


def test_section_at_zero_thickness_is_linear():
    height, along = section_at((0.0, 0.0), (1.0, 3.0), np.array([0.0, 0.5, 1.0]))
    assert np.array_equal(height, np.zeros(3)) and along == pytest.approx([1.0, 2.0, 3.0])


@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf")])
def test_bad_min_feature_is_an_error(sample, value):
    network, design = sample
    with pytest.raises(ValueError, match="min_feature"):
        rib_streams(network, design, min_feature=value)


def test_bad_floor_share_is_an_error(sample):
    network, design = sample
    with pytest.raises(ValueError, match="floor_share"):
        rib_streams(network, design, floor_share=1.5)


def test_design_of_another_network_is_an_error(sample):
    network, design = sample
    other = dataclasses.replace(design, beams=dataclasses.replace(design.beams, triangles=design.beams.triangles[1:]))
    with pytest.raises(ValueError, match="design"):
        rib_streams(network, other)


def _two_point_rib(**changes):
    values = dict(points=np.array([[0.0, 0, 0], [1, 0, 0]]), normals=np.tile([0.0, 0, 1], (2, 1)),
                  across=np.tile([0.0, 1, 0], (2, 1)), thickness=np.ones(2), width_left=np.ones(2),
                  width_right=np.ones(2), edges=np.array([0]))
    values.update(changes)
    return RibStream(**values)


@pytest.mark.parametrize("changes, message", [
    (dict(points=np.zeros((1, 3))), "points"),
    (dict(normals=np.zeros((3, 3))), "normals"),
    (dict(thickness=np.array([1.0, -1.0])), "thickness"),
    (dict(width_left=np.array([1.0, np.nan])), "width_left"),
    (dict(edges=np.array([0, 1])), "edges"),
    (dict(closed=True), "points"),
])
def test_rib_stream_validates_its_arrays(changes, message):
    with pytest.raises(ValueError, match=message):
        _two_point_rib(**changes)
    assert _two_point_rib().segment_count == 1


@pytest.mark.parametrize("value, max_thickness, cell_size, words", [
    (100.0, 4.0, 8.0, "max_thickness = 4 mm"),
    (3.0, 4.0, 8.0, "cell_size = 2 mm"),
    (-0.1, 4.0, 8.0, ">= 0"),
    (math.nan, 4.0, 8.0, "finite"),
    ("0.4", None, None, "must be a number"),
])
def test_min_feature_beyond_h_max_or_the_cells_is_refused(value, max_thickness, cell_size, words):
    with pytest.raises(ParameterError, match=words) as caught:
        check_min_feature(value, max_thickness, cell_size)
    assert caught.value.name == "min_feature"


@pytest.mark.parametrize("value", [0.0, 0.4, 2.0, np.float32(1.0)])
def test_min_feature_within_h_max_and_a_quarter_cell_passes(value):
    assert check_min_feature(value, 4.0, 8.0) == pytest.approx(float(value))


def test_rib_streams_refuses_a_min_feature_that_closes_the_cells(sample):
    network, design = sample
    with pytest.raises(ParameterError, match="close"):
        rib_streams(network, design, min_feature=MIN_FEATURE_CELL_SHARE * network.spacing * 1.01)
