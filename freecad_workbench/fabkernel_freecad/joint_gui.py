"""Joints in the GUI: view provider, task panel and the three create commands.

Gui side of :mod:`fabkernel_freecad.joint_features` (thesis
003_f7a2dd4ed5d9d5f1 ch. 2, Tables 2.2-2.4). The view provider gives each
joint its icon, colours body A and body B apart and opens the task panel on
double-click or "Edit <label>". The task panel has one field per input
property, previews every change by recomputing the joint, shows the derived
values of the table read-only and the kernel's message in red when a value
breaks a rule. OK commits the transaction the panel runs in; Cancel aborts it,
so a new joint disappears and an edited one gets its old values back.

No geometry here: shapes come from the App side.
"""

from __future__ import annotations

import re

import FreeCAD
import FreeCADGui
from PySide import QtGui

from fabkernel_freecad import joint_features
from fabkernel_freecad.command_registry_gui import add_command
from fabkernel_freecad.common_gui import icon_path
from fabkernel_freecad.editing_gui import EditableViewProvider, TransactionTaskPanel
from fabkernel_freecad.panel_widgets_gui import compact_form, panel_form, quantity_box, selectable

JOINT_COMMANDS = {"hinge": "FabKernel_Hinge", "ball_socket": "FabKernel_BallSocket", "slider": "FabKernel_Slider"}
JOINT_NOUNS = {"hinge": "hinge", "ball_socket": "ball and socket", "slider": "slider"}

BODY_COLOURS = ((0.93, 0.55, 0.18), (0.22, 0.52, 0.86))
"""Diffuse colour (red, green, blue in 0..1) of body A (orange) and body B (blue)."""

QUANTITY_UNITS = {"App::PropertyLength": "mm", "App::PropertyAngle": "deg"}
QUANTITY_RANGES = {"mm": (0.0, 1.0e5), "deg": (-360.0, 360.0)}
"""Widget range (minimum, maximum) per unit, mm or degrees; the kernel checks the rest."""
SINGLE_STEPS = {"mm": 1.0, "deg": 5.0, "Clearance": 0.05}
"""Spin-box step per unit, and for the clearance (printers need 0.2-0.4 mm), mm or degrees."""


def words(property_name: str) -> str:
    """A property name as a label: ``"LeafThickness"`` -> ``"Leaf thickness"``."""
    return re.sub(r"(?<=[a-z])(?=[A-Z])", " ", property_name).capitalize()


def body_face_colours(shape) -> list[tuple[float, float, float]] | None:
    """Per-face colours of a joint's compound: faces of solid 0 (body A), then solid 1 (body B).

    None when the shape is not two solids whose faces make up all of its faces.
    """
    if len(shape.Solids) != len(BODY_COLOURS):
        return None
    colours = [colour for solid, colour in zip(shape.Solids, BODY_COLOURS) for _ in solid.Faces]
    return colours if len(colours) == len(shape.Faces) else None


def start_editing(obj, is_new: bool = False) -> None:
    """Open the task panel of joint ``obj``; it runs in a transaction (see :class:`JointTaskPanel`).

    Only a warning if another task dialog is open: FreeCAD shows one at a time.
    """
    if FreeCADGui.Control.activeDialog():
        FreeCAD.Console.PrintWarning(f"Edit {obj.Label}: close the open task dialog first\n")
        return
    obj.ViewObject.Proxy.next_edit_is_new = is_new
    FreeCADGui.getDocument(obj.Document.Name).setEdit(obj.Name, 0)


