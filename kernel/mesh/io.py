"""Mesh intake for casting analysis: read, merge, validate, and repair on request.

Reads OBJ, STL, PLY, OFF and 3MF into one ``trimesh.Trimesh`` with duplicate
vertices merged by position (OBJ texture seams split them: Spot loads with
69,186 raw vertices and has 11,533 after merging, the Spot of seed
``000_4a6205648933b786`` Table C.2). A cast must be a closed, manifold,
consistently and outward oriented surface without degenerate faces; each
failure is a :class:`MeshError` that names the defect and counts it.
Repair (near-coincident vertices merged, orientation fixed, holes up to a
boundary length filled fairly by :mod:`kernel.mesh.hole_fill`, overlapping closed
parts joined) happens only when asked for, says what it changed, and never
keeps a change that opens the mesh. A surface that passes through itself (two overlapping
cubes as one mesh) bounds no solid: it is refused when the caller asks
(``refuse_self_intersections``, what the CLI does before a mold or analysis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from kernel.mesh.hole_fill import MAXIMUM_LOOP_EDGES
from kernel.mesh.primitives import face_areas, signed_volume

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".3mf")
DEGENERATE_AREA = 1e-12
"""Faces below this area, relative to the squared bounding-box diagonal, are degenerate."""

MERGE_RATIO = 1e-6
"""Repair merges vertices closer than this share of the bounding-box diagonal: the two
sides of a scan's crack (seams a few float32 roundings apart), far below any feature
a cast keeps (1 um on a 1 m part)."""

HOLE_BOUNDARY_RATIO = 0.25
"""Repair fills holes whose boundary is at most this share of the bounding-box
diagonal: a patch that size covers about 0.5 % of a compact part's surface (a
circle of that perimeter has area 0.005 D^2); a longer hole is a part of the
shape the scan missed, which no fill can know."""


class MeshError(ValueError):
    """A mesh that can't be read or can't be cast, with what is wrong and where."""


@dataclass(frozen=True)
class MeshCheck:
    """Defect counts of a triangle mesh; all zero (and volume > 0) for a valid cast.

    Attributes
    ----------
    boundary_edges : int
        Edges used by one face (holes).
    nonmanifold_edges : int
        Edges used by three or more faces.
    misoriented_edges : int
        Two-face edges traversed in the same direction by both faces.
    degenerate_faces : int
        Faces with a repeated vertex or (near) zero area.
    volume : float, mm^3
        Signed enclosed volume; negative for an inverted mesh.
    """

    boundary_edges: int
    nonmanifold_edges: int
    misoriented_edges: int
    degenerate_faces: int
    volume: float

    def problems(self) -> list[str]:
        """One sentence per defect, empty for a valid cast."""
        found = []
        if self.boundary_edges:
            found.append(f"not closed: {self.boundary_edges} boundary edges")
        if self.nonmanifold_edges:
            found.append(f"not manifold: {self.nonmanifold_edges} edges shared by more than two faces")
        if self.misoriented_edges:
            found.append(f"inconsistently oriented: {self.misoriented_edges} edges with clashing face winding")
        if self.degenerate_faces:
            found.append(f"{self.degenerate_faces} degenerate faces")
        if not found and not self.volume > 0:
            found.append(f"inverted: enclosed volume {self.volume:.6g} is not positive (faces point inward)")
        return found


def check_mesh(vertices: np.ndarray, faces: np.ndarray) -> MeshCheck:
    """Count the defects of a mesh.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    """
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    undirected, uses = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    _, directed_uses = np.unique(directed, axis=0, return_counts=True)
    areas = face_areas(vertices, faces)
    scale = float(np.ptp(vertices, axis=0).dot(np.ptp(vertices, axis=0))) if len(vertices) else 0.0
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    return MeshCheck(
        boundary_edges=int(np.count_nonzero(uses == 1)),
        nonmanifold_edges=int(np.count_nonzero(uses > 2)),
        misoriented_edges=int(np.count_nonzero(directed_uses > 1)),
        degenerate_faces=int(np.count_nonzero(repeated | (areas <= DEGENERATE_AREA * scale))),
        volume=signed_volume(vertices, faces),
    )


def _load(path: Path) -> trimesh.Trimesh:
    if not path.is_file():
        raise MeshError(f"{path}: no such file")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise MeshError(f"{path.name}: unknown format {path.suffix!r}; use one of {', '.join(MESH_SUFFIXES)}")
    if path.stat().st_size == 0:
        raise MeshError(f"{path.name}: the file is empty")
    try:
        loaded = trimesh.load(path, process=False, force="mesh")
    except Exception as err:  # trimesh raises many kinds on malformed files
        raise MeshError(f"{path.name}: can't read it as {path.suffix[1:].upper()} ({err})") from err
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError(f"{path.name}: holds no triangles")
    return loaded


def merged(vertices: np.ndarray, faces: np.ndarray) -> trimesh.Trimesh:
    """The mesh with vertices at the same position merged (texture and normal seams too)."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    return mesh


