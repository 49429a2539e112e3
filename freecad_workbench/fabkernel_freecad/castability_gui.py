"""Castability in the GUI: view providers, the task panel and the Analyze castability command.

Gui side of :mod:`fabkernel_freecad.castability_analysis` (seed
000_4a6205648933b786 §3-5.1, §6.3). The analysis draws its cut plane with the
d1 and d2 arrows in the colours of their sides; its colours mesh draws one
colour per face class through FreeCAD's own per-face mesh colouring
(:class:`~fabkernel_freecad.common_gui.FaceColoursViewProvider`). The task panel
edits the state with a live recompute and runs the searches; OK commits the
transaction it runs in, Cancel aborts it. No geometry here: states, classes and
shapes come from the App side.
"""

from __future__ import annotations

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from fabkernel_freecad import castability_analysis
from fabkernel_freecad.command_registry_gui import add_command
from fabkernel_freecad.common_gui import FaceColoursViewProvider, ProgressBar, icon_path, log_error, report_error, wait_cursor
from fabkernel_freecad.editing_gui import EditableViewProvider, TransactionTaskPanel, single_selection
from fabkernel_freecad.panel_widgets_gui import (
    AXES,
    OFFSET_RANGE,
    VECTOR_DECIMALS,
    compact_form,
    panel_form,
    push_button,
    quantity_box,
    results_box,
    vector_row,
)

COMMAND_NAME = "FabKernel_AnalyzeCastability"
PANEL_NAME = "CastabilityTaskPanel"
PLANE_TRANSPARENCY = 70
"""Transparency (%) of the plane square, so the part shows through it."""
PLANE_COLOUR = (0.75, 0.75, 0.8)
PLANE_EDGE_COLOUR = (0.35, 0.35, 0.4)
ARROW_LINE_WIDTH = 3.0
"""Line width (pixels) of the plane's outline and the direction arrows."""
TOLERANCE_RANGE = (0.0, 0.99)
"""tau in [0, 1): a cosine (the kernel refuses 1 and above)."""
TOLERANCE_STEP = 0.01
CLASS_LEGEND = (
    (castability_analysis.REMOVABLE_1, "removable towards d1"),
    (castability_analysis.REMOVABLE_2, "removable towards d2"),
    (castability_analysis.CUT_BY_PLANE, "cut by the plane"),
    (castability_analysis.VIOLATING, "violating N.d >= tau"),
)
RESULT_ROWS = (
    ("Energy", "Energy E:"),
    ("ViolatingArea", "Violating area:"),
    ("ViolatingFaces", "Violating triangles:"),
    ("Castable", "Castable:"),
)
"""(label name, row text) of the panel's "Result" box, above the legend."""


def _hex(colour) -> str:
    return QtGui.QColor.fromRgbF(*colour[:3]).name()


def edge_colours(shape) -> list[tuple[float, float, float]] | None:
    """Per-edge colours of an analysis visual: the square's 4 edges, then 3 per arrow
    (d1 in the d1-side colour, d2 in the d2-side colour); None for any other shape."""
    classes = castability_analysis.class_colours()
    arrow_1, arrow_2 = classes[castability_analysis.REMOVABLE_1], classes[castability_analysis.REMOVABLE_2]
    colours = [PLANE_EDGE_COLOUR] * 4 + [arrow_1] * 3 + [arrow_2] * 3
    return colours if len(shape.Faces) == 1 and len(shape.Edges) == len(colours) else None


def colour_edges(document_name: str, object_name: str) -> None:
    """Colour the outline and arrows of an analysis (if it still exists) by :func:`edge_colours`."""
    document = FreeCAD.listDocuments().get(document_name)
    obj = document.getObject(object_name) if document is not None else None
    if obj is None or obj.ViewObject is None:
        return
    colours = edge_colours(obj.Shape)
    if colours is not None:
        obj.ViewObject.LineColorArray = colours


