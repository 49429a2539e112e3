"""Commands on a selection: attach a joint to two parts, split a joint, export for print.

Gui side of :mod:`fabkernel_freecad.joined_parts` (thesis
003_f7a2dd4ed5d9d5f1 §2.7, static carve), :mod:`fabkernel_freecad.split_bodies`
and :mod:`fabkernel_freecad.print_export`. Each command is greyed out until
its selection is there, changes the document inside one transaction, and on
a kernel error aborts it and reports the message in the report view (and in
a message box, unless ``FABKERNEL_NO_DIALOGS=1``, as in the GUI smoke test).

No geometry here beyond reading the picked edge or vertex.
"""

from __future__ import annotations

import os

import FreeCAD
import FreeCADGui
import Part
from PySide import QtGui

from fabkernel_freecad import joined_parts, joint_features, print_export, split_bodies
from fabkernel_freecad.command_registry_gui import add_command
from fabkernel_freecad.common_gui import icon_path, report_error, wait_cursor
from fabkernel_freecad.joint_gui import JOINT_NOUNS


def has_solid(obj) -> bool:
    """True if ``obj`` has a shape holding at least one solid."""
    shape = getattr(obj, "Shape", None)
    return isinstance(shape, Part.Shape) and len(shape.Solids) > 0


def picked_parts(element_type: str):
    """Part A, part B and the picked element of the selection, or None.

    The selection must be exactly two objects with solids, in that order, and
    exactly one subelement of ``element_type`` ("Edge" or "Vertex") picked on
    either of them; other picked subelements (the faces clicked to select a
    part) are ignored.
    """
    selection = FreeCADGui.Selection.getSelectionEx()
    parts = [item.Object for item in selection]
    elements = [element for item in selection for element in item.SubObjects if element.ShapeType == element_type]
    if len(parts) != 2 or not all(map(has_solid, parts)) or len(elements) != 1:
        return None
    return parts[0], parts[1], elements[0]


def edge_axis(edge) -> tuple[FreeCAD.Vector, FreeCAD.Vector]:
    """Origin (mm) and direction of the axis a picked edge stands for.

    A circle or arc gives its centre and axis; any other edge its midpoint
    (by parameter) and the tangent there.
    """
    if isinstance(edge.Curve, Part.Circle):
        return edge.Curve.Center, edge.Curve.Axis
    middle = (edge.FirstParameter + edge.LastParameter) / 2
    return edge.valueAt(middle), edge.tangentAt(middle)


def carry_over_look(joined, part) -> None:
    """Give a joined part the colour and transparency of the part it replaces."""
    joined.ViewObject.ShapeColor = part.ViewObject.ShapeColor
    joined.ViewObject.Transparency = part.ViewObject.Transparency


ATTACH_COMMAND_NAMES = {
    "hinge": "FabKernel_AttachHinge",
    "ball_socket": "FabKernel_AttachBallSocket",
    "slider": "FabKernel_AttachSlider",
}


class AttachJointCommand:
    """Place a joint at the picked edge or vertex and join the two selected parts with it."""

    def __init__(self, joint_name: str, element_type: str, tooltip: str):
        self.joint_name = joint_name
        self.element_type = element_type
        self.tooltip = tooltip

    def GetResources(self):
        noun = JOINT_NOUNS[self.joint_name]
        return {
            "Pixmap": icon_path(ATTACH_COMMAND_NAMES[self.joint_name]),
            "MenuText": f"Attach {noun}",
            "ToolTip": self.tooltip,
            "CmdType": "AlterDoc:AlterSelection",
        }

    def IsActive(self):
        return picked_parts(self.element_type) is not None

    def _frame(self, element):
        if self.element_type == "Vertex":
            return element.Point, None
        return edge_axis(element)

    def Activated(self):
        part_a, part_b, element = picked_parts(self.element_type)
        origin, axis = self._frame(element)
        document = part_a.Document
        title = f"Attach {JOINT_NOUNS[self.joint_name]}"
        document.openTransaction(title)
        try:
            with wait_cursor():
                _, joined_a, joined_b = joined_parts.attach_joint(document, self.joint_name, part_a, part_b, origin, axis)
        except ValueError as error:  # the kernel's message; attach_joint removed what it made
            document.abortTransaction()
            document.recompute()
            report_error(title, error)
            return
        carry_over_look(joined_a, part_a)
        carry_over_look(joined_b, part_b)
        document.commitTransaction()
        FreeCADGui.Selection.clearSelection()


