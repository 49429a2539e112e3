"""Make a shape castable: elastoplastic volumetric ARAP with injected rotations.

Seed ``000_4a6205648933b786`` §5.2-§6.2 and Algorithm 1, on a tetrahedral
mesh whose boundary is the design surface. Until no boundary face wholly on
one side breaks N.d >= 0, or a budget is spent: the removal directions are
re-optimized (:func:`kernel.casting.analysis.search.optimal_directions`); one
ARAP run (:mod:`kernel.casting.deformation.arap`) injects into every local
step the smallest rotation turning each violating face to N.d =
``overshoot`` (§5.3), smoothed by quaternion blending (§5.4, eq. 8); its
result becomes the rest pose (the plastic step of Fig. 7). The weights, and
with them the factorized system, stay those of the first pose. Pins (§6.1)
hold vertices on the plane; importance marks (§6.2) double the weights of
their tetrahedra. Then, and only then (Fig. 13), the post-processing
minimizes the castability energy (2) over the surface at tau > 0
(Algorithm 1, line 100). docs/notes/deformation.md has the details.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from kernel.casting.analysis.castability import CastState, castability_energy, energy_and_gradient, face_geometry, is_castable, violating_faces
from kernel.casting.analysis.search import optimal_directions
from kernel.casting.deformation.arap import ARAPSolver, cotangent_weights
from kernel.casting.deformation.limits import limitations as shape_limitations
from kernel.casting.deformation.limits import linked_parts
from kernel.casting.deformation.rotation_smoothing import face_neighbours, smooth_rotations
from kernel.casting.deformation.settings import DeformSettings
from kernel.core.parameters import ParameterError
from kernel.core.progress import Progress
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.plane_split import split_at_plane
from kernel.mesh.primitives import face_normals
from kernel.mesh.self_intersection import self_intersections


class ImpossibleCastError(ValueError):
    """No cut plane and no deformation can make the shape castable (seed 000 §7.1)."""


@dataclass(frozen=True)
class TetrahedralCast:
    """A cast as a tetrahedral mesh with its boundary surface.

    Attributes
    ----------
    vertices : (n, 3) float, mm
    tets : (t, 4) int, positively oriented
    boundary_faces : (b, 3) int
        Outward boundary triangles, indexing ``vertices``.
    boundary_tets : (b,) int
        The tetrahedron of each boundary face.
    """

    vertices: np.ndarray
    tets: np.ndarray
    boundary_faces: np.ndarray
    boundary_tets: np.ndarray


@dataclass(frozen=True)
class Deformation:
    """Result of :func:`make_castable`.

    Attributes
    ----------
    positions : (n, 3) float, mm
        Deformed tetrahedral-mesh vertices (before post-processing).
    state : CastState
        The deformed surface, cut along the plane by the post-processing, with
        its plane, directions and the post-processing tolerance.
    energy : float, mm^2
        Castability energy (2) of ``state`` (at its tolerance).
    castable : bool
        The energy (2) at tau is within :func:`kernel.casting.analysis.castability.castable_energy_limit`
        (rounding noise is no violation), and the surface does not pass through
        itself (:mod:`kernel.mesh.self_intersection`).
    runs : int
        Elastoplastic runs done.
    castability_energies : list of float
        Castability energy (tau = 0) before each run, and at the end.
    arap_energies : list of list of float
        ARAP energy after each iteration of each run.
    stalled : bool
        The loop stopped because it stopped making progress.
    limitations : tuple of str
        What the method can't handle here (§7.1), in words.
    """

    positions: np.ndarray
    state: CastState
    energy: float
    castable: bool
    runs: int
    castability_energies: list = field(default_factory=list)
    arap_energies: list = field(default_factory=list)
    stalled: bool = False
    limitations: tuple = ()


def surface_of(cast: TetrahedralCast, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The boundary as a compact mesh: vertices (k, 3), faces (b, 3) and the
    tetrahedral-mesh index (k,) of each surface vertex."""
    used, compact = np.unique(cast.boundary_faces, return_inverse=True)
    return positions[used], compact.reshape(-1, 3), used


