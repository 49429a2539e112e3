"""Rib streams (thesis 003 §3.7 "Inflation", Fig. 3.14): the optimized blocks regrouped into one rib per stream.

Every stream of aligned network edges
(:attr:`kernel.reinforcement.network.cell_network.CellNetwork.streams`) becomes one
rib whose thickness and two side widths are given per vertex and interpolated
along it, instead of one solid per block with steps between neighbours. The
averages (per edge and per vertex) and the interpolation (:func:`section_at`:
the thickness linear, the widths so that the section area ``w h`` is linear)
keep exactly the blocks' first-order volume on a flat shell. Diagonals become
short ribs of their own. A positive ``min_feature`` raises loaded runs to the
printable section nearest their own (keeping the area) and drops the runs
that carry only the optimizer's trace, or, without a shell, raises them to
the smallest wall (:func:`rib_streams`). The rules and what they were
measured against: ``docs/notes/reinforcement.md``.

Units: mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from kernel.core.parameters import ParameterError, check_number
from kernel.reinforcement.settings import CellSettings

MIN_FEATURE_CELL_SHARE = 0.25
"""``min_feature`` is at most this share of the cell size H: the ribs around a cell
are about H apart, and walls wider than H / 4 on both sides of two of them
would close the cell (``--min-feature 100`` on 8 mm cells fused into a solid
whose volume no longer matched its ribs)."""


def check_min_feature(min_feature, max_thickness: float | None = None, cell_size: float | None = None) -> float:
    """``min_feature`` (mm) as a float, or :class:`~kernel.core.parameters.ParameterError`
    unless it is finite, >= 0, at most ``max_thickness`` (h_max: raising a rib past
    the tallest rib the design allows) and at most :data:`MIN_FEATURE_CELL_SHARE`
    of ``cell_size`` (H); either bound is skipped when None."""
    value = check_number("min_feature", min_feature)
    if value < 0:
        raise ParameterError("min_feature", min_feature, "must be >= 0 mm (0 writes the design as optimized)")
    if max_thickness is not None and value > max_thickness:
        raise ParameterError("min_feature", min_feature, f"must be <= max_thickness = {max_thickness:g} mm: no wall may "
                             "be taller than the tallest rib; lower min_feature or raise max_thickness")
    if cell_size is not None and value > MIN_FEATURE_CELL_SHARE * cell_size:
        raise ParameterError("min_feature", min_feature, f"must be <= {MIN_FEATURE_CELL_SHARE:g} cell_size = "
                             f"{MIN_FEATURE_CELL_SHARE * cell_size:.4g} mm, or the walls of neighbouring ribs close "
                             "the cells; lower min_feature or raise cell_size")
    return value


TRACE_SLACK = 0.1
"""A block is a trace when its width is at most ``min_width a (1 + TRACE_SLACK)``.

