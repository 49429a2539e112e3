"""GUI smoke steps of the two-piece mold: preview, OK, undo and redo on the figurine; refused
planes and Cancel."""

from __future__ import annotations

import json

import FreeCAD
import FreeCADGui
from gui_smoke_support import OUTPUT_DIR, click_task_button, command_active, mold_form, object_names, process_events, require, scene_nodes, select, type_value
from PySide import QtGui

MOLD_COMMAND = "FabKernel_TwoPieceMold"
MOLD_FIGURINE_BASE = (-280.0, 0.0, 0.0)
"""mm: placement of the figurine the mold is made of, left of the castability objects."""
MOLD_WALL = "10 mm"
"""The wall typed into the mold panel before Preview."""


class MoldSteps:
    """Steps of the :class:`gui_smoke.Smoke` run, sharing its document (``self.document``)."""

    def mold_figurine(self):
        """The sample figurine as a mesh at :data:`MOLD_FIGURINE_BASE` (added once)."""
        import Mesh

        from kernel.samples.figurine import figurine

        existing = self.document.getObject("MoldFigurine")
        if existing is not None:
            return existing
        vertices, faces = figurine()
        source = self.document.addObject("Mesh::Feature", "MoldFigurine")
        source.Mesh = Mesh.Mesh(([FreeCAD.Vector(*row) for row in vertices.tolist()], [tuple(row) for row in faces.tolist()]))
        source.Placement.Base = FreeCAD.Vector(*MOLD_FIGURINE_BASE)
        self.document.recompute()
        return source

    def open_mold_panel(self, source):
        """Select ``source``, run the command; return the panel's form (nothing is added yet)."""
        select(self.document, (source, ""), (self.joints["hinge"], ""))
        require(not command_active(MOLD_COMMAND), "active with two objects selected")
        select(self.document, (source, ""))
        require(command_active(MOLD_COMMAND), f"{MOLD_COMMAND} inactive on {source.Label}")
        before, undo_before = object_names(self.document), self.document.UndoNames
        FreeCADGui.runCommand(MOLD_COMMAND)
        process_events()
        form = mold_form()
        require(form is not None, "the two-piece mold panel did not open")
        require(not command_active(MOLD_COMMAND), "the command is active while its panel is open")
        require(object_names(self.document) == before, "opening the panel changed the document")
        require(self.document.UndoNames == undo_before, "opening the panel changed the undo stack")
        require(not self.document.HasPendingTransaction, "a transaction is open while nothing has changed")
        return form

    def mold_preview_and_accept(self):
        from kernel.casting.mold.settings import MoldBox
        from kernel.core.parameters import field_info

        source = self.mold_figurine()
        form = self.open_mold_panel(source)
        missing = [name for name, _, _ in field_info(MoldBox) if form.findChild(QtGui.QAbstractSpinBox, name) is None]
        require(not missing, f"no field for {missing}")
        titles = sorted(box.title() for box in form.findChildren(QtGui.QGroupBox))
        require({"Block and cavities", "Spout and vents", "Wedge slits", "Registration keys"} <= set(titles), f"groups {titles}")
        require(form.findChild(QtGui.QCheckBox, "OptimalPlane").isChecked(), "the optimal plane is not the default")
        require(not form.findChild(QtGui.QDoubleSpinBox, "PlaneNormal_z").isEnabled(), "plane fields enabled with the optimal plane")
        type_value(form, "wall", MOLD_WALL)
        before, undo_before = object_names(self.document), self.document.UndoNames
        form.findChild(QtGui.QPushButton, "Preview").click()
        process_events()
        status = form.findChild(QtGui.QLabel, "MoldStatus").text()
        energy = form.findChild(QtGui.QLabel, "Energy").text()
        demolding = form.findChild(QtGui.QLabel, "Demolding").text()
        wall = form.findChild(QtGui.QLabel, "MinimumWall").text()
        features = form.findChild(QtGui.QLabel, "Features").text()
        require(features.startswith("1 cavity, 4 keys, 2 slits"), f"features label {features!r}")
        require(mold_preview_nodes() == 2, f"{mold_preview_nodes()} preview nodes shown; status {status!r}")
        require(energy.startswith("0 mm"), f"energy label {energy!r}")
        require(demolding.startswith("clear"), f"demolding label {demolding!r}")
        require(object_names(self.document) == before and not self.document.HasPendingTransaction, "Preview changed the document")
        form.grab().save(str(OUTPUT_DIR / "panel_mold.png"))
        view = FreeCADGui.ActiveDocument.ActiveView
        view.viewIsometric()
        FreeCADGui.SendMsgToActiveView("ViewFit")
        process_events()
        view.saveImage(str(OUTPUT_DIR / "mold_preview.png"), 800, 600, "White")
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(mold_form() is None and not FreeCADGui.Control.activeDialog(), "the panel did not close on OK")
        require(mold_preview_nodes() == 0, "OK left the preview in the view")
        require(not self.document.HasPendingTransaction, "OK left the transaction open")
        require(self.document.UndoNames[0] == "Make two-piece mold", f"undo stack {self.document.UndoNames}")
        added = [self.document.getObject(name) for name in sorted(set(object_names(self.document)) - set(before))]
        halves = [obj for obj in added if obj.TypeId == "Mesh::Feature" and hasattr(obj, "MoldReport")]
        groups = [obj for obj in added if obj.TypeId == "App::DocumentObjectGroup"]
        require(len(added) == 3 and len(halves) == 2 and len(groups) == 1, f"added {[obj.Name for obj in added]}")
        require(sorted(obj.Name for obj in groups[0].Group) == sorted(obj.Name for obj in halves), "halves not in the group")
        for obj in halves:
            require(obj.Mesh.isSolid(), f"{obj.Label}: not a closed mesh")
            require(obj.DemoldingClear and obj.Energy == 0.0, f"{obj.Label}: report {obj.Energy}, {obj.DemoldingClear}")
            require(json.loads(obj.MoldReport)["parameters"]["wall"] == 10.0, f"{obj.Label}: the typed wall is not in the report")
            require(obj.Label.startswith(f"{source.Label} mold half "), f"label {obj.Label!r}")
        messages = [
            f"preview: E = {energy}, minimum wall {wall}, {features}, demolding {demolding}",
            *(f"{obj.Label}: {obj.Mesh.CountFacets} facets, {obj.HalfVolume.UserString}, closed" for obj in halves),
        ]
        added_names = [obj.Name for obj in added]
        self.document.undo()
        require(all(self.document.getObject(name) is None for name in added_names), "undo did not remove the mold")
        self.document.redo()
        require(all(self.document.getObject(name) is not None for name in added_names), "redo did not restore the mold")
        require(self.document.UndoNames == ["Make two-piece mold", *undo_before], f"undo stack {self.document.UndoNames}")
        return messages

    def mold_refused_and_cancel(self):
        source = self.mold_figurine()
        form = self.open_mold_panel(source)
        before, undo_before = object_names(self.document), self.document.UndoNames
        normal = {axis: form.findChild(QtGui.QDoubleSpinBox, f"PlaneNormal_{axis}") for axis in "xyz"}
        preview = form.findChild(QtGui.QPushButton, "Preview")
        form.findChild(QtGui.QCheckBox, "OptimalPlane").setChecked(False)
        process_events()
        require(normal["x"].isEnabled(), "plane fields disabled without the search")
        shown = [normal[axis].value() for axis in "xyz"], form.findChild(QtGui.QAbstractSpinBox, "PlaneOffset").property("rawValue")
        require(shown == ([0.0, 0.0, 1.0], 0.0), f"plane fields start at {shown}, not z = the figurine's centre")
        preview.click()  # the figurine's own plane: castable
        process_events()
        require(mold_preview_nodes() == 2, f"no preview on the plane z = 0: {form.findChild(QtGui.QLabel, 'MoldStatus').text()!r}")
        normal["x"].setValue(1.0)
        normal["z"].setValue(0.0)
        type_value(form, "PlaneOffset", f"{MOLD_FIGURINE_BASE[0]} mm")  # x = the figurine's centre: limbs hang over
        require(mold_preview_nodes() == 0, "a stale preview stays after the plane changed")
        preview.click()
        process_events()
        status = form.findChild(QtGui.QLabel, "MoldStatus").text()
        require("not castable" in status and "energy" in status, f"no refusal in the panel: {status!r}")
        require(mold_preview_nodes() == 0, "a refused mold is previewed")
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(mold_form() is form, "OK closed the panel on a refused mold")
        normal["x"].setValue(0.0)
        normal["z"].setValue(1.0)
        type_value(form, "PlaneOffset", "0 mm")
        preview.click()
        process_events()
        require(mold_preview_nodes() == 2, "no preview after going back to the plane z = 0")
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        require(mold_form() is None, "the panel did not close on Cancel")
        require(mold_preview_nodes() == 0, "Cancel left the preview in the view")
        require(object_names(self.document) == before, "Cancel changed the document")
        require(not self.document.HasPendingTransaction, "a transaction is open after Cancel")
        require(self.document.UndoNames == undo_before, f"Cancel changed the undo stack: {self.document.UndoNames}")
        return [f"refused: {status}", "Cancel with a preview shown: preview gone, document and undo stack unchanged"]


def mold_preview_nodes() -> int:
    """Coin nodes of the two-piece mold preview in the active 3D view's scene graph."""
    from fabkernel_freecad import mold_box_gui

    return scene_nodes(mold_box_gui.PREVIEW_NODE_NAME)
