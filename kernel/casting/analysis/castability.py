"""Castability of a two-piece mold state: removability, the energy (2) and its gradients.

Implements seed ``000_4a6205648933b786`` §3-4 and Appendix A. A *state* is a
closed triangle mesh (V, F), a cut plane p = (n, o) (unit normal n, offset o:
the plane is n.x = o) and two removal directions: d1 for the side n.x >= o,
d2 for the other. A face is removable on its side when N.d >= tau (1). The
castability energy

    E = 1/2 * integral over the surface of min(N.d(x) - tau, 0)^2 dA      (2)

is zero exactly when every face satisfies (1) on its side. Faces that
straddle the plane are split exactly (Appendix A): only the area fraction phi
on the d1 side is needed, a smooth function of the vertices' signed
distances. Gradients are analytic, with respect to the vertices, the plane
and both directions (on (A.2): docs/notes/casting-analysis.md).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from kernel.core.parameters import unit_vector
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.primitives import checked_mesh_arrays, face_areas, face_normals

CASTABLE_ENERGY_RATIO = 1e-10
"""A state is castable when its energy (2) is at most this times the surface area
(mm^2 per mm^2: E / A is half the mean square shortfall of N.d). Rounding is not
an undercut: directions out of L-BFGS, coordinates written to 8 decimals and
float32 files leave energies of 1e-16 to 1e-11 mm^2 (shortfalls of 1e-9 to 1e-5
on a few faces). A shortfall s on a face of size l undercuts it by about s l, and
E <= 1e-10 A bounds that by sqrt(2e-10 A), 1.4e-5 of the part's size (1.4 um on a
100 mm part), far below any print layer; the demolding proof checks the rest."""

PLANE_SNAP_RATIO = 1e-6
"""A vertex closer to the cut plane than this times the mesh's largest absolute
coordinate lies in it (:func:`snap_to_plane`). Single precision (STL, 3MF) rounds
a coordinate x by up to 6e-8 |x|, so a distance to the plane by up to about 2e-7
of the largest; a parting line that came back that far off the plane leaves
slivers in the mold's booleans. Features this close to the plane (1 um on a 1 m
part) are below any printer's resolution."""


def _frozen(array, dtype) -> np.ndarray:
    value = np.array(array, dtype=dtype)
    value.setflags(write=False)
    return value


@dataclass(frozen=True)
class CastState:
    """Mesh, cut plane, removal directions and tolerance (immutable).

    Attributes
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64, outward (counter-clockwise seen from outside)
    plane_normal : (3,) float64, unit
    plane_offset : float, mm
        The plane is ``plane_normal . x = plane_offset``.
    direction_1 : (3,) float64, unit
        Removal direction of the side ``plane_normal . x >= plane_offset``.
    direction_2 : (3,) float64, unit
        Removal direction of the other side.
    tolerance : float
        tau of (1), >= 0 (dimensionless: a cosine).
    """

    vertices: np.ndarray
    faces: np.ndarray
    plane_normal: np.ndarray
    plane_offset: float
    direction_1: np.ndarray
    direction_2: np.ndarray
    tolerance: float = 0.0

    def __post_init__(self) -> None:
        vertices, faces = checked_mesh_arrays(self.vertices, self.faces, min_faces=1)
        vertices, faces = _frozen(vertices, np.float64), _frozen(faces, np.int64)
        if not (np.isfinite(self.tolerance) and 0.0 <= self.tolerance < 1.0):
            raise ValueError(f"tolerance = {self.tolerance!r}: must be in [0, 1)")
        if not np.isfinite(self.plane_offset):
            raise ValueError(f"plane_offset = {self.plane_offset!r}: must be finite")
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)
        for name in ("plane_normal", "direction_1", "direction_2"):
            object.__setattr__(self, name, _frozen(unit_vector(getattr(self, name), name), np.float64))
        object.__setattr__(self, "plane_offset", float(self.plane_offset))
        object.__setattr__(self, "tolerance", float(self.tolerance))

    def with_(self, **changes) -> CastState:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class FaceGeometry:
    """Per-face quantities of a state: areas (m,), unit normals (m, 3), the
    signed vertex distances to the plane (m, 3) and the d1-side area fraction (m,)."""

    areas: np.ndarray
    normals: np.ndarray
    distances: np.ndarray
    fraction_1: np.ndarray


