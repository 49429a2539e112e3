"""Castability of a two-piece mold state: removability, the energy (2) and its gradients.

Implements seed ``000_4a6205648933b786`` §3-4 and Appendix A. A *state* is a
closed triangle mesh (V, F), a cut plane p = (n, o) (unit normal n, offset o:
the plane is n.x = o) and two removal directions: d1 for the side n.x >= o,
d2 for the other. A face is removable on its side when N.d >= tau (1). The
castability energy

    E = 1/2 * integral over the surface of min(N.d(x) - tau, 0)^2 dA      (2)

is zero exactly when every face satisfies (1) on its side. Faces that
straddle the plane are split exactly (Appendix A): the part on the side of
the lone vertex is the small triangle it forms with the plane, so only the
area fraction phi on the d1 side is needed, a smooth function of the signed
distances of the three vertices.

Gradients are analytic: with respect to the vertices (A.1, A.2 plus the
split), the plane (n, o) and both directions. (A.2) as printed scales by
1/A; differentiating the unit normal gives 1/(2A) for the triangle area A,
which is what finite differences confirm (tests/test_castability.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


def _frozen(array, dtype) -> np.ndarray:
    value = np.array(array, dtype=dtype)
    value.setflags(write=False)
    return value


def _unit(vector, name: str) -> np.ndarray:
    value = np.asarray(vector, dtype=np.float64).reshape(3)
    length = float(np.linalg.norm(value))
    if not np.isfinite(length) or length == 0.0:
        raise ValueError(f"{name} = {value.tolist()}: must be a finite non-zero vector")
    return value / length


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
        vertices = _frozen(self.vertices, np.float64)
        faces = _frozen(self.faces, np.int64)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.isfinite(vertices).all():
            raise ValueError(f"vertices: must be a finite (n, 3) array, got shape {vertices.shape}")
        if faces.ndim != 2 or faces.shape[1] != 3 or faces.size == 0:
            raise ValueError(f"faces: must be a non-empty (m, 3) array, got shape {faces.shape}")
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise ValueError(f"faces: indices must lie in [0, {len(vertices) - 1}]")
        if not (np.isfinite(self.tolerance) and 0.0 <= self.tolerance < 1.0):
            raise ValueError(f"tolerance = {self.tolerance!r}: must be in [0, 1)")
        if not np.isfinite(self.plane_offset):
            raise ValueError(f"plane_offset = {self.plane_offset!r}: must be finite")
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)
        for name in ("plane_normal", "direction_1", "direction_2"):
            object.__setattr__(self, name, _frozen(_unit(getattr(self, name), name), np.float64))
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


def _lone_vertex(distances: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For straddling faces: the vertex alone on its side, and whether it is on side 1.

    Returns (straddling mask (m,), lone index (m,), lone_on_side_1 (m,) bool).
    """
    above = distances > 0.0
    count = above.sum(axis=1)
    straddling = (count == 1) | ((count == 2) & (distances < 0.0).any(axis=1))
    lone_above = count == 1
    lone = np.where(lone_above, np.argmax(above, axis=1), np.argmax(~above, axis=1))
    return straddling, lone, lone_above


def _split_terms(distances: np.ndarray, lone: np.ndarray):
    """psi = s_l^2 / ((s_l - s_a)(s_l - s_b)) and its partials for each face (lone vertex l)."""
    rows = np.arange(len(distances))
    s_l = distances[rows, lone]
    s_a = distances[rows, (lone + 1) % 3]
    s_b = distances[rows, (lone + 2) % 3]
    gap_a, gap_b = s_l - s_a, s_l - s_b
    with np.errstate(divide="ignore", invalid="ignore"):
        psi = s_l**2 / (gap_a * gap_b)
        d_lone = 2 * s_l / (gap_a * gap_b) - psi * (1 / gap_a + 1 / gap_b)
        d_a = psi / gap_a
        d_b = psi / gap_b
    return psi, d_lone, d_a, d_b


