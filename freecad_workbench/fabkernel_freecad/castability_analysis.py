"""Castability of a mesh or solid for a two-piece mold, as FeaturePython objects.

App side only (never imports FreeCADGui). The state and energy of seed
``000_4a6205648933b786`` §3-4, the optimal directions (§5.1) and plane (§6.3)
through :mod:`kernel.casting.analysis` (internals, not the :mod:`kernel.mold_box`
façade: the analysis must work without manifold3d, which the façade's molds need).
``FabCastabilityAnalysis`` (a ``Part::FeaturePython``) links a ``Source`` and
holds a state's inputs (cut plane, directions d1/d2, tolerance tau); ``execute()``
checks the source is a closed outward surface, evaluates the state and fills the
read-only "Result" group (energy, violating area and faces, one class per
triangle); its shape shows the plane and the two directions.
``FabCastabilityColours`` (a ``Mesh::FeaturePython``) is the analysed mesh with
one colour per triangle. If the kernel raises, ``execute()`` reports and raises,
so the feature is marked failed and keeps its last shape and results.
"""

from __future__ import annotations

from dataclasses import dataclass

import FreeCAD
import Mesh
import numpy as np
import Part

from kernel.casting.analysis.castability import CastState, castability_energy, face_geometry, face_sides, violating_area, violating_faces
from kernel.casting.analysis.search import SearchResult, optimal_directions, optimal_plane
from kernel.core.progress import Progress
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.io import check_mesh, merged

from fabkernel_freecad.properties import HIDDEN, READ_ONLY, freecad_vector, number, point_array, vector_array
from fabkernel_freecad.stateless import StatelessProxy

INPUT_GROUP = "Castability"
RESULT_GROUP = "Result"

REMOVABLE_1, REMOVABLE_2, CUT_BY_PLANE, VIOLATING = 1, 2, 0, -1
"""``FaceClasses`` values: removable towards d1 (all on the side n.x >= o), towards d2,
cut by the plane (removable on both its parts), breaking N.d >= tau on a side."""

TESSELLATION_DEFLECTION = 0.1
"""Largest distance (mm) between the triangles of a Part shape and its surface
(fine enough for a torus, fast enough for a live panel: docs/notes/workbench.md)."""
SEARCH_DECIMALS = 6
"""The plane and directions a search finds are written back rounded to this many
decimals (unit-vector components; the offset in mm, i.e. to 1e-6 mm, the kernel's distance tolerance)
when that does not raise E. L-BFGS stops with ~1e-11 of noise in its vectors,
so a state that is castable in exact arithmetic (a box pulled along an axis)
came back with E ~ 1e-20 and every wall "violating" by 1e-11; rounded to
1e-6 (0.2 arc seconds) it is exact again: E = 0 for a box, a cylinder, a torus."""
PLANE_SIZE_FACTOR = 1.2
"""Side of the plane square shown, as a multiple of the mesh's bounding-box diagonal."""
ARROW_LENGTH_FACTOR = 0.5
"""Length of the direction arrows, as a multiple of the bounding-box diagonal."""
ARROW_HEAD_FACTOR = (0.15, 0.06)
"""Arrow head length and half width, as multiples of the arrow's length."""

ANALYSIS_NAME = "FabCastabilityAnalysis"
COLOURS_SUFFIX = "_colours"


class SourceError(ValueError):
    """The source can't be analysed: no triangles, or not a closed outward surface."""


def is_mesh_object(obj) -> bool:
    """True for a Mesh::Feature (or a Python mesh feature) with at least one facet."""
    return obj is not None and obj.isDerivedFrom("Mesh::Feature") and obj.Mesh.CountFacets > 0


def has_solid(obj) -> bool:
    """True if ``obj`` has a Part shape holding at least one solid."""
    shape = getattr(obj, "Shape", None)
    return isinstance(shape, Part.Shape) and not shape.isNull() and len(shape.Solids) > 0


def is_castability_analysis(obj) -> bool:
    """True for a FabCastabilityAnalysis."""
    return isinstance(getattr(obj, "Proxy", None), CastabilityAnalysis)


def is_colour_mesh(obj) -> bool:
    """True for a FabCastabilityColours mesh."""
    return isinstance(getattr(obj, "Proxy", None), CastabilityColours)


def can_analyse(obj) -> bool:
    """True for a mesh or a solid that is not itself a castability analysis or its colours."""
    if is_castability_analysis(obj) or is_colour_mesh(obj):
        return False
    return is_mesh_object(obj) or has_solid(obj)


