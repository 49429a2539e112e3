"""The Make two-piece mold command: its task panel, preview and the look of the halves.

Gui side of :mod:`fabkernel_freecad.mold_box_feature` (seed 000 §7). The panel
has one field per :class:`kernel.mold_box.MoldBox` parameter (read from its
field declarations, in groups), the cut plane and the pour direction.
"Preview" builds and proves the mold and shows the halves opened apart as
temporary Coin nodes with its figures; OK adds the halves in one transaction,
Cancel leaves the document as it was. Builds run with the wait cursor and
FreeCAD's progress bar. No geometry here: it all comes from the App side.
"""

from __future__ import annotations

import FreeCAD
import FreeCADGui
from PySide import QtGui

from kernel.core.errors import GeometryError
from kernel.core.parameters import UNIT_ANGLE, UNIT_LENGTH, field_info
from kernel.mold_box import MoldBox

from fabkernel_freecad import castability_analysis, mold_box_feature
from fabkernel_freecad.command_registry_gui import add_command
from fabkernel_freecad.common_gui import ProgressBar, icon_path, log_error, report_error, wait_cursor
from fabkernel_freecad.editing_gui import single_selection
from fabkernel_freecad.panel_widgets_gui import (
    SceneNodes,
    chosen_plane,
    clear_results,
    compact_form,
    mesh_node,
    panel_form,
    plane_box,
    push_button,
    quantity_box,
    results_box,
    show_status,
    status_label,
    vector_row,
)

COMMAND_NAME = "FabKernel_TwoPieceMold"
PANEL_NAME = "TwoPieceMoldTaskPanel"
TITLE = "Make two-piece mold"
PREVIEW_NODE_NAME = "FabKernelMoldPreview"
"""Name of the Coin separator of each previewed half in the scene graph."""
PARAMETER_GROUPS = (
    ("Block and cavities", ()),
    ("Spout and vents", ("spout", "vent", "channel")),
    ("Wedge slits", ("slit",)),
    ("Registration keys", ("key",)),
)
"""Group box title and the field-name prefixes it holds; the first takes every other field."""
FIELD_RANGES = {UNIT_LENGTH: (0.0, 1.0e4), UNIT_ANGLE: (0.0, 90.0), "%": (-49.9, 49.9), "": (0, 1000)}
"""Widget range (minimum, maximum) per unit; the kernel checks the rest (ParameterError)."""
SINGLE_STEPS = {UNIT_LENGTH: 0.5, UNIT_ANGLE: 5.0, "%": 0.1}
PREVIEW_TRANSPARENCY = 0.15
HALF_LOOK_TRANSPARENCY = 0
STALE_TEXT = "Press Preview to build the mold and prove that it opens (the optimal plane search takes seconds)."
RESULT_ROWS = (
    ("Energy", "Energy E:"),
    ("Plane", "Plane:"),
    ("BlockSize", "Block:"),
    ("MinimumWall", "Minimum wall:"),
    ("Volumes", "Volumes:"),
    ("Features", "Features:"),
    ("Demolding", "Demolding:"),
)
"""(label name, row text) of the panel's "Result" box."""


def words(field_name: str) -> str:
    """A field name as a label: ``"spout_outer_radius"`` -> ``"Spout outer radius"``."""
    return field_name.replace("_", " ").capitalize()


def counted(count: int, noun: str) -> str:
    """``"1 key"``, ``"2 keys"``, ``"2 cavities"``."""
    if count == 1:
        return f"1 {noun}"
    consonant_y = noun.endswith("y") and noun[-2:-1] not in ("a", "e", "i", "o", "u")
    return f"{count} {noun[:-1]}ies" if consonant_y else f"{count} {noun}s"


def half_colour(half: int) -> tuple[float, float, float]:
    """Colour of half 1 / 2: that of the castability analysis's side d1 / d2 (blue / green)."""
    classes = castability_analysis.class_colours()
    return tuple(classes[castability_analysis.REMOVABLE_1 if half == 1 else castability_analysis.REMOVABLE_2])


