"""The Reinforce shell command: its task panel, preview and the view providers of the result.

Gui side of :mod:`fabkernel_freecad.shell_ribs_feature` (thesis 003 ch. 3). The
panel picks the supports (elements of Part objects; loops, planes or the whole
boundary for a mesh), the load, the material and the rib settings; "Run" runs
the kernel with a live progress and previews the solid with the network's caps
coloured by thickness as temporary Coin nodes. OK adds (or, editing a
FabShellRibs, rewrites) the feature and its network mesh in one transaction;
Cancel leaves the document as it was. The network mesh is drawn by FreeCAD's
own mesh view, per face. What each control does: docs/notes/workbench.md.
"""

from __future__ import annotations

import FreeCAD
import FreeCADGui
import numpy as np
from PySide import QtGui

from kernel.core.errors import GeometryError
from kernel.reinforcement.settings import PLACEMENTS

from fabkernel_freecad import shell_ribs_feature, shell_ribs_inputs, shell_ribs_mesh, shell_ribs_pipeline
from fabkernel_freecad.command_registry_gui import add_command
from fabkernel_freecad.common_gui import FaceColoursViewProvider, LiveProgress, icon_path, report_error
from fabkernel_freecad.editing_gui import EditableViewProvider, single_selection
from fabkernel_freecad.panel_widgets_gui import (
    VECTOR_RANGE,
    SceneNodes,
    clear_results,
    compact_form,
    entry_list,
    face_set,
    panel_form,
    progress_bar,
    push_button,
    quantity_box,
    remove_selected,
    results_box,
    show_status,
    status_label,
    vector_row,
)
from fabkernel_freecad.shell_ribs_inputs import LOAD_KINDS, ShellRibsInputs

COMMAND_NAME = "FabKernel_ReinforceShell"
PANEL_NAME = "ReinforceShellTaskPanel"
TITLE = "Reinforce shell"
PREVIEW_NODE_NAME = "FabKernelShellRibsPreview"
"""Name of the Coin separator of the preview (the solid and the network strips on its ribs)."""
SOLID_COLOUR = (0.8, 0.8, 0.82)
PREVIEW_SOLID_TRANSPARENCY = 0.0
PREVIEW_DEFLECTION = 0.05
"""mm: tessellation of the previewed solid."""
LENGTH_FIELDS = (
    ("ShellThickness", "shell_thickness", "Shell thickness h_s:", 0.0, 1.0e3, 0.1),
    ("MaxThickness", "max_thickness", "Max rib thickness h_max:", 0.0, 1.0e3, 0.5),
    ("MinThickness", "min_thickness", "Min rib thickness:", 0.0, 1.0e3, 0.1),
    ("CellSize", "cell_size", "Cell size H:", 0.0, 1.0e4, 1.0),
    ("MinFeature", "min_feature", "Min feature:", 0.0, 1.0e3, 0.1),
)
"""(widget name = property name, ShellRibsInputs field, label, minimum, maximum, step) of the mm fields."""
PRESSURE_FIELDS = (
    ("YoungsModulus", "youngs_modulus", "Young's modulus E:", 1.0e5, 1),
    ("AllowedStress", "allowed_stress", "Allowed stress \u03c3\u2080:", 1.0e4, 2),
)
"""(name, field, label, maximum, decimals) of the MPa fields."""
STALE_TEXT = "Pick supports and a load, then press Run (about 20 s for the 80 x 38 mm shelf, most of it for the B-rep solid)."
RESULT_ROWS = (
    ("RibVolume", "Rib volume:"),
    ("StressRatio", "Largest stress / \u03c3\u2080:"),
    ("Cells", "Cells:"),
    ("SolidVolume", "Solid:"),
    ("Time", "Time:"),
)
"""(label name, row text) of the panel's "Result" box."""


def _words(count: int, noun: str) -> str:
    return f"{count} {noun}{'' if count == 1 else 's'}"