def source_triangles(source) -> tuple[np.ndarray, np.ndarray]:
    """The triangles of ``source`` with vertices at the same position merged.

    A mesh gives its facets (``Mesh.Topology``, its placement applied, in
    facet order); a Part shape its tessellation at
    :data:`TESSELLATION_DEFLECTION`, without the triangles that merging
    collapses (repeated vertex: OCCT leaves them at sphere poles).

    Returns
    -------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64

    Raises
    ------
    SourceError
        No source, or it has neither a mesh nor a non-empty shape.
    """
    if source is None:
        raise SourceError("no Source: link a mesh or a solid to analyse")
    if source.isDerivedFrom("Mesh::Feature"):
        points, triangles = source.Mesh.Topology
        from_shape = False
    else:
        shape = getattr(source, "Shape", None)
        if not isinstance(shape, Part.Shape) or shape.isNull():
            raise SourceError(f"{source.Label}: has no mesh or shape to analyse")
        points, triangles = shape.tessellate(TESSELLATION_DEFLECTION)
        from_shape = True
    if not triangles:
        raise SourceError(f"{source.Label}: has no triangles to analyse")
    vertices = point_array(points)
    mesh = merged(vertices, np.asarray(triangles, dtype=np.int64).reshape(-1, 3))
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if from_shape:
        faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])]
    return np.asarray(mesh.vertices, dtype=np.float64), faces


def checked_triangles(source) -> tuple[np.ndarray, np.ndarray]:
    """:func:`source_triangles`, refused unless they are a valid cast.

    Raises
    ------
    SourceError
        As :func:`source_triangles`, or the mesh is not closed, not manifold,
        inconsistently oriented, has degenerate faces or points inward; the
        message names each defect (:meth:`kernel.mesh.io.MeshCheck.problems`).
    """
    vertices, faces = source_triangles(source)
    problems = check_mesh(vertices, faces).problems()
    if problems:
        raise SourceError(
            f"{source.Label}: " + "; ".join(problems) + " (a cast must be a closed, outward-oriented surface; "
            "repair it, e.g. with Mesh Design > Analyze > Evaluate and repair mesh)"
        )
    return vertices, faces


def plane_and_directions(obj) -> dict[str, object]:
    """The state's inputs read from the properties: plane_normal, plane_offset (mm),
    direction_1, direction_2 (3,) float arrays, tolerance (a cosine)."""
    return {
        "plane_normal": vector_array(obj.PlaneNormal),
        "plane_offset": number(obj.PlaneOffset),
        "direction_1": vector_array(obj.Direction1),
        "direction_2": vector_array(obj.Direction2),
        "tolerance": float(obj.Tolerance),
    }


def cast_state(obj, vertices: np.ndarray, faces: np.ndarray) -> CastState:
    """The kernel state of analysis ``obj`` on the given triangles.

    Vertices within ``TOLERANCES.distance`` of the plane count as on it (the
    kernel's rule), so a tessellated sphere's equator ring splits nothing.

    Raises
    ------
    ValueError
        A zero or non-finite vector, a tolerance outside [0, 1) (the kernel's message).
    """
    return CastState(vertices, faces, **plane_and_directions(obj))


def rounded_if_no_worse(state: CastState, with_plane: bool = True) -> CastState:
    """``state`` with its directions (and, ``with_plane``, its plane) rounded to
    :data:`SEARCH_DECIMALS`, unless that raises the energy."""
    rounded = state.with_(
        direction_1=np.round(state.direction_1, SEARCH_DECIMALS),
        direction_2=np.round(state.direction_2, SEARCH_DECIMALS),
    )
    if with_plane:
        rounded = rounded.with_(
            plane_normal=np.round(state.plane_normal, SEARCH_DECIMALS),
            plane_offset=round(float(state.plane_offset), SEARCH_DECIMALS),
        )
    if castability_energy(rounded) <= castability_energy(state):
        return rounded
    return state


def face_classes(state: CastState, geometry=None) -> np.ndarray:
    """Class of each face (m,) int: 1 / 2 removable towards d1 / d2, 0 cut by the plane, -1 violating."""
    geometry = geometry or face_geometry(state)
    classes = face_sides(state, geometry)
    classes[violating_faces(state, geometry, TOLERANCES.removability)] = VIOLATING
    return classes


