"""The reinforced shell as one watertight triangle mesh (thesis 003 §3.7 "Inflation", Fig. 3.14b).

The pieces are the shell slab (the input surface and its offset by ``h_s``
along the vertex normals, walls along an open shell's boundary; none when
``h_s = 0``) and one sweep per rib of :func:`kernel.reinforcement.streams.rib_streams`
through its sections (:mod:`kernel.reinforcement.sections`, split points moved
onto the surface), its quads split along parallel diagonals and its ends
capped. They are fused by one batched manifold3d union
(:func:`kernel.mesh.manifold.union`), not a loop of pairwise unions; on an open
shell the result is intersected with the shell's outline prism, which trims
ribs hanging over the boundary. On a flat shell the ribs hold the optimizer's
volume within the corner terms of (3.1) (:func:`corner_volume`); the bound on
curved shells and its measurements: ``docs/notes/reinforcement.md``.

Units: mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import manifold3d
import numpy as np
import trimesh

from kernel.core.errors import GeometryError
from kernel.core.files import atomic_write
from kernel.mesh.manifold import to_arrays, to_manifold, union
from kernel.core.tolerances import TOLERANCES
from kernel.reinforcement.placement import rib_placement
from kernel.reinforcement.problem import ShellProblem, vertex_normals
from kernel.reinforcement.sections import (
    RIB_SECTION_TOLERANCES,
    SIDE_SPLITS,
    RibSections,
    RibSectionTolerances,
    ShellSurface,
    section_corners,
    swept_sections,
)
from kernel.reinforcement.streams import RibStream, rib_streams


@dataclass(frozen=True)
class RibPieces:
    """The solids to fuse, each a closed manifold3d solid.

    Attributes
    ----------
    shell : manifold3d.Manifold or None
        The shell slab; None when ``h_s = 0``.
    ribs : list of manifold3d.Manifold
        One sweep per rib, in the order of the streams.
    outline : manifold3d.Manifold or None
        The region over an open shell that the ribs are trimmed to: the
        surface's prism along the normals from one margin below it to two
        margins above the tallest rib (margin: the largest of the tallest rib,
        ``h_s`` and 1 mm). A rib's rectangle reaches past its edge's ends by
        its width, and wide ribs meeting the boundary at an angle would hang
        over it. None for a closed shell or no ribs.
    clamped_sections : int
        Section sides whose width the sharp-turn check scaled down.
    largest_base_gap : float, mm
        Largest height of a rib's bottom corner above the shell's top
        (negative: every corner is inside the slab). Large positive values
        come from wide ribs on the convex side of a curved shell, whose flat
        base leaves the surface by ``kappa w^2 / 2`` at its edges (the pipe's
        8 mm wide blocks at resolution 0.3: 1.1 mm).
    """

    shell: manifold3d.Manifold | None
    ribs: list = field(repr=False)
    outline: manifold3d.Manifold | None = None
    clamped_sections: int = 0
    largest_base_gap: float = 0.0

    @property
    def solids(self) -> list[manifold3d.Manifold]:
        """All pieces, the shell first."""
        return ([self.shell] if self.shell is not None else []) + list(self.ribs)


@dataclass(frozen=True)
class RibMesh:
    """The reinforced shell as one watertight mesh.

    The mesh is manifold3d's: every edge in exactly two faces of the indexed
    mesh. Where rib tops are coplanar (every rib at ``h_max``), the union keeps
    a few distinct vertices closer than 1e-8 mm (zero-width features of its
    symbolic perturbation); a reader that merges vertices by position at that
    scale, as STL readers must, sees a handful of non-manifold edges there (6
    on the shelf). 3MF keeps the indexing.

    Attributes
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64
        Outward, counter-clockwise seen from outside.
    manifold : manifold3d.Manifold
        The same solid.
    volume : float, mm^3
    shell_volume : float, mm^3
        The slab's own volume (0 without a shell).
    rib_volume : float, mm^3
        ``volume - shell_volume``: the material the ribs add.
    streams : list of RibStream
        The ribs that were swept.
    bodies : int
        Connected pieces of the solid (1 when everything is fused).
    clamped_sections : int
        See :class:`RibPieces`.
    largest_base_gap : float, mm
        See :class:`RibPieces`.
    """

    vertices: np.ndarray
    faces: np.ndarray
    manifold: manifold3d.Manifold = field(repr=False)
    volume: float
    shell_volume: float
    rib_volume: float
    streams: list = field(repr=False)
    bodies: int = 1
    clamped_sections: int = 0
    largest_base_gap: float = 0.0

    def as_trimesh(self) -> trimesh.Trimesh:
        """The mesh as a :class:`trimesh.Trimesh` (not processed)."""
        return trimesh.Trimesh(self.vertices, self.faces, process=False)

    def write_stl(self, path: str | Path) -> Path:
        """Write a binary STL (mm) at ``path``; nothing is left there if it fails. Returns the path."""
        return self._write(path, ".stl")

    def write_3mf(self, path: str | Path) -> Path:
        """Write a 3MF (mm) at ``path``; nothing is left there if it fails. Returns the path."""
        return self._write(path, ".3mf")

    def _write(self, path: str | Path, suffix: str) -> Path:
        path = Path(path)
        if path.suffix.lower() != suffix:
            raise ValueError(f"path: {str(path)!r} must end in {suffix}")
        mesh = self.as_trimesh()
        return atomic_write(path, lambda temporary: mesh.export(temporary, file_type=suffix[1:]))


# ---------------------------------------------------------------------------
# The shell slab


def shell_slab(vertices: np.ndarray, faces: np.ndarray, thickness: float, *,
               start: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The shell as a closed slab: the surface, its offset and side walls along the boundary.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        A consistently oriented, edge-manifold surface; the slab grows along its normals.
    thickness : float, mm
        ``h_s`` > 0; each vertex is offset by it along its area-weighted normal.
    start : float, mm, default 0
        Offset of the slab's bottom from the surface along the same normals.

    Returns
    -------
    V : (2n, 3) float, mm
        The bottom's vertices (the surface when ``start`` is 0), then the top's.
    F : (2m + 2b, 3) int
        Outward faces: the top, the reversed bottom, two triangles per
        boundary edge (b of them).
    """
    if not (math.isfinite(thickness) and thickness > 0):
        raise ValueError(f"thickness: {thickness!r} mm, a slab needs a positive shell thickness")
    if not math.isfinite(start):
        raise ValueError(f"start: {start!r} mm, must be a finite offset")
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    count = len(vertices)
    normals = vertex_normals(vertices, faces)
    bottom = vertices + start * normals
    top = vertices + (start + thickness) * normals
    a, b = _boundary_edges(faces).T
    walls = np.vstack([np.column_stack([a, b, b + count]), np.column_stack([a, b + count, a + count])])
    return np.vstack([bottom, top]), np.vstack([faces + count, faces[:, ::-1], walls])


