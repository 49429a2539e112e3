"""Two-piece mold boxes of a mesh or solid, as two mesh objects with their report.

App side only (never imports FreeCADGui). Seed ``000_4a6205648933b786`` §7
through :mod:`kernel.mold_box`, on the optimal plane of §6.3 or a given one.
:func:`two_piece_mold` computes (no document change): it triangulates the
source, searches the state, builds the mold and runs the demolding proof,
refusing a state that is not castable and a mold that does not open.
:func:`add_mold_objects` adds the two halves as final ``Mesh::Feature`` objects
in the assembled pose, in a group, each with the kernel's JSON report and its
key figures as read-only properties; :func:`make_two_piece_mold` does both and
leaves the document unchanged on any error.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import FreeCAD
import Mesh
import numpy as np

from kernel.casting.analysis.castability import face_geometry, violating_faces
from kernel.core.errors import GeometryError
from kernel.core.progress import Progress, stage
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.manifold import to_arrays
from kernel.mold_box import DemoldingError as KernelDemoldingError
from kernel.mold_box import Mold, MoldBox, NotCastableError, RemovalProof, SearchResult, best_state, make_mold, mold_report

from fabkernel_freecad.castability_analysis import can_analyse, checked_triangles, rounded_if_no_worse
from fabkernel_freecad.properties import add_read_only_properties, checked_array, freecad_mesh, freecad_vector

REPORT_GROUP = "Mold report"
GROUP_NAME = "TwoPieceMold"
HALF_NAMES = {1: "MoldHalf1", 2: "MoldHalf2"}
HALVES = (1, 2)
PROGRESS_TOTAL = 100
"""The combined progress of a mold runs from 0 to this."""
SEARCH_SHARE = 0.7
"""Share of the progress bar the plane search takes when the optimal plane is searched (it is
most of the work: docs/notes/workbench.md); the rest, and all of it with a given plane, is
:func:`kernel.mold_box.make_mold`'s build and proof."""
OPENING_FACTOR = 0.6
"""A preview opens each half along its removal direction by this many times the
block's thickness across the plane."""


class MoldNotCastableError(NotCastableError):
    """The source can't be cast in a two-piece mold with the plane: nothing is built.

    Attributes as :class:`kernel.casting.mold.box.NotCastableError` (``energy`` in mm^2,
    ``violating_area_fraction`` in 0..1), and ``faces``, the violating triangles.
    """

    def __init__(self, label: str, energy: float, violating_area_fraction: float, faces: int, plane_searched: bool):
        super().__init__(energy, violating_area_fraction, faces)
        self.faces = faces
        if plane_searched:
            where = "even on the optimal cut plane"
            hint = "Its undercuts need a deformation (seed 000 §5) or a mold of more pieces."
        else:
            where = "with this cut plane"
            hint = "Leave the plane to the optimal-plane search, or find a castable one with Analyze castability."
        self.args = (
            f"{label}: not castable in a two-piece mold {where}: energy {energy:.6g} mm\u00b2, {faces} faces "
            f"({100 * violating_area_fraction:.2f} % of the area) violate N.d >= 0 on their side; nothing created. {hint}",
        )


class DemoldingError(GeometryError):
    """The demolding proof of a built mold found interference: nothing is added."""


def is_mold_half(obj) -> bool:
    """True for a mold half made by :func:`add_mold_objects` (a mesh with a ``MoldReport``)."""
    return obj is not None and obj.isDerivedFrom("Mesh::Feature") and hasattr(obj, "MoldReport")


def can_make_mold(obj) -> bool:
    """True for a mesh or solid to cast: what the castability analysis accepts, but not a mold half."""
    return can_analyse(obj) and not is_mold_half(obj)



