"""Optimal removal directions and the globally optimal cut plane of a cast.

Seed ``000_4a6205648933b786`` §5.1 minimizes the castability energy (2) over
the removal directions with L-BFGS, and §6.3 finds the globally optimal
plane by random sampling followed by local optimization. Unit vectors are
optimized through an unconstrained vector u with d = u / |u| (the energy's
gradient projected on the tangent plane, divided by |u|). Both searches run
on the mesh moved to its bounding-box centre and scaled to unit diagonal, and
map the result back: L-BFGS's stopping tests are absolute, so without that a
part and the same part x1000 (mm against metres) ended on different planes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from kernel.casting.analysis.castability import (
    CastState,
    castability_energy,
    energy_and_gradient,
    face_geometry,
    violating_area,
    violating_faces,
)
from kernel.core.parameters import unit_vector
from kernel.core.progress import Progress
from kernel.core.tolerances import TOLERANCES

STOPPING = {"ftol": 1e-15, "gtol": 1e-12}
"""L-BFGS-B's stopping tests in the searches, which run on the unit-diagonal mesh
(energies relative to the part's size squared). scipy's defaults (ftol 2.2e-9,
gtol 1e-5) act as absolute ones once E < 1 and stopped the directions of a
castable 20 mm bar at E = 6e-8 of its area, far above
:data:`kernel.casting.analysis.castability.CASTABLE_ENERGY_RATIO`; with these they reach 1e-25."""


@dataclass(frozen=True)
class SearchResult:
    """An optimized state with its energy (mm^2), violating faces (m,) bool and
    the violating share of the surface area (0..1)."""

    state: CastState
    energy: float
    violating: np.ndarray
    violating_area_fraction: float


def _result(state: CastState) -> SearchResult:
    """The state's figures; violations count beyond the numerical slack ``TOLERANCES.removability``."""
    geometry = face_geometry(state)
    slack = TOLERANCES.removability
    fraction = violating_area(state, geometry, slack) / float(geometry.areas.sum())
    return SearchResult(state, castability_energy(state), violating_faces(state, geometry, slack), fraction)


def _through_unit(vector: np.ndarray, gradient: np.ndarray) -> np.ndarray:
    """Gradient with respect to u of a function of d = u / |u| whose gradient at d is ``gradient``."""
    length = float(np.linalg.norm(vector))
    unit = vector / length
    return (gradient - unit * np.dot(unit, gradient)) / length


def optimal_directions(state: CastState, iterations: int = 200, both_starts: bool = True) -> SearchResult:
    """The state with d1 and d2 minimizing E for its mesh and plane (§5.1, L-BFGS).

    The energy splits into a d1 part and a d2 part, each convex in d over
    R^3. They are minimized from the current directions and, with
    ``both_starts``, also from the plane normal pointing away from the plane
    on each side; the better result is kept.
    """
    best = state
    starts = [(state.direction_1, state.direction_2)]
    if both_starts:
        starts.append((state.plane_normal, -state.plane_normal))
    for start_1, start_2 in starts:

        def objective(packed: np.ndarray) -> tuple[float, np.ndarray]:
            gradient = energy_and_gradient(state.with_(direction_1=packed[:3], direction_2=packed[3:]))
            g1 = _through_unit(packed[:3], gradient.direction_1)
            g2 = _through_unit(packed[3:], gradient.direction_2)
            return gradient.energy, np.concatenate([g1, g2])

        found = minimize(objective, np.concatenate([start_1, start_2]), jac=True, method="L-BFGS-B", options={"maxiter": iterations, **STOPPING})
        candidate = state.with_(direction_1=found.x[:3], direction_2=found.x[3:])
        if castability_energy(candidate) < castability_energy(best):
            best = candidate
    return _result(best)


def _pack(state: CastState) -> np.ndarray:
    return np.concatenate([state.plane_normal, [state.plane_offset], state.direction_1, state.direction_2])


def _unpack(state: CastState, packed: np.ndarray) -> CastState:
    return state.with_(plane_normal=packed[:3], plane_offset=packed[3], direction_1=packed[4:7], direction_2=packed[7:10])


def refine_state(state: CastState, iterations: int = 200) -> SearchResult:
    """Local L-BFGS over plane (normal, offset) and both directions together."""

    def objective(packed: np.ndarray) -> tuple[float, np.ndarray]:
        gradient = energy_and_gradient(_unpack(state, packed))
        g_normal = _through_unit(packed[:3], gradient.plane_normal)
        g1 = _through_unit(packed[4:7], gradient.direction_1)
        g2 = _through_unit(packed[7:10], gradient.direction_2)
        return gradient.energy, np.concatenate([g_normal, [gradient.plane_offset], g1, g2])

    found = minimize(objective, _pack(state), jac=True, method="L-BFGS-B", options={"maxiter": iterations, **STOPPING})
    candidate = _unpack(state, found.x)
    return _result(candidate if castability_energy(candidate) <= castability_energy(state) else state)


def sphere_directions(count: int) -> np.ndarray:
    """``count`` nearly uniform unit vectors (Fibonacci lattice), (count, 3)."""
    index = np.arange(count) + 0.5
    height = 1 - 2 * index / count
    angle = np.pi * (1 + 5**0.5) * index
    radius = np.sqrt(1 - height**2)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle), height])