def start_editing(obj, is_new: bool = False, hidden_sources=()) -> None:
    """Open the task panel of analysis ``obj``; it runs in a transaction (see :class:`CastabilityTaskPanel`).

    ``hidden_sources`` are shown again if the panel is cancelled (the command
    hides the source behind its colours; an aborted transaction does not
    restore visibility). Only a warning if another task dialog is open.
    """
    if FreeCADGui.Control.activeDialog():
        FreeCAD.Console.PrintWarning(f"Edit {obj.Label}: close the open task dialog first\n")
        return
    proxy = obj.ViewObject.Proxy
    proxy.next_edit_is_new = is_new
    proxy.next_edit_hidden_sources = list(hidden_sources)
    FreeCADGui.getDocument(obj.Document.Name).setEdit(obj.Name, 0)


class ViewProviderCastabilityAnalysis(EditableViewProvider):
    """View provider proxy of FabCastabilityAnalysis: translucent plane, coloured arrows."""

    edit_object = staticmethod(start_editing)

    def __init__(self, view_object):
        self.next_edit_is_new = False
        self.next_edit_hidden_sources = []
        view_object.Proxy = self
        view_object.ShapeColor = PLANE_COLOUR
        view_object.Transparency = PLANE_TRANSPARENCY
        view_object.LineWidth = ARROW_LINE_WIDTH
        view_object.PointSize = 1.0

    def attach(self, view_object):
        self.Object = view_object.Object

    def updateData(self, obj, property_name):
        if property_name == "Shape":
            # After the event: the Python proxy hears of the new shape before FreeCAD
            # rebuilds the edges, and colours set now would go to the old ones.
            QtCore.QTimer.singleShot(0, lambda: colour_edges(obj.Document.Name, obj.Name))

    def getIcon(self):
        return icon_path(COMMAND_NAME)


    def setEdit(self, view_object, mode=0):
        if mode != 0:
            return None
        is_new, self.next_edit_is_new = getattr(self, "next_edit_is_new", False), False
        hidden, self.next_edit_hidden_sources = getattr(self, "next_edit_hidden_sources", []), []
        FreeCADGui.Control.showDialog(CastabilityTaskPanel(view_object.Object, is_new, hidden))
        return True


    def onDelete(self, view_object, subelements):
        """Delete the analysis's colours meshes with it; show its source again unless
        another analysis of it remains."""
        obj = view_object.Object
        for colours in castability_analysis.colour_meshes(obj):
            obj.Document.removeObject(colours.Name)
        source = obj.Source
        analyses = filter(castability_analysis.is_castability_analysis, getattr(source, "InList", []))
        others = [other for other in analyses if other != obj]
        if source is not None and not others:
            source.Visibility = True
        return True


class ViewProviderCastabilityColours(FaceColoursViewProvider):
    """View provider proxy of FabCastabilityColours: a double click edits its analysis."""

    owner_property = "Analysis"
    edit_owner = staticmethod(start_editing)

    def getIcon(self):
        return icon_path(COMMAND_NAME)


def attach_analysis_view_provider(view_object) -> ViewProviderCastabilityAnalysis:
    """Give an analysis's view object its proxy (called by ``make_castability_analysis``)."""
    return ViewProviderCastabilityAnalysis(view_object)


def attach_colours_view_provider(view_object) -> ViewProviderCastabilityColours:
    """Give a colours mesh's view object its proxy (called by ``make_colour_mesh``)."""
    return ViewProviderCastabilityColours(view_object)