@dataclass(frozen=True)
class MoldResult:
    """A two-piece mold proven to open, not yet in a document.

    Attributes
    ----------
    source_label : str
    search : SearchResult
        The kernel's search (plane and removal directions); the mold is built
        for its state rounded by :func:`~fabkernel_freecad.castability_analysis.rounded_if_no_worse`
        (``mold.state``, shrinkage-scaled).
    mold : kernel.casting.mold.box.Mold
    traces : dict of str to RemovalProof
        :func:`kernel.casting.mold.demolding.mold_demolding` (continuous); every one clear.
    report : dict
        JSON-ready: ``source``, ``vertices``, ``faces`` (the triangles cast) and
        :func:`kernel.casting.mold.output.mold_report`.
    """

    source_label: str
    search: SearchResult
    mold: Mold
    traces: dict[str, RemovalProof]
    report: dict

    def half_arrays(self, half: int) -> tuple[np.ndarray, np.ndarray]:
        """``(V, F)`` of half 1 or 2 in the assembled pose: (n, 3) float64 mm, (m, 3) int64 outward."""
        return to_arrays(self.mold.half_1 if half == 1 else self.mold.half_2)

    def half_mesh(self, half: int) -> Mesh.Mesh:
        """Half 1 or 2 as a FreeCAD mesh (its points are float32, FreeCAD's precision)."""
        vertices, faces = self.half_arrays(half)
        return freecad_mesh(vertices, faces)

    def removal_direction(self, half: int) -> np.ndarray:
        """(3,) unit vector: d1 for half 1, d2 for half 2."""
        state = self.mold.state
        return state.direction_1 if half == 1 else state.direction_2

    def half_traces(self, half: int) -> dict[str, RemovalProof]:
        """The removal paths of ``half``: off the casting and off the other half."""
        return {name: trace for name, trace in self.traces.items() if name.startswith(f"half_{half}_")}

    def demolding_clear(self, half: int) -> bool:
        return all(trace.clear for trace in self.half_traces(half).values())

    def largest_interference(self, half: int) -> float:
        """mm^3: the largest volume shared on any removal path of ``half``."""
        return max(trace.largest_interference for trace in self.half_traces(half).values())

    def opening_offsets(self, factor: float = OPENING_FACTOR) -> dict[int, np.ndarray]:
        """(3,) mm translation per half that shows the mold opened: along its removal
        direction by ``factor`` times the block's thickness across the plane."""
        travel = factor * float(self.mold.block_size[2])
        return {half: travel * self.removal_direction(half) for half in HALVES}


