"""The Make castable command: its task panel, pin markers and the preview of the result.

Gui side of :mod:`fabkernel_freecad.castable_feature` (seed 000 §5.2-§6.2,
Algorithm 1). The panel sets the cut plane, the deformation settings, the pins
(picked, interior or suggested, drawn as small spheres) and the importance
weights; "Run" deforms with a live progress (:class:`~fabkernel_freecad.common_gui.LiveProgress`:
FreeCAD's status-bar indicator would block the Stop button) and previews the
result beside the source as temporary Coin nodes. OK adds the result in one
transaction; Cancel leaves the document as it was. What each control does:
docs/notes/workbench.md. No geometry here: it all comes from the App side.
"""

from __future__ import annotations

from dataclasses import replace

import FreeCAD
import FreeCADGui
import numpy as np
from PySide import QtGui

from kernel.core.errors import GeometryError
from kernel.mold_box import DeformSettings

from fabkernel_freecad import castable_feature
from fabkernel_freecad.castability_gui import TOLERANCE_RANGE
from fabkernel_freecad.command_registry_gui import add_command
from fabkernel_freecad.common_gui import LiveProgress, icon_path, log_error, report_error, wait_cursor
from fabkernel_freecad.editing_gui import single_selection
from fabkernel_freecad.mold_box_gui import initial_plane
from fabkernel_freecad.panel_widgets_gui import (
    OFFSET_RANGE,
    SceneNodes,
    chosen_plane,
    clear_results,
    compact_form,
    entry_list,
    mesh_node,
    panel_form,
    plane_box,
    progress_bar,
    push_button,
    quantity_box,
    remove_selected,
    results_box,
    show_status,
    status_label,
)

COMMAND_NAME = "FabKernel_MakeCastable"
PANEL_NAME = "MakeCastableTaskPanel"
TITLE = "Make castable"
PIN_NODE_NAME = "FabKernelCastablePins"
"""Name of the Coin annotation holding the pin spheres in the scene graph."""
PREVIEW_NODE_NAME = "FabKernelCastablePreview"
"""Name of the Coin separator of the previewed result in the scene graph."""
PIN_COLOURS = {"surface": (0.85, 0.15, 0.65), "interior": (0.85, 0.15, 0.65), "suggested": (1.0, 0.55, 0.0)}
PIN_RADIUS_FACTOR = 0.015
"""Radius of a pin sphere, as a share of the source's bounding-box diagonal."""
PREVIEW_COLOUR = (0.35, 0.6, 0.9)
PREVIEW_TRANSPARENCY = 0.0
SETTING_RANGES = {
    "max_runs": (1, 10000),
    "smoothing_strength": (0.0, 1.0),
    "smoothing_iterations": (1, 50),
    "tolerance": TOLERANCE_RANGE,
}
SETTING_LABELS = {
    "max_runs": ("Max runs:", "Budget of elastoplastic ARAP runs (Algorithm 1)"),
    "smoothing_strength": ("Smoothing gamma:", "Strength gamma of the rotation smoothing, eq. (8), 0..1 (Table C.2: 0.01-0.2)"),
    "smoothing_iterations": ("Smoothing passes:", "Blending passes of the rotation smoothing (Table C.2: 1-5)"),
    "tolerance": ("Tolerance tau:", "tau of N.d >= tau that the post-processing reaches (App. C: 0.02), a cosine"),
}
"""The DeformSettings fields the panel shows: label and tooltip; the others keep their defaults."""
SUGGESTION_RANGE = (1, 50)
SUGGESTION_DEFAULT = 3
COORDINATE_DECIMALS = 2
STALE_TEXT = "Press Run to deform the shape until it is castable (Stop ends the loop after the current run)."
RESULT_ROWS = (
    ("Energy", "Energy E:"),
    ("Runs", "Runs:"),
    ("Castable", "Castable:"),
    ("Distance", "Hausdorff / diagonal:"),
    ("VolumeChange", "Volume change:"),
    ("Limitations", "Limitations:"),
)
"""(label name, row text) of the panel's "Result" box."""


def _format_point(point) -> str:
    return "(" + ", ".join(f"{value:.{COORDINATE_DECIMALS}f}" for value in point) + ") mm"


