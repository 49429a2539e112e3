"""Widgets and preview nodes the FabKernel task panels share (Gui side).

Each function builds one piece that the joint, castability, two-piece mold,
make castable and reinforce shell panels lay out alike: the panel's form,
compact form layouts (the task view is narrow), push buttons, status and
error labels, the "Result" group of read-only figures, lists of entries,
quantity and vector fields, the cut plane that can be searched. Every widget
gets the object name it is given: the GUI smoke test finds widgets by it.
:class:`SceneNodes`, :func:`mesh_node` and :func:`face_set` draw previews
(the progress of a panel's run is :class:`~fabkernel_freecad.common_gui.LiveProgress`).

No geometry here: the panels and the App side own it.
"""

from __future__ import annotations

import FreeCADGui
from PySide import QtCore, QtGui

COMPACT_MARGIN = 4
"""Margins and label-field spacing in the panels, pixels: the task view is narrow."""
ERROR_STYLE = "color: #c00000;"
"""Style sheet of a label showing an error."""
AXES = ("x", "y", "z")
VECTOR_RANGE = 1.0e3
"""Largest component a vector field accepts; vectors are used as unit vectors."""
VECTOR_DECIMALS = 4
OFFSET_RANGE = 1.0e5
"""Largest |offset| (mm) an offset field accepts."""


def panel_form(name: str, title: str, icon: str) -> tuple[QtGui.QWidget, QtGui.QVBoxLayout]:
    """A task panel's form named ``name``, with its window title and icon (a file path),
    and the form's vertical layout without margins."""
    form = QtGui.QWidget()
    form.setObjectName(name)
    form.setWindowTitle(title)
    form.setWindowIcon(QtGui.QIcon(icon))
    layout = QtGui.QVBoxLayout(form)
    layout.setContentsMargins(0, 0, 0, 0)
    return form, layout


def compact_form(box: QtGui.QGroupBox) -> QtGui.QFormLayout:
    """A form layout for ``box`` with small margins (:data:`COMPACT_MARGIN`), so the fields get the width."""
    layout = QtGui.QFormLayout(box)
    layout.setContentsMargins(COMPACT_MARGIN, 2 * COMPACT_MARGIN, COMPACT_MARGIN, COMPACT_MARGIN)
    layout.setHorizontalSpacing(COMPACT_MARGIN)
    return layout


def push_button(name: str, text: str, tooltip: str, slot) -> QtGui.QPushButton:
    """A push button named ``name`` showing ``text`` that calls ``slot`` when clicked."""
    button = QtGui.QPushButton(text)
    button.setObjectName(name)
    button.setToolTip(tooltip)
    button.clicked.connect(slot)
    return button


def selectable(label: QtGui.QLabel) -> QtGui.QLabel:
    """``label``, its text made selectable with the mouse (to copy a figure or a message)."""
    label.setTextInteractionFlags(label.textInteractionFlags() | QtCore.Qt.TextSelectableByMouse)
    return label


def status_label(name: str) -> QtGui.QLabel:
    """An empty word-wrapped, selectable label named ``name`` for a panel's status line."""
    label = QtGui.QLabel()
    label.setObjectName(name)
    label.setWordWrap(True)
    return selectable(label)


def show_status(label: QtGui.QLabel, text: str, error: bool = False) -> None:
    """Show ``text`` in a :func:`status_label`, in :data:`ERROR_STYLE` if ``error``."""
    label.setText(text)
    label.setStyleSheet(ERROR_STYLE if error else "")


def progress_bar(total: int) -> QtGui.QProgressBar:
    """A progress bar "Progress" of a panel that runs the kernel itself, from 0 to ``total``, at 0."""
    bar = QtGui.QProgressBar()
    bar.setObjectName("Progress")
    bar.setRange(0, total)
    bar.setValue(0)
    return bar


def kernel_error_label() -> QtGui.QLabel:
    """An empty word-wrapped label "KernelError" in :data:`ERROR_STYLE`, for the message of a failed recompute."""
    label = QtGui.QLabel()
    label.setObjectName("KernelError")
    label.setWordWrap(True)
    label.setStyleSheet(ERROR_STYLE)
    return label