def _format_point(point) -> str:
    return "(" + ", ".join(f"{value:.2f}" for value in point) + ")"


def _length_box(name: str, value: float, low: float, high: float, step: float, tooltip: str):
    return quantity_box(name, "mm", low, high, step, float(value), tooltip)


def _number_box(name: str, value: float, high: float, decimals: int, suffix: str, tooltip: str) -> QtGui.QDoubleSpinBox:
    widget = QtGui.QDoubleSpinBox()
    widget.setObjectName(name)
    widget.setRange(0.0, high)
    widget.setDecimals(decimals)
    widget.setSuffix(f" {suffix}")
    widget.setValue(float(value))
    widget.setKeyboardTracking(False)
    widget.setToolTip(tooltip)
    return widget


def _vector_row(name: str, value, tooltip: str, on_changed=None) -> tuple[QtGui.QWidget, list[QtGui.QDoubleSpinBox]]:
    """:func:`~fabkernel_freecad.panel_widgets_gui.vector_row` of points and forces: wider range, unit steps."""
    return vector_row(name, value, tooltip, on_changed, limit=VECTOR_RANGE * 100, step=1.0)


# --- view providers ----------------------------------------------------------------------


def start_editing(obj) -> None:
    """Open the task panel on FabShellRibs ``obj`` (only a warning if another task dialog is open)."""
    if FreeCADGui.Control.activeDialog():
        FreeCAD.Console.PrintWarning(f"Edit {obj.Label}: close the open task dialog first\n")
        return
    FreeCADGui.getDocument(obj.Document.Name).setEdit(obj.Name, 0)


class ViewProviderShellRibs(EditableViewProvider):
    """View provider proxy of FabShellRibs: its icon; double click or "Edit" opens the panel."""

    edit_object = staticmethod(start_editing)

    def __init__(self, view_object):
        view_object.Proxy = self
        view_object.ShapeColor = SOLID_COLOUR

    def attach(self, view_object):
        self.Object = view_object.Object

    def getIcon(self):
        return icon_path(COMMAND_NAME)

    def setEdit(self, view_object, mode=0):
        if mode != 0:
            return None
        FreeCADGui.Control.showDialog(ReinforceShellTaskPanel(edited=view_object.Object))
        return True

    def onDelete(self, view_object, subelements):
        """Delete the network meshes with the reinforcement."""
        obj = view_object.Object
        for network in shell_ribs_feature.network_meshes(obj):
            obj.Document.removeObject(network.Name)
        return True


class ViewProviderShellRibsNetwork(FaceColoursViewProvider):
    """View provider proxy of FabShellRibsNetwork: FreeCAD's mesh view with per-face colouring;
    a double click edits its reinforcement."""

    owner_property = "Ribs"
    edit_owner = staticmethod(start_editing)

    def getIcon(self):
        return icon_path(COMMAND_NAME)


def attach_ribs_view_provider(view_object) -> ViewProviderShellRibs:
    """Give a FabShellRibs view object its proxy (called by the App side's factories)."""
    return ViewProviderShellRibs(view_object)


def attach_network_view_provider(view_object) -> ViewProviderShellRibsNetwork:
    """Give a FabShellRibsNetwork view object its proxy (called by the App side's factories)."""
    return ViewProviderShellRibsNetwork(view_object)


# --- preview -----------------------------------------------------------------------------


