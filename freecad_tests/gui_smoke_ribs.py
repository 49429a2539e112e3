"""GUI smoke step of Reinforce shell: supports, load, Run, OK, undo and redo on a shelf."""

from __future__ import annotations

import FreeCAD
import FreeCADGui
from gui_smoke_support import OUTPUT_DIR, click_task_button, command_active, fit_onto, object_names, process_events, require, ribs_form, scene_nodes, select, type_value
from PySide import QtCore, QtGui

RIBS_COMMAND = "FabKernel_ReinforceShell"
RIBS_SHELF = ((80.0, 38.0), (-280.0, -320.0, 0.0))
"""Size (mm) and placement base (mm) of the Part::Plane shelf reinforced with ribs (thesis Fig. 3.24)."""
RIBS_SUPPORTS = ("Edge1", "Edge3")
"""The shelf's short edges (x = 0 and x = 80 in its frame), picked as supports."""
RIBS_MESH_SIZE = "2.5 mm"
"""Typed into the panel (the Mefisto mesh of the shelf: ~1,700 triangles; the default 1.6 mm: ~1,900)."""


class RibsSteps:
    """Steps of the :class:`gui_smoke.Smoke` run, sharing its document (``self.document``)."""

    def reinforce_shelf(self):
        from fabkernel_freecad import shell_ribs_feature, shell_ribs_gui, shell_ribs_inputs

        (length, width), base = RIBS_SHELF
        shelf = self.document.addObject("Part::Plane", "RibShelf")
        shelf.Length, shelf.Width = length, width
        shelf.Placement.Base = FreeCAD.Vector(*base)
        self.document.recompute()
        select(self.document, (shelf, "Face1"), (self.joints["hinge"], ""))
        require(not command_active(RIBS_COMMAND), "active with two objects selected")
        select(self.document, (shelf, "Face1"))
        require(command_active(RIBS_COMMAND), f"{RIBS_COMMAND} inactive on {shelf.Label}")
        before, undo_before = object_names(self.document), self.document.UndoNames
        FreeCADGui.runCommand(RIBS_COMMAND)
        process_events()
        form = ribs_form()
        require(form is not None, "the Reinforce shell panel did not open")
        require(not command_active(RIBS_COMMAND), "the command is active while its panel is open")
        require(object_names(self.document) == before and not self.document.HasPendingTransaction, "opening the panel changed the document")
        require(form.findChild(QtGui.QLabel, "ShellSource").text() == f"{shelf.Label}: Face1", "the picked face is not the shell")
        supports = form.findChild(QtGui.QListWidget, "Supports")
        select(self.document, *((shelf, edge) for edge in RIBS_SUPPORTS))
        form.findChild(QtGui.QPushButton, "AddSelectedSupports").click()
        process_events()
        require(supports.count() == 2, f"{supports.count()} supports after Add selected")
        require(not FreeCADGui.Selection.getSelectionEx(), "the used picks stay selected")
        type_value(form, "ShellThickness", "0.5 mm")
        type_value(form, "MeshSize", RIBS_MESH_SIZE)
        form.findChild(QtGui.QComboBox, "LoadKind").setCurrentIndex(shell_ribs_inputs.LOAD_KINDS.index(shell_ribs_inputs.TOTAL_FORCE))
        form.findChild(QtGui.QDoubleSpinBox, "TotalForce").setValue(20.0)
        placement = form.findChild(QtGui.QComboBox, "RibPlacement")
        require(placement is not None and placement.currentText() == "auto", "no rib placement box at auto")
        status_label = form.findChild(QtGui.QLabel, "ShellRibsStatus")
        run = form.findChild(QtGui.QPushButton, "Run")
        seen = {"live": [], "inputs_enabled": []}

        def watch():  # runs inside the kernel's progress callback, as a repaint would
            if run.isEnabled():
                return
            seen["live"].append(status_label.text())
            seen["inputs_enabled"].append(form.findChild(QtGui.QPushButton, "AddSelectedSupports").isEnabled())

        timer = QtCore.QTimer()
        timer.timeout.connect(watch)
        timer.start(0)
        try:
            run.click()
        finally:
            timer.stop()
        process_events()
        status = status_label.text()
        labels = {name: form.findChild(QtGui.QLabel, name).text() for name in ("RibVolume", "StressRatio", "Cells", "SolidVolume", "Time")}
        require(status.startswith("Done"), f"status after Run: {status!r}")
        require(any("cells" in text for text in seen["live"]), f"no live progress of the cells: {sorted(set(seen['live']))[:5]}")
        require(seen["inputs_enabled"] and not any(seen["inputs_enabled"]), "inputs enabled while running")
        require(float(labels["StressRatio"].split()[0]) <= 1.0 + 1e-6, f"stress label {labels['StressRatio']!r}")
        require(labels["RibVolume"].endswith("mm\u00b3 on a 0.5 mm shell"), f"rib volume label {labels['RibVolume']!r}")
        require(scene_nodes(shell_ribs_gui.PREVIEW_NODE_NAME) == 1, "no preview of the result")
        require(object_names(self.document) == before and not self.document.HasPendingTransaction, "Run changed the document")
        form.grab().save(str(OUTPUT_DIR / "panel_ribs.png"))
        view = FreeCADGui.ActiveDocument.ActiveView
        view.viewIsometric()
        fit_onto(shell_ribs_gui.PREVIEW_NODE_NAME)
        view.saveImage(str(OUTPUT_DIR / "ribs_preview.png"), 800, 600, "White")
        click_task_button(form, QtGui.QDialogButtonBox.Ok)
        require(ribs_form() is None and not FreeCADGui.Control.activeDialog(), "the panel did not close on OK")
        require(scene_nodes(shell_ribs_gui.PREVIEW_NODE_NAME) == 0, "OK left the preview in the view")
        require(not self.document.HasPendingTransaction, "OK left the transaction open")
        require(self.document.UndoNames[0] == "Reinforce shell", f"undo stack {self.document.UndoNames}")
        added = [self.document.getObject(name) for name in sorted(set(object_names(self.document)) - set(before))]
        ribs = [obj for obj in added if shell_ribs_feature.is_shell_ribs(obj)]
        networks = [obj for obj in added if shell_ribs_feature.is_network_mesh(obj)]
        require(len(added) == 2 and len(ribs) == 1 and len(networks) == 1, f"added {[obj.Name for obj in added]}")
        (ribs,), (network,) = ribs, networks
        require(ribs.State == ["Up-to-date"] and network.State == ["Up-to-date"], f"{ribs.State}, {network.State}")
        require(len(ribs.Shape.Solids) == 1 and ribs.Shape.isValid(), f"{ribs.Label}: not one valid solid")
        require(abs(ribs.Shape.Volume / ribs.SolidVolume.Value - 1.0) < 1e-6, "the solid's volume is not the kernel's")
        require([names for _, names in ribs.SupportElements] == [RIBS_SUPPORTS], f"supports {ribs.SupportElements}")
        require(ribs.ShellThickness.Value == 0.5 and ribs.TotalForce.getValueAs("N") == 20.0, "the typed inputs are not in the feature")
        require(ribs.RibPlacement == "auto", f"rib placement {ribs.RibPlacement!r} in the feature")
        require(network.ViewObject.Coloring and len(network.FaceColors) == network.Mesh.CountFacets, "the network is not coloured per face")
        require(isinstance(ribs.ViewObject.Proxy, shell_ribs_gui.ViewProviderShellRibs), "no view provider on the ribs")
        require(not shelf.Visibility and ribs.Visibility, "OK did not show the ribs in the shelf's place")
        messages = [
            f"run: {labels['RibVolume']}, largest stress {labels['StressRatio']} sigma_0, cells {labels['Cells']}, "
            f"solid {labels['SolidVolume']}, {labels['Time']}",
            f"{ribs.Label}: one valid solid of {ribs.Shape.Volume:.1f} mm^3; {network.Label}: {network.Mesh.CountFacets} facets coloured",
        ]
        undo_after = self.document.UndoNames
        ribs.ViewObject.Proxy.doubleClicked(ribs.ViewObject)
        process_events()
        form = ribs_form()
        require(form is not None and form.windowTitle() == f"Edit {ribs.Label}", "double-click did not open the panel on the ribs")
        require(form.findChild(QtGui.QListWidget, "Supports").count() == 2, "the edit panel lost the supports")
        require(form.findChild(QtGui.QAbstractSpinBox, "ShellThickness").property("rawValue") == 0.5, "the edit panel lost h_s")
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        require(ribs_form() is None and not FreeCADGui.Control.activeDialog(), "the edit panel did not close on Cancel")
        require(self.document.UndoNames == undo_after and ribs.State == ["Up-to-date"], "Cancel of the edit changed the ribs")
        messages.append("double-click: the edit panel shows the inputs; Cancel changed nothing")
        names = [obj.Name for obj in added]
        self.document.undo()
        require(all(self.document.getObject(name) is None for name in names), "undo did not remove the ribs")
        self.document.redo()
        require(all(self.document.getObject(name) is not None for name in names), "redo did not restore the ribs")
        require(self.document.UndoNames[:2] == ["Reinforce shell", *undo_before[:1]], f"undo stack {self.document.UndoNames}")
        for obj in (self.document.getObject(name) for name in names):
            obj.Visibility = False  # the screenshot shows the joints
        return messages