def view_direction(view, point) -> np.ndarray | None:
    """(3,) direction from the eye through ``point`` in ``view`` (the view direction for an
    orthographic camera); None if the view has no camera (not a 3D view)."""
    if view is None or not hasattr(view, "getViewDirection"):
        return None
    if view.getCameraType() == "Perspective":
        eye = np.array(view.getCameraNode().position.getValue().getValue(), dtype=np.float64)
        direction = np.asarray(point, dtype=np.float64) - eye
        if np.linalg.norm(direction) > 0.0:
            return direction
    direction = view.getViewDirection()
    return np.array([direction.x, direction.y, direction.z], dtype=np.float64)


def pin_node(pins, radius: float):
    """An annotation (drawn on top, so interior pins show through the shape) of one sphere per pin."""
    from pivy import coin

    annotation = coin.SoAnnotation()
    annotation.setName(PIN_NODE_NAME)
    pick_style = coin.SoPickStyle()
    pick_style.style = coin.SoPickStyle.UNPICKABLE  # clicks go through to the shape, to pick more points
    annotation.addChild(pick_style)
    for point, kind in pins:
        separator = coin.SoSeparator()
        material = coin.SoMaterial()
        material.diffuseColor.setValue(*PIN_COLOURS[kind])
        material.emissiveColor.setValue(*(0.5 * value for value in PIN_COLOURS[kind]))
        translation = coin.SoTranslation()
        translation.translation.setValue(*(float(value) for value in point))
        sphere = coin.SoSphere()
        sphere.radius.setValue(radius)
        for node in (material, translation, sphere):
            separator.addChild(node)
        annotation.addChild(separator)
    return annotation


class EnergyProgress(LiveProgress):
    """The App side's ``progress(done, total, message)`` as :class:`LiveProgress` shows it, but
    the energy a run ends with goes to the panel's energy label, with the count of runs."""

    def __init__(self, panel: MakeCastableTaskPanel):
        super().__init__(panel, TITLE)
        self.runs = 0

    def show_stage(self, message: str) -> None:
        if message.startswith(castable_feature.ENERGY_PREFIX):
            self.runs += 1
            self.panel.show_energy(message[len(castable_feature.ENERGY_PREFIX):], self.runs)
        else:
            super().show_stage(message)


