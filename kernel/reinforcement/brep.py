"""The reinforced shell as one B-rep solid (thesis 003 §3.7 "Inflation"): planar faces sewn, then fused once.

The B-rep counterpart of :mod:`kernel.reinforcement.mesh`, for CAD (STEP) and
FreeCAD: the same ribs with the same sections (:mod:`kernel.reinforcement.sections`)
on the ribs' own chords. The shell slab is the cell network's triangles, their
offset by ``h_s`` and side walls, sewn from planar polygons into a solid whose
coplanar faces are merged before the fuse (a rib's centre line over an edge of
the slab's top is a coincidence OCCT's boolean handles badly). Each rib is
sewn from planar quads (two triangles where one is twisted) and end caps; an
end on the boundary has its corners moved back onto the slab's wall instead
of a trim boolean. :mod:`kernel.reinforcement.fuse` fuses and checks them. The
B-rep follows the network's flat triangles, not the input surface
(:attr:`RibBrep.chordal_error`). Details and measurements:
``docs/notes/reinforcement.md``.

Units: mm, mm^3, seconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import build123d as bd
import numpy as np
import trimesh
from OCP.BRepBuilderAPI import (
    BRepBuilderAPI_MakeFace,
    BRepBuilderAPI_MakePolygon,
    BRepBuilderAPI_MakeSolid,
    BRepBuilderAPI_Sewing,
)
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.gp import gp_Pnt
from OCP.ShapeFix import ShapeFix_Solid
from OCP.TopAbs import TopAbs_SHELL
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS
from scipy.spatial import cKDTree

from kernel.core.errors import GeometryError
from kernel.core.files import ExportError
from kernel.brep.export import read_step_bodies
from kernel.brep.export import write_step as write_step_bodies
from kernel.reinforcement.fuse import finish, fuse_checked, unified_faces
from kernel.reinforcement.placement import rib_placement
from kernel.reinforcement.streams import RibStream, rib_streams
from kernel.reinforcement.problem import ShellProblem
from kernel.reinforcement.sections import (
    RIB_SECTION_TOLERANCES,
    SIDE_SPLITS,
    RibSectionTolerances,
    section_corners,
    swept_sections,
)
from kernel.core.tolerances import TOLERANCES


@dataclass(frozen=True)
class RibBrepTolerances:
    """The tolerances of the B-rep construction, with their rationale.

    Attributes
    ----------
    sections : RibSectionTolerances
        The rib sections' lengths and shares (overlap into the shell, end
        overlap, floors, sharp-turn clamp, thickness splits): the mesh's, so
        that the two solids agree.
    planarity : float, mm
        A quad whose corners lie within this of their mean plane is tried as
        one planar face (OCCT has the last word: a quad it finds not planar
        becomes two triangles): OCCT's confusion tolerance, 1e-7 mm, so that
        the face's edges lie on its plane within the tolerance they carry.
    sewing : float, mm
        Sewing tolerance: :attr:`kernel.core.tolerances.Tolerances.distance`. The
        faces share their corners exactly (the same floats), so it only has to
        absorb rounding; it is far below the thinnest rib (a 5 um trace is
        5000 times as wide).
    volume : float
        Relative agreement required between the volume of a STEP file read
        back and the solid's (STEP carries 15 significant digits; the re-read
        volume agrees to about 1e-12).
    fuse_volume : float
        Relative agreement required between the fused solid's volume and
        the mesh union of its pieces (:func:`kernel.reinforcement.fuse.mesh_union_volume`: 3e-15 on the
        shelf, 7e-6 on the bowl); one lost rib of the shelf's 67 is 3e-3.
    """

    sections: RibSectionTolerances = RIB_SECTION_TOLERANCES
    planarity: float = 1e-7
    sewing: float = TOLERANCES.distance
    volume: float = 1e-6
    fuse_volume: float = 1e-4

    def __post_init__(self):
        if not isinstance(self.sections, RibSectionTolerances):
            raise TypeError(f"sections: {self.sections!r}, must be a RibSectionTolerances")
        for name in ("planarity", "sewing", "volume", "fuse_volume"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: {value!r}, must be positive")


RIB_BREP_TOLERANCES = RibBrepTolerances()
"""The defaults."""


@dataclass(frozen=True)
class RibBrepPieces:
    """The solids to fuse, each a valid closed build123d solid.

    Attributes
    ----------
    shell : build123d.Solid or None
        The shell slab, its coplanar triangles merged; None when ``h_s = 0``.
    ribs : list of build123d.Solid
        One solid per rib, in the order of ``streams``.
    streams : list of RibStream
    clamped_sections : int
        Section sides whose width the sharp-turn clamp narrowed.
    """

    shell: bd.Solid | None
    ribs: list = field(repr=False)
    streams: list = field(repr=False, default_factory=list)
    clamped_sections: int = 0

    @property
    def solids(self) -> list[bd.Solid]:
        """All pieces to fuse, the shell first."""
        return ([self.shell] if self.shell is not None else []) + list(self.ribs)

    @property
    def shell_volume(self) -> float:
        """mm^3: the slab's own volume (0 without a shell)."""
        return float(self.shell.volume) if self.shell is not None else 0.0