def preview_node(result: shell_ribs_pipeline.ShellRibsResult):
    """A separator drawing the solid and the network strips on its ribs, one colour per facet."""
    from pivy import coin

    root = coin.SoSeparator()
    root.setName(PREVIEW_NODE_NAME)
    hints = coin.SoShapeHints()
    hints.vertexOrdering = coin.SoShapeHints.COUNTERCLOCKWISE
    hints.shapeType = coin.SoShapeHints.UNKNOWN_SHAPE_TYPE  # lit from both sides
    root.addChild(hints)
    strips = coin.SoSeparator()
    vertices, faces, colours = result.network
    material = coin.SoMaterial()
    material.diffuseColor.setValues(0, len(colours), colours.tolist())
    binding = coin.SoMaterialBinding()
    binding.value = coin.SoMaterialBinding.PER_FACE
    for node in (material, binding, *face_set(vertices, faces)):
        strips.addChild(node)
    root.addChild(strips)
    points, triangles = result.solid.shape.tessellate(PREVIEW_DEFLECTION)
    if triangles:
        solid = coin.SoSeparator()
        solid_hints = coin.SoShapeHints()
        solid_hints.vertexOrdering = coin.SoShapeHints.COUNTERCLOCKWISE
        solid_hints.shapeType = coin.SoShapeHints.SOLID  # OCCT's triangles face outward
        solid.addChild(solid_hints)
        solid_material = coin.SoMaterial()
        solid_material.diffuseColor.setValue(*SOLID_COLOUR)
        solid_material.transparency.setValue(PREVIEW_SOLID_TRANSPARENCY)
        solid_vertices = np.array([(point.x, point.y, point.z) for point in points], dtype=np.float64)
        for node in (solid_material, *face_set(solid_vertices, np.asarray(triangles, dtype=np.int64))):
            solid.addChild(node)
        root.addChild(solid)
    return root


# --- the task panel ----------------------------------------------------------------------


