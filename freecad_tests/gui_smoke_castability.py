"""GUI smoke steps of Analyze castability: a box and a mesh sphere, live edits, the searches,
OK, Cancel, deleting an analysis and refusing an open mesh."""

from __future__ import annotations

import FreeCAD
import FreeCADGui
from gui_smoke_support import OUTPUT_DIR, castability_form, click_task_button, command_active, object_names, process_events, require, select
from PySide import QtCore, QtGui

CASTABILITY_COMMAND = "FabKernel_AnalyzeCastability"
CASTABILITY_BOX = ((30.0, 40.0, 20.0), (-185.0, -20.0, 0.0))
"""Size and base (mm) of the solid analysed in the GUI test, left of the joints."""
CASTABILITY_SPHERE = (10.0, 40, (-155.0, 110.0, 10.0))
"""Radius (mm), sampling and centre (mm) of the mesh sphere analysed in the GUI test."""


class CastabilitySteps:
    """Steps of the :class:`gui_smoke.Smoke` run, sharing its document (``self.document``)."""

    def castability_box(self):
        size, base = CASTABILITY_BOX
        box = self.document.addObject("Part::Box", "CastBox")
        box.Length, box.Width, box.Height = size
        box.Placement.Base = FreeCAD.Vector(*base)
        self.document.recompute()
        return box

    def castability_sphere(self, name: str = "CastSphere", open_mesh: bool = False):
        import Mesh

        radius, sampling, centre = CASTABILITY_SPHERE
        sphere = self.document.addObject("Mesh::Feature", name)
        mesh = Mesh.createSphere(radius, sampling)
        if open_mesh:
            mesh.removeFacets([0])
        sphere.Mesh = mesh
        sphere.Placement.Base = FreeCAD.Vector(*centre)
        self.document.recompute()
        return sphere

    def run_castability(self, source):
        """Select ``source``, run the command; return the new analysis, its colours mesh and the panel."""
        select(self.document, (source, ""))
        require(command_active(CASTABILITY_COMMAND), f"{CASTABILITY_COMMAND} inactive on {source.Label}")
        before = set(object_names(self.document))
        FreeCADGui.runCommand(CASTABILITY_COMMAND)
        process_events()
        form = castability_form()
        require(form is not None, "the castability panel did not open")
        require(self.document.HasPendingTransaction, "no transaction while the panel is open")
        require(not command_active(CASTABILITY_COMMAND), "the command is active while its panel is open")
        added = [self.document.getObject(name) for name in set(object_names(self.document)) - before]
        analyses = [obj for obj in added if hasattr(obj, "FaceClasses")]
        colours = [obj for obj in added if hasattr(obj, "FaceColors")]
        require(len(added) == 2 and len(analyses) == 1 and len(colours) == 1, f"added {sorted(obj.Name for obj in added)}")
        analysis, colour_mesh = analyses[0], colours[0]
        require(form.windowTitle() == f"New {analysis.Label}", f"panel title {form.windowTitle()!r}")
        require(not source.Visibility, "the source is still shown over its colours")
        require(analysis.ViewObject.Transparency == 70, f"plane transparency {analysis.ViewObject.Transparency}")
        return analysis, colour_mesh, form

    def check_colours(self, analysis, colour_mesh):
        """The colours mesh shows the analysis: one colour per triangle, red where it violates."""
        from fabkernel_freecad import castability_analysis

        require("Invalid" not in colour_mesh.State, f"{colour_mesh.Label}: {colour_mesh.State}")
        require(colour_mesh.ViewObject.Coloring, "per-face colouring is off")
        facets = colour_mesh.Mesh.CountFacets
        require(len(colour_mesh.FaceColors) == facets == len(analysis.FaceClasses), "colours, facets, classes differ in number")
        red = castability_analysis.class_colours()[castability_analysis.VIOLATING]
        shown_red = sum(1 for colour in colour_mesh.FaceColors if max(abs(a - b) for a, b in zip(colour, red)) < 1e-6)
        require(shown_red == analysis.ViolatingFaces, f"{shown_red} red triangles, {analysis.ViolatingFaces} violating")
        return shown_red

    def shown_result(self, form, analysis) -> str:
        energy = form.findChild(QtGui.QLabel, "Energy").text()
        castable = form.findChild(QtGui.QLabel, "Castable").text()
        require(energy == f"{analysis.Energy:.6g} mm\u00b2", f"energy label {energy!r} is stale ({analysis.Energy})")
        require(castable.startswith("yes" if analysis.Castable else "no"), f"castable label {castable!r} is stale")
        return f"E = {energy}, castable: {castable}"

    def castability_box_plane(self):
        box = self.castability_box()
        select(self.document, (box, ""), (self.joints["hinge"], ""))
        require(not command_active(CASTABILITY_COMMAND), "active with two objects selected")
        analysis, colour_mesh, form = self.run_castability(box)
        messages = [f"initial plane z = {analysis.PlaneOffset.UserString}: {self.shown_result(form, analysis)}"]
        form.findChild(QtGui.QPushButton, "FindOptimalPlane").click()
        process_events()
        require(analysis.Castable and analysis.Energy == 0.0, f"optimal plane of a box: E = {analysis.Energy}")
        normal, pull = analysis.PlaneNormal, analysis.Direction1
        require(max(abs(pull.x), abs(pull.y), abs(pull.z)) == 1.0, f"a box is pulled along an axis, not {pull}")
        shown_normal = [form.findChild(QtGui.QDoubleSpinBox, f"PlaneNormal_{axis}").value() for axis in "xyz"]
        require(max(abs(a - b) for a, b in zip(shown_normal, normal)) < 1e-4, f"normal fields {shown_normal} != {normal}")
        messages.append(
            f"optimal plane n = ({normal.x:.3f}, {normal.y:.3f}, {normal.z:.3f}), d1 = ({pull.x:g}, {pull.y:g}, {pull.z:g}): "
            f"{self.shown_result(form, analysis)}"
        )
        self.check_colours(analysis, colour_mesh)
        require(len(analysis.ViewObject.LineColorArray) == len(analysis.Shape.Edges) == 10, "arrows not coloured")
        field_z = form.findChild(QtGui.QDoubleSpinBox, "PlaneNormal_z")
        shown_z = field_z.value()
        field_z.setValue(shown_z + 0.1)  # one field typed: the others keep the search's digits
        process_events()
        require(analysis.PlaneNormal.x == normal.x and analysis.PlaneNormal.z == shown_z + 0.1, f"normal {analysis.PlaneNormal}")
        field_z.setValue(shown_z)
        process_events()
        require(analysis.Castable, f"the box's optimal plane turned by 1e-4 is not castable: E = {analysis.Energy}")
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(castability_form() is None and not FreeCADGui.Control.activeDialog(), "the panel did not close on OK")
        require(not self.document.HasPendingTransaction, "OK left the transaction open")
        require(self.document.UndoNames[0] == "Analyze castability", f"undo stack {self.document.UndoNames}")
        self.castability = analysis
        return messages

    def castability_mesh_cancel(self):
        sphere = self.castability_sphere()
        names = object_names(self.document)
        analysis, colour_mesh, form = self.run_castability(sphere)
        require(analysis.Castable, f"sphere cut at its centre: E = {analysis.Energy}")
        form.findChild(QtGui.QDoubleSpinBox, "Direction2_z").setValue(1.0)  # both halves pulled up
        process_events()
        require(not analysis.Castable and analysis.ViolatingFaces > 0, "no live recompute of the directions")
        red = self.check_colours(analysis, colour_mesh)
        messages = [f"d2 = +z: {self.shown_result(form, analysis)}, {red} red triangles"]
        form.findChild(QtGui.QPushButton, "OptimalDirections").click()
        process_events()
        require(analysis.Castable, f"optimal directions of a sphere cut at its centre: E = {analysis.Energy}")
        red = self.check_colours(analysis, colour_mesh)
        messages.append(f"optimal directions: {self.shown_result(form, analysis)}, {red} red triangles")
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        require(castability_form() is None, "the panel did not close on Cancel")
        require(object_names(self.document) == names, "Cancel left the analysis behind")
        require(sphere.Visibility, "Cancel did not show the source again")
        require(not self.document.HasPendingTransaction, "Cancel left the transaction open")
        return messages

    def castability_mesh_accept(self):
        sphere = self.document.getObject("CastSphere")
        analysis, colour_mesh, form = self.run_castability(sphere)
        form.findChild(QtGui.QDoubleSpinBox, "Direction1_x").setValue(-1.0)  # d1 tilted 45 deg: red towards the camera
        process_events()
        red = self.check_colours(analysis, colour_mesh)
        require(red > 0, "a 45 degree tilt of d1 shows no violating triangles")
        form.grab().save(str(OUTPUT_DIR / "panel_castability.png"))
        message = f"d1 = (-1, 0, 1): {self.shown_result(form, analysis)}, {red} red triangles"
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(not self.document.HasPendingTransaction, "OK left the transaction open")
        require(not sphere.Visibility and colour_mesh.Visibility, "the colours are not what shows")
        return [message]

    def castability_edit_cancel(self):
        analysis = self.document.getObject("FabCastabilityAnalysis001")
        (colour_mesh,) = [obj for obj in analysis.InList if hasattr(obj, "FaceColors")]
        before = (analysis.Tolerance, list(analysis.FaceClasses), list(colour_mesh.FaceColors))
        analysis.ViewObject.Proxy.doubleClicked(analysis.ViewObject)
        process_events()
        form = castability_form()
        require(form is not None and form.windowTitle() == f"Edit {analysis.Label}", "no edit panel for the analysis")
        form.findChild(QtGui.QDoubleSpinBox, "Tolerance").setValue(0.2)
        process_events()
        require(analysis.Tolerance == 0.2 and list(analysis.FaceClasses) != before[1], "no live recompute of the tolerance")
        self.check_colours(analysis, colour_mesh)
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        after = (analysis.Tolerance, list(analysis.FaceClasses), list(colour_mesh.FaceColors))
        require(after == before, "Cancel did not restore the analysis and its colours")
        require(not self.document.HasPendingTransaction, "Cancel left the transaction open")
        return [f"tolerance 0.2 previewed, Cancel restored tau = {analysis.Tolerance}"]

    def castability_delete(self):
        box = self.document.addObject("Part::Box", "DeleteMe")
        box.Placement.Base = FreeCAD.Vector(-185, -120, 0)
        self.document.recompute()
        analysis, colour_mesh, form = self.run_castability(box)
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        names = analysis.Name, colour_mesh.Name
        select(self.document, (analysis, ""))
        asked = []

        def confirm(attempts_left=50):  # FreeCAD asks, as the colours mesh links the analysis
            dialog = QtGui.QApplication.activeModalWidget()
            if dialog is None:
                if attempts_left:
                    QtCore.QTimer.singleShot(100, lambda: confirm(attempts_left - 1))
                return
            asked.append(dialog.text() if isinstance(dialog, QtGui.QMessageBox) else type(dialog).__name__)
            yes = dialog.button(QtGui.QMessageBox.Yes) if isinstance(dialog, QtGui.QMessageBox) else None
            yes.click() if yes is not None else dialog.reject()

        QtCore.QTimer.singleShot(100, confirm)
        FreeCADGui.runCommand("Std_Delete")
        process_events()
        require(all(self.document.getObject(name) is None for name in names), f"deleting left {names}; asked {asked}")
        require(box.Visibility, "deleting the analysis did not show its source again")
        self.document.removeObject(box.Name)
        # FreeCAD 0.20 leaves Std_Delete's automatic "Delete" transaction active after its
        # confirmation box (a nested event loop), so the removal above opens a "Delete"
        # transaction that stays pending: commit it, or later steps' changes join it.
        pending = self.document.HasPendingTransaction
        self.document.commitTransaction()
        require(not self.document.HasPendingTransaction, "the Delete transaction is still open")
        question = " ".join(asked[0].split()) if asked else "nothing"
        return [f"asked: {question!r}", "analysis and its colours deleted, source shown",
                f"pending 'Delete' transaction after the removal: {'committed' if pending else 'none'}"]

    def castability_open_mesh(self):
        opened = self.castability_sphere("OpenSphere", open_mesh=True)
        names = object_names(self.document)
        select(self.document, (opened, ""))
        FreeCADGui.runCommand(CASTABILITY_COMMAND)
        process_events()
        require(castability_form() is None, "a panel opened for an open mesh")
        require(object_names(self.document) == names, "the failed analysis left objects behind")
        require(opened.Visibility, "the failed analysis hid the mesh")
        require(not self.document.HasPendingTransaction, "the transaction is still open")
        self.document.removeObject(opened.Name)
        return ["open mesh refused, nothing added"]