@dataclass(frozen=True)
class RibBrep:
    """The reinforced shell as one valid B-rep solid.

    Attributes
    ----------
    solid : build123d.Solid
        Valid (``BRepCheck_Analyzer``), one solid, same-domain faces unified.
    volume : float, mm^3
    shell_volume : float, mm^3
        The slab's own volume (0 without a shell).
    rib_volume : float, mm^3
        ``volume - shell_volume``: the material the ribs add.
    seconds : dict[str, float]
        Wall time of "pieces" (building and sewing the slab and the ribs),
        "fuse" (the batched fuse of the ribs, then the slab, and the volume
        check of :func:`fuse_checked`) and "finish" (unifying faces, the
        checks).
    streams : list of RibStream
        The ribs that were built.
    chordal_error : float, mm
        Largest distance of the network's edge midpoints and triangle
        centroids from the input surface (see "Chordal error" in the module
        notes); NaN when it was built without the input surface.
    clamped_sections : int
        See :class:`RibBrepPieces`.
    """

    solid: bd.Solid = field(repr=False)
    volume: float
    shell_volume: float
    rib_volume: float
    seconds: dict
    streams: list = field(repr=False, default_factory=list)
    chordal_error: float = math.nan
    clamped_sections: int = 0

    @property
    def total_seconds(self) -> float:
        """The construction's wall time, s."""
        return float(sum(self.seconds.values()))


# ---------------------------------------------------------------------------
# Faces and sewing


def _polygon_face(corners: np.ndarray, what: str):
    """A planar ``TopoDS_Face`` bounded by ``corners`` (k, 3), in order (k >= 3)."""
    face = _polygon_face_or_none(corners)
    if face is None:
        raise GeometryError(f"{what}: a face's corners {np.round(corners, 6).tolist()} are degenerate or not planar")
    return face


def _polygon_face_or_none(corners: np.ndarray):
    """A planar face bounded by ``corners`` (k, 3), or None when OCCT finds them degenerate or not planar."""
    polygon = BRepBuilderAPI_MakePolygon()
    for corner in corners:
        polygon.Add(gp_Pnt(float(corner[0]), float(corner[1]), float(corner[2])))
    polygon.Close()
    if not polygon.IsDone():
        return None
    maker = BRepBuilderAPI_MakeFace(polygon.Wire(), True)
    return maker.Face() if maker.IsDone() else None


def _quad_faces(quad: np.ndarray, split: tuple[tuple[int, ...], tuple[int, ...]], tolerance: float,
                what: str) -> list:
    """One face for a planar quad (4, 3), else the two triangles ``split`` (corner indices)."""
    normal = np.cross(quad[2] - quad[0], quad[3] - quad[1])
    length = np.linalg.norm(normal)
    if length > 0 and np.max(np.abs((quad - quad.mean(axis=0)) @ (normal / length))) <= tolerance:
        face = _polygon_face_or_none(quad)
        if face is not None:
            return [face]
    return [_polygon_face(quad[list(triangle)], what) for triangle in split]


def _sewn_solid(faces: list, tolerances: RibBrepTolerances, what: str) -> bd.Solid:
    """Sew ``faces`` into one closed shell and make it an outward-oriented valid solid."""
    sewing = BRepBuilderAPI_Sewing(tolerances.sewing)
    for face in faces:
        sewing.Add(face)
    try:
        sewing.Perform()
        sewn = sewing.SewedShape()
    except Exception as err:  # OCP raises Standard_Failure subclasses
        raise GeometryError(f"{what}: sewing its {len(faces)} faces failed ({err})") from err
    shells = []
    explorer = TopExp_Explorer(sewn, TopAbs_SHELL)
    while explorer.More():
        shells.append(TopoDS.Shell(explorer.Current()))
        explorer.Next()
    if len(shells) != 1 or sewing.NbFreeEdges() > 0:
        raise GeometryError(f"{what}: its {len(faces)} faces sew into {len(shells)} shells with "
                            f"{sewing.NbFreeEdges()} free edges, not one closed shell; check the network for folds")
    fix = ShapeFix_Solid(BRepBuilderAPI_MakeSolid(shells[0]).Solid())
    fix.Perform()
    solid = bd.Solid(fix.Solid())
    if not BRepCheck_Analyzer(solid.wrapped).IsValid() or not solid.volume > 0:
        raise GeometryError(f"{what}: OCCT reports the sewn solid invalid (volume {solid.volume:.6g} mm^3)")
    return solid