def style_half(view_object, half: int) -> None:
    """Give a mold half's view the colour of its side (called by ``add_mold_objects``)."""
    view_object.ShapeColor = half_colour(half)
    view_object.Transparency = HALF_LOOK_TRANSPARENCY


def parameter_group(field_name: str) -> str:
    """Title of the :data:`PARAMETER_GROUPS` box a MoldBox field goes in."""
    for title, prefixes in PARAMETER_GROUPS[1:]:
        if field_name.startswith(prefixes):
            return title
    return PARAMETER_GROUPS[0][0]


def initial_plane(source) -> tuple[tuple[float, float, float], float]:
    """Normal and offset (mm) the plane fields start with: those of a castability analysis
    of ``source`` if there is one, else +z through the centre of its bounding box."""
    analyses = [obj for obj in getattr(source, "InList", []) if castability_analysis.is_castability_analysis(obj)]
    if analyses:
        normal = analyses[0].PlaneNormal
        return (normal.x, normal.y, normal.z), float(analyses[0].PlaneOffset.Value)
    return (0.0, 0.0, 1.0), float(castability_analysis.source_centre(source).z)


class TwoPieceMoldTaskPanel:
    """Task panel of Make two-piece mold on ``source``: parameters, plane, pour direction, Preview.

    Nothing enters the document until OK, which adds the mold in the
    transaction "Make two-piece mold"; Cancel leaves the document unchanged.
    """

    def __init__(self, source):
        self.source = source
        self.document = source.Document
        self.result = None
        self.preview = SceneNodes(self.document)
        self.parameter_names = []
        self.result_labels = {}
        self.form, layout = panel_form(PANEL_NAME, f"Two-piece mold of {source.Label}", icon_path(COMMAND_NAME))
        # The result on top: the parameters make the panel taller than the task view.
        layout.addWidget(results_box(RESULT_ROWS, self.result_labels))
        self.status_label = status_label("MoldStatus")
        layout.addWidget(self.status_label)
        self.preview_button = push_button(
            "Preview",
            "Preview",
            "Build the mold and its demolding proof, and show the two halves opened apart along their removal directions",
            self.show_preview,
        )
        layout.addWidget(self.preview_button)
        layout.addWidget(self._plane_box())
        layout.addWidget(self._pour_box())
        for box in self._parameter_boxes():
            layout.addWidget(box)
        self._enable_fields()
        self._inputs_changed()

    # --- widgets ---------------------------------------------------------------------

    def _parameter_widget(self, name: str, default, metadata: dict):
        unit, description = metadata["unit"], metadata["description"]
        low, high = FIELD_RANGES.get(unit, FIELD_RANGES[UNIT_LENGTH])
        tooltip = f"{description} ({unit or 'count'}; default {default})"
        if unit in (UNIT_LENGTH, UNIT_ANGLE):
            widget = quantity_box(name, unit, low, high, SINGLE_STEPS[unit], float(default), tooltip)
        else:
            if unit == "":
                widget = QtGui.QSpinBox()
                widget.setRange(low, high)
                widget.setValue(int(default))
            else:
                widget = QtGui.QDoubleSpinBox()
                widget.setRange(low, high)
                widget.setDecimals(2)
                widget.setSingleStep(SINGLE_STEPS.get(unit, 1.0))
                widget.setSuffix(f" {unit}")
                widget.setValue(float(default))
            widget.setObjectName(name)
            widget.setKeyboardTracking(False)
            widget.setToolTip(tooltip)
        widget.valueChanged.connect(lambda _: self._inputs_changed())
        return widget

    def _parameter_boxes(self) -> list[QtGui.QGroupBox]:
        boxes = {title: QtGui.QGroupBox(title) for title, _ in PARAMETER_GROUPS}
        layouts = {title: compact_form(box) for title, box in boxes.items()}
        for name, default, metadata in field_info(MoldBox):
            widget = self._parameter_widget(name, default, metadata)
            self.parameter_names.append(name)
            layouts[parameter_group(name)].addRow(f"{words(name)}:", widget)
        return [box for title, box in boxes.items() if layouts[title].rowCount()]

    def _plane_box(self) -> QtGui.QGroupBox:
        normal, offset = initial_plane(self.source)
        box, self.optimal_plane_box, self.normal_boxes = plane_box(
            normal, offset, lambda: (self._enable_fields(), self._inputs_changed()), self._inputs_changed
        )
        return box

    def _pour_box(self) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Pour direction")
        form_layout = compact_form(box)
        self.default_pour_box = QtGui.QCheckBox("Default (+z in the plane, or its longest axis)")
        self.default_pour_box.setObjectName("DefaultPour")
        self.default_pour_box.setChecked(True)
        self.default_pour_box.setToolTip("The world's +z projected on the plane, or the cast's longest axis in a horizontal plane")
        self.default_pour_box.toggled.connect(lambda _: (self._enable_fields(), self._inputs_changed()))
        form_layout.addRow(self.default_pour_box)
        row, self.pour_boxes = vector_row(
            "PourDirection", (0.0, 0.0, 1.0), "the pour direction (projected on the plane)", self._inputs_changed
        )
        form_layout.addRow("Up:", row)
        return box

    # --- inputs ----------------------------------------------------------------------

    def field(self, name: str) -> QtGui.QAbstractSpinBox:
        """The panel's spin box ``name``, looked up each time, not kept: under FreeCAD 0.20 the
        Python wrappers of the ``Gui::QuantitySpinBox`` fields were found invalid ("Internal C++
        object already deleted") after a refused OK that ran a build, while the widgets lived on."""
        return self.form.findChild(QtGui.QAbstractSpinBox, name)

    def _enable_fields(self) -> None:
        for widget in (*self.normal_boxes, self.field("PlaneOffset")):
            widget.setEnabled(not self.optimal_plane_box.isChecked())
        for widget in self.pour_boxes:
            widget.setEnabled(not self.default_pour_box.isChecked())

    def parameter_values(self) -> dict:
        """The MoldBox fields as typed: mm and degrees as floats, counts as ints."""
        values = {}
        for name in self.parameter_names:
            widget = self.field(name)
            if isinstance(widget, (QtGui.QSpinBox, QtGui.QDoubleSpinBox)):
                values[name] = widget.value()
            else:
                values[name] = float(widget.property("rawValue"))
        return values

    def plane(self) -> tuple[float, float, float, float] | None:
        """``(nx, ny, nz, offset)`` of the plane fields, or None for the optimal plane."""
        return chosen_plane(self.optimal_plane_box, self.normal_boxes, self.field("PlaneOffset"))

    def pour_direction(self) -> tuple[float, float, float] | None:
        """The pour direction fields, or None for the default."""
        if self.default_pour_box.isChecked():
            return None
        return tuple(box.value() for box in self.pour_boxes)

    def _inputs_changed(self) -> None:
        """An input changed: the preview is stale; say so, or which parameter breaks a rule."""
        self.result = None
        self.preview.remove()
        self._show_result(None)
        try:
            MoldBox(**self.parameter_values())
        except ValueError as error:
            self._show_status(str(error), error=True)
            return
        self._show_status(STALE_TEXT)

    # --- building --------------------------------------------------------------------

    def build(self) -> mold_box_feature.MoldResult | None:
        """Build and prove the mold of the current inputs (progress bar, wait cursor);
        None, with the message in the panel and the report view, if it is refused."""
        progress = ProgressBar(TITLE, show_stage=True)
        try:
            with wait_cursor():
                box = MoldBox(**self.parameter_values())
                return mold_box_feature.two_piece_mold(
                    self.source, box, plane=self.plane(), up=self.pour_direction(), progress=progress
                )
        except (ValueError, GeometryError) as error:
            log_error(TITLE, error)
            self._show_status(str(error), error=True)
            return None
        finally:
            progress.stop()

    def show_preview(self) -> None:
        """Build the mold and show its halves opened apart, with its figures."""
        self._inputs_changed()
        result = self.build()
        if result is None:
            return
        self.result = result
        for half, offset in result.opening_offsets().items():
            vertices, faces = result.half_arrays(half)
            self.preview.add(mesh_node(PREVIEW_NODE_NAME, vertices, faces, offset, half_colour(half), PREVIEW_TRANSPARENCY))
        self._show_result(result)
        self._show_status("Preview: the halves opened apart along their removal directions. OK adds them, assembled.")

    # --- display -----------------------------------------------------------------------

    def _show_status(self, text: str, error: bool = False) -> None:
        show_status(self.status_label, text, error)

    def _show_result(self, result) -> None:
        if result is None:
            clear_results(self.result_labels)
            return
        report = result.report
        volumes = report["volumes_mm3"]
        normal, offset = report["plane"]["normal"], report["plane"]["offset"]
        paths = len(result.traces)
        clear = all(trace.clear for trace in result.traces.values())
        worst = max(trace.largest_interference for trace in result.traces.values())
        texts = {
            "Energy": f"{report['energy']:.6g} mm\u00b2 ({100 * report['violating_area_fraction']:.2f} % of the area violating)",
            "Plane": f"n = ({normal[0]:.4f}, {normal[1]:.4f}, {normal[2]:.4f}), o = {offset:.4f} mm",
            "BlockSize": " x ".join(f"{size:.1f}" for size in report["block_size_mm"]) + " mm",
            "MinimumWall": f"{report['minimum_wall_mm']:.2f} mm",
            "Volumes": f"halves {volumes['half_1']:.0f} + {volumes['half_2']:.0f} mm\u00b3, cavities {volumes['cavities']:.0f} mm\u00b3",
            "Features": ", ".join(
                counted(count, noun)
                for count, noun in (
                    (len(result.mold.cavities), "cavity"),
                    (len(result.mold.keys), "key"),
                    (len(result.mold.slits), "slit"),
                    (len(report["vents"]), "vent"),
                )
            ),
            "Demolding": f"{'clear' if clear else 'NOT clear'} on {paths} paths (largest interference {worst:.2g} mm\u00b3)",
        }
        for name, text in texts.items():
            self.result_labels[name].setText(text)

    # --- OK / Cancel ---------------------------------------------------------------------

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self):
        """Add the previewed mold (or build it) in the transaction "Make two-piece mold" and close;
        refused (the panel stays, with the message) if the mold can't be built."""
        result = self.result or self.build()
        if result is None:
            return False
        self.preview.remove()
        self.document.openTransaction(TITLE)
        try:
            group, half_1, half_2 = mold_box_feature.add_mold_objects(self.document, result)
        except Exception as error:
            self.document.abortTransaction()
            report_error(TITLE, error)
            return False
        self.document.commitTransaction()
        self.document.recompute()
        FreeCADGui.Selection.clearSelection()
        FreeCAD.Console.PrintMessage(f"{TITLE}: added {group.Label} ({half_1.Label}, {half_2.Label})\n")
        return True

    def reject(self):
        """Remove the preview and close; the document is unchanged."""
        self.preview.remove()
        return True


