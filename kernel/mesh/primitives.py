"""Mesh primitives on (V, F) arrays: validation, face normals and areas, volumes, boundaries.

The one place these small formulas live, so the layers above (analysis,
deformation, molds, ribs) compute them the same way. ``vertices`` are (n, 3)
float mm, ``faces`` (m, 3) int triangles indexing them (counter-clockwise
seen from outside), ``tets`` (t, 4) int tetrahedra. Pure numpy.
"""

from __future__ import annotations

import numpy as np

from kernel.core.parameters import require


def checked_mesh_arrays(vertices, faces, name: str = "", min_vertices: int = 0,
                        min_faces: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Float64 (n, 3) vertices and int64 (m, 3) faces, or a ParameterError (a ValueError) naming the defect.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    name : str, default ""
        Prefix of the parameter names in messages (``"first mesh"`` gives ``"first mesh faces"``).
    min_vertices, min_faces : int, default 0
        Fewest vertices and faces accepted.
    """
    prefix = f"{name} " if name else ""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    least_vertices = f", n >= {min_vertices}" if min_vertices else ""
    least_faces = f", m >= {min_faces}" if min_faces else ""
    require(vertices.ndim == 2 and vertices.shape[1] == 3 and len(vertices) >= min_vertices,
            f"{prefix}vertices", vertices.shape, f"must have shape (n, 3){least_vertices}")
    require(faces.ndim == 2 and faces.shape[1] == 3 and len(faces) >= min_faces,
            f"{prefix}faces", faces.shape, f"must have shape (m, 3){least_faces}")
    require(np.issubdtype(faces.dtype, np.integer), f"{prefix}faces", faces.dtype, "must be integers")
    require(bool(np.isfinite(vertices).all()), f"{prefix}vertices", "non-finite", "must be finite")
    if faces.size:
        low, high = int(faces.min()), int(faces.max())
        require(low >= 0 and high < len(vertices), f"{prefix}faces", (low, high), f"must index the {len(vertices)} vertices")
    return vertices, faces.astype(np.int64, copy=False)


def _face_cross(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) (b - a) x (c - a) per face: twice its area times its unit normal."""
    corners = vertices[faces]
    return np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit outward normals (m, 3) of the faces (zero for degenerate faces)."""
    cross = _face_cross(vertices, faces)
    lengths = np.linalg.norm(cross, axis=1)
    return cross / np.where(lengths > 0, lengths, 1.0)[:, None]


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Areas (m,) of the faces, mm^2."""
    return 0.5 * np.linalg.norm(_face_cross(vertices, faces), axis=1)


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """mm^3 enclosed by a closed surface: > 0 when its faces point outward, < 0 for an inverted one.

    The divergence theorem over the faces' tetrahedra with the corners' mean,
    which keeps the sum accurate for a part far from the origin; 0 without faces.
    """
    if len(faces) == 0:
        return 0.0
    corners = vertices[faces] - vertices[faces].reshape(-1, 3).mean(axis=0)
    return float(np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])).sum() / 6.0)


def tet_volumes(vertices: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes (t,) mm^3 of tetrahedra (t, 4), positive for positively oriented ones."""
    corners = vertices[tets]
    return np.einsum("ij,ij->i", corners[:, 1] - corners[:, 0], np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 0])) / 6.0


def boundary_edges(faces: np.ndarray) -> np.ndarray:
    """(b, 2) int: the faces' directed edges whose undirected edge one face uses (the surface on their left).

    Ordered as all faces' first edges (0 -> 1), then second (1 -> 2), then third (2 -> 0).
    """
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    _, inverse, uses = np.unique(np.sort(directed, axis=1), axis=0, return_inverse=True, return_counts=True)
    return directed[uses[inverse.ravel()] == 1]


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """The closed loops of the boundary edges, each (k,) int64 vertices in the order of its faces' half-edges.

    A vertex where two loops touch is in both. Chains that don't close
    (inconsistent winding) and loops of fewer than three vertices are left out.
    """
    outgoing: dict[int, list[int]] = {}
    for start, end in boundary_edges(faces).tolist():
        outgoing.setdefault(start, []).append(end)
    loops = []
    while outgoing:
        first = next(iter(outgoing))
        loop, current = [first], first
        while True:
            ends = outgoing.get(current)
            if not ends:
                loop = None  # an open chain
                break
            following = ends.pop()
            if not ends:
                del outgoing[current]
            if following == first:
                break
            loop.append(following)
            current = following
        if loop is not None and len(loop) >= 3:
            loops.append(np.asarray(loop, dtype=np.int64))
    return loops