# ---------------------------------------------------------------------------
# The shell slab


def shell_slab_brep(network, shell_thickness: float, *, start: float = 0.0,
                    tolerances: RibBrepTolerances = RIB_BREP_TOLERANCES) -> bd.Solid:
    """The shell as a closed slab on the network: its triangles, their offset and side walls.

    Parameters
    ----------
    network : kernel.reinforcement.network.cell_network.CellNetwork
        Its ``vertices`` (p, 3) mm, unit ``vertex_normals`` (p, 3),
        consistently oriented ``triangles`` (t, 3), ``edges`` (e, 2) and
        ``is_boundary`` (e,).
    shell_thickness : float, mm
        ``h_s`` > 0: the top is the bottom offset by it along the normals.
    start : float, mm, default 0
        Offset of the bottom from the network along the same normals.
    tolerances : RibBrepTolerances

    Returns
    -------
    build123d.Solid
        Valid, outward, with 2t + b faces (b boundary edges) before coplanar
        ones are merged.

    Raises
    ------
    ValueError
        On a thickness that is not positive or a start that is not finite.
    GeometryError
        When the faces do not sew into one closed valid solid.
    """
    if not (math.isfinite(shell_thickness) and shell_thickness > 0):
        raise ValueError(f"shell_thickness: {shell_thickness!r} mm, a slab needs a positive shell thickness")
    if not math.isfinite(start):
        raise ValueError(f"start: {start!r} mm, must be a finite offset")
    vertices = np.asarray(network.vertices, dtype=float)
    normals = np.asarray(network.vertex_normals, dtype=float)
    triangles = np.asarray(network.triangles, dtype=np.int64)
    bottom = vertices + start * normals
    top = vertices + (start + shell_thickness) * normals
    what = "shell slab" if start == 0 else "shell outline"
    faces = [_polygon_face(top[triangle], what) for triangle in triangles]
    faces += [_polygon_face(bottom[triangle[::-1]], what) for triangle in triangles]
    boundary = np.asarray(network.edges, dtype=np.int64)[np.asarray(network.is_boundary, dtype=bool)]
    for first, second in _oriented(triangles, boundary).tolist():
        wall = np.array([bottom[first], bottom[second], top[second], top[first]])
        faces += _quad_faces(wall, ((0, 1, 2), (0, 2, 3)), tolerances.planarity, what)
    slab = _sewn_solid(faces, tolerances, what)
    return bd.Solid(unified_faces(slab.wrapped))


def _oriented(triangles: np.ndarray, boundary: np.ndarray) -> np.ndarray:
    """The boundary edges (b, 2) as directed in their triangle (the surface on their left)."""
    directed = set(zip(triangles.ravel().tolist(), np.roll(triangles, -1, axis=1).ravel().tolist()))
    return np.array([(a, b) if (a, b) in directed else (b, a) for a, b in boundary.tolist()],
                    dtype=np.int64).reshape(-1, 2)


# ---------------------------------------------------------------------------
# Rib solids


@dataclass(frozen=True)
class _BoundaryWall:
    """The shell's side wall at a boundary vertex (internal): the planes of its two boundary edges."""

    point: np.ndarray  # (3,) the vertex
    outward: np.ndarray  # (2, 3) unit outward normals of the incoming and outgoing edge's wall planes
    convex: bool  # the shell's corner there is at most 180 degrees: inside means inside both planes