class CastabilityTaskPanel(TransactionTaskPanel):
    """Task panel of an analysis: plane, directions, tolerance, the searches and the results.

    Parameters
    ----------
    obj : FabCastabilityAnalysis
    is_new : bool
        The analysis was just created (the title says "New"); Cancel then removes it.
    hidden_sources : list
        Objects to show again on Cancel.

    The panel runs in the document's pending transaction (the command opens
    "Analyze castability") and opens "Edit <label>" if there is none; OK
    commits it, Cancel aborts it
    (:class:`~fabkernel_freecad.editing_gui.TransactionTaskPanel`).
    """

    def __init__(self, obj, is_new: bool, hidden_sources=()):
        super().__init__(obj, hidden_sources)
        self.vector_boxes = {}
        self.result_labels = {}
        self.form, layout = panel_form(PANEL_NAME, f"{'New' if is_new else 'Edit'} {obj.Label}", icon_path(COMMAND_NAME))
        layout.addWidget(self._plane_box())
        layout.addWidget(self._directions_box())
        layout.addLayout(self._search_buttons())
        layout.addWidget(self._results_box())
        layout.addWidget(self.error_label)
        self._show_state()

    # --- widgets ---------------------------------------------------------------------

    def _add_vector(self, form_layout, label: str, property_name: str) -> None:
        value = getattr(self.obj, property_name)
        row, boxes = vector_row(
            property_name,
            (value.x, value.y, value.z),
            self.obj.getDocumentationOfProperty(property_name),
            lambda: self._on_vector_changed(property_name),
        )
        self.vector_boxes[property_name] = boxes
        form_layout.addRow(label, row)

    def _plane_box(self) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Cut plane n.x = o")
        form_layout = compact_form(box)
        self._add_vector(form_layout, "Normal n:", "PlaneNormal")
        self.offset_box = quantity_box(
            "PlaneOffset",
            "mm",
            -OFFSET_RANGE,
            OFFSET_RANGE,
            1.0,
            self.obj.PlaneOffset.Value,
            self.obj.getDocumentationOfProperty("PlaneOffset"),
        )
        FreeCADGui.ExpressionBinding(self.offset_box).bind(self.obj, "PlaneOffset")
        self.offset_box.valueChanged.connect(lambda _: self._on_offset_changed())
        form_layout.addRow("Offset o:", self.offset_box)
        return box

    def _directions_box(self) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Removal directions")
        form_layout = compact_form(box)
        self._add_vector(form_layout, "d1 (n.x >= o):", "Direction1")
        self._add_vector(form_layout, "d2 (n.x < o):", "Direction2")
        self.tolerance_box = QtGui.QDoubleSpinBox()
        self.tolerance_box.setObjectName("Tolerance")
        self.tolerance_box.setRange(*TOLERANCE_RANGE)
        self.tolerance_box.setDecimals(3)
        self.tolerance_box.setSingleStep(TOLERANCE_STEP)
        self.tolerance_box.setValue(self.obj.Tolerance)
        self.tolerance_box.setKeyboardTracking(False)
        self.tolerance_box.setToolTip(self.obj.getDocumentationOfProperty("Tolerance"))
        self.tolerance_box.valueChanged.connect(self._on_tolerance_changed)
        form_layout.addRow("Tolerance tau:", self.tolerance_box)
        return box

    def _search_buttons(self) -> QtGui.QHBoxLayout:
        row = QtGui.QHBoxLayout()
        self.plane_button = push_button(
            "FindOptimalPlane",
            "Find optimal plane",
            "Search the cut plane and directions of least energy (seed 000 §6.3): sampled planes, "
            "then local optimization. Seconds on a 20k-triangle mesh.",
            self.find_optimal_plane,
        )
        self.directions_button = push_button(
            "OptimalDirections",
            "Optimal directions",
            "d1 and d2 of least energy for the current plane (seed 000 §5.1)",
            self.find_optimal_directions,
        )
        row.addWidget(self.plane_button)
        row.addWidget(self.directions_button)
        return row

    def _results_box(self) -> QtGui.QGroupBox:
        box = results_box(RESULT_ROWS, self.result_labels, word_wrap=False)
        colours = castability_analysis.class_colours()
        legend = " ".join(
            f'<span style="color:{_hex(colours[value])}">&#9632;</span>&nbsp;{text}' for value, text in CLASS_LEGEND
        )
        legend_label = QtGui.QLabel(legend)
        legend_label.setObjectName("Legend")
        legend_label.setWordWrap(True)
        box.layout().addRow(legend_label)
        return box

    # --- edits -------------------------------------------------------------------------

    def _on_vector_changed(self, property_name: str) -> None:
        current = getattr(self.obj, property_name)
        components = []
        for axis, box in zip(AXES, self.vector_boxes[property_name]):
            exact = getattr(current, axis)  # a search's result has more digits than the field shows
            components.append(exact if box.value() == round(exact, VECTOR_DECIMALS) else box.value())
        value = FreeCAD.Vector(*components)
        if (current - value).Length != 0.0:
            setattr(self.obj, property_name, value)
            self._recompute()

    def _on_offset_changed(self) -> None:
        value = self.offset_box.property("rawValue")
        if self.obj.PlaneOffset.Value != value:
            self.obj.PlaneOffset = value
            self._recompute()

    def _on_tolerance_changed(self, value: float) -> None:
        if self.obj.Tolerance != value:
            self.obj.Tolerance = value
            self._recompute()

    def _recompute(self) -> None:
        self.document.recompute()
        self._show_state()

    def _run_search(self, title: str, search) -> None:
        """Run a search with the wait cursor, write its state back (the App function
        does), recompute and show the result; a kernel error goes to the panel."""
        progress = ProgressBar("Castability")
        try:
            with wait_cursor():
                search(progress)
        except ValueError as error:
            log_error(title, error)
            self.error_label.setText(f"{title}: {error}")
            self.error_label.setVisible(True)
            return
        finally:
            progress.stop()
        self._show_inputs()
        self._recompute()

    def find_optimal_plane(self) -> None:
        """Search the optimal plane and directions (seed 000 §6.3) and show them."""
        self._run_search("Find optimal plane", lambda progress: castability_analysis.find_optimal_plane(self.obj, progress))

    def find_optimal_directions(self) -> None:
        """Optimize the directions for the current plane (seed 000 §5.1) and show them."""
        self._run_search("Optimal directions", lambda progress: castability_analysis.find_optimal_directions(self.obj))

    # --- display -------------------------------------------------------------------------

    def _show_inputs(self) -> None:
        """Put the property values into the fields without triggering recomputes."""
        for property_name, boxes in self.vector_boxes.items():
            value = getattr(self.obj, property_name)
            for axis, box in zip(AXES, boxes):
                box.blockSignals(True)
                box.setValue(getattr(value, axis))
                box.blockSignals(False)
        self.offset_box.blockSignals(True)
        self.offset_box.setProperty("rawValue", self.obj.PlaneOffset.Value)
        self.offset_box.blockSignals(False)
        self.tolerance_box.blockSignals(True)
        self.tolerance_box.setValue(self.obj.Tolerance)
        self.tolerance_box.blockSignals(False)

    def _show_state(self) -> None:
        self._show_error()
        obj = self.obj
        triangles = len(obj.FaceClasses)
        self.result_labels["Energy"].setText(f"{obj.Energy:.6g} mm\u00b2")
        self.result_labels["ViolatingArea"].setText(f"{100.0 * obj.ViolatingAreaFraction:.4g} %")
        self.result_labels["ViolatingFaces"].setText(f"{obj.ViolatingFaces} of {triangles}")
        self.result_labels["Castable"].setText("yes" if obj.Castable else "no")