def selected_source():
    """The one selected object if a mold can be made of it (a mesh or a solid, not a mold half), else None."""
    return single_selection(mold_box_feature.can_make_mold)


class TwoPieceMoldCommand:
    """Open the Make two-piece mold task panel on the selected mesh or solid."""

    def GetResources(self):
        return {
            "Pixmap": icon_path(COMMAND_NAME),
            "MenuText": "Make two-piece mold",
            "ToolTip": "Select one mesh or solid: builds a two-piece mold box of it (seed 000 §7): a block "
            "minus the cast, cut at the optimal (or a given) plane, with a pour spout, vents, wedge slits and "
            "registration keys, proven to open by translation. Preview shows the halves opened apart; OK adds "
            "them as two meshes with the mold's report in their properties. A shape with undercuts on the plane "
            "is refused, with its castability energy.",
            # No automatic transaction: the panel changes nothing until OK, which opens its own.
            "CmdType": "AlterDoc:Alter3DView:NoTransaction",
        }

    def IsActive(self):
        return not FreeCADGui.Control.activeDialog() and selected_source() is not None

    def Activated(self):
        FreeCADGui.Control.showDialog(TwoPieceMoldTaskPanel(selected_source()))


def register_commands() -> None:
    """Register FabKernel_TwoPieceMold with FreeCAD."""
    add_command(COMMAND_NAME, TwoPieceMoldCommand())