def _boundary_walls(network) -> dict[tuple, _BoundaryWall]:
    """The walls at the network's boundary vertices, by vertex coordinates (a tuple of 3 floats)."""
    vertices = np.asarray(network.vertices, dtype=float)
    normals = np.asarray(network.vertex_normals, dtype=float)
    boundary = np.asarray(network.edges, dtype=np.int64)[np.asarray(network.is_boundary, dtype=bool)]
    incoming, outgoing = {}, {}
    for first, second in _oriented(np.asarray(network.triangles, dtype=np.int64), boundary).tolist():
        # The surface lies on the edge's left seen from the normals: (second - first) x normal points out.
        outward = np.cross(vertices[second] - vertices[first], normals[first] + normals[second])
        outward /= np.linalg.norm(outward)
        outgoing[first], incoming[second] = (outward, second), (outward, first)
    walls = {}
    for vertex in set(incoming) & set(outgoing):
        (into, previous), (out, following) = incoming[vertex], outgoing[vertex]
        turn = np.cross(vertices[vertex] - vertices[previous], vertices[following] - vertices[vertex])
        walls[tuple(vertices[vertex].tolist())] = _BoundaryWall(
            vertices[vertex], np.array([into, out]), bool(turn @ normals[vertex] >= 0))
    return walls


def _flush(corners: np.ndarray, end: int, inner: int, wall: _BoundaryWall) -> np.ndarray:
    """The end section ``end``'s corners outside ``wall`` moved back along their rails onto it.

    Each corner of the end section moves along the line from the corner of
    section ``inner`` (the next one in) until it is inside both wall planes
    (a convex corner of the shell) or one of them (a reflex corner), never
    further than a share of the rail. The cap of a rib that ends on the boundary then
    lies on the wall, as the mesh's trim to its outline leaves it (see "Flush ends").
    """
    moved = corners.copy()
    for corner in range(4):
        point, rail = corners[end, corner], corners[end, corner] - corners[inner, corner]
        outside = (point - wall.point) @ wall.outward.T  # (2,) signed distances, positive outside
        along = rail @ wall.outward.T  # (2,) how fast the rail leaves each plane
        crossing = (outside > 0) & (along > 0)
        if not np.any(crossing) or (not wall.convex and not np.all(outside > 0)):
            continue
        backs = outside[crossing] / along[crossing]  # shares of the rail back to each plane
        back = float(np.max(backs) if wall.convex else np.min(backs))
        if back < 0.5:
            moved[end, corner] = point - back * rail
    return moved


def _rib_faces(corners: np.ndarray, closed: bool, tolerances: RibBrepTolerances, what: str) -> list:
    """The faces of a rib from its section corners (k, 4, 3): one quad or two triangles per side of each part.

    Corners are numbered as in :mod:`kernel.reinforcement.mesh` (0 bottom right, 1
    bottom left, 2 top left, 3 top right); a twisted quad is split along the
    diagonals of :func:`kernel.reinforcement.mesh.sweep_mesh` (parallel on opposite sides).
    """
    count = len(corners)
    start = np.arange(count if closed else count - 1)
    end = (start + 1) % count
    faces = []
    for first, second in zip(start.tolist(), end.tolist()):
        for corner in range(4):
            following = (corner + 1) % 4
            quad = np.array([corners[first, corner], corners[first, following], corners[second, following],
                             corners[second, corner]])
            faces += _quad_faces(quad, SIDE_SPLITS[corner], tolerances.planarity, what)
    if not closed:
        faces += _quad_faces(corners[0][[0, 3, 2, 1]], ((0, 1, 2), (0, 2, 3)), tolerances.planarity, what)
        faces += _quad_faces(corners[-1], ((0, 1, 2), (0, 2, 3)), tolerances.planarity, what)
    return faces