class ViewProviderJoint(EditableViewProvider):
    """View provider proxy of FabHinge, FabBallSocket and FabSlider."""

    edit_object = staticmethod(start_editing)

    def __init__(self, view_object):
        self.next_edit_is_new = False
        view_object.Proxy = self

    def attach(self, view_object):
        self.Object = view_object.Object

    def updateData(self, obj, property_name):
        if property_name != "Shape":
            return
        colours = body_face_colours(obj.Shape)
        if colours is not None and list(obj.ViewObject.DiffuseColor) != colours:
            obj.ViewObject.DiffuseColor = colours

    def getIcon(self):
        obj = getattr(self, "Object", None)
        if obj is None or not joint_features.is_joint(obj):
            return icon_path("FabKernel")
        return icon_path(JOINT_COMMANDS[obj.Proxy.spec.joint_name])


    def setEdit(self, view_object, mode=0):
        if mode != 0:
            return None
        is_new, self.next_edit_is_new = getattr(self, "next_edit_is_new", False), False
        FreeCADGui.Control.showDialog(JointTaskPanel(view_object.Object, is_new))
        return True



def attach_view_provider(view_object) -> ViewProviderJoint:
    """Give a joint's view object the :class:`ViewProviderJoint` proxy (called by ``make_joint``)."""
    return ViewProviderJoint(view_object)


def _quantity(obj, property_name: str) -> float:
    """Value of a length (mm) or angle (degrees) property as a float."""
    value = getattr(obj, property_name)
    return float(getattr(value, "Value", value))


def _display(value) -> str:
    """A property value as shown to the user: quantities with their unit."""
    return value.UserString if hasattr(value, "UserString") else str(value)


class JointTaskPanel(TransactionTaskPanel):
    """Task panel of a joint: its inputs, a live preview, the derived values, the kernel's error.

    Parameters
    ----------
    obj : FabHinge, FabBallSocket or FabSlider
    is_new : bool
        The joint was just created (the title says "New"); Cancel then removes it.

    The panel runs in the document's pending transaction (a create command
    opens "Create <joint>") and opens "Edit <label>" if there is none, as
    when editing from the tree; OK commits it, Cancel aborts it
    (:class:`~fabkernel_freecad.editing_gui.TransactionTaskPanel`).
    """

    def __init__(self, obj, is_new: bool):
        super().__init__(obj)
        self.spec = obj.Proxy.spec
        self.input_widgets = {}
        self.switch_box = None
        self.derived_labels = {}
        self.form, layout = panel_form(
            "JointTaskPanel", f"{'New' if is_new else 'Edit'} {obj.Label}", icon_path(JOINT_COMMANDS[self.spec.joint_name])
        )
        layout.addWidget(self._inputs_box())
        layout.addWidget(self._derived_box())
        layout.addWidget(self.error_label)
        self._enable_switched_inputs()
        self._show_state()

    def _switched_properties(self) -> list[str]:
        if self.spec.limit_switch is None:
            return []
        fields = self.spec.limit_switch[1]
        return [property_name for property_name, field_name in self.spec.inputs if field_name in fields]

    def _inputs_box(self) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox(f"{JOINT_NOUNS[self.spec.joint_name].capitalize()} parameters")
        form_layout = compact_form(box)
        switched = self._switched_properties()
        for property_name, _ in self.spec.inputs:
            if switched and property_name == switched[0]:
                form_layout.addRow(self._switch_box())
            widget = self._quantity_widget(property_name)
            self.input_widgets[property_name] = widget
            form_layout.addRow(f"{words(property_name)}:", widget)
        return box

    def _switch_box(self) -> QtGui.QCheckBox:
        switch = self.spec.limit_switch[0]
        self.switch_box = QtGui.QCheckBox(words(switch))
        self.switch_box.setObjectName(switch)
        self.switch_box.setChecked(bool(getattr(self.obj, switch)))
        self.switch_box.setToolTip(self.obj.getDocumentationOfProperty(switch))
        self.switch_box.toggled.connect(self._on_switch_toggled)
        return self.switch_box

    def _quantity_widget(self, property_name: str):
        unit = QUANTITY_UNITS[self.obj.getTypeIdOfProperty(property_name)]
        widget = quantity_box(
            property_name,
            unit,
            *QUANTITY_RANGES[unit],
            SINGLE_STEPS.get(property_name, SINGLE_STEPS[unit]),
            _quantity(self.obj, property_name),
            self.obj.getDocumentationOfProperty(property_name),
        )
        FreeCADGui.ExpressionBinding(widget).bind(self.obj, property_name)
        widget.valueChanged.connect(lambda _, name=property_name: self._on_value_changed(name))
        return widget

    def _derived_box(self) -> QtGui.QGroupBox:
        box = QtGui.QGroupBox("Derived (read-only)")
        form_layout = compact_form(box)
        for property_name in [name for name, _, _ in self.spec.derived] + ["RangeStart", "RangeEnd"]:
            label = selectable(QtGui.QLabel())
            label.setObjectName(property_name)
            label.setToolTip(self.obj.getDocumentationOfProperty(property_name))
            self.derived_labels[property_name] = label
            form_layout.addRow(f"{words(property_name)}:", label)
        return box

    def _enable_switched_inputs(self) -> None:
        enabled = self.switch_box is None or self.switch_box.isChecked()
        for property_name in self._switched_properties():
            self.input_widgets[property_name].setEnabled(enabled)

    def _on_value_changed(self, property_name: str) -> None:
        value = self.input_widgets[property_name].property("rawValue")
        if _quantity(self.obj, property_name) != value:
            setattr(self.obj, property_name, value)
            self._recompute()

    def _on_switch_toggled(self, checked: bool) -> None:
        setattr(self.obj, self.spec.limit_switch[0], checked)
        self._enable_switched_inputs()
        self._recompute()

    def _recompute(self) -> None:
        self.obj.recompute()
        self._show_state()

    def _show_state(self) -> None:
        self._show_error()
        for property_name, label in self.derived_labels.items():
            label.setText(_display(getattr(self.obj, property_name)))