def class_colours() -> dict[int, tuple[float, float, float]]:
    """Colour (r, g, b in 0..1) of each face class: those of :mod:`kernel.casting.analysis.report`."""
    # Imported here, not at the top: kernel.casting.analysis.report loads the renderer and the
    # compiled visibility test, which opening a document need not wait for.
    from kernel.casting.analysis.report import SIDE_COLOURS, VIOLATION_COLOUR

    return {
        REMOVABLE_1: SIDE_COLOURS[1],
        REMOVABLE_2: SIDE_COLOURS[2],
        CUT_BY_PLANE: SIDE_COLOURS[0],
        VIOLATING: VIOLATION_COLOUR,
    }


def face_colours(classes) -> list[tuple[float, float, float]]:
    """One colour per face class (as :func:`kernel.casting.analysis.report.removability_colours`)."""
    colours = class_colours()
    return [colours[int(value)] for value in classes]


def _perpendicular(vector: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to the unit ``vector``."""
    helper = np.eye(3)[int(np.argmin(np.abs(vector)))]
    across = np.cross(vector, helper)
    return across / np.linalg.norm(across)


def _arrow(start: np.ndarray, direction: np.ndarray, length: float, side: np.ndarray) -> list:
    """Shaft and two head strokes (Part edges) of an arrow from ``start`` along the unit ``direction``."""
    tip = start + length * direction
    head_length, head_width = (factor * length for factor in ARROW_HEAD_FACTOR)
    across = side - np.dot(side, direction) * direction
    across = across / np.linalg.norm(across) if np.linalg.norm(across) > 1e-9 else _perpendicular(direction)
    edges = [Part.makeLine(freecad_vector(start), freecad_vector(tip))]
    for sign in (1.0, -1.0):
        edges.append(Part.makeLine(freecad_vector(tip), freecad_vector(tip - head_length * direction + sign * head_width * across)))
    return edges


def state_visual(state: CastState) -> Part.Shape:
    """The plane and the directions of ``state`` as one compound: a square face
    (side :data:`PLANE_SIZE_FACTOR` x the bounding-box diagonal, centred at the
    projection of the box centre onto the plane), then the d1 arrow and the d2
    arrow (three edges each: shaft and head) from the square's centre."""
    lower, upper = state.vertices.min(axis=0), state.vertices.max(axis=0)
    centre, diagonal = (lower + upper) / 2, float(np.linalg.norm(upper - lower))
    normal = state.plane_normal
    plane_centre = centre - (np.dot(normal, centre) - state.plane_offset) * normal
    first_axis = _perpendicular(normal)
    second_axis = np.cross(normal, first_axis)
    half_side = PLANE_SIZE_FACTOR * diagonal / 2
    signs = ((1, 1), (-1, 1), (-1, -1), (1, -1))
    corners = [plane_centre + half_side * (first * first_axis + second * second_axis) for first, second in signs]
    square = Part.Face(Part.makePolygon([freecad_vector(corner) for corner in corners + corners[:1]]))
    length = ARROW_LENGTH_FACTOR * diagonal
    arrows = _arrow(plane_centre, state.direction_1, length, first_axis)
    arrows += _arrow(plane_centre, state.direction_2, length, first_axis)
    return Part.Compound([square, *arrows])


@dataclass(frozen=True)
class AnalysisResult:
    """What one evaluation of a state found.

    Attributes
    ----------
    state : CastState
    energy : float, mm^2
        E of (2).
    violating_area_fraction : float
        Share of the surface area (0..1) breaking N.d >= tau on its side.
    face_classes : (m,) int
        :func:`face_classes`.
    visual : Part.Shape
        :func:`state_visual`.
    """

    state: CastState
    energy: float
    violating_area_fraction: float
    face_classes: np.ndarray
    visual: Part.Shape

    @property
    def violating_faces(self) -> int:
        return int(np.count_nonzero(self.face_classes == VIOLATING))

    @property
    def castable(self) -> bool:
        """Every face removable on its side (beyond the kernel's numerical slack)."""
        return self.violating_faces == 0


def evaluate(state: CastState) -> AnalysisResult:
    """Energy, violating area share, face classes and visual of ``state``."""
    geometry = face_geometry(state)
    fraction = violating_area(state, geometry, TOLERANCES.removability) / float(geometry.areas.sum())
    return AnalysisResult(state, castability_energy(state), fraction, face_classes(state, geometry), state_visual(state))


def analyse(obj) -> AnalysisResult:
    """Evaluate the state of analysis ``obj`` on its checked source.

    Raises
    ------
    ValueError
        The source is missing or not a valid cast, or an input breaks a kernel rule.
    """
    vertices, faces = checked_triangles(obj.Source)
    return evaluate(cast_state(obj, vertices, faces))


def add_analysis_properties(obj) -> None:
    """Add the inputs (group "Castability") and the read-only results (group "Result") to ``obj``."""
    inputs = (
        ("App::PropertyLink", "Source", "The mesh or solid to cast (a closed, outward-oriented surface)"),
        ("App::PropertyVector", "PlaneNormal", "Normal n of the cut plane n.x = o (any length; used as a unit vector)"),
        ("App::PropertyDistance", "PlaneOffset", "Offset o of the cut plane n.x = o along the unit normal (mm)"),
        ("App::PropertyVector", "Direction1", "Removal direction d1 of the side n.x >= o (used as a unit vector)"),
        ("App::PropertyVector", "Direction2", "Removal direction d2 of the side n.x < o (used as a unit vector)"),
        ("App::PropertyFloat", "Tolerance", "tau of N.d >= tau, a cosine"),
    )
    for property_type, name, tooltip in inputs:
        obj.addProperty(property_type, name, INPUT_GROUP, tooltip)
    obj.PlaneNormal = FreeCAD.Vector(0, 0, 1)
    obj.Direction1 = FreeCAD.Vector(0, 0, 1)
    obj.Direction2 = FreeCAD.Vector(0, 0, -1)
    obj.Tolerance = 0.0
    results = (
        ("App::PropertyFloat", "Energy", "Castability energy E of (2), mm^2: zero exactly when castable"),
        ("App::PropertyFloat", "ViolatingAreaFraction", "Share of the surface area (0..1) breaking N.d >= tau on its side"),
        ("App::PropertyInteger", "ViolatingFaces", "Triangles with a part breaking N.d >= tau on its side"),
        (
            "App::PropertyIntegerList",
            "FaceClasses",
            "Per triangle: 1 removable towards d1, 2 towards d2, 0 cut by the plane, -1 violating",
        ),
        ("App::PropertyBool", "Castable", "every triangle is removable on its side (by more than the 1e-9 numerical slack)"),
    )
    for property_type, name, tooltip in results:
        obj.addProperty(property_type, name, RESULT_GROUP, tooltip)
        obj.setEditorMode(name, READ_ONLY)
    obj.setEditorMode("Placement", HIDDEN)  # the shape is drawn where the state is


def write_results(obj, result: AnalysisResult) -> None:
    """Fill the "Result" group of ``obj`` from ``result``."""
    obj.Energy = result.energy
    obj.ViolatingAreaFraction = result.violating_area_fraction
    obj.ViolatingFaces = result.violating_faces
    obj.FaceClasses = result.face_classes.tolist()
    obj.Castable = result.castable


class CastabilityAnalysis(StatelessProxy):
    """Proxy of FabCastabilityAnalysis."""

    def __init__(self, obj):
        obj.Proxy = self
        add_analysis_properties(obj)

    def execute(self, obj):
        try:
            result = analyse(obj)
        except Exception as err:
            FreeCAD.Console.PrintError(f"{obj.Label}: {err}\n")
            raise
        write_results(obj, result)
        obj.Shape = result.visual


class CastabilityColours(StatelessProxy):
    """Proxy of FabCastabilityColours: the analysed triangles of ``Analysis``, one colour per class."""

    def __init__(self, obj):
        obj.Proxy = self
        obj.addProperty("App::PropertyLink", "Analysis", "Colours", "The castability analysis whose face classes are shown")
        obj.addProperty("App::PropertyColorList", "FaceColors", "Colours", "One colour per triangle, from the analysis's classes")
        obj.setEditorMode("FaceColors", READ_ONLY)
        obj.setEditorMode("Placement", HIDDEN)

    def execute(self, obj):
        try:
            analysis = obj.Analysis
            if analysis is None:
                raise ValueError("no Analysis linked")
            vertices, faces = source_triangles(analysis.Source)
            classes = analysis.FaceClasses
            if len(classes) != len(faces):
                raise ValueError(f"{analysis.Label}: {len(classes)} face classes for {len(faces)} triangles; recompute it")
        except Exception as err:
            FreeCAD.Console.PrintError(f"{obj.Label}: {err}\n")
            raise
        points = [FreeCAD.Vector(*row) for row in vertices.tolist()]
        obj.Mesh = Mesh.Mesh((points, [tuple(row) for row in faces.tolist()]))
        obj.FaceColors = face_colours(classes)


def source_centre(source) -> FreeCAD.Vector:
    """Centre of the bounding box of a mesh or shape (mm); the origin for anything else."""
    if source is not None and source.isDerivedFrom("Mesh::Feature"):
        return source.Mesh.BoundBox.Center
    shape = getattr(source, "Shape", None)
    if isinstance(shape, Part.Shape) and not shape.isNull():
        return shape.BoundBox.Center
    return FreeCAD.Vector(0, 0, 0)


def make_castability_analysis(doc, source, name: str | None = None):
    """Add a FabCastabilityAnalysis of ``source`` to ``doc``: the plane through the centre
    of its bounding box with normal +z, d1 = +z, d2 = -z, tau = 0.

    Parameters
    ----------
    doc : FreeCAD.Document
    source : Mesh::Feature or an object with a Part shape
    name : str, optional
        Object name; default ``FabCastabilityAnalysis``.

    The view provider is attached only when the GUI is up. The document is not recomputed.
    """
    obj = doc.addObject("Part::FeaturePython", name or ANALYSIS_NAME)
    CastabilityAnalysis(obj)
    obj.Source = source
    obj.PlaneOffset = source_centre(source).z
    if FreeCAD.GuiUp:
        from fabkernel_freecad import castability_gui

        castability_gui.attach_analysis_view_provider(obj.ViewObject)
    return obj


def make_colour_mesh(doc, analysis, name: str | None = None):
    """Add a FabCastabilityColours mesh of ``analysis`` (label ``<label>_colours``) to ``doc``.

    The view provider (per-face colouring on) is attached only when the GUI is up.
    The document is not recomputed.
    """
    obj = doc.addObject("Mesh::FeaturePython", name or f"{analysis.Name}{COLOURS_SUFFIX}")
    CastabilityColours(obj)
    obj.Analysis = analysis
    obj.Label = f"{analysis.Label}{COLOURS_SUFFIX}"
    if FreeCAD.GuiUp:
        from fabkernel_freecad import castability_gui

        castability_gui.attach_colours_view_provider(obj.ViewObject)
    return obj


def colour_meshes(analysis) -> list:
    """The FabCastabilityColours meshes showing ``analysis``."""
    return [obj for obj in analysis.InList if is_colour_mesh(obj) and obj.Analysis == analysis]


def _write_state(obj, state: CastState) -> None:
    obj.PlaneNormal = freecad_vector(state.plane_normal)
    obj.PlaneOffset = float(state.plane_offset)
    _write_directions(obj, state)


def _write_directions(obj, state: CastState) -> None:
    obj.Direction1 = freecad_vector(state.direction_1)
    obj.Direction2 = freecad_vector(state.direction_2)


def find_optimal_plane(obj, progress: Progress | None = None) -> SearchResult:
    """Search the globally optimal plane and directions of the source (§6.3) and write
    PlaneNormal, PlaneOffset, Direction1 and Direction2 (see :data:`SEARCH_DECIMALS`);
    return the kernel's result. The caller recomputes.

    Parameters
    ----------
    obj : FabCastabilityAnalysis
    progress : callable, optional
        ``progress(done, total, message)``, passed to the kernel.

    Raises
    ------
    ValueError
        The source is missing or not a valid cast, or the tolerance breaks a kernel rule.
    """
    vertices, faces = checked_triangles(obj.Source)
    result = optimal_plane(vertices, faces, tolerance=float(obj.Tolerance), progress=progress)
    _write_state(obj, rounded_if_no_worse(result.state))
    return result


def find_optimal_directions(obj) -> SearchResult:
    """Optimize d1 and d2 for the current plane (§5.1) and write Direction1 and Direction2
    (see :data:`SEARCH_DECIMALS`); return the kernel's result. The caller recomputes.

    Raises
    ------
    ValueError
        The source is missing or not a valid cast, or an input breaks a kernel rule.
    """
    vertices, faces = checked_triangles(obj.Source)
    result = optimal_directions(cast_state(obj, vertices, faces))
    _write_directions(obj, rounded_if_no_worse(result.state, with_plane=False))
    return result