def _part_size(vertices: np.ndarray) -> str:
    extent = np.ptp(vertices, axis=0)
    return f"the part is {extent[0]:.4g} x {extent[1]:.4g} x {extent[2]:.4g} mm"


def _diagonal(vertices: np.ndarray) -> float:
    return float(np.linalg.norm(np.ptp(vertices, axis=0)))


def hole_limit(vertices: np.ndarray, max_hole: float | None = None) -> float:
    """The longest hole boundary :func:`repaired` fills, mm: ``max_hole``, or
    ``HOLE_BOUNDARY_RATIO`` of the bounding-box diagonal of ``vertices`` (n, 3)."""
    return HOLE_BOUNDARY_RATIO * _diagonal(vertices) if max_hole is None else float(max_hole)


def _rounded_up(value: float) -> float:
    """``value`` rounded up to two significant digits (a limit to suggest)."""
    step = 10.0 ** (math.floor(math.log10(value)) - 1)
    return math.ceil(value / step * (1 - 1e-12)) * step


def single_precision_mesh(vertices: np.ndarray, faces: np.ndarray) -> tuple[trimesh.Trimesh, list[str]]:
    """The mesh as a single-precision file (STL, 3MF) gives it back, repaired before it
    is written, and the defects left (:func:`check_mesh`; empty when it is closed and
    manifold). Its vertices are rounded to float32 and merged where they meet, as
    readers merge them; a face whose corners rounding merged (a sliver at a seam) is
    dropped, its edges staying shared by its neighbours. Write this mesh: it is what
    the reader will see."""
    rounded = merged(np.asarray(vertices, dtype=np.float64).astype(np.float32).astype(np.float64), faces)
    kept = rounded.faces
    collapsed = (kept[:, 0] == kept[:, 1]) | (kept[:, 1] == kept[:, 2]) | (kept[:, 2] == kept[:, 0])
    repaired = trimesh.Trimesh(rounded.vertices, kept[~collapsed], process=False)
    repaired.remove_unreferenced_vertices()
    return repaired, check_mesh(repaired.vertices, repaired.faces).problems()


def merged_close(mesh: trimesh.Trimesh, tolerance: float) -> tuple[trimesh.Trimesh, str | None]:
    """The mesh with vertices closer than ``tolerance`` (mm) merged, and a sentence saying so (None: nothing merged).

    Each cluster of close vertices (found with a k-d tree, joined transitively)
    becomes its lowest-numbered vertex; faces that lose a corner to the merge are dropped.
    """
    pairs = cKDTree(mesh.vertices).query_pairs(tolerance, output_type="ndarray")
    if not len(pairs):
        return mesh, None
    count = len(mesh.vertices)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count, count))
    clusters, label = connected_components(graph, directed=False)
    _, first = np.unique(label, return_index=True)
    faces = label[mesh.faces]
    collapsed = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    result = trimesh.Trimesh(mesh.vertices[first], faces[~collapsed], process=False)
    said = f"merged {count - clusters} near-coincident vertices (closer than {tolerance:.3g} mm)"
    if collapsed.any():
        said += f" and dropped the {int(collapsed.sum())} faces they collapsed"
    return result, said