def two_piece_mold(
    source,
    box: MoldBox | None = None,
    plane=None,
    up=None,
    spout_at=None,
    progress: Progress | None = None,
) -> MoldResult:
    """Build and prove the two-piece mold of ``source``; the document is not changed.

    Parameters
    ----------
    source : Mesh::Feature or an object with a Part shape
        A closed, outward-oriented surface (mm); its placement is applied.
    box : kernel.casting.mold.settings.MoldBox, optional
        The mold's parameters; default ``MoldBox()``.
    plane : (4,) float, optional
        Cut plane ``(nx, ny, nz, offset)``, ``n.x = offset`` (mm), with its optimal
        directions; default: the globally optimal plane (seconds).
    up : (3,) float or FreeCAD.Vector, optional
        Pour direction (projected on the plane); default the kernel's
        (:func:`kernel.casting.mold.frame.default_up`).
    spout_at : (3,) float or FreeCAD.Vector, optional
        Point (mm) near which the spout leaves the parting line; default its highest point.
    progress : callable, optional
        ``progress(done, total, message)`` with total :data:`PROGRESS_TOTAL`.

    Raises
    ------
    SourceError
        No triangles, or not a closed outward surface (the defects named).
    MoldNotCastableError
        Some face violates N.d >= 0 on its side (energy and violating area named).
    ParameterError
        A parameter breaks a rule, or the features don't fit (the kernel's message).
    GeometryError
        A boolean failed, a half came out in pieces, or (:class:`DemoldingError`) a
        removal path is not clear.
    ValueError
        ``plane``, ``up`` or ``spout_at`` is not 4 / 3 finite numbers.
    """
    box = box if box is not None else MoldBox()
    plane_values = checked_array(plane, "plane", 4)
    up_values, spout_values = checked_array(up, "up"), checked_array(spout_at, "spout_at")
    label = source.Label if source is not None else "no source"
    search_end = SEARCH_SHARE if plane_values is None else 0.0
    stage(progress, 0.0, 0.0, PROGRESS_TOTAL)(0, 1, "triangulating the source")
    vertices, faces = checked_triangles(source)
    plane_tuple = None if plane_values is None else tuple(plane_values)
    search = best_state(vertices, faces, plane_tuple, progress=stage(progress, 0.0, search_end, PROGRESS_TOTAL))
    state = rounded_if_no_worse(search.state, with_plane=plane_values is None)
    try:
        proven = make_mold(vertices, faces, box, state=state, up=up_values, spout_at=spout_values,
                           progress=stage(progress, search_end, 1.0, PROGRESS_TOTAL))
    except NotCastableError as err:
        checked = state.with_(tolerance=0.0)
        count = int(np.count_nonzero(violating_faces(checked, face_geometry(checked), TOLERANCES.removability)))
        raise MoldNotCastableError(label, err.energy, err.violating_area_fraction, count, plane_values is None) from err
    except KernelDemoldingError as err:
        raise DemoldingError(
            f"{label}: the demolding proof failed ({', '.join(err.locked)}: up to {err.worst:.3g} mm\u00b3 of interference); "
            "nothing created. Try fewer keys, a larger key_taper or another pour direction"
        ) from err
    mold, traces = proven.mold, proven.traces
    report = {"source": label, "vertices": int(len(vertices)), "faces": int(len(faces)), **mold_report(mold, traces)}
    return MoldResult(label, search, mold, traces, report)


REPORT_PROPERTIES = (
    ("App::PropertyString", "MoldReport", "The mold's full report (JSON: plane, directions, parameters, volumes, features, demolding)"),
    ("App::PropertyString", "SourceLabel", "Label of the mesh or solid the mold was made for"),
    ("App::PropertyInteger", "Half", "1: the plane normal's side, removed along d1, key sockets; 2: removed along d2, key bumps"),
    ("App::PropertyFloat", "Energy", "Castability energy E of the state, mm^2 (0: castable)"),
    ("App::PropertyFloat", "ViolatingAreaFraction", "Share of the cast's area (0..1) violating N.d >= 0 on its side"),
    ("App::PropertyVector", "PlaneNormal", "Unit normal n of the cut plane n.x = o"),
    ("App::PropertyDistance", "PlaneOffset", "Offset o of the cut plane n.x = o (mm)"),
    ("App::PropertyVector", "RemovalDirection", "Unit direction this half is pulled off along (d1 or d2)"),
    ("App::PropertyVector", "PourDirection", "Unit pour direction in the plane (the spout points along it)"),
    ("App::PropertyLength", "MinimumWall", "Thinnest wall from a cavity to the block faces, keys, slits or another cavity"),
    ("App::PropertyVectorDistance", "BlockSize", "Block size: across, along the pour direction, across the plane (mm)"),
    ("App::PropertyVolume", "BlockVolume", "Volume of the uncut block"),
    ("App::PropertyVolume", "HalfVolume", "Volume of this half"),
    ("App::PropertyVolume", "CavityVolume", "Volume of the cavities (what is cast, without channels)"),
    ("App::PropertyVolume", "ChannelVolume", "Volume of the spouts, runners and vents inside the block"),
    ("App::PropertyInteger", "Cavities", "Cavities in the block"),
    ("App::PropertyInteger", "Keys", "Registration keys"),
    ("App::PropertyInteger", "Slits", "Wedge slits to pry the halves apart"),
    ("App::PropertyInteger", "Vents", "Vents"),
    ("App::PropertyBool", "DemoldingClear", "Pulled along its removal direction, this half clears the casting and the other half"),
    ("App::PropertyVolume", "LargestInterference", "Largest volume this half shares with the casting or the other half on its way out"),
)


