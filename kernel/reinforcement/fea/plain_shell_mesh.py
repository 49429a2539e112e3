"""The plain shell of equal weight, meshed for the FEA check (:mod:`kernel.reinforcement.fea.solid`, thesis 003 Table 3.2).

A surface thickened into a closed slab of a given thickness or volume
(:func:`constant_thickness_slab`, :func:`equal_volume_slab`), and as
tetrahedra: the surface split at its edge midpoints to the edge length, each
triangle's prism cut into ``ceil(h / edge)`` layers of three tetrahedra whose
side quads are cut alike from both neighbours (:func:`equal_volume_slab_tets`),
so that thickness and volume are exact however thin the shell, where
fTetWild's envelope would not be. Units: mm.
"""

from __future__ import annotations

import math

import numpy as np

from kernel.core.errors import GeometryError
from kernel.mesh.io import MeshError, check_mesh
from kernel.core.parameters import check_positive, require

SLAB_VOLUME = 1e-12
"""Relative accuracy to which :func:`equal_volume_slab` matches the volume."""

SLAB_SIDES = {"both": 0.5, "front": 1.0, "back": 0.0}
"""Fraction of the thickness that lies on the normals' side of the surface."""


def triangle_areas(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(m,) areas of the triangles, mm^2."""
    corners = vertices[triangles]
    return 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)


def _boundary_half_edges(faces: np.ndarray) -> np.ndarray:
    """(b, 2) directed edges of the faces whose reverse no face has: the open boundary."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    keys = directed[:, 0] * (int(faces.max()) + 1) + directed[:, 1]
    reverse = directed[:, 1] * (int(faces.max()) + 1) + directed[:, 0]
    return directed[~np.isin(reverse, keys)]


def constant_thickness_slab(surface_vertices, surface_faces, thickness: float, side: str = "both"):
    """The closed solid of a surface thickened by ``thickness`` along its vertex normals.

    The surface is copied twice, offset along the area-weighted vertex
    normals; the two copies are joined by side walls along the open
    boundary (a closed surface gives two nested shells and no walls).

    Parameters
    ----------
    surface_vertices : (n, 3) float, mm
    surface_faces : (m, 3) int
        An edge-manifold, consistently oriented surface, open or closed.
    thickness : float, mm
    side : {"both", "front", "back"}, default "both"
        Where the thickness goes: centred on the surface, all on the side
        the normals point to, or all behind it.

    Returns
    -------
    vertices : (2 n, 3) float64, mm
        The front copy (along the normals), then the back copy.
    faces : (2 m + 2 b, 3) int64
        Outward oriented; ``b`` is the number of open boundary edges.
    """
    from kernel.reinforcement.problem import vertex_normals  # noqa: PLC0415

    vertices, faces = _checked_surface(surface_vertices, surface_faces)
    thickness = check_positive("thickness", thickness)
    require(side in SLAB_SIDES, "side", side, f"must be one of {sorted(SLAB_SIDES)}")
    normals = vertex_normals(vertices, faces)
    front = SLAB_SIDES[side] * thickness
    count = len(vertices)
    boundary = _boundary_half_edges(faces)
    start, end = boundary[:, 0], boundary[:, 1]
    walls = np.concatenate([
        np.column_stack([end, start, start + count]),
        np.column_stack([end, start + count, end + count]),
    ])
    slab_vertices = np.concatenate([vertices + front * normals, vertices - (thickness - front) * normals])
    slab_faces = np.concatenate([faces, faces[:, ::-1] + count, walls])
    return slab_vertices, slab_faces


def _checked_surface(surface_vertices, surface_faces) -> tuple[np.ndarray, np.ndarray]:
    vertices = np.asarray(surface_vertices, dtype=np.float64)
    faces = np.asarray(surface_faces)
    require(vertices.ndim == 2 and vertices.shape[1] == 3 and bool(np.isfinite(vertices).all()),
            "surface_vertices", vertices.shape, "must be a finite (n, 3) array")
    require(faces.ndim == 2 and faces.shape[1] == 3 and len(faces) >= 1 and np.issubdtype(faces.dtype, np.integer),
            "surface_faces", faces.shape, "must be an integer (m, 3) array, m >= 1")
    require(int(faces.min()) >= 0 and int(faces.max()) < len(vertices), "surface_faces",
            (int(faces.min()), int(faces.max())), f"must index the {len(vertices)} vertices")
    check = check_mesh(vertices, faces.astype(np.int64))
    if check.nonmanifold_edges or check.misoriented_edges or check.degenerate_faces:
        problems = "; ".join(problem for problem in check.problems() if not problem.startswith("not closed"))
        raise MeshError(f"the surface cannot be thickened: {problems}")
    return vertices, faces.astype(np.int64)


def equal_volume_slab(surface_vertices, surface_faces, volume: float, side: str = "both"):
    """The plain shell of constant thickness whose volume is ``volume``: the equal-weight peer.

    The thickness starts at ``h_eq = volume / area`` (exact for a flat
    surface) and is corrected, on a curved surface, until the slab of
    :func:`constant_thickness_slab` encloses ``volume`` to ``SLAB_VOLUME``.

    Parameters
    ----------
    surface_vertices : (n, 3) float, mm
    surface_faces : (m, 3) int
        The shell's surface, as for :func:`constant_thickness_slab`.
    volume : float, mm^3
        The volume to match, e.g. the reinforced shell's.
    side : {"both", "front", "back"}, default "both"

    Returns
    -------
    vertices : (2 n, 3) float64, mm
    faces : (f, 3) int64
        Closed and outward; see :func:`constant_thickness_slab`.

    Raises
    ------
    ValueError
        A non-positive volume, or a surface that is not edge-manifold and
        consistently oriented.
    GeometryError
        The thickness needed folds the offset surface (volume not matched).
    """
    vertices, faces = _checked_surface(surface_vertices, surface_faces)
    volume = check_positive("volume", volume)
    area = float(triangle_areas(vertices, faces).sum())
    thickness = volume / area
    enclosed = float("nan")
    for _ in range(20):
        slab = constant_thickness_slab(vertices, faces, thickness, side)
        enclosed = check_mesh(*slab).volume
        if enclosed > 0 and abs(enclosed - volume) <= SLAB_VOLUME * volume:
            return slab
        if not enclosed > 0:
            break
        thickness *= volume / enclosed
    raise GeometryError(
        f"no constant thickness near {volume / area:.4g} mm gives a slab of {volume:.6g} mm^3 "
        f"(last {enclosed:.6g} mm^3): the offset surface folds; use a finer or smoother surface"
    )


def subdivided_surface(surface_vertices, surface_faces, edge_length: float) -> tuple[np.ndarray, np.ndarray]:
    """The surface split 1 to 4 at its edge midpoints until its mean edge is at most 1.5 ``edge_length``.

    Each split halves the edges, so the mean edge ends within
    [0.75, 1.5] x ``edge_length`` (or stays below it). The new vertices lie on
    the old triangles: the surface is the same set of points.

    Returns
    -------
    vertices : (n', 3) float64, mm
    faces : (m 4^k, 3) int64
    """
    vertices, faces = _checked_surface(surface_vertices, surface_faces)
    edge_length = check_positive("edge_length", edge_length)
    while _mean_edge(vertices, faces) > 1.5 * edge_length:
        vertices, faces = _split_at_midpoints(vertices, faces)
    return vertices, faces


def _mean_edge(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Mean length of the faces' sides, mm."""
    return float(np.linalg.norm(vertices[faces] - vertices[np.roll(faces, 1, axis=1)], axis=2).mean())


def _split_at_midpoints(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each triangle a, b, c into four by the midpoints of its sides (shared by the neighbours)."""
    sides = np.sort(np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    unique, side_index = np.unique(sides, axis=0, return_inverse=True)
    middle = len(vertices) + side_index.reshape(-1, 3)  # (m, 3): midpoints of a-b, b-c, c-a
    a, b, c = faces.T
    ab, bc, ca = middle.T
    split = np.concatenate([np.column_stack(corners) for corners in
                            ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return np.concatenate([vertices, vertices[unique].mean(axis=1)]), split


def slab_tets(front: np.ndarray, back: np.ndarray, faces: np.ndarray, layers: int) -> tuple[np.ndarray, np.ndarray]:
    """A conforming tetrahedral mesh of the prisms between two copies of a triangulated surface.

    Each triangle's prism is cut into ``layers`` prisms through the
    thickness and each of those into three tetrahedra. The cut of a prism's
    side quad runs from its lower-numbered vertex on the back to the other's on
    the front, the same in both prisms that share it, so the mesh is conforming.

    Parameters
    ----------
    front, back : (n, 3) float, mm
        The two copies, vertex for vertex.
    faces : (m, 3) int
    layers : int, >= 1

    Returns
    -------
    vertices : ((layers + 1) n, 3) float64, mm
        Level k (from the back) is ``vertices[k n:(k + 1) n]``.
    tets : (3 layers m, 4) int64
        Orientation is free (:func:`solve_compliance` accepts either).
    """
    require(int(layers) == layers and layers >= 1, "layers", layers, "must be an integer >= 1")
    count = len(front)
    levels = [back + (front - back) * (level / layers) for level in range(layers + 1)]
    a, b, c = np.sort(np.asarray(faces, dtype=np.int64), axis=1).T
    tets = []
    for level in range(layers):
        low, high = level * count, (level + 1) * count
        tets += [np.column_stack([a + low, b + low, c + low, c + high]),
                 np.column_stack([a + low, b + low, b + high, c + high]),
                 np.column_stack([a + low, a + high, b + high, c + high])]
    return np.concatenate(levels), np.concatenate(tets)


def equal_volume_slab_tets(surface_vertices, surface_faces, volume: float, edge_length: float,
                           side: str = "both") -> tuple[np.ndarray, np.ndarray]:
    """The plain shell of :func:`equal_volume_slab` meshed directly into prisms cut into tetrahedra.

    The surface is split to about ``edge_length`` (:func:`subdivided_surface`)
    and thickened to ``volume``; the thickness is cut into
    ``ceil(h / edge_length)`` layers. fTetWild keeps a surface only to its
    envelope (0.02 mm at edge 1 mm, a tenth of the bowl's 0.23 mm plain
    shell); prisms keep the thickness exactly, however thin, with one
    element through it, as quadratic tetrahedra allow (see the module notes).

    Returns
    -------
    vertices : (k, 3) float64, mm
    tets : (t, 4) int64
        Their volume is ``volume`` to the slab's accuracy, less the difference
        between the side walls' two triangulations (none for a closed surface).
    """
    vertices, faces = subdivided_surface(surface_vertices, surface_faces, edge_length)
    slab_vertices, _ = equal_volume_slab(vertices, faces, volume, side)
    front, back = slab_vertices[: len(vertices)], slab_vertices[len(vertices):]
    thickness = float(np.linalg.norm(front - back, axis=1).mean())
    return slab_tets(front, back, faces, max(1, math.ceil(thickness / edge_length)))