def _filled(mesh: trimesh.Trimesh, limit: float, name: str, max_hole_option: str) -> tuple[trimesh.Trimesh, list[str]]:
    """The mesh with its holes up to ``limit`` (mm of boundary) filled, and what was done; or MeshError
    for a longer hole or a fill that crosses the surface."""
    from kernel.mesh.hole_fill import fill_holes
    from kernel.mesh.self_intersection import self_intersections

    result = fill_holes(mesh.vertices, mesh.faces, limit)
    if result.too_long:
        longest = max(result.too_long, key=lambda hole: hole.length)
        raise MeshError(
            f"{name}: not closed: {len(result.too_long)} hole(s) longer than the repair fills; the longest has "
            f"{len(longest.vertices)} edges and a boundary {longest.length:.4g} mm long, over the {limit:.4g} mm limit "
            f"({max_hole_option}; by default {100 * HOLE_BOUNDARY_RATIO:g} % of the bounding-box diagonal, "
            f"{_part_size(mesh.vertices)}): set {max_hole_option} to {_rounded_up(longest.length):g} mm to fill it, "
            "or close it in a mesh editor (a hole that long is a part of the shape the scan missed)")
    changes = []
    if result.patches:
        changes.append(_fill_sentence(result.patches))
        new_faces = result.new_faces
        crossings = self_intersections(result.vertices, result.faces)
        crossing = crossings[np.isin(crossings, new_faces).any(axis=1)] if len(crossings) else crossings
        if len(crossing):
            raise MeshError(f"{name}: {changes[0]}, but the fill crosses the surface ({len(crossing)} face pairs); "
                            "close the hole in a mesh editor")
    if result.untriangulable:
        sizes = ", ".join(str(len(hole.vertices)) for hole in result.untriangulable)
        changes.append(f"left {len(result.untriangulable)} hole(s) of {sizes} edges open: no triangulation of them "
                       f"avoids the surface's own edges (or more than {MAXIMUM_LOOP_EDGES} edges)")
    return trimesh.Trimesh(result.vertices, result.faces, process=False), changes


def _fill_sentence(patches: list) -> str:
    """'filled 1 hole of 20 edges (boundary 14.2 mm) with 38 triangles', listing up to three holes."""
    edges = [len(patch.hole.vertices) for patch in patches]
    lengths = [patch.hole.length for patch in patches]
    triangles = [len(patch.faces) for patch in patches]
    if len(patches) == 1:
        return f"filled 1 hole of {edges[0]} edges (boundary {lengths[0]:.3g} mm) with {triangles[0]} triangles"
    if len(patches) <= 3:
        return (f"filled {len(patches)} holes of {', '.join(map(str, edges))} edges (boundaries "
                f"{', '.join(f'{length:.3g}' for length in lengths)} mm) with {sum(triangles)} triangles")
    return (f"filled {len(patches)} holes of {min(edges)} to {max(edges)} edges (boundaries {min(lengths):.3g} to "
            f"{max(lengths):.3g} mm) with {sum(triangles)} triangles")