def selected_source():
    """The one selected object if it can be analysed (a mesh or a solid), else None."""
    return single_selection(castability_analysis.can_analyse)


class AnalyzeCastabilityCommand:
    """Add a castability analysis of the selected mesh or solid, with its colours, and open its panel."""

    def GetResources(self):
        return {
            "Pixmap": icon_path(COMMAND_NAME),
            "MenuText": "Analyze castability",
            "ToolTip": "Select one mesh or solid: adds a castability analysis for a two-piece mold (seed 000 "
            "§3-6): a cut plane n.x = o, removal directions d1 and d2, and the energy E (mm^2), zero "
            "exactly when every face is removable (N.d >= tau) on its side. Colours the triangles: blue / "
            "green removable towards d1 / d2, yellow cut by the plane, red violating. Opens its task panel "
            "with the optimal plane and direction searches.",
            "CmdType": "AlterDoc:Alter3DView",
        }

    def IsActive(self):
        return not FreeCADGui.Control.activeDialog() and selected_source() is not None

    def Activated(self):
        source = selected_source()
        document = source.Document
        title = "Analyze castability"
        document.openTransaction(title)
        try:
            analysis = castability_analysis.make_castability_analysis(document, source)
            castability_analysis.make_colour_mesh(document, analysis)
        except Exception:
            document.abortTransaction()
            raise
        with wait_cursor():
            document.recompute()
        if "Invalid" in analysis.State:  # the source is no valid cast: nothing to edit
            message = analysis.getStatusString()
            document.abortTransaction()
            document.recompute()
            report_error(title, ValueError(message))
            return
        source.Visibility = False
        FreeCADGui.Selection.clearSelection()
        start_editing(analysis, is_new=True, hidden_sources=[source])


def register_commands() -> None:
    """Register FabKernel_AnalyzeCastability with FreeCAD."""
    add_command(COMMAND_NAME, AnalyzeCastabilityCommand())
