"""One castability analysis of a mesh, as a report a mold maker reads.

Combines the castability energy of seed ``000_4a6205648933b786`` (the
optimal plane and directions, or a given plane) with the direction tests of
seed ``002_4e287786d706f45e`` (castable directions among candidates, draft)
into a JSON-ready dict.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kernel.casting.analysis.castability import CastState, face_sides, is_castable, violating_faces
from kernel.casting.analysis.exact.candidates import exact_castable_directions
from kernel.casting.analysis.search import SearchResult, best_state, sphere_directions
from kernel.casting.analysis.visibility import DEFAULT_RESOLUTION, DirectionTester, draft_angles
from kernel.core.progress import Progress
from kernel.mesh.primitives import face_areas, face_normals

SIDE_COLOURS = {1: (0.35, 0.6, 0.9), 2: (0.45, 0.8, 0.45), 0: (0.95, 0.85, 0.3)}
"""Render colours: removable on the d1 side (blue), on the d2 side (green), cut by the plane (yellow)."""
VIOLATION_COLOUR = (0.9, 0.15, 0.1)


def candidate_directions(vertices: np.ndarray, faces: np.ndarray, sphere_samples: int = 64, face_samples: int = 256) -> np.ndarray:
    """Candidate casting directions (k, 3), unit (seed 002 §4): the principal axes of
    the vertex cloud, the normals of the largest faces (the most area-weighted
    ``face_samples``, duplicates merged) and a sampled half sphere.

    A direction and its opposite test the same two-part mold, so only one of each is kept.
    """
    centred = vertices - vertices.mean(axis=0)
    principal = np.linalg.svd(centred, full_matrices=False)[2]
    largest = np.argsort(-face_areas(vertices, faces))[:face_samples]
    normals = face_normals(vertices, faces)[largest]
    sampled = sphere_directions(2 * sphere_samples)
    candidates = np.vstack([principal, normals, sampled[sampled[:, 2] >= 0]])
    # One of each +-pair, then merge directions closer than 1e-6 rad.
    flip = (candidates[:, 2] < 0) | ((candidates[:, 2] == 0) & ((candidates[:, 1] < 0) | ((candidates[:, 1] == 0) & (candidates[:, 0] < 0))))
    candidates[flip] *= -1
    _, first = np.unique(np.round(candidates, 6), axis=0, return_index=True)
    return candidates[np.sort(first)]


def minimum_draft(state: CastState) -> float:
    """Smallest draft (deg) of any face against the removal direction of its side
    (faces cut by the plane count on both sides)."""
    sides = face_sides(state)
    drafts = [
        draft_angles(state.vertices, state.faces[(sides == side) | (sides == 0)], direction).min()
        for side, direction in ((1, state.direction_1), (2, state.direction_2))
        if ((sides == side) | (sides == 0)).any()
    ]
    return float(min(drafts))


def analyze(
    vertices: np.ndarray,
    faces: np.ndarray,
    plane: tuple[float, float, float, float] | None = None,
    tolerance: float = 0.0,
    directions: np.ndarray | None = None,
    resolution: int = DEFAULT_RESOLUTION,
    progress: Progress | None = None,
    exact: bool = False,
) -> tuple[SearchResult, dict]:
    """Analyse a closed mesh for two-piece casting.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
    plane : (nx, ny, nz, offset), optional
        The cut plane n.x = offset; without it the optimal plane is searched.
    tolerance : float
        tau of the removability condition (1).
    directions : (k, 3) float, optional
        Directions to test for castability (seed 002); default
        :func:`candidate_directions` (principal axes, largest faces' normals, sampled sphere).
    resolution : int
        Pixels of the visibility test along the part's projection.
    progress : callable, optional
        ``progress(done, total, message)``.
    exact : bool
        Test the exact candidates of seed 002 §4.2 instead (the vertices of
        the pairwise inaccessibility regions and their arcs' crossings,
        :mod:`kernel.casting.analysis.exact`; parts up to 5,000 faces): if any
        direction is castable, one of these is.

    Returns
    -------
    (SearchResult, dict)
        The state with its energy, and the report.
    """
    result = best_state(vertices, faces, plane, tolerance, progress)
    if exact:
        tested, castable_mask = exact_castable_directions(vertices, faces, resolution, progress=progress)
    else:
        tested = candidate_directions(vertices, faces) if directions is None else np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        castable_mask = DirectionTester(vertices, faces, resolution).castable_directions(tested)
    if progress is not None:
        progress(1, 1, f"tested {len(tested)} directions")
    castable = [direction / np.linalg.norm(direction) for direction in tested[castable_mask]]
    state = result.state
    report = {
        "plane": {"normal": state.plane_normal.tolist(), "offset": state.plane_offset},
        "direction_1": state.direction_1.tolist(),
        "direction_2": state.direction_2.tolist(),
        "tolerance": state.tolerance,
        "energy": result.energy,
        "castable": is_castable(state),  # energy within CASTABLE_ENERGY_RATIO of the area: rounding is no violation
        "violating_faces": int(result.violating.sum()),
        "violating_area_fraction": result.violating_area_fraction,
        "minimum_draft_degrees": minimum_draft(state),
        "directions_tested": len(tested),
        "castable_directions": [direction.tolist() for direction in castable],
        "visibility_resolution": resolution,
        "candidates": "exact (seed 002 §4.2)" if exact else ("given" if directions is not None else "sampled"),
        "tested_directions": tested.tolist(),
        "tested_castable": castable_mask.tolist(),
    }
    return result, report


def removability_colours(state: CastState) -> np.ndarray:
    """Per-face colours (m, 3): removable towards d1, towards d2, cut by the plane, violating (red)."""
    sides = face_sides(state)
    colours = np.array([SIDE_COLOURS[side] for side in sides])
    colours[violating_faces(state)] = VIOLATION_COLOUR
    return colours


def write_pictures(state: CastState, report: dict, stem: Path) -> list[Path]:
    """``<stem>_removability.png`` (the cast seen along the plane from both sides, pour
    direction up, with the legend of the classes of :func:`removability_colours`) and
    ``<stem>_gauss_sphere.png`` (the tested directions, d1 and d2); returns the paths."""
    from kernel.casting.pictures import gauss_sphere_figure, removability_figure
    from kernel.pictures.legends import save_png

    removability = save_png(removability_figure(state), stem.with_name(f"{stem.name}_removability.png"))
    sphere = gauss_sphere_figure(np.array(report["tested_directions"]), np.array(report["tested_castable"], dtype=bool),
                                 state.direction_1, state.direction_2)
    return [removability, save_png(sphere, stem.with_name(f"{stem.name}_gauss_sphere.png"))]