def repaired(mesh: trimesh.Trimesh, max_hole: float | None = None, name: str = "mesh",
             max_hole_option: str = "max_hole") -> trimesh.Trimesh:
    """A repaired copy of a mesh; ``metadata["repairs"]`` lists what changed, in words.

    Vertices closer than ``MERGE_RATIO`` of the diagonal are merged (scan
    cracks), degenerate faces dropped, faces wound consistently, holes whose
    boundary is at most ``max_hole`` long filled by :func:`kernel.mesh.hole_fill.fill_holes`
    (triangulated, refined, faired), and faces turned outward. Dropping a
    sliver that would leave the mesh more open than it was is not kept, and
    the list says so.

    Parameters
    ----------
    mesh : trimesh.Trimesh
    max_hole : float, mm, optional
        Longest hole boundary filled; default ``HOLE_BOUNDARY_RATIO`` of the bounding-box diagonal.
    name : str
        The mesh's name in messages (its file name).
    max_hole_option : str
        How the caller spells ``max_hole`` (the CLI: ``"--max-hole"``).

    Raises
    ------
    MeshError
        A hole longer than the limit (its edges, length, the limit and the
        option named), or a fill that would cross the surface.
    """
    if max_hole is not None and not (math.isfinite(max_hole) and max_hole > 0):
        raise ValueError(f"{max_hole_option} = {max_hole!r}: must be a positive length in mm")
    limit = hole_limit(mesh.vertices, max_hole)
    fixed, changes = merged_close(mesh, MERGE_RATIO * _diagonal(mesh.vertices))
    changes = [changes] if changes else []
    before = check_mesh(fixed.vertices, fixed.faces)
    degenerate = int(np.count_nonzero(~fixed.nondegenerate_faces()))
    if degenerate:
        candidate = fixed.copy()
        candidate.update_faces(candidate.nondegenerate_faces())
        candidate.remove_unreferenced_vertices()
        trimesh.repair.fill_holes(candidate)
        after = check_mesh(candidate.vertices, candidate.faces)
        if after.boundary_edges <= before.boundary_edges and after.nonmanifold_edges <= before.nonmanifold_edges:
            fixed = candidate
            changes.append(f"dropped {degenerate} degenerate faces")
        else:
            changes.append(f"kept {degenerate} degenerate faces: dropping them would open the mesh "
                           f"({after.boundary_edges} boundary edges)")
    oriented = check_mesh(fixed.vertices, fixed.faces)
    trimesh.repair.fix_winding(fixed)
    if oriented.boundary_edges:
        fixed, filled = _filled(fixed, limit, name, max_hole_option)
        changes += filled
    trimesh.repair.fix_inversion(fixed)
    after = check_mesh(fixed.vertices, fixed.faces)
    if after.misoriented_edges < oriented.misoriented_edges:
        changes.append(f"made the winding consistent: misoriented edges {oriented.misoriented_edges} -> {after.misoriented_edges}")
    elif oriented.volume <= 0 < after.volume:
        changes.append(f"turned the faces outward: volume {oriented.volume:.6g} -> {after.volume:.6g} mm^3")
    fixed.metadata["repairs"] = changes
    return fixed


def joined_parts(mesh: trimesh.Trimesh, name: str = "mesh") -> trimesh.Trimesh:
    """The union of a mesh's connected parts, each of them closed and outward
    (two overlapping cubes become one solid), with ``metadata["repairs"]`` saying so.

    Raises
    ------
    MeshError
        The mesh is one part (a surface that crosses itself can't be joined),
        a part is not a closed outward solid, or the union fails.
    """
    from kernel.mesh.manifold import to_arrays, to_manifold, union

    parts = mesh.split(only_watertight=False)
    if len(parts) < 2:
        raise MeshError(f"{name}: one connected surface passes through itself; repair joins only overlapping "
                        "closed parts, so fix the fold in a mesh editor (MeshLab: Select Self Intersecting Faces)")
    for index, part in enumerate(parts):
        problems = check_mesh(part.vertices, part.faces).problems()
        if problems:
            raise MeshError(f"{name}: part {index} of {len(parts)} is {'; '.join(problems)}: only closed outward "
                            "parts can be joined")
    try:
        solid = union([to_manifold(part.vertices, part.faces, f"{name} part {index}") for index, part in enumerate(parts)])
    except ValueError as err:  # GeometryError is a RuntimeError; to_manifold raises ValueError on bad input
        raise MeshError(f"{name}: the parts can't be joined ({err})") from err
    vertices, faces = to_arrays(solid)
    joined = trimesh.Trimesh(vertices, faces, process=False)
    before = float(sum(part.volume for part in parts))
    joined.metadata["repairs"] = list(mesh.metadata.get("repairs", [])) + [
        f"joined {len(parts)} overlapping closed parts into one solid (manifold3d union): volume {before:.6g} -> "
        f"{joined.volume:.6g} mm^3, {len(mesh.faces)} -> {len(faces)} faces"]
    return joined