def face_geometry(state: CastState) -> FaceGeometry:
    """Areas, normals, plane distances and side-1 area fractions of every face."""
    corners = state.vertices[state.faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    double_areas = np.linalg.norm(cross, axis=1)
    normals = cross / np.where(double_areas > 0, double_areas, 1.0)[:, None]
    distances = corners @ state.plane_normal - state.plane_offset
    fraction = (distances >= 0.0).all(axis=1).astype(np.float64)
    straddling, lone, lone_above = _lone_vertex(distances)
    psi, _, _, _ = _split_terms(distances[straddling], lone[straddling])
    fraction[straddling] = np.where(lone_above[straddling], psi, 1.0 - psi)
    return FaceGeometry(0.5 * double_areas, normals, distances, fraction)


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


def violating_faces(state: CastState, geometry: FaceGeometry | None = None) -> np.ndarray:
    """Boolean mask (m,): faces with a part that breaks (1) on its side."""
    geometry = geometry or face_geometry(state)
    margin_1, margin_2 = removability_margins(state, geometry)
    return ((geometry.fraction_1 > 0) & (margin_1 < 0)) | ((geometry.fraction_1 < 1) & (margin_2 < 0))


def violating_area(state: CastState, geometry: FaceGeometry | None = None) -> float:
    """Area (mm^2) of the surface that breaks (1) on its side (split faces counted by part)."""
    geometry = geometry or face_geometry(state)
    margin_1, margin_2 = removability_margins(state, geometry)
    part_1 = geometry.fraction_1 * (margin_1 < 0)
    part_2 = (1 - geometry.fraction_1) * (margin_2 < 0)
    return float(np.dot(geometry.areas, part_1 + part_2))


def castability_energy(state: CastState) -> float:
    """E of (2), mm^2 (the integrand is dimensionless)."""
    geometry = face_geometry(state)
    margin_1, margin_2 = removability_margins(state, geometry)
    shortfall_1, shortfall_2 = np.minimum(margin_1, 0.0), np.minimum(margin_2, 0.0)
    density = geometry.fraction_1 * shortfall_1**2 + (1 - geometry.fraction_1) * shortfall_2**2
    return 0.5 * float(np.dot(geometry.areas, density))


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
    """E of (2) with its analytic gradients (Appendix A, A.1 and A.2)."""
    geometry = face_geometry(state)
    areas, normals, fraction = geometry.areas, geometry.normals, geometry.fraction_1
    margin_1, margin_2 = removability_margins(state, geometry)
    shortfall_1, shortfall_2 = np.minimum(margin_1, 0.0), np.minimum(margin_2, 0.0)
    energy = 0.5 * float(np.dot(areas, fraction * shortfall_1**2 + (1 - fraction) * shortfall_2**2))

    d_area = 0.5 * (fraction * shortfall_1**2 + (1 - fraction) * shortfall_2**2)  # dE/dA (m,)
    d_normal = areas[:, None] * (  # dE/dN (m, 3)
        (fraction * shortfall_1)[:, None] * state.direction_1 + ((1 - fraction) * shortfall_2)[:, None] * state.direction_2
    )
    d_fraction = 0.5 * areas * (shortfall_1**2 - shortfall_2**2)  # dE/dphi (m,)

    corners = state.vertices[state.faces]
    vertex_gradient = np.zeros((len(state.faces), 3, 3))
    double_areas = np.where(areas > 0, 2 * areas, 1.0)
    for corner in range(3):
        following, opposite = corners[:, (corner + 1) % 3], corners[:, (corner + 2) % 3]
        edge = opposite - following  # w - v for the corner u of (u, v, w)
        area_gradient = 0.5 * np.cross(normals, edge)  # (A.1)
        # (A.2): only moving u off the face's plane turns N, towards (w - v) x N, by 1 / (2A) per mm.
        turn = np.einsum("ij,ij->i", d_normal, np.cross(edge, normals)) / double_areas
        vertex_gradient[:, corner] = d_area[:, None] * area_gradient + turn[:, None] * normals

    plane_normal_gradient = np.zeros(3)
    plane_offset_gradient = 0.0
    straddling, lone, lone_above = _lone_vertex(geometry.distances)
    if straddling.any():
        faces_cut = np.flatnonzero(straddling)
        _, d_lone, d_a, d_b = _split_terms(geometry.distances[faces_cut], lone[faces_cut])
        sign = np.where(lone_above[faces_cut], 1.0, -1.0)  # phi = psi or 1 - psi
        d_distances = np.zeros((len(faces_cut), 3))
        rows = np.arange(len(faces_cut))
        for partial, offset in ((d_lone, 0), (d_a, 1), (d_b, 2)):
            d_distances[rows, (lone[faces_cut] + offset) % 3] = sign * partial * d_fraction[faces_cut]
        vertex_gradient[faces_cut] += d_distances[:, :, None] * state.plane_normal
        plane_normal_gradient = np.einsum("fk,fkj->j", d_distances, corners[faces_cut])
        plane_offset_gradient = -float(d_distances.sum())

    gradient = np.zeros_like(state.vertices)
    np.add.at(gradient, state.faces.reshape(-1), vertex_gradient.reshape(-1, 3))
    return EnergyGradient(
        energy=energy,
        vertices=gradient,
        plane_normal=plane_normal_gradient,
        plane_offset=plane_offset_gradient,
        direction_1=(areas * fraction * shortfall_1) @ normals,
        direction_2=(areas * (1 - fraction) * shortfall_2) @ normals,
    )
