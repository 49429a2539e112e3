"""The cell network's entry point: the stages in order, the result compacted, checked and frozen.

Every vertex is a point of an input face (crossings, boundary points, mesh
vertices), so it lies on the surface exactly; triangles are chords of it.
The triangles must form an edge-manifold surface of the input's Euler
characteristic, or the build fails loudly (a kernel failure that a slightly
different H avoids) rather than handing a broken network to the optimizer.
"""

from __future__ import annotations

import math

import numpy as np

from kernel.core.progress import Progress
from kernel.reinforcement.network.cell_network import SETTINGS, CellNetwork, NetworkSettings
from kernel.reinforcement.network.cells import Cells, newell, triangulate_cell
from kernel.reinforcement.network.graph import clean_edges, graph_faces, network_graph
from kernel.reinforcement.network.streams import find_streams
from kernel.reinforcement.network.surface import Surface, shell_size, tracing_surface
from kernel.reinforcement.network.tracing import Tracer, find_singularities, trace_streamlines


def build_cell_network(
    vertices: np.ndarray,
    faces: np.ndarray,
    directions: np.ndarray,
    spacing: float,
    *,
    progress: Progress | None = None,
    settings: NetworkSettings = SETTINGS,
) -> CellNetwork:
    """Conforming quad-dominant cell network of spacing about H along a cross-field (seed 003 §3.6.4).

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        An edge-manifold, consistently oriented triangle mesh (open or closed).
    directions : (m, 3) float
        One unit tangent representative of the cross-field per face; the other
        is ``normal x direction``.
    spacing : float, mm
        H, the target edge length of the cells.
    progress : callable, optional
        ``progress(done, total, message)``.
    settings : NetworkSettings
        Separations and angles (shares of H, degrees).

    Returns
    -------
    CellNetwork

    Raises
    ------
    ValueError
        On a non-manifold or inconsistently oriented mesh, degenerate faces,
        directions of the wrong shape or not tangent, or an H that is not
        positive or larger than the shell (no interior cell possible).
    RuntimeError
        If the streamline graph does not decompose the surface into disks
        (a kernel failure; a different H usually avoids it).
    """
    def report(done: int, message: str) -> None:
        if progress is not None:
            progress(done, 5, message)

    surface = tracing_surface(vertices, faces, directions)
    spacing = float(spacing)
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing: H = {spacing!r} mm, must be a positive finite length")
    size = shell_size(surface)
    if spacing > size:
        raise ValueError(
            f"spacing: H = {spacing:g} mm is larger than the shell (size {size:.3g} mm: twice the largest "
            "distance to its boundary): no interior cell is possible; choose H below that"
        )
    singularities = find_singularities(surface, spacing, settings.singular * spacing)
    report(0, "tracing streamlines")
    lines = trace_streamlines(Tracer(surface, spacing, settings, singularities))
    report(1, f"intersecting {len(lines)} streamlines")
    graph = network_graph(lines, surface, spacing, settings)
    kept = clean_edges(graph)
    report(2, "extracting cells")
    cells = Cells(graph, kept, graph_faces(graph, kept, surface), surface)
    cells.collapse_short_edges(settings.merge * spacing)
    cells.add_hubs(surface, singularities.vertices, settings)
    report(3, "splitting cells into triangles")
    network = _assemble(cells, surface, spacing, settings)
    _check_decomposition(network, surface)
    report(5, f"{len(network.cell_offsets) - 1} cells, {len(network.streams)} streams")
    return network


def _assemble(cells: Cells, surface: Surface, spacing: float, settings: NetworkSettings) -> CellNetwork:
    """Compact the cells, split them into triangles, find edges and streams."""
    loops = cells.live_loops()
    used = np.unique(np.concatenate([np.array(loop) for loop in loops])) if loops else np.empty(0, dtype=np.int64)
    renumber = np.full(len(cells.position), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    vertices, source_face, normals = cells.position[used], cells.face[used], cells.normal[used]
    triangles, triangle_cell, diagonals = [], [], set()
    for cell_index, loop in enumerate(loops):
        corners = renumber[np.array(loop)]
        for triangle in triangulate_cell(vertices[corners], newell(vertices[corners])
                                          / max(np.linalg.norm(newell(vertices[corners])), 1e-300)):
            triangles.append(corners[list(triangle)])
            triangle_cell.append(cell_index)
            for a, b in ((triangle[0], triangle[1]), (triangle[1], triangle[2]), (triangle[2], triangle[0])):
                if (b - a) % len(loop) not in (1, len(loop) - 1):
                    diagonals.add((min(corners[a], corners[b]), max(corners[a], corners[b])))
    triangles = np.array(triangles, dtype=np.int64).reshape(-1, 3)
    sides = np.stack([triangles, np.roll(triangles, -1, axis=1)], axis=2).reshape(-1, 2)
    edges, side_edge, side_count = np.unique(np.sort(sides, axis=1), axis=0, return_inverse=True, return_counts=True)
    side_edge = side_edge.reshape(-1)
    is_diagonal = np.array([(int(a), int(b)) in diagonals for a, b in edges], dtype=bool)
    is_boundary = side_count == 1
    labels = np.array([cells.label.get((min(used[a], used[b]), max(used[a], used[b])), -1 - len(cells.label))
                       for a, b in edges], dtype=np.int64)
    streams, stream_vertices, closed = find_streams(vertices, normals, edges, ~is_diagonal, labels, settings)
    offsets = np.concatenate([[0], np.cumsum([len(loop) for loop in loops])]).astype(np.int64)
    streams = [_frozen(stream) for stream in streams]
    stream_vertices = [_frozen(stream) for stream in stream_vertices]
    cell_vertices = renumber[np.concatenate([np.array(loop) for loop in loops])] if loops else np.empty(0, dtype=np.int64)
    return CellNetwork(
        vertices=_frozen(vertices), source_face=_frozen(source_face), vertex_normals=_frozen(normals),
        triangles=_frozen(triangles), triangle_cell=_frozen(np.array(triangle_cell, dtype=np.int64)),
        cell_offsets=_frozen(offsets), cell_vertices=_frozen(cell_vertices), edges=_frozen(edges.astype(np.int64)),
        is_diagonal=_frozen(is_diagonal), is_boundary=_frozen(is_boundary),
        triangle_edges=_frozen(side_edge.reshape(-1, 3).astype(np.int64)), streams=streams,
        stream_vertices=stream_vertices, stream_closed=_frozen(closed), spacing=spacing,
    )


def _frozen(array: np.ndarray) -> np.ndarray:
    """A read-only copy (the network is immutable)."""
    value = np.array(array)
    value.setflags(write=False)
    return value


def _check_decomposition(network: CellNetwork, surface: Surface) -> None:
    """RuntimeError unless the triangles form an edge-manifold surface of the input's Euler characteristic."""
    side_count = np.bincount(network.triangle_edges.reshape(-1), minlength=len(network.edges))
    euler = len(network.vertices) - len(network.edges) + len(network.triangles)
    if side_count.max(initial=0) > 2 or euler != surface.euler or not len(network.triangles):
        raise RuntimeError(
            f"cell network: the streamlines did not decompose the surface into cells (Euler characteristic "
            f"{euler}, surface {surface.euler}; an edge in {int(side_count.max(initial=0))} triangles); "
            f"try a slightly different spacing H = {network.spacing:g} mm"
        )
