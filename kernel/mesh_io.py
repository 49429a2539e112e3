"""Mesh intake for casting analysis: read, merge, validate, and repair on request.

Reads OBJ, STL, PLY, OFF and 3MF into one ``trimesh.Trimesh`` with duplicate
vertices merged by position (OBJ texture seams split them: Spot loads with
69,186 raw vertices and has 11,533 after merging, the Spot of seed
``000_4a6205648933b786`` Table C.2). A cast must be a closed, manifold,
consistently and outward oriented surface without degenerate faces; each
failure is a :class:`MeshError` that names the defect and counts it.
Repair (orientation fix, small-hole fill) happens only when asked for.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".3mf")
DEGENERATE_AREA = 1e-12
"""Faces below this area, relative to the squared bounding-box diagonal, are degenerate."""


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
    corners = vertices[faces]
    areas = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    scale = float(np.ptp(vertices, axis=0).dot(np.ptp(vertices, axis=0))) if len(vertices) else 0.0
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    volume = float(np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])).sum() / 6.0)
    return MeshCheck(
        boundary_edges=int(np.count_nonzero(uses == 1)),
        nonmanifold_edges=int(np.count_nonzero(uses > 2)),
        misoriented_edges=int(np.count_nonzero(directed_uses > 1)),
        degenerate_faces=int(np.count_nonzero(repeated | (areas <= DEGENERATE_AREA * scale))),
        volume=volume,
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


def repaired(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """A copy with degenerate faces dropped, small holes (one missing triangle or
    quad, trimesh's ``fill_holes``) filled and faces turned consistently outward."""
    fixed = mesh.copy()
    fixed.update_faces(fixed.nondegenerate_faces())
    fixed.remove_unreferenced_vertices()
    trimesh.repair.fill_holes(fixed)
    trimesh.repair.fix_winding(fixed)
    trimesh.repair.fix_inversion(fixed)
    return fixed


def read_surface(path: str | Path) -> trimesh.Trimesh:
    """Read a shell surface from ``path`` (OBJ, STL, PLY, OFF or 3MF, mm): merged by position, open or closed.

    Unlike :func:`read_mesh` it does not ask for a closed solid; the shell's
    own checks (edge-manifold, positive areas) are
    :class:`kernel.shell_problem.ShellProblem`'s.

    Raises MeshError for a missing, empty, unreadable or unknown file or non-finite coordinates.
    """
    path = Path(path)
    loaded = _load(path)
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    if not np.isfinite(vertices).all():
        bad = int(np.count_nonzero(~np.isfinite(vertices).all(axis=1)))
        raise MeshError(f"{path.name}: {bad} vertices have NaN or infinite coordinates")
    return merged(vertices, np.asarray(loaded.faces, dtype=np.int64))


def read_mesh(path: str | Path, repair: bool = False) -> trimesh.Trimesh:
    """Read a cast from ``path``: merged by position, validated (repaired if asked).

    Parameters
    ----------
    path : str or Path
        OBJ, STL, PLY, OFF or 3MF file, in mm.
    repair : bool, default False
        Drop degenerate faces, fill small holes and fix the orientation
        before validating. Without it a defective mesh is refused.

    Returns
    -------
    trimesh.Trimesh
        ``vertices`` (n, 3) float64, ``faces`` (m, 3) int64, outward, closed.

    Raises
    ------
    MeshError
        Missing, empty, unreadable or unknown file; non-finite coordinates;
        or a defect, named and counted (e.g. "not closed: 12 boundary edges").
    """
    path = Path(path)
    mesh = read_surface(path)
    if repair:
        mesh = repaired(mesh)
    problems = check_mesh(mesh.vertices, mesh.faces).problems()
    if problems:
        hint = "" if repair else " (repair=True / --repair fixes orientation and small holes)"
        raise MeshError(f"{path.name}: " + "; ".join(problems) + hint)
    return mesh
