"""Procedural rib-reinforcement problems that match the thesis 003 ch. 3 figures.

- :func:`shelf`: a plate on two end supports under a uniform load (Fig. 3.24;
  Table 3.1: diagonal 88.54 mm, 2,400 triangles, h = 4, h_s = 0.5);
- :func:`cantilever_plate`: a plate clamped on one edge and loaded at the
  middle of the opposite one, in its plane (Fig. 3.3a) or across it;
- :func:`bowl`: a spherical cap standing on its bottom under a uniform
  downward load (Table 3.1: diagonal 117.77 mm, 4,779 triangles, h = 2, h_s = 0);
- :func:`pipe`: an open cylinder held at both ends under internal pressure
  (Fig. 3.3c; Table 3.1: diagonal 159.48 mm, 10,409 triangles, h = 2, h_s = 0).

Each returns a :class:`kernel.reinforcement.problem.ShellProblem` in mm, N and MPa;
``resolution`` scales the triangle count (1.0 is the thesis's count).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kernel.reinforcement.problem import ShellProblem, area_load, boundary_loops, point_load
from kernel.reinforcement.settings import PLA, Material


def grid_plate(length: float, width: float, columns: int, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """A rectangle [0, length] x [0, width] in z = 0 as 2 x columns x rows triangles, normals +z.

    The split diagonal alternates like a chequerboard so the mesh has no
    preferred diagonal direction.

    Returns
    -------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    """
    if columns < 1 or rows < 1:
        raise ValueError(f"a plate needs at least one column and one row, got {columns} x {rows}")
    x, y = np.meshgrid(np.linspace(0.0, length, columns + 1), np.linspace(0.0, width, rows + 1), indexing="ij")
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    index = np.arange(x.size).reshape(columns + 1, rows + 1)
    faces = []
    for i in range(columns):
        for j in range(rows):
            a, b, c, d = index[i, j], index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]
            faces += [(a, b, c), (a, c, d)] if (i + j) % 2 == 0 else [(a, b, d), (b, c, d)]
    return vertices, np.array(faces, dtype=np.int64)


def shelf(resolution: float = 1.0, total_load: float = 20.0, cell_size: float = 8.0,
          material: Material = PLA) -> ShellProblem:
    """An 80 x 38 mm shelf, 0.5 mm thick, on its two short ends, under ``total_load`` N downwards."""
    length, width = 80.0, 38.0
    columns, rows = _grid_counts(48, 25, resolution)
    vertices, faces = grid_plate(length, width, columns, rows)
    ends = np.flatnonzero((vertices[:, 0] < 1e-9) | (vertices[:, 0] > length - 1e-9))
    loads = area_load(vertices, faces, total_load / (length * width), (0.0, 0.0, -1.0))
    return ShellProblem(vertices, faces, shell_thickness=0.5, max_thickness=4.0, supports=ends,
                        loads=loads, cell_size=cell_size, material=material)


def cantilever_plate(resolution: float = 1.0, in_plane: bool = True, load: float | None = None,
                     cell_size: float = 10.0, material: Material = PLA) -> ShellProblem:
    """A 100 x 50 mm plate clamped on x <= 12 mm with ``load`` N at the middle of x = 100.

    The supports fix positions only, so the clamp is a band (a single line of
    fixed vertices would leave the plate free to turn about it). In its plane
    the load points along -y (the classic cantilever, Fig. 3.3a, tension and
    compression); across it, along -z (bending). The default ``load`` (N), 200
    in the plane and 10 across, is more than the 0.5 mm shell holds alone.
    """
    load = (200.0 if in_plane else 10.0) if load is None else load
    length, width = 100.0, 50.0
    columns, rows = _grid_counts(40, 20, resolution)
    vertices, faces = grid_plate(length, width, columns, rows)
    clamped = np.flatnonzero(vertices[:, 0] <= 12.0 + 1e-9)
    direction = (0.0, -1.0, 0.0) if in_plane else (0.0, 0.0, -1.0)
    loads = point_load(vertices, (length, width / 2, 0.0), load * np.array(direction))
    return ShellProblem(vertices, faces, shell_thickness=0.5, max_thickness=4.0, supports=clamped,
                        loads=loads, cell_size=cell_size, material=material)


def spherical_cap(radius: float, opening_angle: float, rings: int) -> tuple[np.ndarray, np.ndarray]:
    """A spherical cap about -z, bottom at the origin, as 6 rings^2 triangles, normals towards the centre.

    Parameters
    ----------
    radius : float, mm
    opening_angle : float, degrees
        Polar angle of the rim from the bottom (90 is a hemisphere).
    rings : int
        Concentric vertex rings; ring k holds 6k vertices.
    """
    if rings < 1:
        raise ValueError(f"a cap needs at least one ring, got {rings}")
    planar = [np.zeros((1, 2))]
    for ring in range(1, rings + 1):
        angles = 2 * np.pi * np.arange(6 * ring) / (6 * ring)
        planar.append(ring / rings * np.column_stack([np.cos(angles), np.sin(angles)]))
    disk = np.vstack(planar)
    faces = _ring_faces(rings)
    rho = np.linalg.norm(disk, axis=1)
    polar = np.radians(opening_angle) * rho
    azimuth = np.arctan2(disk[:, 1], disk[:, 0])
    vertices = radius * np.column_stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth),
                                         1.0 - np.cos(polar)])
    return vertices, faces


def bowl(resolution: float = 1.0, total_load: float = 10.0, cell_size: float = 10.0,
         material: Material = PLA) -> ShellProblem:
    """A hemisphere of radius 40 mm (80 x 80 x 40 mm) standing on the vertices within 8 mm of its
    bottom, under ``total_load`` N spread downwards over the surface (its contents)."""
    rings = max(2, int(round(28 * np.sqrt(resolution))))
    vertices, faces = spherical_cap(40.0, 90.0, rings)
    standing = np.flatnonzero((np.linalg.norm(vertices[:, :2], axis=1) <= 8.0) & (vertices[:, 2] < 4.0))
    area = 2 * np.pi * 40.0 ** 2
    loads = area_load(vertices, faces, total_load / area, (0.0, 0.0, -1.0))
    return ShellProblem(vertices, faces, shell_thickness=0.0, max_thickness=2.0, supports=standing,
                        loads=loads, cell_size=cell_size, material=material)


def cylinder(radius: float, length: float, around: int, along: int) -> tuple[np.ndarray, np.ndarray]:
    """An open cylinder about the z axis from z = 0 to ``length``, 2 x around x along triangles, normals out."""
    if around < 3 or along < 1:
        raise ValueError(f"a cylinder needs at least 3 x 1 quads, got {around} x {along}")
    angles = 2 * np.pi * np.arange(around) / around
    heights = np.linspace(0.0, length, along + 1)
    theta, z = np.meshgrid(angles, heights, indexing="ij")
    vertices = np.column_stack([radius * np.cos(theta.ravel()), radius * np.sin(theta.ravel()), z.ravel()])
    index = np.arange(theta.size).reshape(around, along + 1)
    faces = []
    for i in range(around):
        following = (i + 1) % around
        for j in range(along):
            a, b, c, d = index[i, j], index[following, j], index[following, j + 1], index[i, j + 1]
            faces += [(a, b, c), (a, c, d)] if (i + j) % 2 == 0 else [(a, b, d), (b, c, d)]
    return vertices, np.array(faces, dtype=np.int64)


def pipe(resolution: float = 1.0, pressure: float = 0.05, cell_size: float = 12.0,
         material: Material = PLA) -> ShellProblem:
    """A pipe of radius 22 mm and length 145 mm held at both end loops, under internal ``pressure`` MPa."""
    around, along = _grid_counts(72, 72, resolution)
    vertices, faces = cylinder(22.0, 145.0, around, along)
    ends = np.concatenate(boundary_loops(faces))
    loads = area_load(vertices, faces, pressure)
    return ShellProblem(vertices, faces, shell_thickness=0.0, max_thickness=2.0, supports=ends,
                        loads=loads, cell_size=cell_size, material=material)


@dataclass(frozen=True)
class GridCellNetwork:
    """A plate sample's own grid as a cell network: its quads are the cells, split by their diagonals.

    It carries the attributes :func:`kernel.reinforcement.cells.optimize_cells` reads
    from a :class:`kernel.reinforcement.network.cell_network.CellNetwork`; the cells are aligned
    with the plate's axes rather than with a stress field.

    Attributes
    ----------
    vertices : (n, 3) float, mm
    triangles : (m, 3) int
    source_face : (n,) int
        A face of the plate that holds each vertex (the vertices are the plate's own).
    edges : (e, 2) int
    is_diagonal : (e,) bool
        The edges that are neither along x nor along y.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    source_face: np.ndarray
    edges: np.ndarray
    is_diagonal: np.ndarray


def grid_cell_network(problem: ShellProblem) -> GridCellNetwork:
    """The :class:`GridCellNetwork` of a problem on a :func:`grid_plate` (shelf, cantilever plate)."""
    vertices, faces = problem.vertices, problem.faces
    if np.ptp(vertices[:, 2]) > 0:
        raise ValueError("grid_cell_network needs a flat plate in z = 0 (a grid_plate sample)")
    source = np.zeros(len(vertices), dtype=np.int64)
    source[faces.ravel()] = np.repeat(np.arange(len(faces)), 3)
    sides = np.sort(np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    edges = np.unique(sides, axis=0)
    vectors = vertices[edges[:, 1]] - vertices[edges[:, 0]]
    slanted = (np.abs(vectors[:, 0]) > 1e-9) & (np.abs(vectors[:, 1]) > 1e-9)
    return GridCellNetwork(vertices, faces, source, edges, slanted)


def _grid_counts(columns: int, rows: int, resolution: float) -> tuple[int, int]:
    """Grid counts scaled so the triangle count scales by ``resolution`` (> 0)."""
    if not resolution > 0:
        raise ValueError(f"resolution must be > 0, got {resolution!r}")
    scale = np.sqrt(resolution)
    return max(2, int(round(columns * scale))), max(2, int(round(rows * scale)))


def _ring_faces(rings: int) -> np.ndarray:
    """Triangles of :func:`spherical_cap`: a fan about the centre, then each ring zipped to the next by angle.

    Ring k (6k vertices) starts at index 3k(k-1)+1; the centre is vertex 0.
    """
    faces = [(0, 1 + step, 1 + (step + 1) % 6) for step in range(6)]
    for ring in range(2, rings + 1):
        inner_start, inner_count = 3 * (ring - 1) * (ring - 2) + 1, 6 * (ring - 1)
        outer_start, outer_count = 3 * ring * (ring - 1) + 1, 6 * ring
        inner = outer = 0
        while inner < inner_count or outer < outer_count:
            b = inner_start + inner % inner_count
            a = outer_start + outer % outer_count
            advance_outer = inner >= inner_count or (
                outer < outer_count and (outer + 1) / outer_count <= (inner + 1) / inner_count)
            if advance_outer:
                faces.append((b, a, outer_start + (outer + 1) % outer_count))
                outer += 1
            else:
                faces.append((b, a, inner_start + (inner + 1) % inner_count))
                inner += 1
    return np.array(faces, dtype=np.int64)