def results_box(rows, labels: dict, word_wrap: bool = True) -> QtGui.QGroupBox:
    """The group box "Result": one row per ``(name, label text)`` of ``rows``, each an empty
    selectable label named ``name`` (word-wrapped if ``word_wrap``), put into ``labels[name]``."""
    box = QtGui.QGroupBox("Result")
    layout = compact_form(box)
    for name, text in rows:
        value_label = QtGui.QLabel()
        value_label.setObjectName(name)
        if word_wrap:
            value_label.setWordWrap(True)
        labels[name] = selectable(value_label)
        layout.addRow(text, value_label)
    return box


def clear_results(labels: dict) -> None:
    """Show a dash in every label of a :func:`results_box` (no result yet)."""
    for label in labels.values():
        label.setText("\u2013")


def entry_list(name: str, height: int, tooltip: str) -> QtGui.QListWidget:
    """A list named ``name`` of at most ``height`` pixels for a panel's entries (pins, supports),
    several of which can be selected, for :func:`remove_selected`."""
    entries = QtGui.QListWidget()
    entries.setObjectName(name)
    entries.setSelectionMode(QtGui.QAbstractItemView.ExtendedSelection)
    entries.setMaximumHeight(height)
    entries.setToolTip(tooltip)
    return entries


def remove_selected(widget: QtGui.QListWidget, entries: list) -> None:
    """Take the items selected in an :func:`entry_list` ``widget`` out of it, and the entries of their rows out of ``entries``."""
    rows = sorted((widget.row(item) for item in widget.selectedItems()), reverse=True)
    for row in rows:
        widget.takeItem(row)
        del entries[row]


def quantity_box(name: str, unit: str, low: float, high: float, step: float, value: float, tooltip: str,
                 keyboard_tracking: bool = False):
    """A ``Gui::QuantitySpinBox`` named ``name`` in ``unit`` ("mm", "deg"), from ``low`` to
    ``high`` by ``step``, at ``value``; read it with ``property("rawValue")``. Without
    ``keyboard_tracking`` it emits ``valueChanged`` only once an edit is finished."""
    widget = FreeCADGui.UiLoader().createWidget("Gui::QuantitySpinBox")
    widget.setObjectName(name)
    widget.setProperty("unit", unit)
    widget.setProperty("minimum", low)
    widget.setProperty("maximum", high)
    widget.setProperty("singleStep", step)
    widget.setProperty("rawValue", value)
    if not keyboard_tracking:
        widget.setKeyboardTracking(False)
    widget.setToolTip(tooltip)
    return widget


def vector_row(name: str, value, tooltip: str, on_changed=None, limit: float = VECTOR_RANGE,
               step: float = 0.1) -> tuple[QtGui.QWidget, list[QtGui.QDoubleSpinBox]]:
    """Three spin boxes (x, y, z) in a row, named ``<name>_x`` ..., at the components of
    ``value``, from ``-limit`` to ``limit`` by ``step``, each with the tooltip "<axis> of
    ``tooltip``"; ``on_changed()`` is called when one changes (if given). Returns the row
    and the boxes."""
    row = QtGui.QWidget()
    layout = QtGui.QHBoxLayout(row)
    layout.setContentsMargins(0, 0, 0, 0)
    layout.setSpacing(2)
    boxes = []
    for axis, component in zip(AXES, value):
        box = QtGui.QDoubleSpinBox()
        box.setObjectName(f"{name}_{axis}")
        box.setRange(-limit, limit)
        box.setDecimals(VECTOR_DECIMALS)
        box.setSingleStep(step)
        box.setValue(float(component))
        box.setKeyboardTracking(False)
        box.setToolTip(f"{axis} of {tooltip}")
        if on_changed is not None:
            box.valueChanged.connect(lambda _: on_changed())
        layout.addWidget(box)
        boxes.append(box)
    return row, boxes


