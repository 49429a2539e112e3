"""From a closed mesh to a castable one: plane, tetrahedra, pins, deformation, report.

The job behind ``fabkernel castable`` and ``fabkernel mold --deform``: the
optimal (or a given) cut plane of :mod:`kernel.casting.analysis.search`, the
tetrahedral mesh of :mod:`kernel.mesh.tetrahedra`, pins snapped to its nearest
vertices, importance marks carried from the input's faces to the nearest
boundary faces, :func:`kernel.casting.deformation.deform.make_castable`, and what a designer
checks afterwards: the two-sided Hausdorff distance to the input over the
bounding-box diagonal (seed 000 App. C, :mod:`kernel.mesh.distance`), the
volume change and a picture of the displacement. The plane search is
seeded; fTetWild is not (its floatTetWild::Random draws its seed from
std::random_device), so its tetrahedra, and the result, vary between runs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from kernel.casting.analysis.search import best_state
from kernel.casting.deformation.deform import Deformation, TetrahedralCast, make_castable, refuse_linked_parts
from kernel.casting.deformation.settings import DeformSettings
from kernel.core.limits import check_castable_faces
from kernel.core.progress import Progress
from kernel.mesh.distance import relative_hausdorff, surface_distance
from kernel.mesh.io import check_mesh
from kernel.mesh.tetrahedra import tetrahedralize


@dataclass(frozen=True)
class CastableJob:
    """A finished castability deformation with its figures.

    Attributes
    ----------
    deformation : Deformation
    displacement : (k,) float, mm
        Distance of each vertex of ``deformation.state`` from the input surface.
    relative_hausdorff : float
        Two-sided Hausdorff distance from the input to the result over the
        input's bounding-box diagonal.
    volume_change : float
        Result volume over input volume, minus 1.
    pins : (p, 3) float, mm
        Where the pins were put (tetrahedral-mesh vertices).
    """

    deformation: Deformation
    displacement: np.ndarray
    relative_hausdorff: float
    volume_change: float
    pins: np.ndarray

    def report(self) -> dict:
        """JSON-ready figures of the job."""
        state = self.deformation.state
        return {
            "castable": self.deformation.castable,
            "energy": self.deformation.energy,
            "tolerance": state.tolerance,
            "plane": {"normal": state.plane_normal.tolist(), "offset": state.plane_offset},
            "direction_1": state.direction_1.tolist(),
            "direction_2": state.direction_2.tolist(),
            "runs": self.deformation.runs,
            "stalled": self.deformation.stalled,
            "castability_energy_by_run": self.deformation.castability_energies,
            "relative_hausdorff": self.relative_hausdorff,
            "largest_displacement_mm": float(self.displacement.max()),
            "volume_change": self.volume_change,
            "pins": self.pins.tolist(),
            "limitations": list(self.deformation.limitations),
        }


def _nearest_vertices(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    return np.unique(cKDTree(vertices).query(np.asarray(points, dtype=np.float64).reshape(-1, 3))[1])


def _carried_marks(face_marks: np.ndarray | None, vertices, faces, cast: TetrahedralCast) -> np.ndarray | None:
    """Marks per input face (m,) carried to each boundary face of ``cast`` from the input face nearest its centroid."""
    if face_marks is None:
        return None
    centroids = np.asarray(vertices)[np.asarray(faces)].mean(axis=1)
    boundary = cast.vertices[cast.boundary_faces].mean(axis=1)
    return np.asarray(face_marks)[cKDTree(centroids).query(boundary)[1]]


def deform_to_castable(
    vertices: np.ndarray,
    faces: np.ndarray,
    plane=None,
    pins=None,
    face_marks=None,
    settings: DeformSettings | None = None,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
    seed: int = 0,
) -> CastableJob:
    """Make a closed mesh castable (seed 000 Algorithm 1) and measure the result.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, outward
    plane : (nx, ny, nz, offset), optional
        Cut plane; default the optimal one.
    pins : (p, 3) float, mm, optional
        Points to hold on the plane (each snaps to the nearest tetrahedral-mesh vertex).
    face_marks : (m,) int, optional
        Importance marks per input face.
    settings : DeformSettings, optional
    progress : callable, optional
        ``progress(done, total, message)``.
    stop : callable, optional
        Polled between elastoplastic runs; True ends the loop (see :func:`kernel.casting.deformation.deform.make_castable`).
    seed : int
        Seed of the plane search (:func:`kernel.casting.analysis.search.optimal_plane`).

    Raises
    ------
    ParameterError
        More faces than :data:`kernel.core.limits.MAXIMUM_CASTABLE_FACES`, before any work.
    ImpossibleCastError
        Linked parts: checked first, before the plane search and the tetrahedra.
    """
    vertices, faces = np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    if face_marks is not None and len(face_marks) != len(faces):
        raise ValueError(f"face marks: {len(face_marks)} given for {len(faces)} faces")
    check_castable_faces(len(faces))
    refuse_linked_parts(vertices, faces)
    state = best_state(vertices, faces, plane, progress=progress, seed=seed).state
    tet_mesh = tetrahedralize(vertices, faces, progress=progress)
    cast = TetrahedralCast(tet_mesh.vertices, tet_mesh.tets, tet_mesh.boundary_faces, tet_mesh.boundary_tets)
    pinned = np.zeros(0, dtype=np.int64) if pins is None or len(pins) == 0 else _nearest_vertices(pins, cast.vertices)
    deformation = make_castable(cast, state, pins=pinned, marks=_carried_marks(face_marks, vertices, faces, cast), settings=settings, progress=progress, stop=stop)
    result = deformation.state
    displacement = surface_distance(result.vertices, vertices, faces)
    distance = relative_hausdorff(vertices, faces, result.vertices, result.faces)
    change = check_mesh(result.vertices, result.faces).volume / check_mesh(vertices, faces).volume - 1.0
    return CastableJob(deformation, displacement, distance, change, cast.vertices[pinned])


def write_displacement_picture(job: CastableJob, path: Path) -> Path:
    """The result coloured by displacement (mm, with its colour bar), seen along the plane
    from both sides with the pour direction up (:func:`kernel.casting.pictures.displacement_figure`), as PNG."""
    from kernel.casting.pictures import displacement_figure
    from kernel.pictures.legends import save_png

    return save_png(displacement_figure(job.deformation.state, job.displacement), path)