class MakeCastableTaskPanel:
    """Task panel of Make castable on ``source``: plane, settings, pins, weights, Run / Stop.

    Nothing enters the document until OK, which adds the castable mesh in the
    transaction "Make castable"; Cancel leaves the document unchanged.
    """

    def __init__(self, source):
        self.source = source
        self.document = source.Document
        self.result = None
        self.running = False
        self.stop_requested = False
        self.pins: list[tuple[np.ndarray, str]] = []
        self.marks: np.ndarray | None = None
        self.pin_markers = SceneNodes(self.document)
        self.preview = SceneNodes(self.document)
        self.setting_widgets = {}
        self.result_labels = {}
        self.form, layout = panel_form(PANEL_NAME, f"Make {source.Label} castable", icon_path(COMMAND_NAME))
        layout.addWidget(results_box(RESULT_ROWS, self.result_labels))
        self.status_label = status_label("CastableStatus")
        layout.addWidget(self.status_label)
        self.progress_bar = progress_bar(castable_feature.PROGRESS_TOTAL)
        layout.addWidget(self.progress_bar)
        layout.addLayout(self._run_buttons())
        self.inputs = [self._plane_box(), self._settings_box(), self._pins_box(), self._weights_box()]
        for box in self.inputs:
            layout.addWidget(box)
        self._enable_fields()
        self._inputs_changed()
        self._show_marks()

    # --- widgets ---------------------------------------------------------------------

    def _run_buttons(self) -> QtGui.QHBoxLayout:
        row = QtGui.QHBoxLayout()
        self.run_button = push_button(
            "Run", "Run", "Deform the shape until it is castable (seed 000 Algorithm 1); the energy shows after each run", self.run
        )
        self.stop_button = push_button(
            "Stop", "Stop", "End the loop after the current run; the post-processing still runs", self.request_stop
        )
        self.stop_button.setEnabled(False)
        row.addWidget(self.run_button)
        row.addWidget(self.stop_button)
        return row

    def _plane_box(self) -> QtGui.QGroupBox:
        normal, offset = initial_plane(self.source)
        box, self.optimal_plane_box, self.normal_boxes = plane_box(
            normal, offset, lambda: (self._enable_fields(), self._inputs_changed()), self._inputs_changed
        )
        return box

    def _settings_box(self) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Deformation")
        form_layout = compact_form(box)
        defaults = DeformSettings()
        for name, (label, tooltip) in SETTING_LABELS.items():
            default = getattr(defaults, name)
            low, high = SETTING_RANGES[name]
            if isinstance(default, int):
                widget = QtGui.QSpinBox()
                widget.setRange(low, high)
                widget.setValue(default)
            else:
                widget = QtGui.QDoubleSpinBox()
                widget.setRange(low, high)
                widget.setDecimals(3)
                widget.setSingleStep(0.01)
                widget.setValue(default)
            widget.setObjectName(name)
            widget.setKeyboardTracking(False)
            widget.setToolTip(f"{tooltip} (default {default})")
            widget.valueChanged.connect(lambda _: self._inputs_changed())
            self.setting_widgets[name] = widget
            form_layout.addRow(label, widget)
        return box

    def _pins_box(self) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Pins to the plane")
        layout = QtGui.QVBoxLayout(box)
        self.pin_list = entry_list(
            "Pins", 110, "Points held on the cut plane (seed 000 §6.1); each snaps to the nearest tetrahedral vertex"
        )
        layout.addWidget(self.pin_list)
        picked_row = QtGui.QHBoxLayout()
        self.interior_box = QtGui.QCheckBox("Interior")
        self.interior_box.setObjectName("InteriorPin")
        self.interior_box.setToolTip(
            "Pin the point halfway along the view ray's chord through the solid (seed 000 §6.1) instead of the picked surface point"
        )
        picked_row.addWidget(
            push_button(
                "AddPickedPin",
                "Add picked point",
                f"Add the points picked on {self.source.Label} in the 3D view (click it, Ctrl+click for more)",
                self.add_picked_pins,
            )
        )
        picked_row.addWidget(self.interior_box)
        layout.addLayout(picked_row)
        suggested_row = QtGui.QHBoxLayout()
        suggested_row.addWidget(
            push_button(
                "AddSuggestedPins",
                "Add suggested pins",
                "Show and add the centres of the largest balls inside the shape (a medial-axis approximation)",
                self.add_suggested_pins,
            )
        )
        self.suggestion_count = QtGui.QSpinBox()
        self.suggestion_count.setObjectName("SuggestionCount")
        self.suggestion_count.setRange(*SUGGESTION_RANGE)
        self.suggestion_count.setValue(SUGGESTION_DEFAULT)
        self.suggestion_count.setToolTip("Most suggested pins to add")
        suggested_row.addWidget(self.suggestion_count)
        layout.addLayout(suggested_row)
        edit_row = QtGui.QHBoxLayout()
        edit_row.addWidget(push_button("RemovePins", "Remove", "Remove the pins selected in the list", self.remove_pins))
        edit_row.addWidget(push_button("ClearPins", "Clear", "Remove every pin", self.clear_pins))
        layout.addLayout(edit_row)
        return box

    def _weights_box(self) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Importance weights")
        layout = QtGui.QVBoxLayout(box)
        self.marks_label = QtGui.QLabel()
        self.marks_label.setObjectName("WeightedFaces")
        self.marks_label.setWordWrap(True)
        layout.addWidget(self.marks_label)
        if self.source.isDerivedFrom("Mesh::Feature"):
            radius_row = QtGui.QHBoxLayout()
            radius_box = quantity_box(
                "BrushRadius",
                "mm",
                0.0,
                OFFSET_RANGE,
                1.0,
                0.0,
                "Around each point picked on the mesh, weight the triangles within this distance (0: the triangle under the point)",
                keyboard_tracking=True,
            )
            radius_row.addWidget(QtGui.QLabel("Brush radius:"))
            radius_row.addWidget(radius_box)
            layout.addLayout(radius_row)
        row = QtGui.QHBoxLayout()
        row.addWidget(
            push_button(
                "WeightSelectedFaces",
                "Weight selected faces",
                "Mark the selected solid faces, or the mesh triangles under the points clicked on the mesh "
                "(Ctrl+click for more; within the brush radius), once more: each mark doubles the stiffness "
                "of their tetrahedra (seed 000 §6.2), so they keep their shape",
                self.weight_selected_faces,
            )
        )
        row.addWidget(push_button("ClearWeights", "Clear", "Remove every mark", self.clear_weights))
        layout.addLayout(row)
        return box

    # --- inputs ----------------------------------------------------------------------

    def field(self, name: str) -> QtGui.QAbstractSpinBox:
        """The panel's spin box ``name``, looked up each time (see the two-piece mold panel)."""
        return self.form.findChild(QtGui.QAbstractSpinBox, name)

    def _enable_fields(self) -> None:
        for widget in (*self.normal_boxes, self.field("PlaneOffset")):
            widget.setEnabled(not self.optimal_plane_box.isChecked())

    def plane(self) -> tuple[float, float, float, float] | None:
        """``(nx, ny, nz, offset)`` of the plane fields, or None for the optimal plane."""
        return chosen_plane(self.optimal_plane_box, self.normal_boxes, self.field("PlaneOffset"))

    def settings(self) -> DeformSettings:
        """The default settings with the panel's fields (raises ParameterError on a broken rule)."""
        return replace(DeformSettings(), **{name: widget.value() for name, widget in self.setting_widgets.items()})

    def pin_points(self) -> np.ndarray:
        """(p, 3) mm: the pins of the list, in order."""
        return np.array([point for point, _ in self.pins], dtype=np.float64).reshape(-1, 3)

    def _inputs_changed(self) -> None:
        """An input changed: the result is stale; say so, or which setting breaks a rule."""
        self.result = None
        self.preview.remove()
        self._show_result(None)
        try:
            self.settings()
        except ValueError as error:
            self.show_status(str(error), error=True)
            return
        self.show_status(STALE_TEXT)

    # --- pins --------------------------------------------------------------------------

    def _picked_points(self) -> list[np.ndarray]:
        """The points (3,) mm picked on the source in the selection."""
        picked = []
        for selection in FreeCADGui.Selection.getSelectionEx(self.document.Name):
            if selection.Object.Name == self.source.Name:
                picked += [np.array([point.x, point.y, point.z], dtype=np.float64) for point in selection.PickedPoints]
        return picked

    def add_picked_pins(self) -> None:
        """Add the points picked on the source (or their interior ray midpoints) as pins."""
        picked = self._picked_points()
        if not picked:
            self.show_status(f"Pick a point on {self.source.Label} in the 3D view first, then press Add picked point.", error=True)
            return
        interior = self.interior_box.isChecked()
        view = FreeCADGui.getDocument(self.document.Name).ActiveView
        added = []
        try:
            for point in picked:
                if interior:
                    direction = view_direction(view, point)
                    if direction is None:
                        raise ValueError("no 3D view to take the view direction from")
                    added.append((castable_feature.interior_pin(self.source, point, direction), "interior"))
                else:
                    added.append((point, "surface"))
        except ValueError as error:
            log_error(TITLE, error)
            self.show_status(str(error), error=True)
            return
        self._add_pins(added)
        FreeCADGui.Selection.clearSelection()

    def add_suggested_pins(self) -> None:
        """Compute the suggested pins, show them as spheres and add them."""
        try:
            with wait_cursor():
                points = castable_feature.suggested_pin_points(self.source, self.suggestion_count.value())
        except (ValueError, GeometryError) as error:
            log_error(TITLE, error)
            self.show_status(str(error), error=True)
            return
        known = self.pin_points()
        new = [point for point in points if not len(known) or np.linalg.norm(known - point, axis=1).min() > 0.0]
        self._add_pins([(point, "suggested") for point in new])

    def _add_pins(self, pins: list[tuple[np.ndarray, str]]) -> None:
        for point, kind in pins:
            self.pins.append((np.asarray(point, dtype=np.float64), kind))
            item = QtGui.QListWidgetItem(f"{_format_point(point)} \u2013 {kind}")
            item.setForeground(QtGui.QColor(*(int(255 * value) for value in PIN_COLOURS[kind])))
            self.pin_list.addItem(item)
        self._show_pins()
        self._inputs_changed()

    def remove_pins(self) -> None:
        remove_selected(self.pin_list, self.pins)
        self._show_pins()
        self._inputs_changed()

    def clear_pins(self) -> None:
        self.pin_list.clear()
        self.pins = []
        self._show_pins()
        self._inputs_changed()

    def _show_pins(self) -> None:
        self.pin_markers.remove()
        if self.pins:
            box = self.source.Mesh.BoundBox if self.source.isDerivedFrom("Mesh::Feature") else self.source.Shape.BoundBox
            self.pin_markers.add(pin_node(self.pins, PIN_RADIUS_FACTOR * box.DiagonalLength))

    # --- weights -------------------------------------------------------------------------

    def _selected_elements(self) -> tuple[list[str], list]:
        """The sub-element names and the picked points of the source in the selection."""
        names, points = [], []
        for selection in FreeCADGui.Selection.getSelectionEx(self.document.Name):
            if selection.Object.Name == self.source.Name:
                names += list(selection.SubElementNames)
                points += list(selection.PickedPoints)
        return names, points

    def weight_selected_faces(self) -> None:
        """Mark the selected facets or faces of the source once more."""
        names, points = self._selected_elements()
        radius_box = self.field("BrushRadius")
        reach = float(radius_box.property("rawValue")) if radius_box is not None else 0.0
        try:
            triangles = castable_feature.marked_triangles(self.source, names, points, reach)
            if self.marks is None:
                self.marks = np.zeros(len(castable_feature.source_arrays(self.source)[1]), dtype=np.int64)
        except ValueError as error:
            log_error(TITLE, error)
            self.show_status(str(error), error=True)
            return
        if not len(triangles):
            self.show_status(f"Select facets (mesh) or faces (solid) of {self.source.Label} in the 3D view first.", error=True)
            return
        self.marks[triangles] += 1
        FreeCADGui.Selection.clearSelection()
        if self.source.isDerivedFrom("Mesh::Feature") and getattr(self.source, "ViewObject", None) is not None:
            self.source.ViewObject.clearSelection()  # facets picked with FreeCAD's mesh tools: counted
        self._show_marks()
        self._inputs_changed()

    def clear_weights(self) -> None:
        self.marks = None
        self._show_marks()
        self._inputs_changed()

    def _show_marks(self) -> None:
        if self.marks is None or not self.marks.any():
            self.marks_label.setText("No faces weighted.")
            return
        count = int(np.count_nonzero(self.marks))
        self.marks_label.setText(
            f"{count} triangle{'s' if count != 1 else ''} weighted, up to {int(self.marks.max())} marks "
            f"(stiffness x{2 ** int(self.marks.max())})"
        )

    # --- running -------------------------------------------------------------------------

    def set_running(self, running: bool) -> None:
        """Enable Stop while running, Run and the inputs while not."""
        self.running = running
        self.run_button.setEnabled(not running)
        self.stop_button.setEnabled(running)
        for box in self.inputs:
            box.setEnabled(not running)

    def request_stop(self) -> None:
        """Ask the loop to end after the current run (read by the ``stop`` callback)."""
        if self.running:
            self.stop_requested = True
            self.stop_button.setEnabled(False)
            self.show_status("Stopping after the current run, then post-processing\u2026")

    def run(self) -> castable_feature.CastableResult | None:
        """Run the deformation of the current inputs with the live energy display; preview
        and return the result, or None (message in the panel and the report view)."""
        if self.running:
            return None
        self._inputs_changed()
        self.stop_requested = False
        result = EnergyProgress(self).run(
            lambda progress: castable_feature.castable_mesh(
                self.source,
                plane=self.plane(),
                pins=self.pin_points(),
                face_marks=self.marks,
                settings=self.settings(),
                progress=progress,
                stop=lambda: self.stop_requested,
            ),
            (ValueError, GeometryError),
        )
        if result is None:
            return None
        self.result = result
        self._show_result(result)
        self._show_preview(result)
        refused = castable_feature.refusal(result)
        if refused:
            self.show_status(refused, error=True)
        else:
            stopped = " (stopped by hand)" if result.stopped else ""
            self.show_status(f"Castable{stopped}: the result is shown in blue beside the source. OK adds it in the source's place.")
        return result

    # --- display -----------------------------------------------------------------------

    def show_status(self, text: str, error: bool = False) -> None:
        show_status(self.status_label, text, error)

    def show_energy(self, energy_text: str, runs: int) -> None:
        """The live figures after a run: ``energy_text`` (mm^2) and the run count."""
        self.result_labels["Energy"].setText(f"{energy_text} mm\u00b2 (tau = 0, after run {runs})")
        self.result_labels["Runs"].setText(str(runs))


    def _show_preview(self, result) -> None:
        """Draw the result beside the source (which stays pickable, for more pins)."""
        self.preview.remove()
        vertices, faces = result.arrays()
        self.preview.add(
            mesh_node(PREVIEW_NODE_NAME, vertices, faces, result.beside_offset(), PREVIEW_COLOUR, PREVIEW_TRANSPARENCY)
        )

    def _show_result(self, result) -> None:
        if result is None:
            clear_results(self.result_labels)
            self.progress_bar.setValue(0)
            return
        report = result.report
        texts = {
            "Energy": f"{report['energy']:.6g} mm\u00b2 at tau = {report['tolerance']:g}",
            "Runs": f"{report['runs']}{' (stopped)' if report['stopped'] else ' (stalled)' if report['stalled'] else ''}",
            "Castable": "yes" if report["castable"] else "no",
            "Distance": f"{report['relative_hausdorff']:.4g}",
            "VolumeChange": f"{100 * report['volume_change']:+.2f} %",
            "Limitations": "; ".join(report["limitations"]) or "none",
        }
        for name, text in texts.items():
            self.result_labels[name].setText(text)
        self.progress_bar.setValue(self.progress_bar.maximum())

    def _clean_up(self) -> None:
        self.preview.remove()
        self.pin_markers.remove()

    # --- OK / Cancel ---------------------------------------------------------------------

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self):
        """Add the result (or run first) in the transaction "Make castable" and close; refused
        (the panel stays, with the message) while running, or if the result is not castable."""
        if self.running:
            self.show_status("Running: press Stop and wait for the post-processing, then OK.", error=True)
            return False
        result = self.result or self.run()
        if result is None:
            return False
        refused = castable_feature.refusal(result)
        if refused:
            self.show_status(refused, error=True)
            return False
        self.document.openTransaction(TITLE)
        try:
            obj = castable_feature.add_castable_object(self.document, result)
        except Exception as error:
            self.document.abortTransaction()
            report_error(TITLE, error)
            return False
        self.document.commitTransaction()
        self._clean_up()
        self.source.Visibility = False  # the result lies where the source is
        self.document.recompute()
        FreeCADGui.Selection.clearSelection()
        FreeCAD.Console.PrintMessage(
            f"{TITLE}: added {obj.Label} (E = {obj.Energy:.3g} mm\u00b2, {obj.Runs} runs, "
            f"Hausdorff/diagonal {obj.RelativeHausdorff:.3g})\n"
        )
        return True

    def reject(self):
        """Remove the markers and the preview and close; the document is unchanged.
        While running, ask the loop to stop instead (Cancel again once it has ended)."""
        if self.running:
            self.request_stop()
            return False
        self._clean_up()
        return True