def optimal_plane(
    vertices: np.ndarray,
    faces: np.ndarray,
    tolerance: float = 0.0,
    samples: int = 32,
    offsets: int = 3,
    refined: int = 4,
    seed: int = 0,
    progress: Progress | None = None,
) -> SearchResult:
    """The globally optimal cut plane with its optimal directions (§6.3).

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    tolerance : float
        tau of (1).
    samples : int
        Plane normals sampled (half a Fibonacci sphere: n and -n are one plane),
        besides the three coordinate and three principal axes.
    offsets : int
        Offsets per normal, spread over the middle 80 % of the mesh's extent
        along it, besides the offset through the vertex centroid.
    refined : int
        The best samples refined by local optimization of plane and directions.
    seed : int
        Seed of the random rotation of the sample lattice (the same seed, the same plane).
    progress : callable, optional
        ``progress(done, total, message)``.
    """
    original = np.asarray(vertices, dtype=np.float64)
    box_centre, scale = unit_frame(original)
    vertices = (original - box_centre) / scale
    rotation = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))[0]
    sampled = sphere_directions(2 * samples) @ rotation.T
    sampled = sampled[sampled @ rotation[:, 2] >= 0][:samples]
    # Designed parts are often cast along their own axes: try the coordinate and principal axes too.
    principal = np.linalg.svd(vertices - vertices.mean(axis=0), full_matrices=False)[2]
    normals = np.vstack([np.eye(3), principal, sampled])
    centre = vertices.mean(axis=0)
    total = len(normals) * offsets + refined
    scored = []
    for index, normal in enumerate(normals):
        heights = vertices @ normal
        low, high = np.percentile(heights, [10, 90])
        for offset in np.unique(np.append(np.linspace(low, high, offsets), normal @ centre)):
            start = CastState(vertices, faces, normal, offset, normal, -normal, tolerance)
            scored.append(optimal_directions(start, iterations=30, both_starts=False))
        if progress is not None:
            progress((index + 1) * offsets, total, "sampling planes")
    scored.sort(key=lambda result: result.energy)
    best = None
    for rank, candidate in enumerate(scored[:refined]):
        result = refine_state(candidate.state)
        if best is None or result.energy < best.energy:
            best = result
        if progress is not None:
            progress(len(normals) * offsets + rank + 1, total, "refining")
    return _result(_back_from_unit(best.state, original, box_centre, scale))


def best_state(
    vertices: np.ndarray,
    faces: np.ndarray,
    plane: tuple[float, float, float, float] | None = None,
    tolerance: float = 0.0,
    progress: Progress | None = None,
    seed: int = 0,
) -> SearchResult:
    """The optimal directions for ``plane`` (nx, ny, nz, offset: n.x = offset, mm),
    or without it the globally optimal plane with its directions (``seed``: see
    :func:`optimal_plane`)."""
    if plane is None:
        return optimal_plane(vertices, faces, tolerance=tolerance, seed=seed, progress=progress)
    vertices = np.asarray(vertices, dtype=np.float64)
    centre, scale = unit_frame(vertices)
    normal = unit_vector(plane[:3], "plane normal")
    offset = (float(plane[3]) - normal @ centre) / scale
    found = optimal_directions(CastState((vertices - centre) / scale, faces, normal, offset, normal, -normal, tolerance))
    return _result(_back_from_unit(found.state, vertices, centre, scale))


def unit_frame(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """The centre (3,) mm of the bounding box of ``vertices`` (n, 3) and its diagonal
    (mm; 1 for a single point): the searches run on (vertices - centre) / diagonal."""
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    diagonal = float(np.linalg.norm(high - low))
    return 0.5 * (low + high), diagonal if diagonal > 0 else 1.0


def _back_from_unit(state: CastState, vertices: np.ndarray, centre: np.ndarray, scale: float) -> CastState:
    """A state found on the unit mesh, on the original ``vertices`` (the plane offset scaled and shifted back)."""
    return state.with_(vertices=vertices, plane_offset=state.plane_offset * scale + float(state.plane_normal @ centre))