class ReinforceShellTaskPanel:
    """Task panel of Reinforce shell: supports, load, material, ribs, Run.

    On a new reinforcement of ``source`` (with ``shell_faces``, "Face<i>" names;
    none: all faces) nothing enters the document until OK, which adds it in
    the transaction "Reinforce shell". On an ``edited`` FabShellRibs the
    fields start at its inputs and OK writes them and the new result in the
    transaction "Edit <label>". Cancel leaves the document unchanged.
    """

    def __init__(self, source=None, shell_faces=(), edited=None):
        self.edited = edited
        initial = shell_ribs_feature.inputs_of(edited) if edited is not None else ShellRibsInputs(
            source=source, shell_faces=tuple(shell_faces)
        )
        self.source = initial.source
        self.shell_faces = tuple(initial.shell_faces)
        self.document = (edited or source).Document
        self.is_mesh = self.source is not None and self.source.isDerivedFrom("Mesh::Feature")
        self.supports: list[tuple] = []
        self.load_faces: tuple[str, ...] = tuple(initial.load_faces)
        self.result = None
        self.running = False
        self.preview = SceneNodes(self.document)
        self.result_labels = {}
        self.form, layout = panel_form(
            PANEL_NAME,
            f"Edit {edited.Label}" if edited is not None else f"Reinforce {initial.source_label}",
            icon_path(COMMAND_NAME),
        )
        layout.addWidget(results_box(RESULT_ROWS, self.result_labels))
        self.status_label = status_label("ShellRibsStatus")
        layout.addWidget(self.status_label)
        self.progress_bar = progress_bar(shell_ribs_pipeline.PROGRESS_TOTAL)
        layout.addWidget(self.progress_bar)
        self.run_button = push_button("Run", "Run", "Run the field, the cell network, the cell optimization and the solid", self.run)
        layout.addWidget(self.run_button)
        self.inputs_boxes = [
            self._shell_box(initial),
            self._supports_box(initial),
            self._load_box(initial),
            self._material_box(initial),
            self._ribs_box(initial),
        ]
        for box in self.inputs_boxes:
            layout.addWidget(box)
        self._load_supports(initial)
        self._enable_load_fields()
        self._inputs_changed()

    # --- widgets -------------------------------------------------------------------------

    def _connect(self, widget) -> None:
        widget.valueChanged.connect(lambda *_: self._inputs_changed())

    def _shell_box(self, initial: ShellRibsInputs) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Shell")
        form_layout = compact_form(box)
        faces = ", ".join(self.shell_faces) if self.shell_faces else ("its facets" if self.is_mesh else "all its faces")
        source_label = QtGui.QLabel(f"{initial.source_label}: {faces}")
        source_label.setObjectName("ShellSource")
        source_label.setWordWrap(True)
        form_layout.addRow("Source:", source_label)
        mesh_size = _length_box("MeshSize", initial.mesh_size, 0.0, 1.0e3, 0.1,
                                "Largest triangle edge when the Part faces are meshed (0: a fifth of the cell size)")
        mesh_size.setEnabled(not self.is_mesh)
        self._connect(mesh_size)
        form_layout.addRow("Mesh size:", mesh_size)
        return box

    def _supports_box(self, initial: ShellRibsInputs) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Supports")
        layout = QtGui.QVBoxLayout(box)
        self.support_list = entry_list("Supports", 90, "What fixes the shell: picked elements, boundary loops and planes")
        layout.addWidget(self.support_list)
        row = QtGui.QHBoxLayout()
        row.addWidget(push_button(
            "AddSelectedSupports", "Add selected",
            "Fix the shell's vertices on the edges, faces or vertices selected in the 3D view (any Part object)",
            self.add_selected_supports,
        ))
        row.addWidget(push_button(
            "AddLoopSupport", "Add loop at picked point",
            "Fix the boundary loop nearest to each point picked on the source (the selector for a mesh)",
            self.add_loop_supports,
        ))
        layout.addLayout(row)
        plane_layout = QtGui.QFormLayout()
        plane_row, self.plane_point_boxes = _vector_row("SupportPlanePoint", (0.0, 0.0, 0.0), "a point of the plane (mm)")
        plane_layout.addRow("Plane point:", plane_row)
        normal_row, self.plane_normal_boxes = _vector_row("SupportPlaneNormal", (1.0, 0.0, 0.0), "the plane normal")
        plane_layout.addRow("Plane normal:", normal_row)
        tolerance = _length_box("SupportPlaneTolerance", initial.support_plane_tolerance, 0.0, 1.0e3, 0.01,
                                "Vertices this close to a support plane are fixed")
        self._connect(tolerance)
        plane_layout.addRow("Plane tolerance:", tolerance)
        layout.addLayout(plane_layout)
        edit_row = QtGui.QHBoxLayout()
        edit_row.addWidget(push_button("AddPlaneSupport", "Add plane", "Fix the vertices near the plane above", self.add_plane_support))
        self.boundary_box = QtGui.QCheckBox("Whole boundary")
        self.boundary_box.setObjectName("SupportBoundary")
        self.boundary_box.setChecked(bool(initial.support_boundary))
        self.boundary_box.setToolTip("Fix every boundary vertex of the shell")
        self.boundary_box.toggled.connect(lambda _: self._inputs_changed())
        edit_row.addWidget(self.boundary_box)
        edit_row.addWidget(push_button("RemoveSupports", "Remove", "Remove the supports selected in the list", self.remove_supports))
        edit_row.addWidget(push_button("ClearSupports", "Clear", "Remove every support", self.clear_supports))
        layout.addLayout(edit_row)
        return box

    def _load_box(self, initial: ShellRibsInputs) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Load")
        form_layout = compact_form(box)
        self.load_kind = QtGui.QComboBox()
        self.load_kind.setObjectName("LoadKind")
        self.load_kind.addItems(list(LOAD_KINDS))
        self.load_kind.setCurrentIndex(LOAD_KINDS.index(initial.load_kind))
        self.load_kind.setToolTip("Total force or force per area along the direction, a pressure along the normals, or none")
        self.load_kind.currentIndexChanged.connect(lambda _: (self._enable_load_fields(), self._inputs_changed()))
        form_layout.addRow("Kind:", self.load_kind)
        total = _number_box("TotalForce", initial.total_force, 1.0e7, 3, "N", "The load, spread uniformly over the loaded faces")
        per_area = _number_box("ForcePerArea", initial.force_per_area, 1.0e3, 6, "N/mm\u00b2",
                               "Load per area: along the direction, or along the normals for a pressure")
        for widget in (total, per_area):
            self._connect(widget)
        form_layout.addRow("Total force:", total)
        form_layout.addRow("Force per area:", per_area)
        row, self.direction_boxes = _vector_row("LoadDirection", initial.load_direction, "the load direction", self._inputs_changed)
        form_layout.addRow("Direction:", row)
        self.load_faces_label = QtGui.QLabel()
        self.load_faces_label.setObjectName("LoadFaces")
        self.load_faces_label.setWordWrap(True)
        form_layout.addRow("On:", self.load_faces_label)
        faces_row = QtGui.QHBoxLayout()
        self.use_faces_button = push_button(
            "UseSelectedLoadFaces", "Use selected faces", "Load only the faces of the source selected in the 3D view",
            self.use_selected_load_faces,
        )
        self.use_faces_button.setEnabled(not self.is_mesh)
        faces_row.addWidget(self.use_faces_button)
        faces_row.addWidget(push_button("WholeShellLoad", "Whole shell", "Load the whole shell", self.load_whole_shell))
        form_layout.addRow(faces_row)
        density = _number_box("GravityDensity", initial.gravity_density, 1.0e5, 1, "kg/m\u00b3",
                              "Density of a layer whose weight loads the shell (0: no weight)")
        self._connect(density)
        form_layout.addRow("Gravity density:", density)
        layer = _length_box("GravityThickness", initial.gravity_thickness, 0.0, 1.0e3, 0.1,
                            "Thickness of the weighing layer (0: the shell thickness)")
        self._connect(layer)
        form_layout.addRow("Gravity layer:", layer)
        self.gravity_direction = tuple(initial.gravity_direction)
        self._show_load_faces()
        return box

    def _material_box(self, initial: ShellRibsInputs) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Material")
        form_layout = compact_form(box)
        for name, field_name, label, high, decimals in PRESSURE_FIELDS:
            widget = _number_box(name, getattr(initial, field_name), high, decimals, "MPa", label.rstrip(":"))
            self._connect(widget)
            form_layout.addRow(label, widget)
        return box

    def _ribs_box(self, initial: ShellRibsInputs) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Ribs")
        form_layout = compact_form(box)
        tooltips = {name: tooltip for _, name, _, _, tooltip in shell_ribs_feature.PROPERTIES}
        for name, field_name, label, low, high, step in LENGTH_FIELDS:
            widget = _length_box(name, getattr(initial, field_name), low, high, step, tooltips[name])
            self._connect(widget)
            form_layout.addRow(label, widget)
        self.rib_placement = QtGui.QComboBox()
        self.rib_placement.setObjectName("RibPlacement")
        self.rib_placement.addItems(list(PLACEMENTS))
        self.rib_placement.setCurrentIndex(PLACEMENTS.index(initial.rib_placement))
        self.rib_placement.setToolTip(tooltips["RibPlacement"])
        self.rib_placement.currentIndexChanged.connect(lambda _: self._inputs_changed())
        form_layout.addRow("Placement:", self.rib_placement)
        iterations = QtGui.QSpinBox()
        iterations.setObjectName("Iterations")
        iterations.setRange(1, 1000)
        iterations.setValue(int(initial.iterations))
        iterations.setToolTip(tooltips["Iterations"])
        self._connect(iterations)
        form_layout.addRow("Iterations:", iterations)
        return box

    # --- inputs ----------------------------------------------------------------------------

    def field(self, name: str) -> QtGui.QAbstractSpinBox:
        """The panel's spin box ``name``, looked up each time (see the two-piece mold panel)."""
        return self.form.findChild(QtGui.QAbstractSpinBox, name)

    def _length(self, name: str) -> float:
        return float(self.field(name).property("rawValue"))

    def _enable_load_fields(self) -> None:
        kind = self.load_kind.currentText()
        self.field("TotalForce").setEnabled(kind == shell_ribs_inputs.TOTAL_FORCE)
        self.field("ForcePerArea").setEnabled(kind in (shell_ribs_inputs.FORCE_PER_AREA, shell_ribs_inputs.PRESSURE))
        for widget in self.direction_boxes:
            widget.setEnabled(kind in (shell_ribs_inputs.TOTAL_FORCE, shell_ribs_inputs.FORCE_PER_AREA))

    def inputs(self) -> ShellRibsInputs:
        """The panel's inputs."""
        elements: dict[str, tuple] = {}
        for entry in self.supports:
            if entry[0] == "element":
                obj, name = entry[1], entry[2]
                previous = elements.get(obj.Name, (obj, ()))
                elements[obj.Name] = (obj, previous[1] + (name,))
        planes = [entry for entry in self.supports if entry[0] == "plane"]
        values = {field_name: self._length(name) for name, field_name, *_ in LENGTH_FIELDS}
        values.update({field_name: self.field(name).value() for name, field_name, *_ in PRESSURE_FIELDS})
        return ShellRibsInputs(
            source=self.source,
            shell_faces=self.shell_faces,
            mesh_size=self._length("MeshSize"),
            support_elements=tuple(elements.values()),
            support_boundary=self.boundary_box.isChecked(),
            support_loop_points=tuple(entry[1] for entry in self.supports if entry[0] == "loop"),
            support_plane_points=tuple(entry[1] for entry in planes),
            support_plane_normals=tuple(entry[2] for entry in planes),
            support_plane_tolerance=self._length("SupportPlaneTolerance"),
            load_faces=self.load_faces,
            load_kind=self.load_kind.currentText(),
            total_force=self.field("TotalForce").value(),
            force_per_area=self.field("ForcePerArea").value(),
            load_direction=tuple(box.value() for box in self.direction_boxes),
            gravity_density=self.field("GravityDensity").value(),
            gravity_thickness=self._length("GravityThickness"),
            gravity_direction=self.gravity_direction,
            iterations=self.field("Iterations").value(),
            rib_placement=self.rib_placement.currentText(),
            **values,
        )

    def _inputs_changed(self) -> None:
        """An input changed: the result is stale."""
        self.result = None
        self.preview.remove()
        self._show_result(None)
        self.show_status(STALE_TEXT)

    # --- supports ---------------------------------------------------------------------------

    def _load_supports(self, initial: ShellRibsInputs) -> None:
        entries = [("element", obj, name) for obj, names in initial.support_elements for name in names]
        entries += [("loop", tuple(point)) for point in initial.support_loop_points]
        entries += [("plane", tuple(point), tuple(normal))
                    for point, normal in zip(initial.support_plane_points, initial.support_plane_normals)]
        self._add_supports(entries)

    def _add_supports(self, entries) -> None:
        for entry in entries:
            if entry in self.supports:
                continue
            self.supports.append(entry)
            if entry[0] == "element":
                text = f"{entry[1].Label}.{entry[2]}"
            elif entry[0] == "loop":
                text = f"boundary loop near {_format_point(entry[1])} mm"
            else:
                text = f"plane through {_format_point(entry[1])} mm, normal {_format_point(entry[2])}"
            self.support_list.addItem(text)
        self._inputs_changed()

    def _selection(self):
        return FreeCADGui.Selection.getSelectionEx(self.document.Name)

    def add_selected_supports(self) -> None:
        """Add the edges, faces and vertices selected in the 3D view as supports."""
        entries = []
        for item in self._selection():
            if item.Object.isDerivedFrom("Mesh::Feature"):
                continue
            entries += [("element", item.Object, name) for name in item.SubElementNames
                        if name.startswith(("Edge", "Face", "Vertex"))]
        if not entries:
            self.show_status("Select edges or faces (Ctrl+click for more) in the 3D view first, then press Add selected.", error=True)
            return
        self._add_supports(entries)
        FreeCADGui.Selection.clearSelection()

    def add_loop_supports(self) -> None:
        """Add the boundary loop nearest to each point picked on the source."""
        points = [
            (point.x, point.y, point.z)
            for item in self._selection() if item.Object.Name == self.source.Name
            for point in item.PickedPoints
        ]
        if not points:
            self.show_status(f"Click {self.source.Label} near a boundary in the 3D view first, then press Add loop.", error=True)
            return
        self._add_supports([("loop", point) for point in points])
        FreeCADGui.Selection.clearSelection()

    def add_plane_support(self) -> None:
        normal = tuple(box.value() for box in self.plane_normal_boxes)
        if not any(normal):
            self.show_status("The plane normal must not be zero.", error=True)
            return
        self._add_supports([("plane", tuple(box.value() for box in self.plane_point_boxes), normal)])

    def remove_supports(self) -> None:
        remove_selected(self.support_list, self.supports)
        self._inputs_changed()

    def clear_supports(self) -> None:
        self.support_list.clear()
        self.supports = []
        self._inputs_changed()

    # --- load faces -------------------------------------------------------------------------

    def _show_load_faces(self) -> None:
        self.load_faces_label.setText(", ".join(self.load_faces) if self.load_faces else "the whole shell")

    def use_selected_load_faces(self) -> None:
        names = [
            name for item in self._selection() if item.Object.Name == self.source.Name
            for name in shell_ribs_mesh.face_names(item.SubElementNames)
        ]
        if not names:
            self.show_status(f"Select faces of {self.source.Label} in the 3D view first, then press Use selected faces.", error=True)
            return
        self.load_faces = tuple(dict.fromkeys(names))
        self._show_load_faces()
        FreeCADGui.Selection.clearSelection()
        self._inputs_changed()

    def load_whole_shell(self) -> None:
        self.load_faces = ()
        self._show_load_faces()
        self._inputs_changed()

    # --- running ------------------------------------------------------------------------------

    def set_running(self, running: bool) -> None:
        """Enable Run and the inputs while not running."""
        self.running = running
        self.run_button.setEnabled(not running)
        for box in self.inputs_boxes:
            box.setEnabled(not running)

    def run(self) -> shell_ribs_pipeline.ShellRibsResult | None:
        """Run the kernel on the panel's inputs with the live progress; preview and return the
        result, or None (the message in the panel and the report view)."""
        if self.running:
            return None
        self._inputs_changed()
        result = LiveProgress(self, TITLE).run(
            lambda progress: shell_ribs_pipeline.reinforce_shell(self.inputs(), progress=progress),
            (ValueError, GeometryError, ImportError),
        )
        if result is None:
            return None
        self.result = result
        self._show_result(result)
        self.preview.add(preview_node(result))
        design = result.design
        if design.overloaded:
            self.show_status(
                f"{_words(int(design.overloaded), 'block')} stay over \u03c3\u2080: their cells are full at the largest "
                "thickness; raise the max rib thickness or lower the load. OK still adds the result.", error=True
            )
        else:
            self.show_status("Done: the ribs coloured by thickness (blue thin, red at the largest). OK adds the solid and the network.")
        return result

    # --- display ------------------------------------------------------------------------------

    def show_status(self, text: str, error: bool = False) -> None:
        show_status(self.status_label, text, error)

    def _show_result(self, result) -> None:
        if result is None:
            clear_results(self.result_labels)
            self.progress_bar.setValue(0)
            return
        figures = result.figures()
        texts = {
            "RibVolume": f"{figures['rib_volume']:.1f} mm\u00b3 on a {result.problem.shell_thickness:g} mm shell",
            "StressRatio": f"{figures['largest_stress_ratio']:.4f}"
            + (f" ({_words(figures['overloaded_blocks'], 'block')} over)" if figures["overloaded_blocks"] else ""),
            "Cells": f"{figures['cells']} ({figures['network_triangles']} triangles; shell {figures['shell_triangles']}, "
            f"{figures['supported_vertices']} fixed vertices)",
            "SolidVolume": f"{figures['solid_volume']:.1f} mm\u00b3",
            "Time": f"{figures['seconds']:.1f} s",
        }
        for name, text in texts.items():
            self.result_labels[name].setText(text)
        self.progress_bar.setValue(self.progress_bar.maximum())

    # --- OK / Cancel ------------------------------------------------------------------------

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self):
        """Add (or write to the edited feature) the result, running first if it is stale, in one
        transaction, and close; refused (the panel stays, with the message) while running or on an error."""
        if self.running:
            self.show_status("Running: wait for the result, then OK.", error=True)
            return False
        result = self.result or self.run()
        if result is None:
            return False
        title = f"Edit {self.edited.Label}" if self.edited is not None else TITLE
        self.document.openTransaction(title)
        try:
            if self.edited is not None:
                ribs = self.edited
                shell_ribs_feature.write_inputs(ribs, result.inputs)
                shell_ribs_feature.write_result(ribs, result)
                for network in shell_ribs_feature.network_meshes(ribs):
                    network.Mesh = result.network_mesh()
                    network.FaceColors = result.network_colours()
                    network.purgeTouched()
                ribs.purgeTouched()
            else:
                ribs, _ = shell_ribs_feature.add_shell_ribs(self.document, result)
        except Exception as error:
            self.document.abortTransaction()
            report_error(title, error)
            return False
        if self.source is not None and self.edited is None:
            self.source.Visibility = False  # the solid lies where the shell is
        self.document.commitTransaction()
        self.preview.remove()
        self.document.recompute()
        FreeCADGui.Selection.clearSelection()
        if self.edited is not None:
            FreeCADGui.getDocument(self.document.Name).resetEdit()
        FreeCAD.Console.PrintMessage(
            f"{title}: {ribs.Label}: ribs {ribs.RibVolume.Value:.1f} mm\u00b3, largest stress "
            f"{ribs.LargestStressRatio:.4f} \u03c3\u2080, {ribs.Cells} cells\n"
        )
        return True

    def reject(self):
        """Remove the preview and close; the document is unchanged (refused while running)."""
        if self.running:
            self.show_status("Running: wait for the result, then Cancel.", error=True)
            return False
        self.preview.remove()
        if self.edited is not None:
            FreeCADGui.getDocument(self.document.Name).resetEdit()
        return True


