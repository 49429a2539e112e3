"""GUI smoke steps of the joints: create, edit, cancel, kernel errors in the panel, attaching
joints to parts, splitting bodies and exporting for print."""

from __future__ import annotations

import os

import FreeCAD
import FreeCADGui
from gui_smoke_support import (
    CREATE_COMMANDS,
    INTERFACE_EDGE,
    OUTPUT_DIR,
    click_task_button,
    command_active,
    input_values,
    object_names,
    process_events,
    require,
    select,
    task_form,
    type_value,
)
from PySide import QtGui

BOX_SIZE = (30.0, 40.0, 10.0)
"""Length, width, height of each test part, mm; part B sits at +x of part A, touching."""
LENGTH_TOLERANCE = 1e-9
"""Tolerance of point and direction comparisons, mm (unit vectors: dimensionless)."""


class JointSteps:
    """Steps of the :class:`gui_smoke.Smoke` run, sharing its document (``self.document``)."""

    def create_and_accept(self, joint_name: str, field: str, text: str):
        before = object_names(self.document)
        FreeCADGui.runCommand(CREATE_COMMANDS[joint_name])
        process_events()
        form = task_form()
        require(form is not None, "the task panel did not open")
        require(self.document.HasPendingTransaction, "no transaction while the panel is open")
        require(not command_active(CREATE_COMMANDS[joint_name]), "create command active while its panel is open")
        (name,) = set(object_names(self.document)) - set(before)
        obj = self.document.getObject(name)
        require(form.windowTitle() == f"New {obj.Label}", f"panel title {form.windowTitle()!r}")
        volume = obj.Shape.Volume
        type_value(form, field, text)
        require(abs(obj.Shape.Volume - volume) > 1e-6, f"{field} = {text}: no live preview")
        form.grab().save(str(OUTPUT_DIR / f"panel_{joint_name}.png"))
        derived = form.findChild(QtGui.QLabel, obj.Proxy.spec.derived[0][0]).text()
        require(derived == _shown(getattr(obj, obj.Proxy.spec.derived[0][0])), f"derived label {derived!r} is stale")
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(task_form() is None and not FreeCADGui.Control.activeDialog(), "the panel did not close on OK")
        require(not self.document.HasPendingTransaction, "OK left the transaction open")
        require(self.document.UndoNames[0].startswith("Create"), f"undo stack {self.document.UndoNames}")
        require(obj.State == ["Up-to-date"] or obj.State == [], f"{obj.Label}: {obj.State}")
        colours = {tuple(round(component, 3) for component in colour[:3]) for colour in obj.ViewObject.DiffuseColor}
        require(len(obj.ViewObject.DiffuseColor) == len(obj.Shape.Faces) and len(colours) == 2, "bodies not coloured A/B")
        require(os.path.isfile(obj.ViewObject.Proxy.getIcon()), "no tree icon")
        self.joints[joint_name] = obj
        return [f"{obj.Label}: {field} = {getattr(obj, field).UserString}, volume {obj.Shape.Volume:.1f} mm^3"]

    def create_and_cancel(self):
        before, undo_before = object_names(self.document), self.document.UndoNames
        FreeCADGui.runCommand(CREATE_COMMANDS["slider"])
        process_events()
        form = task_form()
        require(form is not None and len(self.document.Objects) == len(before) + 1, "no new slider with a panel")
        type_value(form, "Width", "14 mm")
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        require(task_form() is None, "the panel did not close on Cancel")
        require(object_names(self.document) == before, f"Cancel left {set(object_names(self.document)) - set(before)}")
        require(not self.document.HasPendingTransaction, "Cancel left the transaction open")
        require(self.document.UndoNames == undo_before, f"Cancel changed the undo stack: {self.document.UndoNames}")
        return ["Cancel removed the new slider; document objects and undo stack as before"]

    def edit_and_cancel(self):
        hinge = self.joints["hinge"]
        before, undo_before = input_values(hinge), self.document.UndoNames
        hinge.ViewObject.Proxy.doubleClicked(hinge.ViewObject)
        process_events()
        form = task_form()
        require(form is not None and form.windowTitle() == f"Edit {hinge.Label}", "double-click did not open the panel")
        minimum = form.findChild(QtGui.QAbstractSpinBox, "MinAngle")
        require(not minimum.isEnabled(), "angle fields enabled while LimitRotation is off")
        form.findChild(QtGui.QCheckBox, "LimitRotation").setChecked(True)
        process_events()
        require(minimum.isEnabled() and hinge.LimitRotation, "the switch did not enable the angles")
        type_value(form, "MinAngle", "-45 °")
        type_value(form, "Radius", "7 mm")
        require(hinge.Radius.Value == 7 and hinge.MinAngle.Value == -45, "the panel did not write the properties")
        require(self.document.HasPendingTransaction, "the edits run outside a transaction")
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        after = input_values(hinge)
        changed = {name: (before[name], after[name]) for name in before if before[name] != after[name]}
        require(not changed, f"Cancel did not restore {changed}")
        require("ReadOnly" in hinge.getEditorMode("MinAngle"), "MinAngle editable again after Cancel")
        require(self.document.UndoNames == undo_before, f"Cancel changed the undo stack: {self.document.UndoNames}")
        return ["Cancel restored radius, switch, angles and shape exactly; undo stack as before"]

    def edit_and_accept(self):
        ball = self.joints["ball_socket"]
        menu = QtGui.QMenu()
        ball.ViewObject.Proxy.setupContextMenu(ball.ViewObject, menu)
        (edit,) = [action for action in menu.actions() if action.text() == f"Edit {ball.Label}"]
        edit.trigger()
        process_events()
        form = task_form()
        require(form is not None, "the context menu entry did not open the panel")
        type_value(form, "Radius", "7 mm")
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(ball.Radius.Value == 7, "OK did not keep the edit")
        require(self.document.UndoNames[0] == f"Edit {ball.Label}", f"undo stack {self.document.UndoNames}")
        self.document.undo()
        require(ball.Radius.Value != 7, "undo did not revert the edit")
        self.document.redo()
        require(ball.Radius.Value == 7, "redo did not reapply the edit")
        return [f"undo entry {self.document.UndoNames[0]!r}"]

    def error_in_panel(self):
        hinge = self.joints["hinge"]
        before = input_values(hinge)
        hinge.ViewObject.Proxy.doubleClicked(hinge.ViewObject)
        process_events()
        form = task_form()
        type_value(form, "Radius", "0.5 mm")
        error = form.findChild(QtGui.QLabel, "KernelError")
        message = error.text()
        form.grab().save(str(OUTPUT_DIR / "panel_error.png"))
        require(error.isVisible() and "radius" in message, f"no kernel message in the panel: {message!r}")
        require(hinge.Shape.Volume == before["Volume"], "the failed joint lost its last good shape")
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(task_form() is form, "OK closed the panel while a value is in error")
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        require(input_values(hinge) == before and "Invalid" not in hinge.State, f"after Cancel: {hinge.State}")
        return [f"red label: {message}"]

    def spread_joints(self):
        for index, obj in enumerate(self.joints.values()):
            obj.Placement = FreeCAD.Placement(FreeCAD.Vector(-70, 70 * index, 0), FreeCAD.Rotation())
        self.document.recompute()
        return [f"{obj.Label} at {obj.Placement.Base}" for obj in self.joints.values()]

    def add_parts(self, name: str, y: float):
        length, width, height = BOX_SIZE
        parts = []
        for suffix, x in (("A", 0.0), ("B", length)):
            box = self.document.addObject("Part::Box", f"{name}{suffix}")
            box.Length, box.Width, box.Height = length, width, height
            box.Placement.Base = FreeCAD.Vector(x, y, 0)
            parts.append(box)
        self.document.recompute()
        return parts

    def attach(self, command_name: str, element: str, y: float):
        part_a, part_b = self.add_parts(command_name.replace("FabKernel_", ""), y)
        select(self.document, (part_a, ""), (part_b, ""))
        require(not command_active(command_name), "active without a picked element")
        select(self.document, (part_a, element))
        require(not command_active(command_name), "active with one part")
        select(self.document, (part_a, element), (part_b, "Face6"))
        require(command_active(command_name), "inactive with two parts and the element")
        before = set(object_names(self.document))
        FreeCADGui.runCommand(command_name)
        process_events()
        added = [self.document.getObject(name) for name in set(object_names(self.document)) - before]
        joined = [obj for obj in added if hasattr(obj, "Side")]
        require(len(added) == 3 and len(joined) == 2, f"added {[obj.Name for obj in added]}")
        for obj in joined:
            require("Invalid" not in obj.State and len(obj.Shape.Solids) == 1, f"{obj.Label}: {obj.State}")
        require(not (part_a.Visibility or part_b.Visibility), "the original parts are still shown")
        require(not self.document.HasPendingTransaction, "the transaction is still open")
        require(self.document.UndoNames[0].startswith("Attach"), f"undo stack {self.document.UndoNames}")
        return [f"{obj.Label}: volume {obj.Shape.Volume:.1f} mm^3" for obj in sorted(joined, key=lambda obj: obj.Side)]

    def attach_failure(self):
        part_a, part_b = self.add_parts("Apart", 260.0)
        part_b.Placement.Base = FreeCAD.Vector(300, 260, 0)
        self.document.recompute()
        select(self.document, (part_a, INTERFACE_EDGE), (part_b, ""))
        before = object_names(self.document)
        FreeCADGui.runCommand("FabKernel_AttachHinge")
        process_events()
        require(object_names(self.document) == before, "a failed attach left objects behind")
        require(part_a.Visibility and part_b.Visibility, "a failed attach hid the parts")
        for obj in (part_a, part_b):
            self.document.removeObject(obj.Name)
        return ["failed attach rolled back, error in the report view only"]

    def circle_axis(self):
        import Part

        from fabkernel_freecad import commands_gui

        circle = Part.makeCircle(5, FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(0, 0, 1))
        circle.Placement = FreeCAD.Placement(FreeCAD.Vector(10, 20, 30), FreeCAD.Rotation(FreeCAD.Vector(1, 0, 0), 90))
        origin, axis = commands_gui.edge_axis(circle)
        require((origin - FreeCAD.Vector(10, 20, 30)).Length < LENGTH_TOLERANCE, f"circle centre {origin}")
        require((axis - FreeCAD.Vector(0, -1, 0)).Length < LENGTH_TOLERANCE, f"circle axis {axis}")
        line = Part.makeLine(FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(0, 0, 8))
        origin, axis = commands_gui.edge_axis(line)
        require((origin - FreeCAD.Vector(0, 0, 4)).Length < LENGTH_TOLERANCE and axis.z > 0.999, f"line {origin} {axis}")
        return ["circle: centre and axis; line: midpoint and tangent"]

    def split_bodies(self):
        hinge = self.joints["hinge"]
        select(self.document, (self.document.getObject("AttachHingeA"), ""))
        require(not command_active("FabKernel_SplitBodies"), "split active on a plain box")
        select(self.document, (hinge, ""))
        require(command_active("FabKernel_SplitBodies"), "split inactive on a joint")
        FreeCADGui.runCommand("FabKernel_SplitBodies")
        copy_names = [f"{hinge.Name}_{body}" for body in ("A", "B")]
        copies = [self.document.getObject(name) for name in copy_names]
        require(all(copy is not None and len(copy.Shape.Solids) == 1 for copy in copies), "no two solid copies")
        for copy, solid in zip(copies, hinge.Shape.Solids):
            require(abs(copy.Shape.Volume - solid.Volume) < 1e-6 * solid.Volume, f"{copy.Label}: volume differs")
        require(not hinge.Visibility, "the split joint is still shown")
        messages = [f"{copy.Label}: volume {copy.Shape.Volume:.1f} mm^3" for copy in copies]
        self.document.undo()
        require(all(self.document.getObject(name) is None for name in copy_names), "undo did not remove the copies")
        self.document.redo()
        require(all(self.document.getObject(name) is not None for name in copy_names), "redo did not restore the copies")
        return messages

    def export_for_print(self):
        path = OUTPUT_DIR / "print.stl"
        path.unlink(missing_ok=True)
        objects = (self.joints["ball_socket"], self.joints["slider"])
        select(self.document, *((obj, "") for obj in objects))
        require(command_active("FabKernel_ExportForPrint"), "export inactive on two joints")
        asked = []
        original = QtGui.QFileDialog.getSaveFileName

        def answer(*arguments, **keywords):
            asked.append(arguments[2])  # (parent, caption, default path, filter)
            return str(path), "STL mesh (*.stl)"

        QtGui.QFileDialog.getSaveFileName = staticmethod(answer)
        try:
            FreeCADGui.runCommand("FabKernel_ExportForPrint")
        finally:
            QtGui.QFileDialog.getSaveFileName = original
        require(asked, "the command did not ask for a file name")
        require(path.is_file(), f"{path} not written")
        triangles = int.from_bytes(path.read_bytes()[80:84], "little")
        require(triangles > 0 and path.stat().st_size == 84 + 50 * triangles, "not a binary STL")
        return [f"asked with default {asked[0]}", f"{path}: {triangles} triangles"]


def _shown(value) -> str:
    return value.UserString if hasattr(value, "UserString") else str(value)