def check_self_intersections(mesh: trimesh.Trimesh, name: str = "mesh", repair: bool = False,
                             repair_option: str = "repair=True") -> trimesh.Trimesh:
    """``mesh`` if no two faces cross, else (with ``repair``) its parts joined, else :class:`MeshError`.

    The message counts the crossing face pairs and contains "self-intersect";
    ``repair_option`` is how the caller spells the repair (``"--repair"`` on
    the command line). Costs about 0.1 s on a 23,000-face mesh.
    """
    from kernel.mesh.self_intersection import self_intersections

    crossings = self_intersections(mesh.vertices, mesh.faces)
    if not len(crossings):
        return mesh
    first = crossings[0].tolist()
    described = (f"{name}: the surface self-intersects: {len(crossings)} pairs of faces cross (the first: faces "
                 f"{first[0]} and {first[1]}), so it bounds no solid and volumes and molds of it are wrong")
    if not repair:
        parts = len(mesh.split(only_watertight=False))
        hint = (f"; {repair_option} joins its {parts} overlapping parts into one solid" if parts > 1 else
                "; fix the fold in a mesh editor (MeshLab: Select Self Intersecting Faces) or join its parts by a union")
        raise MeshError(described + hint)
    try:
        joined = joined_parts(mesh, name)
    except MeshError as err:
        raise MeshError(f"{described}; {repair_option} can't fix it: {err}") from err
    left = self_intersections(joined.vertices, joined.faces)
    if len(left):
        raise MeshError(f"{described}; joining its parts left {len(left)} crossing pairs")
    return joined


def read_surface(path: str | Path) -> trimesh.Trimesh:
    """Read a shell surface from ``path`` (OBJ, STL, PLY, OFF or 3MF, mm): merged by position, open or closed.

    Unlike :func:`read_mesh` it does not ask for a closed solid; the shell's
    own checks (edge-manifold, positive areas) are
    :class:`kernel.reinforcement.problem.ShellProblem`'s.

    Raises MeshError for a missing, empty, unreadable or unknown file or non-finite coordinates.
    """
    path = Path(path)
    loaded = _load(path)
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    if not np.isfinite(vertices).all():
        bad = int(np.count_nonzero(~np.isfinite(vertices).all(axis=1)))
        raise MeshError(f"{path.name}: {bad} vertices have NaN or infinite coordinates")
    return merged(vertices, np.asarray(loaded.faces, dtype=np.int64))


def read_mesh(path: str | Path, repair: bool = False, *, refuse_self_intersections: bool = False,
              repair_option: str = "repair=True", max_hole: float | None = None,
              max_hole_option: str = "max_hole") -> trimesh.Trimesh:
    """Read a cast from ``path``: merged by position, validated (repaired if asked).

    Parameters
    ----------
    path : str or Path
        OBJ, STL, PLY, OFF or 3MF file, in mm.
    repair : bool, default False
        Merge near-coincident vertices, drop degenerate faces, fill holes
        up to ``max_hole`` and fix the orientation before validating
        (:func:`repaired`; and, with ``refuse_self_intersections``, join
        overlapping closed parts). Without it a defective mesh is refused.
        ``metadata["repairs"]`` lists what changed.
    refuse_self_intersections : bool, default False
        Also refuse a surface whose faces cross (:func:`check_self_intersections`).
    repair_option : str, default ``"repair=True"``
        How the caller spells the repair, for the hints (the CLI: ``"--repair"``).
    max_hole : float, mm, optional
        Longest hole boundary the repair fills; default ``HOLE_BOUNDARY_RATIO``
        of the bounding-box diagonal.
    max_hole_option : str, default ``"max_hole"``
        How the caller spells ``max_hole`` (the CLI: ``"--max-hole"``).

    Returns
    -------
    trimesh.Trimesh
        ``vertices`` (n, 3) float64, ``faces`` (m, 3) int64, outward, closed.

    Raises
    ------
    MeshError
        Missing, empty, unreadable or unknown file; non-finite coordinates;
        a defect, named and counted (e.g. "not closed: 12 boundary edges");
        a hole longer than the repair fills (its length, the limit, the option);
        or crossing faces ("self-intersects").
    """
    path = Path(path)
    mesh = read_surface(path)
    if repair:
        mesh = repaired(mesh, max_hole, path.name, max_hole_option)
    problems = check_mesh(mesh.vertices, mesh.faces).problems()
    if problems:
        if repair:
            done = "; ".join(mesh.metadata.get("repairs", [])) or "nothing it can fix"
            hint = f" ({repair_option} changed: {done})"
        else:
            hint = (f" ({repair_option} fixes orientation, merges near-coincident vertices and fills holes whose "
                    f"boundary is up to {hole_limit(mesh.vertices, max_hole):.4g} mm long; {_part_size(mesh.vertices)})")
        raise MeshError(f"{path.name}: " + "; ".join(problems) + hint)
    if refuse_self_intersections:
        mesh = check_self_intersections(mesh, path.name, repair, repair_option)
    return mesh