# --- the command -------------------------------------------------------------------------


def selected_shell():
    """The one selected object to reinforce and the faces picked on it, or None."""
    source = single_selection(shell_ribs_feature.can_reinforce)
    if source is None:
        return None
    names = [name for item in FreeCADGui.Selection.getSelectionEx() for name in item.SubElementNames]
    faces = () if source.isDerivedFrom("Mesh::Feature") else shell_ribs_mesh.face_names(names)
    return source, faces


class ReinforceShellCommand:
    """Open the Reinforce shell task panel on the selected mesh, shell or faces."""

    def GetResources(self):
        return {
            "Pixmap": icon_path(COMMAND_NAME),
            "MenuText": "Reinforce shell",
            "ToolTip": "Select a mesh, a shell or faces of a Part shape: reinforces it with ribs laid out along the "
            "optimal stress field and sized by the cell optimization (thesis 003 ch. 3). Pick the supports "
            "(edges or faces; boundary loops or planes of a mesh) and the load, set the material and the rib "
            "limits, Run and watch the progress; OK adds the reinforced solid (recomputable) and the rib network "
            "coloured by thickness.",
            # No automatic transaction: the panel changes nothing until OK, which opens its own.
            "CmdType": "AlterDoc:Alter3DView:NoTransaction",
        }

    def IsActive(self):
        return not FreeCADGui.Control.activeDialog() and selected_shell() is not None

    def Activated(self):
        source, faces = selected_shell()
        FreeCADGui.Selection.clearSelection()  # so that the next picks are supports
        FreeCADGui.Control.showDialog(ReinforceShellTaskPanel(source, faces))


def register_commands() -> None:
    """Register FabKernel_ReinforceShell with FreeCAD."""
    add_command(COMMAND_NAME, ReinforceShellCommand())