def selected_source():
    """The one selected object if it can be made castable (a mesh or a solid, not a mold half), else None."""
    return single_selection(castable_feature.can_make_castable)


class MakeCastableCommand:
    """Open the Make castable task panel on the selected mesh or solid."""

    def GetResources(self):
        return {
            "Pixmap": icon_path(COMMAND_NAME),
            "MenuText": "Make castable",
            "ToolTip": "Select one mesh or solid: deforms it until a two-piece mold can cast it (seed 000 §5-6): "
            "volumetric elastoplastic ARAP with injected rotations, on the optimal (or a given) cut plane. Pin "
            "points to the plane (picked in the 3D view, or the suggested ones), weight faces that should keep "
            "their shape, then Run (Stop ends the loop) and watch the energy fall. OK adds the castable mesh "
            "with its report (energy, Hausdorff distance, volume change, limitations).",
            # No automatic transaction: the panel changes nothing until OK, which opens its own.
            "CmdType": "AlterDoc:Alter3DView:NoTransaction",
        }

    def IsActive(self):
        return not FreeCADGui.Control.activeDialog() and selected_source() is not None

    def Activated(self):
        source = selected_source()
        FreeCADGui.Selection.clearSelection()  # so that the first pick on the source is a point to pin
        FreeCADGui.Control.showDialog(MakeCastableTaskPanel(source))


def register_commands() -> None:
    """Register FabKernel_MakeCastable with FreeCAD."""
    add_command(COMMAND_NAME, MakeCastableCommand())