def refuse_linked_parts(vertices: np.ndarray, faces: np.ndarray) -> None:
    """Raise :class:`ImpossibleCastError` if the surface has linked parts (§7.1)."""
    if linked_parts(vertices, faces):
        raise ImpossibleCastError("the shape has linked parts (like two tori in a Hopf link): no cut plane and no deformation "
                                  "makes it castable in a two-piece mold (seed 000 §7.1); cast the parts separately")


def _rotation_towards(normals: np.ndarray, directions: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotations (k, 3, 3) turning each normal towards its direction by ``angles`` (k,) radians."""
    axes = np.cross(normals, directions)
    lengths = np.linalg.norm(axes, axis=1)
    # A normal exactly opposite its direction: any axis across it.
    helper = np.eye(3)[np.argmin(np.abs(normals), axis=1)]
    fallback = np.cross(normals, helper)
    axes = np.where(lengths[:, None] > 1e-12, axes, fallback)
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return Rotation.from_rotvec(axes * angles[:, None]).as_matrix()


def injected_rotations(cast: TetrahedralCast, positions: np.ndarray, state: CastState, overshoot: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-tetrahedron injected rotations (t, 3, 3) (§5.3), and the angle (radians)
    each violating boundary face needs (b,), 0 for the others.

    A boundary face wholly on side 1 (2) that breaks N.d1 >= 0 (N.d2 >= 0)
    is turned about N x d until N.d = ``overshoot``; faces cut by the plane
    are skipped. A tetrahedron with several such faces gets their product.
    """
    corners = positions[cast.boundary_faces]
    normals = face_normals(positions, cast.boundary_faces)
    heights = corners @ state.plane_normal - state.plane_offset
    heights[np.abs(heights) <= TOLERANCES.distance] = 0.0
    side_1, side_2 = (heights >= 0).all(axis=1), (heights <= 0).all(axis=1)
    directions = np.where(side_1[:, None], state.direction_1, state.direction_2)
    cosine = np.einsum("ij,ij->i", normals, directions)
    violating = (side_1 ^ side_2) & (cosine < 0)
    needed = np.zeros(len(normals))
    needed[violating] = np.arccos(np.clip(cosine[violating], -1, 1)) - np.arccos(overshoot)
    turns = _rotation_towards(normals[violating], directions[violating], needed[violating])
    return _products(len(cast.tets), np.asarray(cast.boundary_tets[violating], dtype=np.int64), turns), needed


@njit(cache=True)
def _products(count: int, tets: np.ndarray, turns: np.ndarray) -> np.ndarray:
    """Per-tetrahedron rotations (count, 3, 3): the product of the ``turns`` (k, 3, 3)
    of each tetrahedron in ``tets`` (k,), later ones applied after earlier ones."""
    rotations = np.zeros((count, 3, 3))
    for t in range(count):
        for a in range(3):
            rotations[t, a, a] = 1.0
    for index in range(tets.shape[0]):
        rotations[tets[index]] = turns[index] @ rotations[tets[index]]
    return rotations


@dataclass(frozen=True)
class _Unchanged:
    """The state as given, where :func:`optimal_directions` would return its result."""

    state: CastState


def _surface_state(cast: TetrahedralCast, positions: np.ndarray, state: CastState) -> CastState:
    vertices, faces, _ = surface_of(cast, positions)
    return CastState(vertices, faces, state.plane_normal, state.plane_offset, state.direction_1, state.direction_2, 0.0)


def _elastoplastic_castable(state: CastState) -> bool:
    """No face wholly on one side breaks N.d >= 0 (straddling faces are the post-processing's)."""
    geometry = face_geometry(state)
    whole = (geometry.fraction_1 == 0.0) | (geometry.fraction_1 == 1.0)
    return not (violating_faces(state, geometry, TOLERANCES.removability) & whole).any()


def _importance(cast: TetrahedralCast, marks: np.ndarray | None) -> np.ndarray:
    """Weight factor per tetrahedron (t,): 2 ** (marks of its boundary faces)."""
    factor = np.ones(len(cast.tets))
    if marks is not None:
        counts = np.zeros(len(cast.tets))
        np.add.at(counts, cast.boundary_tets, np.asarray(marks, dtype=np.float64))
        factor = 2.0**counts
    return factor


def _run(solver: ARAPSolver, cast: TetrahedralCast, positions: np.ndarray, state: CastState, neighbours: np.ndarray, settings: DeformSettings) -> tuple[np.ndarray, list[float]]:
    """One ARAP run from the rest pose ``positions`` with rotations injected into
    every local step (§5.3), after the best-fit rotations (7), smoothed (§5.4).

    Returns the pose and the ARAP energy after each iteration.
    """
    solver.restart(positions)
    rotations = np.tile(np.eye(3), (len(solver.tets), 1, 1))
    energies: list[float] = []
    current = positions
    for _ in range(settings.iterations_per_run):
        injected, _ = injected_rotations(cast, current, state, settings.overshoot)
        rotations = injected @ rotations
        rotations = smooth_rotations(rotations, neighbours, settings.smoothing_strength, settings.smoothing_iterations)
        current = solver.global_step(rotations, current=positions)
        rotations = solver.local_step(current)
        energies.append(solver.energy(current, rotations))
        if len(energies) > 1 and abs(energies[-1] - energies[-2]) <= settings.run_progress * energies[-2]:
            break
    return current, energies


def arap_run(solver: ARAPSolver, rest: np.ndarray, iterations: int, progress: float) -> tuple[np.ndarray, list[float]]:
    """Plain local-global ARAP from ``rest`` (no injection) until an iteration lowers
    the energy by less than ``progress`` of itself; the pose and the energies."""
    solver.restart(rest)
    rotations = np.tile(np.eye(3), (len(solver.tets), 1, 1))
    energies: list[float] = []
    current = rest
    for _ in range(iterations):
        current = solver.global_step(rotations, current=rest)
        rotations = solver.local_step(current)
        energies.append(solver.energy(current, rotations))
        if len(energies) > 1 and energies[-2] - energies[-1] <= progress * energies[-2]:
            break
    return current, energies


def postprocess(state: CastState, tolerance: float, iterations: int, rounds: int = 12, hold_parting_line: bool = False) -> CastState:
    """Minimize the castability energy (2) over the vertex positions at ``tolerance``
    (Algorithm 1, line 100) until the state is castable at tau
    (:func:`kernel.casting.analysis.castability.is_castable`).

    The surface is first cut along the plane (:func:`kernel.mesh.plane_split.split_at_plane`):
    no face straddles it, and the vertices of the parting line only slide
    in the plane, or hold still with ``hold_parting_line`` (sliding, the
    line can cross itself in the plane; held, the rest of the surface does
    all the moving: docs/notes/deformation.md). Each round aims at a slightly
    larger tolerance than asked (tau + 0.01 * round), so that faces cross tau
    instead of creeping towards it.
    """
    vertices, faces, on_plane = split_at_plane(state.vertices, state.faces, state.plane_normal, state.plane_offset)
    state = state.with_(vertices=vertices, faces=faces, tolerance=tolerance)
    shape = vertices.shape
    normal = state.plane_normal
    bounds = None
    if hold_parting_line:
        held = np.repeat(on_plane, 3)
        bounds = [(value, value) if hold else (None, None) for value, hold in zip(vertices.ravel(), held)]

    def on_the_plane(flat: np.ndarray) -> np.ndarray:
        points = flat.reshape(shape).copy()
        points[on_plane] -= np.outer(points[on_plane] @ normal - state.plane_offset, normal)
        return points

    for round_index in range(rounds):
        if is_castable(state):
            break
        aimed = state.with_(tolerance=min(tolerance + 0.01 * (round_index + 1), 0.99))

        def objective(flat: np.ndarray) -> tuple[float, np.ndarray]:
            gradient = energy_and_gradient(aimed.with_(vertices=flat.reshape(shape)))
            moves = gradient.vertices.copy()
            moves[on_plane] -= np.outer(moves[on_plane] @ normal, normal)  # the parting line slides in the plane
            return gradient.energy, moves.ravel()

        def done(intermediate_result) -> None:
            if is_castable(state.with_(vertices=on_the_plane(intermediate_result.x))):
                raise StopIteration  # castable at the asked tolerance: stop here

        found = minimize(objective, state.vertices.ravel(), jac=True, method="L-BFGS-B", bounds=bounds, callback=done, options={"maxiter": iterations})
        state = state.with_(vertices=on_the_plane(found.x))
    return state


def make_castable(
    cast: TetrahedralCast,
    state: CastState,
    pins: np.ndarray | None = None,
    marks: np.ndarray | None = None,
    settings: DeformSettings | None = None,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
) -> Deformation:
    """Deform ``cast`` until it is castable for ``state``'s plane (directions re-optimized).

    Parameters
    ----------
    cast : TetrahedralCast
    state : CastState
        Plane and starting directions; its mesh is ignored (the cast's boundary is used).
    pins : (k,) int, optional
        Tetrahedral-mesh vertices held on the plane.
    marks : (b,) int, optional
        Importance marks per boundary face (0, 1, 2, ...).
    settings : DeformSettings, optional
    progress : callable, optional
        ``progress(done, total, message)`` after each run, the message holding
        the castability energy.
    stop : callable, optional
        Polled between runs; True ends the loop (the post-processing still runs).
    """
    settings = settings or DeformSettings()
    start = _surface_state(cast, cast.vertices, state)
    refuse_linked_parts(start.vertices, start.faces)
    if marks is not None and len(marks) != len(cast.boundary_faces):
        raise ParameterError("marks", len(marks), f"needs one entry per boundary face ({len(cast.boundary_faces)})")
    normal = state.plane_normal
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    across = np.cross(normal, helper)
    across /= np.linalg.norm(across)
    frame = np.array([across, np.cross(normal, across), normal])
    weights = cotangent_weights(cast.vertices, cast.tets) * _importance(cast, marks)[:, None]
    solver = ARAPSolver(cast.vertices, cast.tets, weights, frame, state.plane_offset, np.zeros(0) if pins is None else pins)
    neighbours = face_neighbours(cast.tets)
    positions = np.array(cast.vertices, dtype=np.float64)
    if pins is not None and len(pins):  # plain ARAP brings the pins onto the plane first
        positions = arap_run(solver, positions, settings.iterations_per_run, settings.run_progress)[0]
    directions = optimal_directions if settings.optimize_directions else (lambda given: _Unchanged(given))
    current = directions(_surface_state(cast, positions, state)).state
    castability_energies, arap_energies = [castability_energy(current)], []
    limitations = shape_limitations(start)
    best, since_best, stalled, runs = castability_energies[0], 0, False, 0
    for runs in range(1, settings.max_runs + 1):
        if _elastoplastic_castable(current) or (stop is not None and stop()):
            runs -= 1
            break
        if runs == 1:
            _, needed = injected_rotations(cast, positions, current, settings.overshoot)
            if (needed > np.pi / 2).any():
                limitations.append(f"{int((needed > np.pi / 2).sum())} faces would need more than 90 degrees of rotation (§7.1): "
                                   "they may turn the wrong way; pin the shape to the plane or choose another plane")
        positions, energies = _run(solver, cast, positions, current, neighbours, settings)
        arap_energies.append(energies)
        current = directions(_surface_state(cast, positions, current)).state
        castability_energies.append(castability_energy(current))
        if progress is not None:
            progress(runs, settings.max_runs, f"E = {castability_energies[-1]:.4g}")
        if castability_energies[-1] < 0.99 * best:
            best, since_best = castability_energies[-1], 0
        else:
            since_best += 1
        if since_best >= settings.stall_runs:
            stalled = True
            break
    final = postprocess(current, settings.tolerance, settings.postprocess_iterations)
    crossings = self_intersections(final.vertices, final.faces)
    if len(crossings):  # the parting line crossed itself as it slid: hold it instead
        final = postprocess(current, settings.tolerance, settings.postprocess_iterations, hold_parting_line=True)
        crossings = self_intersections(final.vertices, final.faces)
    energy = castability_energy(final)
    if len(crossings):
        where = final.vertices[final.faces[crossings[0, 0]]].mean(axis=0)
        limitations.append(f"the deformed surface passes through itself at {len(crossings)} pairs of faces "
                           f"(first near {', '.join(f'{value:.1f}' for value in where)} mm): no mold can be made of it; "
                           "pin the shape near there or choose another plane")
    castable = is_castable(final) and not len(crossings)
    return Deformation(positions, final, energy, castable, runs, castability_energies, arap_energies, stalled, tuple(limitations))