The iteration moves a block that wants no material geometrically from a/3 to
the floor (step 0.5): after the 17-21 iterations it takes on the samples such
a block is within 1.003 of the floor. Blocks that need a little more than the
floor continue without a gap above it (shelf, bowl, pipe: up to 1.1, then
1.107, 1.116, ...), so the line is a choice: within 10 % of the floor a block
is under 1.1e-3 of its triangle's height (under 10 um on these networks),
orders of magnitude below a printable wall."""

@dataclass(frozen=True)
class RibStream:
    """One rib: a stream of network edges with its sections described per vertex.

    Attributes
    ----------
    points : (k, 3) float, mm
        The stream's vertices on the shell surface, in order (a closed stream
        does not repeat its first vertex).
    normals : (k, 3) float
        Unit surface normals there (:attr:`CellNetwork.vertex_normals`); the rib
        stands on this side of the surface.
    across : (k, 3) float
        Unit tangent direction across the stream, ``normal x direction``,
        with ``direction`` the mean of the unit directions of the edges in and
        out of the vertex (projected onto the tangent plane): it points to the
        stream's *left*.
    thickness : (k,) float, mm
        Rib height above the shell's top.
    width_left, width_right : (k,) float, mm
        How far the rib reaches on either side of the stream, measured
        perpendicular to its edges: the section at vertex i spans
        ``[-width_right[i], width_left[i]]`` along ``across[i]`` (widened by the
        miter where the stream turns, :mod:`kernel.reinforcement.mesh`). Between
        vertices, :func:`section_at` gives the thickness and widths.
    edges : (k - 1,) or (k,) int
        The network edges, in order (edge i joins points i and i + 1; a closed
        stream's last edge joins its last point to its first).
    closed : bool
        The stream is a loop (around a pipe, for example).
    diagonal : bool
        A diagonal's own one-edge rib.
    centered : bool
        The rib is centred on the shell's mid-surface, reaching ``thickness / 2``
        beyond either face, instead of standing on its top
        (:mod:`kernel.reinforcement.placement`).
    """

    points: np.ndarray
    normals: np.ndarray
    across: np.ndarray
    thickness: np.ndarray
    width_left: np.ndarray
    width_right: np.ndarray
    edges: np.ndarray
    closed: bool = False
    diagonal: bool = False
    centered: bool = False

    def __post_init__(self):
        count = len(self.points)
        if count < (3 if self.closed else 2):
            raise ValueError(f"points: a {'closed' if self.closed else 'open'} rib needs at least "
                             f"{3 if self.closed else 2} points, got {count}")
        for name in ("points", "normals", "across"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (count, 3) or not np.all(np.isfinite(value)):
                raise ValueError(f"{name}: must be a finite ({count}, 3) array, got shape {value.shape}")
        for name in ("thickness", "width_left", "width_right"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (count,) or not np.all(np.isfinite(value)) or np.any(value < 0):
                raise ValueError(f"{name}: must be a finite non-negative ({count},) array, got {value!r}")
        edge_count = count if self.closed else count - 1
        if np.shape(self.edges) != (edge_count,):
            raise ValueError(f"edges: must hold {edge_count} edge indices, got shape {np.shape(self.edges)}")

    @property
    def segment_count(self) -> int:
        """Number of edges (sections joined by quads)."""
        return len(self.points) if self.closed else len(self.points) - 1


@dataclass(frozen=True)
class _EdgeBlocks:
    """Per network edge, oriented ``edges[e, 0] -> edges[e, 1]`` (internal)."""

    width: np.ndarray  # (e, 2) mm: left, right block width (0 where there is no block)
    thickness: np.ndarray  # (e,) mm: width-weighted mean of the blocks' thicknesses
    trace: np.ndarray  # (e,) bool: every block of the edge is at the width floor
    length: np.ndarray  # (e,) mm


def rib_streams(network, design, *, min_feature: float = 0.0, drop_traces: bool = True, centered: bool = False,
                floor_share: float = CellSettings().min_width) -> list[RibStream]:
    """The ribs of a cell design, one per stream of network edges and one per diagonal (§3.7 "Inflation").

    Parameters
    ----------
    network : kernel.reinforcement.network.cell_network.CellNetwork
        The network the design was optimized on.
    design : kernel.reinforcement.cells.CellDesign
        Its blocks' widths and thicknesses, (t, 3) mm, on ``network.triangles``.
    min_feature : float, mm, default 0
        Smallest wall the printer makes. When positive, the edges carrying
        only the width floor's trace are dropped (if ``drop_traces``), each
        stream split into runs of loaded and of trace edges, and every
        section made at least this wide and tall, keeping its area where it
        can (see the module notes); 0 keeps the design as it is, one rib per
        stream.
    drop_traces : bool, default True
        Whether ``min_feature`` drops the trace-only edges or raises them like
        the others. Without a shell (``h_s = 0``) the traces are what joins
        the loaded ribs, so :func:`kernel.reinforcement.mesh.rib_solid_mesh` keeps them there.
    centered : bool, default False
        Centre the ribs on the shell's mid-surface instead of standing them on
        its top (:mod:`kernel.reinforcement.placement`).
    floor_share : float, default ``CellSettings().min_width`` (1e-3)
        The width floor the design was optimized with, as a share of the
        triangle height (only used when ``min_feature`` is positive).

    Returns
    -------
    list of RibStream
        The streams' ribs (their runs, in order along each stream) in the
        network's stream order, then the diagonals'.

    Raises
    ------
    ValueError
        On a negative or non-finite ``min_feature`` (or one above
        :data:`MIN_FEATURE_CELL_SHARE` of the spacing) or ``floor_share``, or a
        design that was not made on this network (other triangles).
    """
    min_feature = check_min_feature(min_feature, cell_size=network.spacing or None)
    if not (math.isfinite(floor_share) and 0 <= floor_share < 1):
        raise ValueError(f"floor_share: {floor_share!r}, must be a share of the triangle height in [0, 1)")
    beams = design.beams
    if beams.triangles.shape != network.triangles.shape or not np.array_equal(beams.triangles, network.triangles):
        raise ValueError(f"design: its {len(beams.triangles)} triangles are not the network's "
                         f"{len(network.triangles)}; optimize the design on this network")
    blocks = _edge_blocks(network, design, floor_share)
    trace = blocks.trace if min_feature > 0 else np.zeros(len(blocks.trace), dtype=bool)
    ribs = []
    for edges, vertices, closed in zip(network.streams, network.stream_vertices, network.stream_closed):
        edges, vertices = np.asarray(edges, dtype=np.int64), np.asarray(vertices, dtype=np.int64)
        for run_edges, run_vertices, run_closed, run_trace in stream_runs(
                edges, vertices[:-1] if closed else vertices, bool(closed), trace[edges]):
            if not (run_trace and drop_traces):
                ribs.append(_rib(network, blocks, run_edges, run_vertices, run_closed, False, min_feature, run_trace))
    for edge in np.flatnonzero(network.is_diagonal):
        if not (trace[edge] and drop_traces):
            ribs.append(_rib(network, blocks, np.array([edge]), np.asarray(network.edges[edge], dtype=np.int64),
                             False, True, min_feature, bool(trace[edge])))
    return [replace(rib, centered=True) for rib in ribs] if centered else ribs


def stream_runs(edges: np.ndarray, vertices: np.ndarray, closed: bool,
                trace: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, bool, bool]]:
    """A stream split into its runs of trace and of loaded edges, as ``(edges, vertices, closed, trace)``.

    Parameters
    ----------
    edges : (m,) int
        The stream's edges in order.
    vertices : (m + 1,) int open, (m,) closed
        Its vertices (a closed stream does not repeat its first); edge i joins
        vertices i and i + 1.
    closed : bool
    trace : (m,) bool
        Which edges carry only the trace.

    Returns
    -------
    list of (edges (r,), vertices (r + 1,) or (r,), closed, trace)
        In order along the stream, trace and loaded runs alternating. A stream
        of one kind stays one run (closed if it was); a closed stream of both
        kinds becomes open runs, started where the kind changes so that no
        run wraps past its start.
    """
    trace = np.asarray(trace, dtype=bool)
    if np.all(trace == trace[0]):
        return [(edges, vertices, closed, bool(trace[0]))]
    if closed:
        shift = int(np.flatnonzero(trace != np.roll(trace, 1))[0])
        edges, trace = np.roll(edges, -shift), np.roll(trace, -shift)
        vertices = np.roll(vertices, -shift)
        vertices = np.append(vertices, vertices[0])
    bounds = np.concatenate([[0], np.flatnonzero(trace[1:] != trace[:-1]) + 1, [len(edges)]])
    return [(edges[first:last], vertices[first:last + 1], False, bool(trace[first]))
            for first, last in zip(bounds[:-1], bounds[1:])]


def _edge_blocks(network, design, floor_share: float) -> _EdgeBlocks:
    """Each network edge's left and right blocks, from the design's (t, 3) blocks."""
    triangles = np.asarray(network.triangles, dtype=np.int64)
    edges = np.asarray(network.edges, dtype=np.int64)
    count = len(network.vertices)
    starts, ends = triangles.ravel(), np.roll(triangles, -1, axis=1).ravel()
    directed = starts * count + ends
    order = np.argsort(directed)
    keys = directed[order]
    width = np.zeros((len(edges), 2))
    thickness_sum = np.zeros(len(edges))
    thickness_plain = np.zeros(len(edges))
    present = np.zeros((len(edges), 2), dtype=bool)
    trace = np.ones(len(edges), dtype=bool)
    block_width = np.asarray(design.width, dtype=float).ravel()
    block_thickness = np.asarray(design.thickness, dtype=float).ravel()
    floor = floor_share * np.asarray(design.beams.side_height, dtype=float).ravel() * (1 + TRACE_SLACK)
    for side, (first, second) in enumerate(((edges[:, 0], edges[:, 1]), (edges[:, 1], edges[:, 0]))):
        wanted = first * count + second
        slot = np.clip(np.searchsorted(keys, wanted), 0, len(keys) - 1)
        found = keys[slot] == wanted
        block = order[slot]
        present[:, side] = found
        width[:, side] = np.where(found, block_width[block], 0.0)
        thickness_sum += np.where(found, block_width[block] * block_thickness[block], 0.0)
        thickness_plain += np.where(found, block_thickness[block], 0.0)
        trace &= ~found | (block_width[block] <= floor[block])
    if not np.all(present.any(axis=1)):
        raise ValueError("design: some network edges have no block; optimize the design on this network")
    total = width.sum(axis=1)
    thickness = np.where(total > 0, thickness_sum / np.where(total > 0, total, 1.0),
                         thickness_plain / present.sum(axis=1))
    vertices = np.asarray(network.vertices, dtype=float)
    length = np.linalg.norm(vertices[edges[:, 1]] - vertices[edges[:, 0]], axis=1)
    return _EdgeBlocks(width, thickness, trace, length)


def _rib(network, blocks: _EdgeBlocks, edges: np.ndarray, vertices: np.ndarray, closed: bool, diagonal: bool,
         min_feature: float, trace: bool) -> RibStream:
    """The rib of one run of a stream (edges (m,), vertices (m + 1,) open or (m,) closed).

    A ``trace`` run with a positive ``min_feature`` becomes the smallest wall,
    ``min_feature`` wide and tall (see the module notes).
    """
    following = np.roll(vertices, -1)[: len(edges)]
    forward = np.asarray(network.edges, dtype=np.int64)[edges, 0] == vertices[: len(edges)]
    if np.any(np.where(forward, network.edges[edges, 1], network.edges[edges, 0]) != following):
        raise ValueError("network: a stream's edges do not join its vertices in order")
    left = np.where(forward, blocks.width[edges, 0], blocks.width[edges, 1])
    right = np.where(forward, blocks.width[edges, 1], blocks.width[edges, 0])
    length = blocks.length[edges]
    points = np.asarray(network.vertices, dtype=float)[vertices]
    normals = np.asarray(network.vertex_normals, dtype=float)[vertices]
    edge_thickness = blocks.thickness[edges]
    thickness = _at_vertices(edge_thickness, length, closed)
    width_left = _at_vertices(left, length * edge_thickness, closed, fallback=length)
    width_right = _at_vertices(right, length * edge_thickness, closed, fallback=length)
    across = _across(points, normals, closed)
    if min_feature > 0:
        area = 0.0 if trace else (width_left + width_right) * thickness
        thickness = np.full_like(thickness, min_feature) if trace else np.maximum(thickness, min_feature)
        width_left, width_right = _resized(width_left, width_right, np.maximum(area / thickness, min_feature))
    return RibStream(points, normals, across, thickness, width_left, width_right, edges.copy(), closed, diagonal)


def _at_vertices(values: np.ndarray, weights: np.ndarray, closed: bool,
                 fallback: np.ndarray | None = None) -> np.ndarray:
    """Per-vertex weighted means of per-edge ``values`` (m,): (m + 1,) open, (m,) closed.

    Where a vertex's weights are all 0 (blocks of zero thickness), ``fallback`` weights are used.
    """
    def means(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        weighted = values * weights
        if closed:
            return weighted + np.roll(weighted, 1), weights + np.roll(weights, 1)
        return (np.concatenate([[0.0], weighted]) + np.concatenate([weighted, [0.0]]),
                np.concatenate([[0.0], weights]) + np.concatenate([weights, [0.0]]))

    sums, totals = means(weights)
    if fallback is not None and np.any(totals <= 0):
        fallback_sums, fallback_totals = means(fallback)
        sums = np.where(totals > 0, sums, fallback_sums)
        totals = np.where(totals > 0, totals, fallback_totals)
    return sums / totals


def section_at(thickness: tuple[float, float] | np.ndarray, width: tuple[float, float] | np.ndarray,
               parameter: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Thickness and width at ``parameter`` s in [0, 1] along an edge from its end values.

    Parameters
    ----------
    thickness : (2, ...) float, mm
        ``h_0``, ``h_1`` at the edge's ends.
    width : (2, ...) float, mm
        ``w_0``, ``w_1`` (one side).
    parameter : float or array, in [0, 1]

    Returns
    -------
    thickness, width : float arrays, mm
        ``h(s) = (1 - s) h_0 + s h_1`` and ``w(s) = ((1 - s) h_0 w_0 + s h_1 w_1) / h(s)``
        (linear where ``h(s)`` is 0), so that ``w h`` is linear in s.
    """
    (first_thickness, last_thickness), (first_width, last_width) = thickness, width
    s = np.asarray(parameter, dtype=float)
    height = (1 - s) * first_thickness + s * last_thickness
    area = (1 - s) * first_thickness * first_width + s * last_thickness * last_width
    linear = (1 - s) * first_width + s * last_width
    positive = height > 0
    return height, np.where(positive, area / np.where(positive, height, 1.0), linear)


def _across(points: np.ndarray, normals: np.ndarray, closed: bool) -> np.ndarray:
    """Unit ``across`` (k, 3): each normal x the mean of the unit directions in and out of the vertex."""
    chords = np.roll(points, -1, axis=0) - points if closed else np.diff(points, axis=0)
    chords = chords / np.linalg.norm(chords, axis=1, keepdims=True)
    if closed:
        incoming, outgoing = np.roll(chords, 1, axis=0), chords
    else:
        incoming = np.vstack([chords[:1], chords])
        outgoing = np.vstack([chords, chords[-1:]])
    direction = _tangent(incoming, normals) + _tangent(outgoing, normals)
    across = np.cross(normals, direction)
    return across / np.linalg.norm(across, axis=1, keepdims=True)


def _tangent(directions: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Unit projections of ``directions`` (k, 3) onto the planes of ``normals`` (k, 3)."""
    projected = directions - np.sum(directions * normals, axis=1, keepdims=True) * normals
    lengths = np.linalg.norm(projected, axis=1, keepdims=True)
    if np.any(lengths < 1e-9):
        raise ValueError("network: a stream edge runs along the surface normal (a folded network)")
    return projected / lengths


def _resized(left: np.ndarray, right: np.ndarray, total: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Side widths (k,) scaled, in proportion, to the full widths ``total`` (k,) (equal halves from 0)."""
    current = left + right
    empty = current <= 0
    share = np.where(empty, 0.5, left / np.where(empty, 1.0, current))
    return share * total, (1 - share) * total