def face_geometry(state: CastState) -> FaceGeometry:
    """Areas, normals, plane distances and side-1 area fractions of every face."""
    normals = face_normals(state.vertices, state.faces)
    distances = _on_plane_snapped(state.vertices[state.faces] @ state.plane_normal - state.plane_offset)
    return FaceGeometry(face_areas(state.vertices, state.faces), normals, distances,
                        _side_1_fractions(distances, normals @ state.plane_normal))


def _on_plane_snapped(distances: np.ndarray) -> np.ndarray:
    """Distances within ``TOLERANCES.distance`` of the plane set to 0: a vertex on the
    plane (1e-16 off in a tessellated sphere's equator) splits nothing."""
    return np.where(np.abs(distances) <= TOLERANCES.distance, 0.0, distances)


def removability_margins(state: CastState, geometry: FaceGeometry | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``N.d1 - tau`` and ``N.d2 - tau`` per face (m,) each; >= 0 means removable that way."""
    geometry = geometry or face_geometry(state)
    return geometry.normals @ state.direction_1 - state.tolerance, geometry.normals @ state.direction_2 - state.tolerance


def face_sides(state: CastState, geometry: FaceGeometry | None = None) -> np.ndarray:
    """Side of each face (m,) int: 1 (all on the d1 side), 2 (all on the d2 side), 0 (cut by the plane)."""
    geometry = geometry or face_geometry(state)
    sides = np.zeros(len(geometry.areas), dtype=np.int64)
    sides[geometry.fraction_1 == 1.0] = 1
    sides[geometry.fraction_1 == 0.0] = 2
    return sides


def violating_faces(state: CastState, geometry: FaceGeometry | None = None, slack: float = 0.0) -> np.ndarray:
    """Boolean mask (m,): faces with a part that breaks (1) on its side by more than ``slack``."""
    geometry = geometry or face_geometry(state)
    margin_1, margin_2 = removability_margins(state, geometry)
    return ((geometry.fraction_1 > 0) & (margin_1 < -slack)) | ((geometry.fraction_1 < 1) & (margin_2 < -slack))


def violating_area(state: CastState, geometry: FaceGeometry | None = None, slack: float = 0.0) -> float:
    """Area (mm^2) of the surface that breaks (1) on its side by more than ``slack``
    (faces cut by the plane counted by part)."""
    geometry = geometry or face_geometry(state)
    margin_1, margin_2 = removability_margins(state, geometry)
    part_1 = geometry.fraction_1 * (margin_1 < -slack)
    part_2 = (1 - geometry.fraction_1) * (margin_2 < -slack)
    return float(np.dot(geometry.areas, part_1 + part_2))


@njit(cache=True)
def _split_fraction(distances: np.ndarray, facing: float) -> tuple[float, int, float, float, float, float]:
    """Side-1 area fraction phi of a face from its vertex distances (3,), and for a
    face cut by the plane: the lone vertex, the sign of phi in psi (+1: phi = psi,
    -1: phi = 1 - psi) and the partials of psi by the lone and the two other distances.

    A face lying in the plane belongs to the side it faces (``facing`` = N.n):
    the flat back of a relief, facing -n, is molded by the half of side 2.
    """
    above = (distances[0] > 0.0) + (distances[1] > 0.0) + (distances[2] > 0.0)
    below = (distances[0] < 0.0) + (distances[1] < 0.0) + (distances[2] < 0.0)
    if above == 0 and below == 0:
        return (1.0 if facing >= 0.0 else 0.0), -1, 0.0, 0.0, 0.0, 0.0
    if below == 0:
        return 1.0, -1, 0.0, 0.0, 0.0, 0.0
    if above == 0:
        return 0.0, -1, 0.0, 0.0, 0.0, 0.0
    lone_above = above == 1
    lone = 0
    for corner in range(3):
        if (distances[corner] > 0.0) == lone_above:
            lone = corner
    s_l, s_a, s_b = distances[lone], distances[(lone + 1) % 3], distances[(lone + 2) % 3]
    gap_a, gap_b = s_l - s_a, s_l - s_b
    psi = s_l * s_l / (gap_a * gap_b)
    d_lone = 2 * s_l / (gap_a * gap_b) - psi * (1 / gap_a + 1 / gap_b)
    sign = 1.0 if lone_above else -1.0
    return (psi if lone_above else 1.0 - psi), lone, sign, d_lone, psi / gap_a, psi / gap_b


@njit(cache=True)
def _side_1_fractions(distances: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """phi of every face (m,) from the vertex distances (m, 3) and N.n (m,)."""
    fractions = np.empty(distances.shape[0])
    for face in range(distances.shape[0]):
        fractions[face] = _split_fraction(distances[face], facing[face])[0]
    return fractions


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def _energy_kernel(vertices, faces, normal, offset, direction_1, direction_2, tolerance, on_plane, with_gradient):
    """E of (2) and, if ``with_gradient``, its gradients; one pass over the faces, no allocation inside."""
    energy = 0.0
    vertex_gradient = np.zeros(vertices.shape)
    plane_gradient = np.zeros(4)  # normal (3), offset
    direction_gradients = np.zeros((2, 3))
    distances = np.empty(3)
    corners = np.empty((3, 3))
    for face in range(faces.shape[0]):
        for corner in range(3):
            for axis in range(3):
                corners[corner, axis] = vertices[faces[face, corner], axis]
        n0, n1, n2 = _cross(
            corners[1, 0] - corners[0, 0], corners[1, 1] - corners[0, 1], corners[1, 2] - corners[0, 2],
            corners[2, 0] - corners[0, 0], corners[2, 1] - corners[0, 1], corners[2, 2] - corners[0, 2],
        )
        double_area = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        if double_area == 0.0:
            continue
        n0, n1, n2 = n0 / double_area, n1 / double_area, n2 / double_area
        area = 0.5 * double_area
        for corner in range(3):
            distance = normal[0] * corners[corner, 0] + normal[1] * corners[corner, 1] + normal[2] * corners[corner, 2] - offset
            distances[corner] = 0.0 if abs(distance) <= on_plane else distance  # as _on_plane_snapped
        facing = n0 * normal[0] + n1 * normal[1] + n2 * normal[2]
        fraction, lone, sign, d_lone, d_a, d_b = _split_fraction(distances, facing)
        shortfall_1 = min(n0 * direction_1[0] + n1 * direction_1[1] + n2 * direction_1[2] - tolerance, 0.0)
        shortfall_2 = min(n0 * direction_2[0] + n1 * direction_2[1] + n2 * direction_2[2] - tolerance, 0.0)
        density = fraction * shortfall_1**2 + (1 - fraction) * shortfall_2**2
        energy += 0.5 * area * density
        if not with_gradient or (shortfall_1 == 0.0 and shortfall_2 == 0.0):
            continue
        weight_1, weight_2 = area * fraction * shortfall_1, area * (1 - fraction) * shortfall_2
        g0 = weight_1 * direction_1[0] + weight_2 * direction_2[0]  # dE/dN
        g1 = weight_1 * direction_1[1] + weight_2 * direction_2[1]
        g2 = weight_1 * direction_1[2] + weight_2 * direction_2[2]
        for corner in range(3):
            following, opposite = (corner + 1) % 3, (corner + 2) % 3
            e0 = corners[opposite, 0] - corners[following, 0]  # w - v for the corner u of (u, v, w)
            e1 = corners[opposite, 1] - corners[following, 1]
            e2 = corners[opposite, 2] - corners[following, 2]
            a0, a1, a2 = _cross(n0, n1, n2, e0, e1, e2)  # N x (w - v) = -(w - v) x N
            turn = -(g0 * a0 + g1 * a1 + g2 * a2) / double_area  # (A.2), see the module docstring
            vertex = faces[face, corner]
            vertex_gradient[vertex, 0] += 0.25 * density * a0 + turn * n0  # (A.1): dA/du = N x (w - v) / 2
            vertex_gradient[vertex, 1] += 0.25 * density * a1 + turn * n1
            vertex_gradient[vertex, 2] += 0.25 * density * a2 + turn * n2
        if lone >= 0:
            d_fraction = 0.5 * area * (shortfall_1**2 - shortfall_2**2)
            for step in range(3):
                partial = d_lone if step == 0 else (d_a if step == 1 else d_b)
                corner = (lone + step) % 3
                d_distance = sign * partial * d_fraction
                for axis in range(3):
                    vertex_gradient[faces[face, corner], axis] += d_distance * normal[axis]
                    plane_gradient[axis] += d_distance * corners[corner, axis]
                plane_gradient[3] -= d_distance
        direction_gradients[0, 0] += weight_1 * n0
        direction_gradients[0, 1] += weight_1 * n1
        direction_gradients[0, 2] += weight_1 * n2
        direction_gradients[1, 0] += weight_2 * n0
        direction_gradients[1, 1] += weight_2 * n1
        direction_gradients[1, 2] += weight_2 * n2
    return energy, vertex_gradient, plane_gradient, direction_gradients


def _run_kernel(state: CastState, with_gradient: bool):
    return _energy_kernel(
        state.vertices, state.faces, state.plane_normal, state.plane_offset,
        state.direction_1, state.direction_2, state.tolerance, TOLERANCES.distance, with_gradient,
    )


def castability_energy(state: CastState) -> float:
    """E of (2), mm^2 (the integrand is dimensionless)."""
    return float(_run_kernel(state, False)[0])


@dataclass(frozen=True)
class EnergyGradient:
    """E and its gradients: vertices (n, 3), plane normal (3,), plane offset,
    direction_1 (3,), direction_2 (3,) (unconstrained: not projected on the sphere)."""

    energy: float
    vertices: np.ndarray
    plane_normal: np.ndarray
    plane_offset: float
    direction_1: np.ndarray
    direction_2: np.ndarray


def energy_and_gradient(state: CastState) -> EnergyGradient:
    """E of (2) with its analytic gradients (Appendix A, A.1 and A.2, plus the split)."""
    energy, vertices, plane, directions = _run_kernel(state, True)
    return EnergyGradient(float(energy), vertices, plane[:3].copy(), float(plane[3]), directions[0].copy(), directions[1].copy())


def castable_energy_limit(state: CastState, geometry: FaceGeometry | None = None) -> float:
    """mm^2: the largest energy (2) a castable state may have, :data:`CASTABLE_ENERGY_RATIO` times its area."""
    geometry = geometry or face_geometry(state)
    return CASTABLE_ENERGY_RATIO * float(geometry.areas.sum())


def is_castable(state: CastState, geometry: FaceGeometry | None = None) -> bool:
    """Whether the state is castable at its tolerance: energy (2) within
    :func:`castable_energy_limit` (rounding noise is not a violation)."""
    return castability_energy(state) <= castable_energy_limit(state, geometry)


def snap_to_plane(vertices: np.ndarray, normal, offset: float) -> tuple[np.ndarray, int]:
    """Vertices (n, 3) mm within :data:`PLANE_SNAP_RATIO` of the largest absolute
    coordinate from the plane ``normal . x = offset`` moved onto it, and how many moved."""
    vertices = np.array(vertices, dtype=np.float64)
    normal = unit_vector(normal, "plane normal")
    heights = vertices @ normal - float(offset)
    near = (np.abs(heights) <= PLANE_SNAP_RATIO * float(np.abs(vertices).max(initial=0.0))) & (heights != 0.0)
    vertices[near] -= np.outer(heights[near], normal)
    return vertices, int(near.sum())
