"""Make a mesh or solid castable: the deformed shape as a mesh object with its report.

App side only (never imports FreeCADGui). Seed ``000_4a6205648933b786``
§5.2-§6.2 and Algorithm 1 (volumetric elastoplastic ARAP, pins, importance
weights, the tau post-processing) through :mod:`kernel.mold_box`, on the optimal
cut plane or a given one, with the §7.1 limitations (linked parts refused at
once, the others reported). :func:`castable_mesh` computes without touching a
document (pins are points held on the plane, weights marks per source triangle;
``stop`` ends the loop between runs); :func:`add_castable_object` adds a
castable result as a final ``Mesh::Feature`` with the kernel's JSON report and
its key figures as read-only properties; :func:`make_castable_mesh` does both
and leaves the document unchanged on any error.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass

import Mesh
import numpy as np

from kernel.casting.deformation.limits import linked_parts
from kernel.casting.deformation.pins import ray_midpoint
from kernel.core.progress import Progress, stage
from kernel.mesh.manifold import to_manifold
from kernel.mold_box import CastableJob, DeformSettings, ImpossibleCastError, deform_to_castable, suggested_pins

from fabkernel_freecad.castability_analysis import TESSELLATION_DEFLECTION, checked_triangles, is_mesh_object
from fabkernel_freecad.mold_box_feature import can_make_mold
from fabkernel_freecad.properties import add_read_only_properties, checked_array, checked_points, freecad_mesh, freecad_vector, point_array

Stop = Callable[[], bool]

REPORT_GROUP = "Castable report"
OBJECT_NAME = "Castable"
LABEL_SUFFIX = " castable"
PROGRESS_TOTAL = 100
"""The combined progress of a job runs from 0 to this."""
PROGRESS_SHARES = {"search": 0.2, "tetrahedra": 0.1, "loop": 0.6, "finish": 0.1}
"""Shares of the progress bar: the optimal-plane search (its share goes to the loop when
the plane is given), the tetrahedral mesh, the elastoplastic runs (one step per run of
the budget) and the post-processing with the measurements."""
ENERGY_PREFIX = "E = "
"""Progress messages of the elastoplastic loop start with this, then the castability energy (mm^2)."""
DEFAULT_SUGGESTIONS = 5
"""Suggested pins asked for by default (:func:`kernel.casting.deformation.pins.suggested_pins`)."""
RAY_START_FACTOR = 1e-3
"""The ray of an interior pin starts this many bounding-box diagonals before the picked
surface point (on the eye's side, so outside the solid) and reaches 3 diagonals."""
CENTROID_MATCH_FACTOR = 1e-6
"""A solid face's triangle is one of the source's when their centroids are closer than
this many bounding-box diagonals (they are the same OCCT triangulation, so ~1e-12)."""
BESIDE_FACTOR = 1.2
"""A preview shows the result this many of its bounding-box diagonals beside the source."""
FACET_PREFIX, FACE_PREFIX = "Facet", "Face"
"""Sub-element names: ``Facet<i>`` of a mesh (0-based, FreeCAD's facet index), ``Face<i>`` of a solid (1-based)."""


class NotCastableResultError(ValueError):
    """The deformation ended without making the shape castable: nothing is added."""


@dataclass(frozen=True)
class CastableResult:
    """A finished castability deformation of a source, not yet in a document.

    Attributes
    ----------
    source_label : str
    job : kernel.casting.deformation.job.CastableJob
        ``job.deformation.state`` is the deformed surface with its plane,
        directions and the post-processing tolerance.
    stopped : bool
        ``stop`` ended the elastoplastic loop before it finished or stalled.
    report : dict
        JSON-ready: ``source``, ``vertices``, ``faces`` (the source's triangles),
        ``stopped`` and :meth:`kernel.casting.deformation.job.CastableJob.report`.
    """

    source_label: str
    job: CastableJob
    stopped: bool
    report: dict

    @property
    def castable(self) -> bool:
        return bool(self.job.deformation.castable)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(V, F)`` of the castable surface: (n, 3) float64 mm, (m, 3) int64 outward."""
        state = self.job.deformation.state
        return state.vertices, state.faces

    def beside_offset(self, factor: float = BESIDE_FACTOR) -> np.ndarray:
        """(3,) mm translation that shows the result beside its source, for a preview:
        ``factor`` times its bounding-box diagonal along the plane's in-plane axis
        nearest the world x axis (y when the plane is across x)."""
        state = self.job.deformation.state
        normal = state.plane_normal
        axis = np.eye(3)[0] if abs(normal[0]) < 0.9 else np.eye(3)[1]
        along = axis - np.dot(axis, normal) * normal
        return factor * _diagonal(state.vertices) * along / np.linalg.norm(along)

    def mesh(self) -> Mesh.Mesh:
        """The castable surface as a FreeCAD mesh (its points are float32, FreeCAD's precision)."""
        vertices, faces = self.arrays()
        return freecad_mesh(vertices, faces)


def is_castable_result(obj) -> bool:
    """True for a mesh made by :func:`add_castable_object` (a mesh with a ``CastableReport``)."""
    return obj is not None and obj.isDerivedFrom("Mesh::Feature") and hasattr(obj, "CastableReport")


def can_make_castable(obj) -> bool:
    """True for a mesh or solid to deform: what the two-piece mold accepts (not a mold half)."""
    return can_make_mold(obj)



def _marks(face_marks, faces: int, label: str) -> np.ndarray | None:
    """``face_marks`` as (faces,) int64 >= 0, or None when there are none."""
    if face_marks is None:
        return None
    marks = np.asarray(face_marks)
    if marks.shape != (faces,) or not np.issubdtype(marks.dtype, np.integer) or (marks < 0).any():
        raise ValueError(
            f"{label}: face marks must be one whole number >= 0 per source triangle ({faces}); got shape {marks.shape}"
        )
    return marks.astype(np.int64) if marks.any() else None


def _diagonal(vertices: np.ndarray) -> float:
    return float(np.linalg.norm(np.ptp(vertices, axis=0)))


def _refuse_linked(label: str, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Raise ImpossibleCastError if the source has linked parts (§7.1), before anything slow runs."""
    linked = linked_parts(vertices, faces)
    if linked:
        raise ImpossibleCastError(
            f"{label}: {len(linked)} pair{'s' if len(linked) > 1 else ''} of linked parts (like two tori in a Hopf link): "
            "no cut plane and no deformation makes it castable in a two-piece mold (seed 000 §7.1); nothing created. "
            "Cast the parts separately"
        )


class _JobProgress:
    """The job's progress on [0, :data:`PROGRESS_TOTAL`]: the elastoplastic runs (messages
    :data:`ENERGY_PREFIX`...) on the loop's share, every other kernel message (the plane
    search, stages) on the share before it; messages are passed on unchanged."""

    def __init__(self, progress: Progress | None, plane_given: bool):
        shares = dict(PROGRESS_SHARES)
        if plane_given:
            shares["loop"] += shares.pop("search")
            shares["search"] = 0.0
        self.before_loop = stage(progress, 0.0, shares["search"], PROGRESS_TOTAL)
        loop_start = shares["search"] + shares["tetrahedra"]
        self.loop = stage(progress, loop_start, loop_start + shares["loop"], PROGRESS_TOTAL)
        self.after_loop = stage(progress, loop_start + shares["loop"], 1.0, PROGRESS_TOTAL)

    def __call__(self, done: int, total: int, message: str) -> None:
        (self.loop if message.startswith(ENERGY_PREFIX) else self.before_loop)(done, total, message)


def _run_job(vertices, faces, plane, pins, marks, settings, progress: _JobProgress, stop: Stop):
    """:func:`kernel.casting.deformation.job.deform_to_castable` with ``stop`` passed to the loop;
    returns a :class:`kernel.casting.deformation.job.CastableJob`."""
    return deform_to_castable(vertices, faces, plane, pins if len(pins) else None, marks, settings, progress, stop=stop)


def castable_mesh(
    source,
    plane=None,
    pins=None,
    face_marks=None,
    settings: DeformSettings | None = None,
    progress: Progress | None = None,
    stop: Stop | None = None,
) -> CastableResult:
    """Deform ``source`` until a two-piece mold can cast it; the document is not changed.

    Parameters
    ----------
    source : Mesh::Feature or an object with a Part shape
        A closed, outward-oriented surface (mm); its placement is applied.
    plane : (4,) float, optional
        Cut plane ``(nx, ny, nz, offset)``, ``n.x = offset`` (mm), with its optimal
        directions; default: the globally optimal plane (seconds).
    pins : sequence of (3,) float or FreeCAD.Vector, mm, optional
        Points held on the plane (§6.1); each snaps to the nearest vertex of the
        tetrahedral mesh. Surface points, or interior ones (:func:`interior_pin`,
        :func:`suggested_pin_points`).
    face_marks : (m,) int, optional
        Importance marks per source triangle, in :func:`checked_triangles` order
        (§6.2: each mark doubles the weight of its tetrahedra once).
    settings : kernel.casting.deformation.settings.DeformSettings, optional
    progress : callable, optional
        ``progress(done, total, message)`` with total :data:`PROGRESS_TOTAL`; during
        the elastoplastic loop the message is :data:`ENERGY_PREFIX` and the
        castability energy (mm^2) after each run.
    stop : callable, optional
        Polled between runs; True ends the loop (the post-processing still runs).

    Raises
    ------
    SourceError
        No triangles, or not a closed outward surface (the defects named).
    ImpossibleCastError
        The source has linked parts: no plane and no deformation helps (§7.1).
    ParameterError
        A setting breaks a rule (the kernel's message).
    ValueError
        ``plane`` is not 4 finite numbers, a pin not 3, marks not one per triangle.
    """
    label = source.Label if source is not None else "no source"
    plane_values = checked_array(plane, "plane", 4)
    pin_points = checked_points(pins, "pins")
    settings = settings or DeformSettings()
    stage(progress, 0.0, 0.0, PROGRESS_TOTAL)(0, 1, "triangulating the source")
    vertices, faces = checked_triangles(source)
    marks = _marks(face_marks, len(faces), label)
    _refuse_linked(label, vertices, faces)
    stopped = []

    def polled() -> bool:
        if stop is not None and stop():
            stopped.append(True)
            return True
        return False

    plane_tuple = None if plane_values is None else tuple(plane_values)
    try:
        job = _run_job(vertices, faces, plane_tuple, pin_points, marks, settings, _JobProgress(progress, plane_tuple is not None), polled)
    except ImpossibleCastError as err:
        raise ImpossibleCastError(f"{label}: {err}; nothing created") from err
    report = {
        "source": label,
        "vertices": int(len(vertices)),
        "faces": int(len(faces)),
        "weighted_faces": int(0 if marks is None else np.count_nonzero(marks)),
        "stopped": bool(stopped),
        **job.report(),
    }
    stage(progress, 1.0, 1.0, PROGRESS_TOTAL)(1, 1, "done")
    return CastableResult(label, job, bool(stopped), report)


def source_arrays(source) -> tuple[np.ndarray, np.ndarray]:
    """The source's checked triangles ``(V, F)``, as the job uses them (:func:`checked_triangles`)."""
    return checked_triangles(source)


def suggested_pin_points(source, count: int = DEFAULT_SUGGESTIONS) -> np.ndarray:
    """Up to ``count`` interior points (k, 3) mm to pin: the centres of the largest
    inscribed balls, largest first (:func:`kernel.casting.deformation.pins.suggested_pins`)."""
    if not isinstance(count, int) or count < 1:
        raise ValueError(f"count = {count!r}: must be a whole number >= 1")
    vertices, faces = checked_triangles(source)
    return suggested_pins(vertices, faces, count)


def interior_pin(source, picked, view_direction) -> np.ndarray:
    """The §6.1 pin of a picked surface point: halfway between where the view ray
    through it enters the solid (the picked point) and where it leaves it next.

    Parameters
    ----------
    source : Mesh::Feature or an object with a Part shape
    picked : (3,) float or FreeCAD.Vector, mm
        A point on the source's surface, seen from the eye.
    view_direction : (3,) float or FreeCAD.Vector
        From the eye through the picked point (into the scene).

    Raises
    ------
    ValueError
        The ray through the point misses the solid (the point is not on its
        surface as seen along ``view_direction``), or a vector is not 3 finite numbers.
    """
    point, direction = checked_array(picked, "picked point"), checked_array(view_direction, "view direction")
    length = float(np.linalg.norm(direction))
    if length == 0.0:
        raise ValueError("view direction: must not be zero")
    direction = direction / length
    vertices, faces = checked_triangles(source)
    diagonal = _diagonal(vertices)
    start = point - RAY_START_FACTOR * diagonal * direction
    midpoint = ray_midpoint(to_manifold(vertices, faces, source.Label), start, direction, 3.0 * diagonal)
    if midpoint is None:
        raise ValueError(
            f"{source.Label}: the view ray through ({point[0]:.3f}, {point[1]:.3f}, {point[2]:.3f}) mm misses the solid; "
            "pick a point on its surface"
        )
    return midpoint


def _triangle_keys(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    return vertices[faces].mean(axis=1)


def triangles_near(vertices: np.ndarray, faces: np.ndarray, points, reach: float = 0.0) -> np.ndarray:
    """Indices (k,) int64 of the triangles within ``reach`` (mm) of any of ``points`` (p, 3) mm;
    with ``reach`` 0, the one nearest each point (the triangle a pick on the surface hit)."""
    from kernel.mesh.distance import point_triangle_distance

    points = checked_points(points, "picked points")
    if not len(points):
        return np.zeros(0, dtype=np.int64)
    if not (np.isfinite(reach) and reach >= 0.0):
        raise ValueError(f"reach = {reach!r}: must be a finite distance >= 0 (mm)")
    corners = vertices[faces]
    distances = point_triangle_distance(points[:, None], corners[None, :, 0], corners[None, :, 1], corners[None, :, 2])
    chosen = np.flatnonzero((distances <= reach).any(axis=0)) if reach > 0.0 else np.zeros(0, dtype=np.int64)
    return np.union1d(chosen, np.argmin(distances, axis=1)).astype(np.int64)


def marked_triangles(source, element_names=(), picked_points=(), reach: float = 0.0) -> np.ndarray:
    """Indices (k,) int64 of the source triangles (:func:`checked_triangles` order) to weight.

    Parameters
    ----------
    source : Mesh::Feature or an object with a Part shape
    element_names : sequence of str
        Picked sub-elements: mesh facets ``"Facet<i>"`` (0-based) or solid faces
        ``"Face<i>"`` (1-based: every triangle of its tessellation). Other names
        (edges, vertices, a mesh's ``"Main"``) are ignored.
    picked_points : sequence of (3,) float or FreeCAD.Vector, mm
        Points picked on a mesh (FreeCAD 0.20 reports a click on a mesh as the
        whole object with the point): the triangles within ``reach`` of each,
        or with ``reach`` 0 the one under it. Ignored for a solid (its faces are picked).
    reach : float, mm
        Brush radius around each picked point.

    A mesh's facets selected with FreeCAD's own mesh tools (its facet selection,
    :meth:`Mesh.Mesh.getFacetSelection`) count too.

    Raises
    ------
    ValueError
        A facet or face number out of range, or a negative ``reach``.
    """
    vertices, faces = checked_triangles(source)
    chosen: list[np.ndarray] = []
    if is_mesh_object(source):
        for name in element_names:
            if name.startswith(FACET_PREFIX) and name[len(FACET_PREFIX):].isdigit():
                index = int(name[len(FACET_PREFIX):])
                if index >= len(faces):
                    raise ValueError(f"{source.Label}: {name} is not one of its {len(faces)} facets")
                chosen.append(np.array([index]))
        chosen.append(np.asarray(source.Mesh.getFacetSelection(), dtype=np.int64))
        chosen.append(triangles_near(vertices, faces, picked_points, reach))
        return np.unique(np.concatenate(chosen)).astype(np.int64)
    shape = source.Shape
    from scipy.spatial import cKDTree

    centroids = cKDTree(_triangle_keys(vertices, faces))
    tolerance = CENTROID_MATCH_FACTOR * _diagonal(vertices)
    for name in element_names:
        if not (name.startswith(FACE_PREFIX) and name[len(FACE_PREFIX):].isdigit()):
            continue
        number = int(name[len(FACE_PREFIX):])
        if not 1 <= number <= len(shape.Faces):
            raise ValueError(f"{source.Label}: {name} is not one of its {len(shape.Faces)} faces")
        points, triangles = shape.Faces[number - 1].tessellate(TESSELLATION_DEFLECTION)
        if not triangles:
            continue
        face_vertices = point_array(points)
        distances, indices = centroids.query(_triangle_keys(face_vertices, np.asarray(triangles, dtype=np.int64)))
        chosen.append(indices[distances <= tolerance])
    return np.unique(np.concatenate(chosen)).astype(np.int64) if chosen else np.zeros(0, dtype=np.int64)


REPORT_PROPERTIES = (
    ("App::PropertyString", "CastableReport", "The deformation's full report (JSON: plane, directions, runs, energies, distances, pins, limitations)"),
    ("App::PropertyString", "SourceLabel", "Label of the mesh or solid that was deformed"),
    ("App::PropertyBool", "Castable", "Every triangle is removable (N.d >= tau) on its side of the plane"),
    ("App::PropertyFloat", "Energy", "Castability energy E at the tolerance tau, mm^2 (0: castable)"),
    ("App::PropertyFloat", "Tolerance", "tau of N.d >= tau reached by the post-processing, a cosine"),
    ("App::PropertyInteger", "Runs", "Elastoplastic ARAP runs done"),
    ("App::PropertyBool", "Stopped", "The loop was stopped by hand before it finished"),
    ("App::PropertyBool", "Stalled", "The loop ended because it stopped making progress"),
    ("App::PropertyFloat", "RelativeHausdorff", "Two-sided Hausdorff distance to the source over its bounding-box diagonal (seed 000 App. C)"),
    ("App::PropertyFloat", "VolumeChange", "Volume of the result over the source's, minus 1"),
    ("App::PropertyDistance", "LargestDisplacement", "Largest distance of a result vertex from the source's surface (mm)"),
    ("App::PropertyVector", "PlaneNormal", "Unit normal n of the cut plane n.x = o"),
    ("App::PropertyDistance", "PlaneOffset", "Offset o of the cut plane n.x = o (mm)"),
    ("App::PropertyVector", "Direction1", "Removal direction d1 of the side n.x >= o"),
    ("App::PropertyVector", "Direction2", "Removal direction d2 of the side n.x < o"),
    ("App::PropertyVectorList", "Pins", "Where the pins held the shape on the plane (tetrahedral-mesh vertices, mm, before the deformation)"),
    ("App::PropertyInteger", "WeightedFaces", "Source triangles with an importance mark"),
    ("App::PropertyStringList", "Limitations", "What the method can't handle on this shape (seed 000 §7.1), in words"),
)


def write_report(obj, result: CastableResult) -> None:
    """Fill the "Castable report" properties of ``obj`` from ``result``."""
    report = result.report
    obj.CastableReport = json.dumps(report, indent=2)
    obj.SourceLabel = result.source_label
    obj.Castable = bool(report["castable"])
    obj.Energy = float(report["energy"])
    obj.Tolerance = float(report["tolerance"])
    obj.Runs = int(report["runs"])
    obj.Stopped = bool(report["stopped"])
    obj.Stalled = bool(report["stalled"])
    obj.RelativeHausdorff = float(report["relative_hausdorff"])
    obj.VolumeChange = float(report["volume_change"])
    obj.LargestDisplacement = float(report.get("largest_displacement_mm", 0.0))
    obj.PlaneNormal = freecad_vector(report["plane"]["normal"])
    obj.PlaneOffset = float(report["plane"]["offset"])
    obj.Direction1 = freecad_vector(report["direction_1"])
    obj.Direction2 = freecad_vector(report["direction_2"])
    obj.Pins = [freecad_vector(point) for point in report["pins"]]
    obj.WeightedFaces = int(report["weighted_faces"])
    obj.Limitations = [str(text) for text in report["limitations"]]


def report_of(obj) -> dict:
    """The JSON report of a castable result, parsed."""
    return json.loads(obj.CastableReport)


def refusal(result: CastableResult) -> str | None:
    """Why ``result`` can't be added (not castable), in words; None when it can."""
    if result.castable:
        return None
    report = result.report
    runs = f"{report['runs']} run{'s' if report['runs'] != 1 else ''}"
    if result.stopped:
        why = f"stopped after {runs}"
        hint = "Run again and let it finish, or raise the budget of runs"
    elif report["stalled"]:
        why = f"stalled after {runs}"
        hint = "Pin the shape to the plane (suggested pins), choose another plane or lower the smoothing"
    else:
        why = f"the budget of {runs} is spent"
        hint = "Raise the budget of runs or pin the shape to the plane"
    limits = f" Limitations: {'; '.join(report['limitations'])}." if report["limitations"] else ""
    return (
        f"{result.source_label}: not castable yet ({why}): energy {report['energy']:.6g} mm\u00b2 at tau = "
        f"{report['tolerance']:g}; nothing created. {hint}.{limits}"
    )


def add_castable_object(doc, result: CastableResult, name: str = OBJECT_NAME):
    """Add the castable surface of ``result`` to ``doc`` as a ``Mesh::Feature``
    labelled ``"<source> castable"`` with the report properties; returns it.

    Raises
    ------
    NotCastableResultError
        The result is not castable (:func:`refusal`); nothing is added.

    If adding fails, the object is removed and the error raised. The object is
    final (not parametric), so nothing is left to recompute.
    """
    refused = refusal(result)
    if refused:
        raise NotCastableResultError(refused)
    obj = doc.addObject("Mesh::Feature", name)
    try:
        obj.Label = f"{result.source_label}{LABEL_SUFFIX}"
        obj.Mesh = result.mesh()
        add_read_only_properties(obj, REPORT_PROPERTIES, REPORT_GROUP)
        write_report(obj, result)
        obj.purgeTouched()
    except Exception:
        if doc.getObject(obj.Name) is not None:
            doc.removeObject(obj.Name)
        raise
    return obj


def make_castable_mesh(
    doc,
    source,
    plane=None,
    pins=None,
    face_marks=None,
    settings: DeformSettings | None = None,
    progress: Progress | None = None,
    stop: Stop | None = None,
):
    """Deform ``source`` (:func:`castable_mesh`) and add the result to ``doc``
    (:func:`add_castable_object`); returns the new mesh object.

    Raises what :func:`castable_mesh` and :func:`add_castable_object` raise, before
    anything is added: on an error the document is unchanged. No transaction is
    opened (the GUI command runs this inside one).
    """
    result = castable_mesh(source, plane=plane, pins=pins, face_marks=face_marks, settings=settings, progress=progress, stop=stop)
    return add_castable_object(doc, result)