def rib_stream_breps(ribs: list[RibStream], shell_thickness: float, *, network=None,
                     tolerances: RibBrepTolerances = RIB_BREP_TOLERANCES) -> tuple[list[bd.Solid], int]:
    """One solid per rib, sewn from its sides, top, bottom and end caps (none for a closed loop).

    The sections are the mesh's (:mod:`kernel.reinforcement.mesh`, with
    ``tolerances.sections``) on the ribs' own chords: mitered at turns,
    edges split where the thickness changes much, floors on width and
    height, open ends reaching ``end_overlap`` past their vertices, the
    sharp-turn clamp. An end on the network's boundary is cut back to the
    boundary's wall ("Flush ends" in the module notes).

    Parameters
    ----------
    ribs : list of RibStream
    shell_thickness : float, mm
        ``h_s`` >= 0: the ribs stand on the shell's top, ``h_s`` along their
        normals, from ``min(shell_overlap, h_s / 2)`` below it.
    network : kernel.reinforcement.network.cell_network.CellNetwork, optional
        The network the ribs were made on; without it, no end is cut back.
    tolerances : RibBrepTolerances

    Returns
    -------
    solids : list of build123d.Solid
        Valid and outward, in the order of ``ribs``.
    clamped : int
        Section sides the sharp-turn clamp narrowed.

    Raises
    ------
    ValueError
        On a negative shell thickness.
    GeometryError
        When a section turns over, or a rib's faces do not sew into a valid solid.
    """
    if not (math.isfinite(shell_thickness) and shell_thickness >= 0):
        raise ValueError(f"shell_thickness: {shell_thickness!r} mm, must be >= 0")
    walls = _boundary_walls(network) if network is not None and shell_thickness > 0 else {}
    solids, clamped = [], 0
    for rib, (what, sections, scale) in zip(ribs, swept_sections(ribs, None, shell_thickness, tolerances.sections)):
        clamped += int(np.sum(scale < 1))
        corners = section_corners(sections, scale)
        if not rib.closed:
            for end, inner, vertex in ((0, 1, rib.points[0]), (len(corners) - 1, len(corners) - 2, rib.points[-1])):
                wall = walls.get(tuple(np.asarray(vertex, dtype=float).tolist()))
                if wall is not None:
                    corners = _flush(corners, end, inner, wall)
        solids.append(_sewn_solid(_rib_faces(corners, rib.closed, tolerances, what), tolerances, what))
    return solids, clamped


def rib_brep_pieces(network, shell_thickness: float, ribs: list[RibStream], *,
                    tolerances: RibBrepTolerances = RIB_BREP_TOLERANCES) -> RibBrepPieces:
    """The shell slab (when ``h_s > 0``) and one solid per rib, not yet fused.

    Parameters
    ----------
    network : kernel.reinforcement.network.cell_network.CellNetwork
        The network the ribs were made on (its triangles make the slab).
    shell_thickness : float, mm
        ``h_s`` >= 0.
    ribs : list of RibStream
    tolerances : RibBrepTolerances

    Raises
    ------
    ValueError
        On a negative shell thickness.
    GeometryError
        When a piece can't be built.
    """
    if not (math.isfinite(shell_thickness) and shell_thickness >= 0):
        raise ValueError(f"shell_thickness: {shell_thickness!r} mm, must be >= 0")
    shell = shell_slab_brep(network, shell_thickness, tolerances=tolerances) if shell_thickness > 0 else None
    solids, clamped = rib_stream_breps(ribs, shell_thickness, network=network, tolerances=tolerances)
    return RibBrepPieces(shell, solids, list(ribs), clamped)


# ---------------------------------------------------------------------------
# Public entry points


def chordal_error(problem: ShellProblem, network, *, candidates: int = 16) -> float:
    """mm: largest distance of the network's edge midpoints and triangle centroids from the input surface.

    Parameters
    ----------
    problem : ShellProblem
        Its ``vertices`` (n, 3) mm and ``faces`` (m, 3) are the input surface.
    network : kernel.reinforcement.network.cell_network.CellNetwork
    candidates : int, default 16
        Input faces, nearest by centroid, searched for each point's closest point.
    """
    vertices = np.asarray(network.vertices, dtype=float)
    samples = np.vstack([vertices[np.asarray(network.edges, dtype=np.int64)].mean(axis=1),
                         vertices[np.asarray(network.triangles, dtype=np.int64)].mean(axis=1)])
    corners = np.asarray(problem.vertices, dtype=float)[np.asarray(problem.faces, dtype=np.int64)]
    count = min(candidates, len(corners))
    _, nearest = cKDTree(corners.mean(axis=1)).query(samples, k=count)
    nearest = np.asarray(nearest).reshape(len(samples), count)
    repeated = np.repeat(samples, count, axis=0)
    distance = np.linalg.norm(trimesh.triangles.closest_point(corners[nearest.ravel()], repeated) - repeated, axis=1)
    return float(distance.reshape(len(samples), count).min(axis=1).max())