def plane_box(normal, offset: float, on_toggled, on_changed) -> tuple[QtGui.QGroupBox, QtGui.QCheckBox, list]:
    """The group box "Cut plane n.x = o" of a panel that can search the plane: the ticked
    check box "OptimalPlane" (``on_toggled()`` when it toggles), the normal fields
    "PlaneNormal_x" ... at ``normal`` and the offset field "PlaneOffset" (mm) at ``offset``
    (``on_changed()`` when a field changes). Returns the box, the check box and the normal
    fields; read the offset with :func:`chosen_plane`."""
    box = QtGui.QGroupBox("Cut plane n.x = o")
    layout = compact_form(box)
    optimal = QtGui.QCheckBox("Optimal plane (search)")
    optimal.setObjectName("OptimalPlane")
    optimal.setChecked(True)
    optimal.setToolTip(
        "Search the cut plane and removal directions of least castability energy (seed 000 §6.3); "
        "unticked: the plane below with its optimal directions (§5.1)"
    )
    optimal.toggled.connect(lambda _: on_toggled())
    layout.addRow(optimal)
    row, normal_boxes = vector_row("PlaneNormal", normal, "the plane normal n", on_changed)
    layout.addRow("Normal n:", row)
    offset_box = quantity_box(
        "PlaneOffset", "mm", -OFFSET_RANGE, OFFSET_RANGE, 1.0, offset,
        "Offset o of the plane n.x = o along the unit normal (mm)",
    )
    offset_box.valueChanged.connect(lambda _: on_changed())
    layout.addRow("Offset o:", offset_box)
    return box, optimal, normal_boxes


def chosen_plane(optimal: QtGui.QCheckBox, normal_boxes, offset_box) -> tuple[float, float, float, float] | None:
    """``(nx, ny, nz, offset)`` of a :func:`plane_box`'s fields, or None while "OptimalPlane" is ticked."""
    if optimal.isChecked():
        return None
    return (*(box.value() for box in normal_boxes), float(offset_box.property("rawValue")))


class SceneNodes:
    """Coin nodes a panel shows in a document's active 3D view (a preview, markers), removed together."""

    def __init__(self, document):
        self.document = document
        self.nodes = []
        self.scene_graph = None

    def _graph(self):
        if self.scene_graph is None:
            view = FreeCADGui.getDocument(self.document.Name).ActiveView
            if view is not None and hasattr(view, "getSceneGraph"):
                self.scene_graph = view.getSceneGraph()
        return self.scene_graph

    def add(self, node) -> None:
        """Add ``node`` to the scene graph (nothing if the document has no 3D view)."""
        graph = self._graph()
        if graph is not None:
            graph.addChild(node)
            self.nodes.append(node)

    def remove(self) -> None:
        """Take the nodes out of the scene graph (nothing if there are none)."""
        if self.scene_graph is not None:
            for node in self.nodes:
                self.scene_graph.removeChild(node)
        self.nodes = []
        self.scene_graph = None


def face_set(vertices, faces) -> tuple:
    """The coordinates and indexed face set nodes of the triangles ``(V, F)`` (numpy arrays)."""
    from pivy import coin

    coordinates = coin.SoCoordinate3()
    coordinates.point.setValues(0, len(vertices), vertices.tolist())
    faces_node = coin.SoIndexedFaceSet()
    indices = [index for face in faces.tolist() for index in (*face, -1)]
    faces_node.coordIndex.setValues(0, len(indices), indices)
    return coordinates, faces_node


def mesh_node(name: str, vertices, faces, offset, colour, transparency: float):
    """A separator named ``name`` drawing the closed, outward-facing triangles ``(V, F)``
    moved by ``offset`` (3,) mm, in ``colour`` (red, green, blue in 0..1) and ``transparency``."""
    from pivy import coin

    separator = coin.SoSeparator()
    separator.setName(name)
    transform = coin.SoTransform()
    transform.translation.setValue(*(float(value) for value in offset))
    material = coin.SoMaterial()
    material.diffuseColor.setValue(*colour)
    material.transparency.setValue(transparency)
    hints = coin.SoShapeHints()
    hints.vertexOrdering = coin.SoShapeHints.COUNTERCLOCKWISE
    hints.shapeType = coin.SoShapeHints.SOLID
    for node in (transform, material, hints, *face_set(vertices, faces)):
        separator.addChild(node)
    return separator