class CreateJointCommand:
    """Add a joint at the origin of the active document and open its task panel."""

    def __init__(self, joint_name: str, tooltip: str):
        self.joint_name = joint_name
        self.tooltip = tooltip

    def GetResources(self):
        return {
            "Pixmap": icon_path(JOINT_COMMANDS[self.joint_name]),
            "MenuText": JOINT_NOUNS[self.joint_name].capitalize(),
            "ToolTip": self.tooltip,
            "CmdType": "AlterDoc:Alter3DView:AlterSelection",
        }

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None and not FreeCADGui.Control.activeDialog()

    def Activated(self):
        document = FreeCAD.ActiveDocument
        document.openTransaction(f"Create {JOINT_NOUNS[self.joint_name]}")
        try:
            obj = joint_features.make_joint(document, self.joint_name)
        except Exception:
            document.abortTransaction()
            raise
        document.recompute()
        start_editing(obj, is_new=True)


CREATE_COMMANDS = {
    "FabKernel_Hinge": CreateJointCommand(
        "hinge",
        "Add a print-in-place barrel hinge (thesis Table 2.2): knuckles alternating between body A "
        "(with the pin) and body B on the z axis, one leaf each, the clearance c (mm) between them. "
        "Lengths in mm, angles in degrees; opens its task panel.",
    ),
    "FabKernel_BallSocket": CreateJointCommand(
        "ball_socket",
        "Add a print-in-place ball and socket (thesis Table 2.3): a socket shell on a base (body A) "
        "around a ball on a pin (body B) that tilts in a cone, the clearance c (mm) between them. "
        "Lengths in mm, angles in degrees; opens its task panel.",
    ),
    "FabKernel_Slider": CreateJointCommand(
        "slider",
        "Add a print-in-place slider (thesis Table 2.4): a closed rail (body A) holding a T-slider "
        "with a top plate (body B) that travels along x, the clearance c (mm) between them. "
        "Lengths in mm; opens its task panel.",
    ),
}


def register_commands() -> None:
    """Register FabKernel_Hinge, FabKernel_BallSocket and FabKernel_Slider with FreeCAD."""
    for command_name, command in CREATE_COMMANDS.items():
        add_command(command_name, command)
