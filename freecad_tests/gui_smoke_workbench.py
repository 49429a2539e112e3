"""GUI smoke steps on the workbench itself: activation, a new document, the preferences page,
the screenshot, saving and reopening the document, and the final state."""

from __future__ import annotations

import os
import traceback

import FreeCAD
import FreeCADGui
from gui_smoke_support import CREATE_COMMANDS, OUTPUT_DIR, click_task_button, command_active, input_values, process_events, require, task_form, type_value
from PySide import QtCore, QtGui

WORKBENCH = "FabKernelWorkbench"
SELECTION_COMMANDS = (
    "FabKernel_AttachHinge",
    "FabKernel_AttachBallSocket",
    "FabKernel_AttachSlider",
    "FabKernel_SplitBodies",
    "FabKernel_ExportForPrint",
    "FabKernel_AnalyzeCastability",
    "FabKernel_TwoPieceMold",
    "FabKernel_MakeCastable",
    "FabKernel_ReinforceShell",
)
RED_PIXELS_SHOWN = 20
"""Fewest red pixels (every other pixel sampled) of the sphere's violating triangles in an 800x600 view."""


class WorkbenchSteps:
    """Steps of the :class:`gui_smoke.Smoke` run, sharing its document (``self.document``)."""

    def activate_workbench(self):
        FreeCADGui.activateWorkbench(WORKBENCH)
        require(FreeCADGui.activeWorkbench().name() == WORKBENCH, "the workbench did not activate")
        listed = set(FreeCADGui.listCommands())
        missing = [name for name in (*CREATE_COMMANDS.values(), *SELECTION_COMMANDS) if name not in listed]
        require(not missing, f"commands not registered: {missing}")
        main_window = FreeCADGui.getMainWindow()
        toolbar = main_window.findChild(QtGui.QToolBar, "FabKernel")
        require(toolbar is not None and toolbar.isVisible(), "no visible FabKernel toolbar")
        menus = [action.text().replace("&", "") for action in main_window.menuBar().actions()]
        require("FabKernel" in menus, f"no FabKernel menu in {menus}")
        for name in (*CREATE_COMMANDS.values(), *SELECTION_COMMANDS):
            pixmap = FreeCADGui.Command.get(name).getInfo()["pixmap"]
            require(os.path.isfile(pixmap) and not QtGui.QIcon(pixmap).isNull(), f"{name}: no icon at {pixmap}")
        return [f"{len(toolbar.actions())} toolbar actions, menus {menus}"]

    def new_document(self):
        self.document = FreeCAD.newDocument("FabKernelSmoke")
        require(FreeCADGui.ActiveDocument.Document is self.document, "new document is not active")
        FreeCADGui.Selection.clearSelection()
        inactive = [name for name in SELECTION_COMMANDS if command_active(name)]
        require(not inactive, f"active without a selection: {inactive}")
        require(all(map(command_active, CREATE_COMMANDS.values())), "create commands inactive with a document")
        return ["selection commands greyed out with nothing selected"]

    def preferences_page(self):
        from fabkernel_freecad import preferences

        parameters = FreeCAD.ParamGet(preferences.PARAMETER_PATH)
        saved = _saved_parameters(parameters)
        seen = {}

        def drive_dialog(attempts_left=50):
            dialog = QtGui.QApplication.activeModalWidget()
            if dialog is None:
                if attempts_left:
                    QtCore.QTimer.singleShot(100, lambda: drive_dialog(attempts_left - 1))
                return
            try:
                printer = dialog.findChild(QtGui.QComboBox, "PrinterKind")
                clearance = dialog.findChild(QtGui.QDoubleSpinBox, "ClearanceSLA")
                seen["items"] = [printer.itemText(index) for index in range(printer.count())]
                seen["shown"] = clearance.value()
                groups = dialog.findChild(QtGui.QListWidget)
                (group,) = groups.findItems("FabKernel", QtCore.Qt.MatchExactly)
                groups.setCurrentItem(group)
                process_events()
                dialog.grab().save(str(OUTPUT_DIR / "preferences.png"))
                printer.setCurrentIndex(1)
                clearance.setValue(0.25)
                dialog.accept()
            except Exception:
                seen["error"] = traceback.format_exc()
                dialog.reject()

        QtCore.QTimer.singleShot(100, drive_dialog)
        try:
            FreeCADGui.runCommand("Std_DlgPreferences")
            require("error" not in seen, seen.get("error", ""))
            require(seen.get("items") == ["FDM", "SLA"], f"printer kinds {seen.get('items')}")
            require("PrinterKind" in parameters.GetInts(), "PrinterKind not stored as an integer")
            require({"ClearanceFDM", "ClearanceSLA"} <= set(parameters.GetFloats()), "clearances not stored as floats")
            require(preferences.printer_kind() == "SLA", f"printer kind {preferences.printer_kind()}")
            require(abs(preferences.default_clearance() - 0.25) < 1e-9, f"clearance {preferences.default_clearance()}")
        finally:
            _restore_parameters(parameters, saved)
        return [f"page showed SLA clearance {seen['shown']} mm; wrote PrinterKind=1, ClearanceSLA=0.25 (restored after)"]

    def screenshot(self):
        FreeCADGui.Selection.clearSelection()
        for obj in self.document.Objects:
            if obj.Name.startswith(self.joints["hinge"].Name + "_"):
                obj.Visibility = False  # the split copies, so the hinge itself shows, coloured
        for obj in self.joints.values():
            obj.Visibility = True
        FreeCADGui.ActiveDocument.ActiveView.viewIsometric()
        FreeCADGui.SendMsgToActiveView("ViewFit")
        process_events()
        path = OUTPUT_DIR / "screenshot.png"
        FreeCADGui.ActiveDocument.ActiveView.saveImage(str(path), 800, 600, "White")
        require(path.is_file() and path.stat().st_size > 0, "no screenshot")
        return [str(path)]

    def save_and_reopen(self):
        from fabkernel_freecad import joint_gui

        path = OUTPUT_DIR / "joints.FCStd"
        joint_names = {joint_name: obj.Name for joint_name, obj in self.joints.items()}
        self.document.saveAs(str(path))
        FreeCAD.closeDocument(self.document.Name)
        self.document = FreeCAD.openDocument(str(path))
        self.joints = {joint_name: self.document.getObject(name) for joint_name, name in joint_names.items()}
        hinge = self.joints["hinge"]
        for obj in self.joints.values():
            require(isinstance(obj.ViewObject.Proxy, joint_gui.ViewProviderJoint), f"{obj.Label}: view provider lost")
            require(os.path.isfile(obj.ViewObject.Proxy.getIcon()), f"{obj.Label}: no icon after reopening")
        self.document.recompute()
        before = input_values(hinge)
        hinge.ViewObject.Proxy.doubleClicked(hinge.ViewObject)
        process_events()
        form = task_form()
        require(form is not None, "no panel for a reopened joint")
        type_value(form, "Length", "50 mm")
        click_task_button(form, QtGui.QDialogButtonBox.Cancel)
        require(input_values(hinge) == before, "Cancel did not restore the reopened joint")
        analyses = [obj for obj in self.document.Objects if hasattr(obj, "FaceClasses")]
        colour_meshes = [obj for obj in self.document.Objects if hasattr(obj, "FaceColors") and hasattr(obj, "Analysis")]
        require(len(analyses) == len(colour_meshes) == 2, f"{len(analyses)} analyses, {len(colour_meshes)} colours meshes")
        for obj in analyses + colour_meshes:
            proxy_name = type(obj.ViewObject.Proxy).__name__
            require(proxy_name.startswith("ViewProviderCastability"), f"{obj.Label}: view provider lost ({proxy_name})")
        for colour_mesh in colour_meshes:
            require(colour_mesh.ViewObject.Coloring, f"{colour_mesh.Label}: colouring off after reopening")
        ribs = [obj for obj in self.document.Objects if hasattr(obj, "NetworkMesh") or hasattr(obj, "Ribs")]
        require(len(ribs) == 2, f"{len(ribs)} reinforcement objects after reopening")
        for obj in ribs:
            proxy_name = type(obj.ViewObject.Proxy).__name__
            require(proxy_name.startswith("ViewProviderShellRibs"), f"{obj.Label}: view provider lost ({proxy_name})")
        FreeCADGui.ActiveDocument.ActiveView.viewIsometric()
        FreeCADGui.SendMsgToActiveView("ViewFit")
        process_events()
        FreeCADGui.ActiveDocument.ActiveView.saveImage(str(OUTPUT_DIR / "reopened.png"), 800, 600, "White")
        red = red_pixels(OUTPUT_DIR / "reopened.png")
        require(red > RED_PIXELS_SHOWN, f"{red} red pixels: the violating triangles do not show after reopening")
        return [
            f"{path}: {len(self.document.Objects)} objects; joints and castability analyses keep their view provider",
            f"{OUTPUT_DIR / 'reopened.png'}: {red} red pixels of violating triangles",
        ]

    def final_state(self):
        self.document.recompute()
        invalid = [f"{obj.Label}: {obj.State}" for obj in self.document.Objects if "Invalid" in obj.State]
        require(not invalid, f"invalid objects: {invalid}")
        require(not FreeCADGui.Control.activeDialog(), "a task dialog is still open")
        require(not self.document.HasPendingTransaction, "a transaction is still open")
        return [f"{len(self.document.Objects)} objects, none invalid"]


def red_pixels(path) -> int:
    """Pixels of ``path`` (a PNG) in the red of violating triangles, however lit:
    strong red, weak green and blue (no other object in the test is red)."""
    image = QtGui.QImage(str(path))
    count = 0
    for y in range(0, image.height(), 2):
        for x in range(0, image.width(), 2):
            colour = QtGui.QColor(image.pixel(x, y))
            count += colour.red() > 150 and colour.green() < 80 and colour.blue() < 80
    return count


def _saved_parameters(parameters) -> dict:
    return {
        "ints": {name: parameters.GetInt(name) for name in parameters.GetInts()},
        "floats": {name: parameters.GetFloat(name) for name in parameters.GetFloats()},
    }


def _restore_parameters(parameters, saved: dict) -> None:
    for name in set(parameters.GetInts()) - set(saved["ints"]):
        parameters.RemInt(name)
    for name in set(parameters.GetFloats()) - set(saved["floats"]):
        parameters.RemFloat(name)
    for name, value in saved["ints"].items():
        parameters.SetInt(name, value)
    for name, value in saved["floats"].items():
        parameters.SetFloat(name, value)