def rib_solid_brep(problem: ShellProblem, network, design, *, min_feature: float = 0.0,
                   drop_traces: bool | None = None, placement: str = "auto",
                   tolerances: RibBrepTolerances = RIB_BREP_TOLERANCES) -> RibBrep:
    """The reinforced shell of an optimized design as one valid B-rep solid (§3.7 "Inflation").

    Parameters
    ----------
    problem : ShellProblem
        Its ``shell_thickness`` (``h_s``, mm) makes the slab; its surface
        gives :attr:`RibBrep.chordal_error`.
    network : kernel.reinforcement.network.cell_network.CellNetwork
        The slab and the ribs stand on its triangles.
    design : kernel.reinforcement.cells.CellDesign
        Optimized on ``network`` (:func:`kernel.reinforcement.pipeline.reinforce`).
    min_feature : float, mm, default 0
        Smallest wall the printer makes (:func:`kernel.reinforcement.streams.rib_streams`).
    drop_traces : bool, optional
        Whether ``min_feature`` drops ribs that carry only the width floor's
        trace; by default as :func:`kernel.reinforcement.mesh.rib_solid_mesh`: when there
        is a shell (``h_s > 0``) to join what is left.
    placement : str, default "auto"
        ``"standing"`` ribs on the shell's top, ``"centered"`` ribs across it,
        or ``"auto"``: the one the design suits (:func:`kernel.reinforcement.placement.rib_placement`).
    tolerances : RibBrepTolerances

    Returns
    -------
    RibBrep

    Raises
    ------
    ValueError
        On a bad ``min_feature`` or ``placement``, or a design not made on ``network``.
    GeometryError
        When a piece can't be built or the fuse is not one valid solid.
    """
    if drop_traces is None:
        drop_traces = problem.shell_thickness > 0
    centered = rib_placement(design, problem.shell_thickness, placement) == "centered"
    ribs = rib_streams(network, design, min_feature=min_feature, drop_traces=drop_traces, centered=centered)
    brep = rib_solid_brep_from_streams(network, problem.shell_thickness, ribs, tolerances=tolerances)
    return replace(brep, chordal_error=chordal_error(problem, network))


def rib_solid_brep_from_streams(network, shell_thickness: float, ribs: list[RibStream], *,
                                tolerances: RibBrepTolerances = RIB_BREP_TOLERANCES) -> RibBrep:
    """The slab on ``network`` and ``ribs`` fused into one valid solid (see :func:`rib_brep_pieces`).

    Parameters
    ----------
    network : kernel.reinforcement.network.cell_network.CellNetwork
    shell_thickness : float, mm
        ``h_s`` >= 0; no slab when 0.
    ribs : list of RibStream
    tolerances : RibBrepTolerances

    Raises
    ------
    ValueError
        On a negative shell thickness.
    GeometryError
        When a piece can't be built or the fuse is not one valid solid.
    """
    start = time.perf_counter()
    pieces = rib_brep_pieces(network, shell_thickness, ribs, tolerances=tolerances)
    built = time.perf_counter()
    fused = fuse_checked(pieces.shell, pieces.ribs, tolerances.fuse_volume)
    joined = time.perf_counter()
    solid = finish(fused)
    done = time.perf_counter()
    volume = float(solid.volume)
    seconds = {"pieces": built - start, "fuse": joined - built, "finish": done - joined}
    return RibBrep(solid, volume, pieces.shell_volume, volume - pieces.shell_volume, seconds, list(ribs),
                   clamped_sections=pieces.clamped_sections)


def write_step(brep: RibBrep, path: str | Path, *, label: str = "reinforced shell",
               tolerances: RibBrepTolerances = RIB_BREP_TOLERANCES) -> Path:
    """Write the solid to a STEP file (mm) and check that reading it back gives the same volume.

    The file is written by :func:`kernel.brep.export.write_step` (never left half
    written) and read back by :func:`kernel.brep.export.read_step_bodies`.

    Parameters
    ----------
    brep : RibBrep
    path : str or Path
        Ends in ``.step`` or ``.stp``; its folder must exist.
    label : str
        The solid's name in the file.
    tolerances : RibBrepTolerances
        ``volume`` is the relative agreement required.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        On another suffix.
    ExportError
        When writing fails, or the file read back holds other than one solid
        of the same volume (the file is removed then).
    """
    path = Path(path)
    if path.suffix.lower() not in (".step", ".stp"):
        raise ValueError(f"path: {str(path)!r} must end in .step or .stp")
    write_step_bodies(path, {label: brep.solid}, label)
    try:
        solids = list(read_step_bodies(path).values())
    except Exception as err:  # OCP raises Standard_Failure subclasses
        path.unlink(missing_ok=True)
        raise ExportError(f"exporting {path.name} failed: the file can't be read back ({err})") from err
    volume = sum(float(solid.volume) for solid in solids)
    if len(solids) != 1 or not abs(volume - brep.volume) <= tolerances.volume * abs(brep.volume):
        path.unlink(missing_ok=True)
        raise ExportError(f"exporting {path.name} failed: reading it back gives {len(solids)} solids of "
                          f"{volume:.9g} mm^3, not one of {brep.volume:.9g} mm^3")
    return path
