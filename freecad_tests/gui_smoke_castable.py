"""GUI smoke steps of Make castable: pins, weights, Run and OK on the tilted bar; Stop after a
run and Cancel on a chevron."""

from __future__ import annotations

import json

import FreeCAD
import FreeCADGui
from gui_smoke_support import OUTPUT_DIR, castable_form, click_task_button, command_active, fit_onto, object_names, process_events, require, scene_nodes, select
from PySide import QtCore, QtGui

CASTABLE_COMMAND = "FabKernel_MakeCastable"
CASTABLE_BAR = ((40.0, 6.0, 6.0), 30.0, (-280.0, -160.0, 0.0))
"""Size (mm, centred), tilt about y (degrees) and placement base (mm) of the bar made castable
(seed 000 Fig. 8); the base is in x and y only, so the cut plane z = 0 goes through its centre."""
CASTABLE_TOLERANCE = 0.01
"""tau typed into the Make castable panel (the default 0.02 is left to the App tests)."""
CHEVRON = ((24.0, 6.0, 6.0), 10.0, (-380.0, -160.0, 0.0))
"""Arm size (mm), arm centres at x = +-this (mm) and base (mm) of the chevron whose loop is stopped."""


class CastableSteps:
    """Steps of the :class:`gui_smoke.Smoke` run, sharing its document (``self.document``)."""

    def castable_bar(self):
        """The tilted bar as a mesh at its base (added once)."""
        import manifold3d
        import Mesh

        from kernel.mesh.manifold import to_arrays

        existing = self.document.getObject("CastableBar")
        if existing is not None:
            return existing
        size, tilt, base = CASTABLE_BAR
        vertices, faces = to_arrays(manifold3d.Manifold.cube(size, center=True).rotate((0.0, tilt, 0.0)))
        source = self.document.addObject("Mesh::Feature", "CastableBar")
        source.Mesh = Mesh.Mesh(([FreeCAD.Vector(*row) for row in vertices.tolist()], [tuple(row) for row in faces.tolist()]))
        source.Placement.Base = FreeCAD.Vector(*base)
        self.document.recompute()
        return source

    def open_castable_panel(self, source):
        """Select ``source``, run the command; return the panel's form (nothing is added yet)."""
        select(self.document, (source, ""), (self.joints["hinge"], ""))
        require(not command_active(CASTABLE_COMMAND), "active with two objects selected")
        select(self.document, (source, ""))
        require(command_active(CASTABLE_COMMAND), f"{CASTABLE_COMMAND} inactive on {source.Label}")
        before, undo_before = object_names(self.document), self.document.UndoNames
        FreeCADGui.runCommand(CASTABLE_COMMAND)
        process_events()
        form = castable_form()
        require(form is not None, "the Make castable panel did not open")
        require(not command_active(CASTABLE_COMMAND), "the command is active while its panel is open")
        require(object_names(self.document) == before, "opening the panel changed the document")
        require(self.document.UndoNames == undo_before, "opening the panel changed the undo stack")
        require(not self.document.HasPendingTransaction, "a transaction is open while nothing has changed")
        require(form.findChild(QtGui.QCheckBox, "OptimalPlane").isChecked(), "the optimal plane is not the default")
        return form

    def given_plane(self, form) -> None:
        """Untick the optimal plane: the fields start at +z through the source's centre (z = 0)."""
        form.findChild(QtGui.QCheckBox, "OptimalPlane").setChecked(False)
        process_events()
        normal = [form.findChild(QtGui.QDoubleSpinBox, f"PlaneNormal_{axis}").value() for axis in "xyz"]
        offset = form.findChild(QtGui.QAbstractSpinBox, "PlaneOffset").property("rawValue")
        require(normal == [0.0, 0.0, 1.0] and abs(offset) < 1e-9, f"plane fields start at {normal}, {offset}")

    def look_at(self, source) -> None:
        """Top view, zoomed onto ``source``; the selection cleared."""
        select(self.document, (source, ""))
        view = FreeCADGui.ActiveDocument.ActiveView
        view.viewTop()
        FreeCADGui.SendMsgToActiveView("ViewSelection")
        FreeCADGui.Selection.clearSelection()
        process_events()

    def castable_bar_accept(self):
        from fabkernel_freecad import castable_gui

        size, tilt, base = CASTABLE_BAR
        source = self.castable_bar()
        form = self.open_castable_panel(source)
        before, undo_before = object_names(self.document), self.document.UndoNames
        self.given_plane(form)
        form.findChild(QtGui.QDoubleSpinBox, "tolerance").setValue(CASTABLE_TOLERANCE)
        pins = form.findChild(QtGui.QListWidget, "Pins")
        form.findChild(QtGui.QSpinBox, "SuggestionCount").setValue(1)
        form.findChild(QtGui.QPushButton, "AddSuggestedPins").click()
        process_events()
        require(pins.count() == 1 and pins.item(0).text().endswith("suggested"), f"pins after the suggestion: {pins.count()}")
        require(scene_nodes(castable_gui.PIN_NODE_NAME) == 1, "the suggested pin is not shown")
        # A point picked on the top face, pinned inside along the view ray (top view: -z).
        self.look_at(source)
        turn = FreeCAD.Rotation(FreeCAD.Vector(0, 1, 0), tilt)
        top_centre = FreeCAD.Vector(*base) + turn.multVec(FreeCAD.Vector(0.0, 0.0, size[2] / 2))
        click_on(self.document, source, top_centre)
        form.findChild(QtGui.QCheckBox, "InteriorPin").setChecked(True)
        form.findChild(QtGui.QPushButton, "AddPickedPin").click()
        process_events()
        require(pins.count() == 2 and pins.item(1).text().endswith("interior"), f"pins after the pick: {pins.count()}")
        require(not FreeCADGui.Selection.getSelectionEx(), "the used pick stays selected")
        # A click on the top face weights the triangle under it.
        click_on(self.document, source, top_centre + FreeCAD.Vector(5.0, 0.0, 0.0))
        form.findChild(QtGui.QPushButton, "WeightSelectedFaces").click()
        process_events()
        weighted = form.findChild(QtGui.QLabel, "WeightedFaces").text()
        require(weighted.startswith("1 triangle weighted"), f"weights label {weighted!r}")
        require(object_names(self.document) == before and not self.document.HasPendingTransaction, "the inputs changed the document")
        form.findChild(QtGui.QPushButton, "Run").click()
        process_events()
        status = form.findChild(QtGui.QLabel, "CastableStatus").text()
        energy = form.findChild(QtGui.QLabel, "Energy").text()
        runs = form.findChild(QtGui.QLabel, "Runs").text()
        require(status.startswith("Castable"), f"status after Run: {status!r}")
        # Castable is an energy within rounding of 0 (kernel.casting.analysis.castability.CASTABLE_ENERGY_RATIO of the area).
        require(0.0 <= float(energy.split(" mm")[0]) <= 1e-6, f"energy label {energy!r}")
        require(scene_nodes(castable_gui.PREVIEW_NODE_NAME) == 1, "no preview of the result")
        require(source.ViewObject.isVisible(), "the source is hidden while its result is previewed beside it")
        require(object_names(self.document) == before and not self.document.HasPendingTransaction, "Run changed the document")
        form.grab().save(str(OUTPUT_DIR / "panel_castable.png"))
        view = FreeCADGui.ActiveDocument.ActiveView
        view.viewIsometric()
        fit_onto(castable_gui.PREVIEW_NODE_NAME)
        view.saveImage(str(OUTPUT_DIR / "castable_preview.png"), 800, 600, "White")
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(castable_form() is None and not FreeCADGui.Control.activeDialog(), "the panel did not close on OK")
        require(scene_nodes(castable_gui.PREVIEW_NODE_NAME) == 0, "OK left the preview in the view")
        require(scene_nodes(castable_gui.PIN_NODE_NAME) == 0, "OK left the pins in the view")
        require(not self.document.HasPendingTransaction, "OK left the transaction open")
        require(self.document.UndoNames[0] == "Make castable", f"undo stack {self.document.UndoNames}")
        added = [self.document.getObject(name) for name in sorted(set(object_names(self.document)) - set(before))]
        require(len(added) == 1, f"added {[obj.Name for obj in added]}")
        (obj,) = added
        report = json.loads(obj.CastableReport)
        require(obj.TypeId == "Mesh::Feature" and obj.Label == f"{source.Label} castable", f"{obj.TypeId} {obj.Label!r}")
        require(obj.Mesh.isSolid(), f"{obj.Label}: not a closed mesh")
        require(obj.Castable and 0.0 <= obj.Energy <= 1e-6 and report["energy"] == obj.Energy, f"{obj.Label}: E = {obj.Energy}")
        require(obj.Tolerance == CASTABLE_TOLERANCE, f"the typed tolerance is not in the result: {obj.Tolerance}")
        require(tuple(obj.PlaneNormal) == (0.0, 0.0, 1.0) and obj.PlaneOffset.Value == 0.0, "not the given plane")
        require(1 <= len(obj.Pins) <= 2 and obj.WeightedFaces == 1, f"pins {len(obj.Pins)}, weighted {obj.WeightedFaces}")
        require(obj.Runs == report["runs"] and not obj.Stopped, f"runs {obj.Runs}, stopped {obj.Stopped}")
        require(not source.Visibility and obj.Visibility, "OK did not show the result in the source's place")
        messages = [
            f"run: {runs} runs, energy {energy}; {status}",
            f"{obj.Label}: {obj.Mesh.CountFacets} facets, E = {obj.Energy}, tau = {obj.Tolerance}, "
            f"Hausdorff/diagonal {obj.RelativeHausdorff:.4f}, volume change {100 * obj.VolumeChange:+.2f} %, "
            f"{len(obj.Pins)} pins, {obj.WeightedFaces} weighted triangle",
        ]
        name = obj.Name
        self.document.undo()
        require(self.document.getObject(name) is None, "undo did not remove the result")
        self.document.redo()
        require(self.document.getObject(name) is not None, "redo did not restore the result")
        require(self.document.UndoNames == ["Make castable", *undo_before], f"undo stack {self.document.UndoNames}")
        return messages

    def castable_chevron(self):
        """A chevron solid (two bars turned +-30 degrees) at its base: castable on z = 0 only once deformed."""
        import Part

        size, spread, base = CHEVRON
        tilt = CASTABLE_BAR[1]
        arm = Part.makeBox(*size)
        arm.translate(FreeCAD.Vector(*(-length / 2 for length in size)))
        arms = []
        for sign in (1.0, -1.0):
            turned = arm.copy()
            turned.rotate(FreeCAD.Vector(), FreeCAD.Vector(0, 1, 0), -sign * tilt)
            turned.translate(FreeCAD.Vector(sign * spread, 0.0, 0.0))
            arms.append(turned)
        source = self.document.addObject("Part::Feature", "CastableChevron")
        source.Shape = arms[0].fuse(arms[1]).removeSplitter()
        source.Placement.Base = FreeCAD.Vector(*base)
        self.document.recompute()
        return source

    def castable_stop_and_cancel(self):
        from fabkernel_freecad import castable_gui

        source = self.castable_chevron()
        form = self.open_castable_panel(source)
        before, undo_before = object_names(self.document), self.document.UndoNames
        self.given_plane(form)
        run, stop = form.findChild(QtGui.QPushButton, "Run"), form.findChild(QtGui.QPushButton, "Stop")
        energy_label, runs_label = form.findChild(QtGui.QLabel, "Energy"), form.findChild(QtGui.QLabel, "Runs")
        require(not stop.isEnabled(), "Stop is enabled before Run")
        seen = {"live": [], "inputs_enabled": []}

        def watch():  # runs inside the loop's progress callback, as a user's click would
            if not stop.isEnabled():
                return
            seen["inputs_enabled"].append(form.findChild(QtGui.QPushButton, "AddSuggestedPins").isEnabled())
            if runs_label.text() == "1":
                seen["live"].append(energy_label.text())
                stop.click()
                timer.stop()

        timer = QtCore.QTimer()
        timer.timeout.connect(watch)
        timer.start(0)
        try:
            run.click()
        finally:
            timer.stop()
        process_events()
        status = form.findChild(QtGui.QLabel, "CastableStatus").text()
        runs = runs_label.text()
        require(len(seen["live"]) == 1 and seen["live"][0].endswith("after run 1)"), f"live energy labels {seen['live']}")
        require(seen["inputs_enabled"] and not any(seen["inputs_enabled"]), "inputs enabled while running")
        require(runs == "1 (stopped)", f"runs label {runs!r}; status {status!r}")
        require(run.isEnabled() and not stop.isEnabled(), "Run / Stop not reset after the run")
        castable = status.startswith("Castable")
        require(castable or "stopped after 1 run" in status, f"status after Stop: {status!r}")
        require(scene_nodes(castable_gui.PREVIEW_NODE_NAME) == 1, "no preview of the stopped result")
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        require(castable_form() is None, "the panel did not close on Cancel")
        require(scene_nodes(castable_gui.PREVIEW_NODE_NAME) == 0, "Cancel left the preview in the view")
        require(source.ViewObject.isVisible(), "Cancel hid the source")
        require(object_names(self.document) == before, "Cancel changed the document")
        require(not self.document.HasPendingTransaction, "a transaction is open after Cancel")
        require(self.document.UndoNames == undo_before, f"Cancel changed the undo stack: {self.document.UndoNames}")
        source.Visibility = False
        return [f"live: {seen['live'][0]}; Stop -> runs {runs}; {status}", "Cancel: preview gone, document and undo stack unchanged"]


def click_on(document, obj, point) -> None:
    """Add to the selection what a click on the screen pixel of ``point`` (mm) picks, as a
    user's Ctrl+click does: ``obj`` with the picked sub-element and the surface point."""
    view = FreeCADGui.ActiveDocument.ActiveView
    x, y = view.getPointOnScreen(FreeCAD.Vector(*point))
    info = view.getObjectInfo((int(round(x)), int(round(y))))
    require(info is not None and info.get("Object") == obj.Name, f"a click at {point} picks {info}, not {obj.Name}")
    FreeCADGui.Selection.addSelection(document.Name, obj.Name, info.get("Component", ""), info["x"], info["y"], info["z"])
