"""The cell network's settings and its result: a conforming quad-dominant network, split into triangles.

:class:`NetworkSettings` holds the separations and angles every stage reads
(shares of the spacing H, degrees), validated once; :class:`CellNetwork` is
what :func:`kernel.reinforcement.network.build.build_cell_network` returns and
the cell optimization, the rib streams and the solids read. Both are frozen
and hold no geometry code, so the stages depend on them and not on each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class NetworkSettings:
    """Separations and angles of the streamline network, with their rationale.

    Lengths are shares of the spacing H; angles are in degrees.

    Attributes
    ----------
    seed : float
        A seed is kept when no parallel line is within ``seed`` H. Jobard and
        Lefer's d_sep: gaps between parallel lines end up in
        [seed, 1 + seed) H (a new line fits in a gap of 1 + seed); 0.8 keeps
        them within [0.8, 1.8) H.
    stop : float
        A line stops closer than ``stop`` H to a parallel line (d_test = d_sep / 2).
    boundary_seed : float
        No seed closer than this to a boundary within ``boundary_parallel_angle`` of its direction.
    boundary_stop : float
        A line running within ``boundary_parallel_angle`` of the boundary
        stops this close to it, instead of meeting it at a grazing angle (a sliver cell).
    sample : float
        Spacing of the samples the separation tests use (3 % error on ``stop`` H).
    merge : float
        Network edges shorter than this are collapsed (the brief's "merge
        vertices closer than a small fraction of H").
    closing : float
        A line coming back within this of its seed, in its direction, closes into a loop.
    boundary_split : float
        Boundary pieces between nodes longer than this are split evenly
        (their chords lose area on curved boundaries).
    family_angle : float, degrees
        Two lines are of the same family where their directions are within
        this of each other (the other family is 90 degrees away).
    boundary_parallel_angle : float, degrees
        A line or seed is parallel to the boundary within this angle (only
        then does the boundary stop it or reject it).
    corner_angle : float, degrees
        A boundary vertex whose boundary turns by more than this is a corner (always a network vertex).
    straight_angle : float, degrees
        Two edges at a vertex continue each other in a stream when they are
        within this of a straight line (the same traced line: 1.5 times this).
    singular : float
        Lines stop on entering a face at a singular vertex of the field or
        with its centroid within this of one (the field turns fast there);
        the converging lines around it stop on ``stop`` anyway.
    hub_sides : int
        A cell of more sides around a singular vertex is split into a fan
        about it (see :meth:`kernel.reinforcement.network.cells.Cells.add_hubs`).
    """

    seed: float = 0.8
    stop: float = 0.5
    boundary_seed: float = 0.5
    boundary_stop: float = 0.25
    sample: float = 0.25
    merge: float = 0.25
    closing: float = 0.25
    boundary_split: float = 1.5
    family_angle: float = 45.0
    boundary_parallel_angle: float = 20.0
    corner_angle: float = 30.0
    straight_angle: float = 35.0
    singular: float = 0.25
    hub_sides: int = 8

    def __post_init__(self) -> None:
        for name in ("seed", "stop", "boundary_seed", "boundary_stop", "sample", "merge", "closing", "singular"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 < value <= 2):
                raise ValueError(f"{name}: {value!r} (share of H) must lie in (0, 2]")
        if self.stop >= self.seed:
            raise ValueError(f"stop: {self.stop} must be below seed = {self.seed} (lines would stop where they may start)")
        if self.merge >= self.stop:
            raise ValueError(f"merge: {self.merge} must be below stop = {self.stop} (it would collapse whole cells)")
        if not self.boundary_split > 1:
            raise ValueError(f"boundary_split: {self.boundary_split} must exceed 1 (pieces are split into pieces of H)")
        for name in ("family_angle", "boundary_parallel_angle", "corner_angle", "straight_angle"):
            value = getattr(self, name)
            if not 0 < value < 90:
                raise ValueError(f"{name}: {value!r} degrees must lie in (0, 90)")
        if self.hub_sides < 4:
            raise ValueError(f"hub_sides: {self.hub_sides} must be at least 4")


SETTINGS = NetworkSettings()
"""The defaults :func:`kernel.reinforcement.network.build.build_cell_network` uses."""


@dataclass(frozen=True)
class CellNetwork:
    """A conforming quad-dominant cell network, its cells split into triangles.

    Attributes
    ----------
    vertices : (p, 3) float64, mm
        On the input surface.
    source_face : (p,) int64
        The input face each vertex lies on.
    vertex_normals : (p, 3) float64, unit
        The normal of that face.
    triangles : (t, 3) int64
        Oriented like the input faces (their normals agree).
    triangle_cell : (t,) int64
        The polygonal cell each triangle belongs to.
    cell_offsets : (c + 1,) int64
    cell_vertices : (cell_offsets[-1],) int64
        CSR loops: cell i is ``cell_vertices[cell_offsets[i]:cell_offsets[i + 1]]``,
        counter-clockwise about the normal (see :attr:`cells`).
    edges : (e, 2) int64
        Unique undirected edges of the triangles (lower index first).
    is_diagonal : (e,) bool
        Added inside a cell to split it into triangles.
    is_boundary : (e,) bool
        On the boundary of the surface (one triangle).
    triangle_edges : (t, 3) int64
        Edge of side ``(triangles[:, k], triangles[:, (k + 1) % 3])``.
    streams : list of (k,) int64 arrays
        Ordered edge indices of each stream; every non-diagonal edge is in exactly one.
    stream_vertices : list of int64 arrays
        The stream's vertices in order (k + 1 of them; closed streams repeat the first at the end).
    stream_closed : (s,) bool
    spacing : float, mm
        H.
    """

    vertices: np.ndarray
    source_face: np.ndarray
    vertex_normals: np.ndarray
    triangles: np.ndarray
    triangle_cell: np.ndarray
    cell_offsets: np.ndarray
    cell_vertices: np.ndarray
    edges: np.ndarray
    is_diagonal: np.ndarray
    is_boundary: np.ndarray
    triangle_edges: np.ndarray
    streams: list = field(repr=False)
    stream_vertices: list = field(repr=False)
    stream_closed: np.ndarray = field(repr=False)
    spacing: float = 0.0

    @property
    def cells(self) -> list[np.ndarray]:
        """The cells as vertex loops, counter-clockwise about the normal."""
        return [self.cell_vertices[start:stop] for start, stop in zip(self.cell_offsets[:-1], self.cell_offsets[1:])]

    @property
    def cell_sizes(self) -> np.ndarray:
        """Number of vertices (sides) of each cell, (c,) int64."""
        return np.diff(self.cell_offsets)