def _boundary_edges(faces: np.ndarray) -> np.ndarray:
    """(b, 2) int: the directed boundary edges of a consistently oriented surface (surface on their left)."""
    starts, ends = faces.ravel(), np.roll(faces, -1, axis=1).ravel()
    directed = set(zip(starts.tolist(), ends.tolist()))
    return np.array([(a, b) for a, b in zip(starts.tolist(), ends.tolist()) if (b, a) not in directed],
                    dtype=np.int64).reshape(-1, 2)


# ---------------------------------------------------------------------------
# Sweeps


def sweep_mesh(sections: RibSections, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(V, F)`` of a rib's sweep: (4K, 3) corners and outward triangles (quads, caps when open).

    Where the normals twist about an edge its quads are not planar. Opposite
    quads (left and right, bottom and top) are split along parallel diagonals
    (from the start's bottom to the end's top, from the start's right to the
    end's left), so that each pair stays apart by the interpolated width or
    height: with crossed diagonals a 10 um wide, 2 mm tall rib twisted by
    0.3 rad folds through itself.
    """
    count = len(sections.centers)
    vertices = section_corners(sections, scale).reshape(-1, 3)
    start = np.arange(count if sections.closed else count - 1)
    end = (start + 1) % count
    faces = []
    for corner in range(4):
        following = (corner + 1) % 4
        quads = np.column_stack([4 * start + corner, 4 * start + following, 4 * end + following, 4 * end + corner])
        faces += [quads[:, list(triangle)] for triangle in SIDE_SPLITS[corner]]
    if not sections.closed:
        last = 4 * (count - 1)
        faces.append(np.array([[0, 2, 1], [0, 3, 2], [last, last + 1, last + 2], [last, last + 2, last + 3]]))
    return vertices, np.vstack(faces).astype(np.int64)


def _base_gap(surface: ShellSurface | None, sections: RibSections, corners: np.ndarray, shell_thickness: float) -> float:
    """Largest height of the sweep's bottom corners above the shell's top (see :class:`RibPieces`)."""
    if surface is None:
        return -math.inf
    bottom = corners[:, :2].reshape(-1, 3)
    normals = np.repeat(sections.normals, 2, axis=0)
    _, faces, weights = surface.closest(bottom)
    top = surface.offset_points(faces, weights, shell_thickness)
    return float(np.max(np.sum((bottom - top) * normals, axis=1)))


# ---------------------------------------------------------------------------
# Public entry points


def rib_pieces(shell_vertices: np.ndarray, shell_faces: np.ndarray, shell_thickness: float, ribs: list[RibStream],
               *, tolerances: RibSectionTolerances = RIB_SECTION_TOLERANCES) -> RibPieces:
    """The shell slab and one closed sweep per rib, not yet fused.

    Parameters
    ----------
    shell_vertices : (n, 3) float, mm
    shell_faces : (m, 3) int
        The shell's surface, consistently oriented; ribs stand on the side of
        its normals (their own ``normals``).
    shell_thickness : float, mm
        ``h_s`` >= 0; no slab when 0.
    ribs : list of RibStream
    tolerances : RibSectionTolerances

    Raises
    ------
    ValueError
        On a negative shell thickness.
    GeometryError
        When a sweep or the slab is not a valid manifold, or a section turns over.
    """
    if not (math.isfinite(shell_thickness) and shell_thickness >= 0):
        raise ValueError(f"shell_thickness: {shell_thickness!r} mm, must be >= 0")
    surface = ShellSurface(shell_vertices, shell_faces, tolerances)
    shell = None
    if shell_thickness > 0:
        shell = to_manifold(*shell_slab(shell_vertices, shell_faces, shell_thickness), "shell slab")
    outline = None
    if ribs and len(_boundary_edges(np.asarray(shell_faces, dtype=np.int64))):
        margin = max(max(float(np.max(rib.thickness)) for rib in ribs), shell_thickness, 1.0)
        outline = to_manifold(*shell_slab(shell_vertices, shell_faces, shell_thickness + 3 * margin, start=-margin),
                              "shell outline")
    solids, clamped, gap = [], 0, -math.inf
    for what, sections, scale in swept_sections(ribs, surface, shell_thickness, tolerances):
        clamped += int(np.sum(scale < 1))
        vertices, faces = sweep_mesh(sections, scale)
        gap = max(gap, _base_gap(surface, sections, vertices.reshape(-1, 4, 3), shell_thickness))
        solid = to_manifold(vertices, faces, what)
        if solid.volume() <= 0:
            raise GeometryError(f"{what}: the sweep is inside out (volume {solid.volume():.3g} mm^3)")
        solids.append(solid)
    return RibPieces(shell, solids, outline, clamped, gap)


def fuse(pieces: RibPieces, ribs: list[RibStream]) -> RibMesh:
    """One batched union of ``pieces`` (:func:`kernel.mesh.manifold.union`), trimmed to their outline.

    Raises GeometryError when manifold3d reports an error or the result is empty.
    """
    solids = pieces.solids
    if not solids:
        raise GeometryError("rib solid: nothing to fuse (no shell and no ribs)")
    try:
        solid = union(solids)
        if pieces.outline is not None:
            solid = solid ^ pieces.outline
    except Exception as err:  # manifold3d raises plain RuntimeErrors
        raise GeometryError(f"rib solid: the union of {len(solids)} pieces failed ({err})") from err
    if solid.status() != manifold3d.Error.NoError or solid.is_empty():
        raise GeometryError(f"rib solid: the union of {len(solids)} pieces is invalid ({solid.status().name})")
    vertices, faces = to_arrays(solid)
    shell_volume = float(pieces.shell.volume()) if pieces.shell is not None else 0.0
    volume = float(solid.volume())
    bodies = sum(1 for piece in solid.decompose() if piece.volume() > TOLERANCES.interference_volume)
    return RibMesh(vertices, faces, solid, volume, shell_volume, volume - shell_volume, list(ribs), bodies,
                   pieces.clamped_sections, pieces.largest_base_gap)


def rib_solid(shell_vertices: np.ndarray, shell_faces: np.ndarray, shell_thickness: float, ribs: list[RibStream],
              *, tolerances: RibSectionTolerances = RIB_SECTION_TOLERANCES) -> RibMesh:
    """The shell slab and the ribs' sweeps fused into one watertight mesh (see :func:`rib_pieces`)."""
    return fuse(rib_pieces(shell_vertices, shell_faces, shell_thickness, ribs, tolerances=tolerances), ribs)


def rib_solid_mesh(problem: ShellProblem, network, design, *, min_feature: float = 0.0,
                   drop_traces: bool | None = None, placement: str = "auto",
                   tolerances: RibSectionTolerances = RIB_SECTION_TOLERANCES) -> RibMesh:
    """The reinforced shell of an optimized design as one watertight mesh (§3.7 "Inflation").

    Parameters
    ----------
    problem : ShellProblem
        Its surface and ``shell_thickness`` make the slab.
    network : kernel.reinforcement.network.cell_network.CellNetwork
    design : kernel.reinforcement.cells.CellDesign
        Optimized on ``network`` (:func:`kernel.reinforcement.pipeline.reinforce`).
    min_feature : float, mm, default 0
        Smallest wall the printer makes (:func:`kernel.reinforcement.streams.rib_streams`).
    drop_traces : bool, optional
        Whether ``min_feature`` drops ribs that carry only the width floor's
        trace. Default: when there is a shell (``h_s > 0``) to join what is
        left; without one the traces hold the ribs together and are kept.
    placement : str, default "auto"
        ``"standing"`` ribs on the shell's top, ``"centered"`` ribs across it,
        or ``"auto"``: the one the design suits (:func:`kernel.reinforcement.placement.rib_placement`).
    tolerances : RibSectionTolerances

    Returns
    -------
    RibMesh

    Raises
    ------
    ValueError
        On a bad ``min_feature`` or ``placement``, or a design not made on ``network``.
    GeometryError
        When a piece or the union is invalid.
    """
    if drop_traces is None:
        drop_traces = problem.shell_thickness > 0
    centered = rib_placement(design, problem.shell_thickness, placement) == "centered"
    ribs = rib_streams(network, design, min_feature=min_feature, drop_traces=drop_traces, centered=centered)
    return rib_solid(problem.vertices, problem.faces, problem.shell_thickness, ribs, tolerances=tolerances)


def corner_volume(design) -> float:
    """``Q = sum l w h - V``, mm^3: the corner terms of (3.1), the tolerance of the solid's rib volume.

    ``sum l w h`` runs over the design's blocks (edge length, width,
    thickness) and ``V`` is the design's volume (3.1). The ribs of
    :func:`rib_solid_mesh` on a flat shell hold ``V`` within ``Q`` (see "Volume"
    in the module notes).
    """
    beams = design.beams
    first_order = np.sum(np.asarray(design.width) * np.asarray(design.thickness) * beams.edge_length[beams.block_edge])
    return float(first_order - design.volume)