class SplitBodiesCommand:
    """Copy body A and body B of each selected joint into two plain solids."""

    def GetResources(self):
        return {
            "Pixmap": icon_path("FabKernel_SplitBodies"),
            "MenuText": "Split bodies",
            "ToolTip": "Select one or more joints: adds two plain solids per joint, <label>_A and "
            "<label>_B, where the joint places them, and hides the joint.",
            "CmdType": "AlterDoc",
        }

    def IsActive(self):
        selection = FreeCADGui.Selection.getSelection()
        return bool(selection) and all(map(joint_features.is_joint, selection))

    def Activated(self):
        joints = FreeCADGui.Selection.getSelection()
        document = joints[0].Document
        document.openTransaction("Split bodies")
        try:
            for joint in joints:
                split_bodies.split_bodies(document, joint)
        except ValueError as error:
            document.abortTransaction()
            report_error("Split bodies", error)
            return
        document.recompute()
        document.commitTransaction()


def default_stl_path(objects) -> str:
    """``<first label>.stl`` beside the document's file, or in the home folder if it has none."""
    document_file = objects[0].Document.FileName
    folder = os.path.dirname(document_file) if document_file else os.path.expanduser("~")
    return os.path.join(folder, f"{objects[0].Label}.stl")


class ExportForPrintCommand:
    """Write every solid of the selection (joints: both bodies) into one STL to print in place."""

    def GetResources(self):
        return {
            "Pixmap": icon_path("FabKernel_ExportForPrint"),
            "MenuText": "Export for print...",
            "ToolTip": "Select joints or other solids: writes them all, in place, into one binary "
            "STL in mm (watertight mesh, each body a separate shell) to print in one go.",
        }

    def IsActive(self):
        selection = FreeCADGui.Selection.getSelection()
        return any(joint_features.is_joint(obj) or has_solid(obj) for obj in selection)

    def Activated(self):
        objects = FreeCADGui.Selection.getSelection()
        path, _ = QtGui.QFileDialog.getSaveFileName(
            FreeCADGui.getMainWindow(), "Export for print", default_stl_path(objects), "STL mesh (*.stl)"
        )
        if not path:
            return
        if not os.path.splitext(path)[1]:
            path += ".stl"
        try:
            with wait_cursor():
                written = print_export.export_for_print(objects, path)
        except (ValueError, OSError) as error:
            report_error("Export for print", error)
            return
        FreeCAD.Console.PrintMessage(f"Export for print: wrote {written}\n")


CARVE_NOTE = (
    "Fuses body A into the first selected part and body B into the second, and carves each part "
    "clear of the other body by the clearance c (mm, from the preferences: 0.2-0.4 mm). "
    "The originals are hidden, not deleted; editing the joint updates the joined parts."
)
SELECTION_COMMANDS = {
    "FabKernel_AttachHinge": AttachJointCommand(
        "hinge",
        "Edge",
        "Select two solid parts and one edge on either (the hinge axis: a straight edge's midpoint and "
        f"direction, or a circle's centre and axis); adds a hinge there. {CARVE_NOTE}",
    ),
    "FabKernel_AttachBallSocket": AttachJointCommand(
        "ball_socket",
        "Vertex",
        "Select two solid parts and one vertex on either (the ball centre); adds a ball and socket "
        f"there whose pin points towards the second part. {CARVE_NOTE}",
    ),
    "FabKernel_AttachSlider": AttachJointCommand(
        "slider",
        "Edge",
        "Select two solid parts and one edge on either (the direction of travel: a straight edge's "
        f"midpoint and direction, or a circle's centre and axis); adds a slider there. {CARVE_NOTE}",
    ),
    "FabKernel_SplitBodies": SplitBodiesCommand(),
    "FabKernel_ExportForPrint": ExportForPrintCommand(),
}


def register_commands() -> None:
    """Register the attach, split and export commands with FreeCAD."""
    for command_name, command in SELECTION_COMMANDS.items():
        add_command(command_name, command)