def write_report(obj, result: MoldResult, half: int) -> None:
    """Fill the "Mold report" properties of half ``half`` (1 or 2) from ``result``."""
    report, mold = result.report, result.mold
    volumes = report["volumes_mm3"]
    obj.MoldReport = json.dumps(report, indent=2)
    obj.SourceLabel = result.source_label
    obj.Half = half
    obj.Energy = float(report["energy"])
    obj.ViolatingAreaFraction = float(report["violating_area_fraction"])
    obj.PlaneNormal = freecad_vector(report["plane"]["normal"])
    obj.PlaneOffset = float(report["plane"]["offset"])
    obj.RemovalDirection = freecad_vector(result.removal_direction(half))
    obj.PourDirection = freecad_vector(report["frame"]["up"])
    obj.MinimumWall = float(report["minimum_wall_mm"])
    obj.BlockSize = freecad_vector(report["block_size_mm"])
    obj.BlockVolume = float(volumes["block"])
    obj.HalfVolume = float(volumes[f"half_{half}"])
    obj.CavityVolume = float(volumes["cavities"])
    obj.ChannelVolume = float(volumes["channels"])
    obj.Cavities = len(mold.cavities)
    obj.Keys = len(mold.keys)
    obj.Slits = len(mold.slits)
    obj.Vents = len(report["vents"])
    obj.DemoldingClear = result.demolding_clear(half)
    obj.LargestInterference = result.largest_interference(half)


def report_of(obj) -> dict:
    """The JSON report of a mold half, parsed."""
    return json.loads(obj.MoldReport)


def add_mold_objects(doc, result: MoldResult):
    """Add the halves of ``result`` to ``doc``: a group ``"<source> mold"`` holding
    ``"<source> mold half 1"`` and ``"... half 2"`` (``Mesh::Feature``, assembled pose).

    Returns ``(group, half_1, half_2)``. If adding fails, what was added is removed
    and the error raised. The objects are final (not parametric), so nothing is
    left to recompute. When the GUI is up the halves get the colours of their
    sides (:func:`fabkernel_freecad.mold_box_gui.style_half`).
    """
    created = []
    try:
        group = doc.addObject("App::DocumentObjectGroup", GROUP_NAME)
        created.append(group)
        group.Label = f"{result.source_label} mold"
        halves = []
        for half in HALVES:
            obj = doc.addObject("Mesh::Feature", HALF_NAMES[half])
            created.append(obj)
            obj.Label = f"{result.source_label} mold half {half}"
            obj.Mesh = result.half_mesh(half)
            add_read_only_properties(obj, REPORT_PROPERTIES, REPORT_GROUP)
            write_report(obj, result, half)
            group.addObject(obj)
            halves.append(obj)
        for obj in created:
            obj.purgeTouched()
    except Exception:
        for obj in reversed(created):
            if doc.getObject(obj.Name) is not None:
                doc.removeObject(obj.Name)
        raise
    if FreeCAD.GuiUp:
        from fabkernel_freecad import mold_box_gui

        for half, obj in zip(HALVES, halves):
            mold_box_gui.style_half(obj.ViewObject, half)
    return group, halves[0], halves[1]


def make_two_piece_mold(
    doc,
    source,
    box: MoldBox | None = None,
    plane=None,
    up=None,
    spout_at=None,
    progress: Progress | None = None,
):
    """Build the two-piece mold of ``source`` (:func:`two_piece_mold`) and add it to ``doc``
    (:func:`add_mold_objects`); returns ``(group, half_1, half_2)``.

    Raises what :func:`two_piece_mold` raises, before anything is added: on
    an error the document is unchanged. No transaction is opened (the GUI
    command runs this inside one).
    """
    result = two_piece_mold(source, box, plane=plane, up=up, spout_at=spout_at, progress=progress)
    return add_mold_objects(doc, result)
