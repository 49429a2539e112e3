"""GUI smoke test of the FabKernel workbench: every command, its task panel and its preferences.

Run under Xvfb (``freecad_tests/run_gui_smoke.sh`` does this)::

    QTWEBENGINE_DISABLE_SANDBOX=1 xvfb-run -a -s "-screen 0 1280x1024x24" \\
        freecad freecad_tests/gui_smoke.py

Writes into ``$FABKERNEL_GUI_OUTPUT`` (default ``/tmp/fabkernel_gui``):
``report.json`` (each step: ok, messages, errors; ``"passed"``),
``status.txt`` ("passed" or "failed", as FreeCAD's exit status does not
carry the result), ``screenshot.png`` (the 3D view, isometric) and
``print.stl`` (export for print), and pictures of the task panels
(``panel_<joint>.png``, ``panel_error.png``, ``panel_castability.png``,
``panel_mold.png``, ``panel_castable.png``, ``panel_ribs.png``), of the mold
preview (``mold_preview.png``), the castable result's (``castable_preview.png``)
and the reinforced shelf's (``ribs_preview.png``), of
the preferences page (``preferences.png``) and of the reopened document
(``reopened.png``). Then it quits FreeCAD.

A step fails if it raises, or if an error reaches FreeCAD's console while it
runs (a Python ``FreeCAD.Console.PrintError`` call, or a red line in the
report view, where FreeCAD's C++ side reports exceptions in commands), unless
the step expects that error. At the end no object may be "Invalid". Message
boxes are off (``FABKERNEL_NO_DIALOGS=1``), and the one modal dialog opened
(Preferences) is driven and closed by a timer.
"""

from __future__ import annotations

import json
import os
import traceback
from pathlib import Path

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

OUTPUT_DIR = Path(os.environ.get("FABKERNEL_GUI_OUTPUT", "/tmp/fabkernel_gui"))
WORKBENCH = "FabKernelWorkbench"
CREATE_COMMANDS = {"hinge": "FabKernel_Hinge", "ball_socket": "FabKernel_BallSocket", "slider": "FabKernel_Slider"}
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
CASTABILITY_COMMAND = "FabKernel_AnalyzeCastability"
MOLD_COMMAND = "FabKernel_TwoPieceMold"
CASTABLE_COMMAND = "FabKernel_MakeCastable"
RIBS_COMMAND = "FabKernel_ReinforceShell"
RIBS_SHELF = ((80.0, 38.0), (-280.0, -320.0, 0.0))
"""Size (mm) and placement base (mm) of the Part::Plane shelf reinforced with ribs (thesis Fig. 3.24)."""
RIBS_SUPPORTS = ("Edge1", "Edge3")
"""The shelf's short edges (x = 0 and x = 80 in its frame), picked as supports."""
RIBS_MESH_SIZE = "2.5 mm"
"""Typed into the panel (the Mefisto mesh of the shelf: ~1,700 triangles; the default 1.6 mm: ~1,900)."""
CASTABLE_BAR = ((40.0, 6.0, 6.0), 30.0, (-280.0, -160.0, 0.0))
"""Size (mm, centred), tilt about y (degrees) and placement base (mm) of the bar made castable
(seed 000 Fig. 8); the base is in x and y only, so the cut plane z = 0 goes through its centre."""
CASTABLE_TOLERANCE = 0.01
"""tau typed into the Make castable panel (the default 0.02 is left to the App tests)."""
CHEVRON = ((24.0, 6.0, 6.0), 10.0, (-380.0, -160.0, 0.0))
"""Arm size (mm), arm centres at x = +-this (mm) and base (mm) of the chevron whose loop is stopped."""
MOLD_FIGURINE_BASE = (-280.0, 0.0, 0.0)
"""mm: placement of the figurine the mold is made of, left of the castability objects."""
MOLD_WALL = "10 mm"
"""The wall typed into the mold panel before Preview."""
CASTABILITY_BOX = ((30.0, 40.0, 20.0), (-185.0, -20.0, 0.0))
"""Size and base (mm) of the solid analysed in the GUI test, left of the joints."""
CASTABILITY_SPHERE = (10.0, 40, (-155.0, 110.0, 10.0))
"""Radius (mm), sampling and centre (mm) of the mesh sphere analysed in the GUI test."""
RED_PIXELS_SHOWN = 20
"""Fewest red pixels (every other pixel sampled) of the sphere's violating triangles in an 800x600 view."""
BOX_SIZE = (30.0, 40.0, 10.0)
"""Length, width, height of each test part, mm; part B sits at +x of part A, touching."""
INTERFACE_EDGE = "Edge6"
"""Part A's top edge on the face it shares with part B: (30, 0, 10)-(30, 40, 10) in A's frame."""
INTERFACE_VERTEX = "Vertex6"
"""Part A's corner (30, 0, 10) on the shared face."""
LENGTH_TOLERANCE = 1e-9
"""Tolerance of point and direction comparisons, mm (unit vectors: dimensionless)."""
OUTPUT_FILES = (
    "report.json",
    "status.txt",
    "screenshot.png",
    "print.stl",
    "joints.FCStd",
    "preferences.png",
    "panel_error.png",
    "panel_castability.png",
    "panel_mold.png",
    "mold_preview.png",
    "panel_castable.png",
    "castable_preview.png",
    "panel_ribs.png",
    "ribs_preview.png",
    "reopened.png",
)

os.environ["FABKERNEL_NO_DIALOGS"] = "1"


def process_events() -> None:
    """Let Qt deliver posted events (report view lines, deferred deletes, repaints)."""
    for _ in range(3):
        QtGui.QApplication.processEvents()


def require(condition, message: str) -> None:
    """Raise AssertionError(message) unless ``condition`` holds."""
    if not condition:
        raise AssertionError(message)


class ErrorWatch:
    """Collects the errors FreeCAD shows while a step runs.

    Two sources: calls of ``FreeCAD.Console.PrintError`` from Python (the
    function is wrapped during the test; FreeCAD 0.20 has no Python console
    observer), and new lines in the report view drawn in the error colour
    (FreeCAD's C++ side reports exceptions in commands and recomputes there).
    """

    def __init__(self):
        self.original_print_error = FreeCAD.Console.PrintError
        self.console_errors = []
        self.report_view = FreeCADGui.getMainWindow().findChild(QtGui.QTextEdit, "Report view")
        self.error_colour = self._error_colour()
        process_events()
        self.seen_blocks = self._block_count()

    @staticmethod
    def _error_colour() -> str:
        packed = FreeCAD.ParamGet("User parameter:BaseApp/Preferences/OutputWindow").GetUnsigned("colorError", 0xFF000000)
        return QtGui.QColor((packed >> 24) & 0xFF, (packed >> 16) & 0xFF, (packed >> 8) & 0xFF).name()

    def _block_count(self) -> int:
        return self.report_view.document().blockCount() if self.report_view is not None else 0

    def start(self) -> None:
        FreeCAD.Console.PrintError = self._record

    def stop(self) -> None:
        FreeCAD.Console.PrintError = self.original_print_error

    def _record(self, text) -> None:
        self.console_errors.append(str(text).rstrip())
        self.original_print_error(text)

    def _new_report_errors(self) -> list[str]:
        if self.report_view is None:
            return []
        document = self.report_view.document()
        errors = []
        for number in range(self.seen_blocks, document.blockCount()):
            block = document.findBlockByNumber(number)
            colours = {format_range.format.foreground().color().name() for format_range in block.layout().formats()}
            if self.error_colour in colours and block.text().strip():
                errors.append(block.text().strip())
        self.seen_blocks = document.blockCount()
        return errors

    def take(self) -> dict[str, list[str]]:
        """The errors since the last call, by source."""
        process_events()
        taken = {"console": self.console_errors, "report_view": self._new_report_errors()}
        self.console_errors = []
        return taken


# --- the GUI, as a user reaches it -------------------------------------------------------


def task_form(name: str = "JointTaskPanel"):
    """The form widget of the task panel ``name`` shown in the task view, or None."""
    forms = [form for form in FreeCADGui.getMainWindow().findChildren(QtGui.QWidget, name) if form.isVisible()]
    require(len(forms) <= 1, f"{len(forms)} {name} panels are visible")
    return forms[0] if forms else None


def castability_form():
    """The castability task panel's form widget shown in the task view, or None."""
    return task_form("CastabilityTaskPanel")


def mold_form():
    """The two-piece mold task panel's form widget shown in the task view, or None."""
    return task_form("TwoPieceMoldTaskPanel")


def castable_form():
    """The Make castable task panel's form widget shown in the task view, or None."""
    return task_form("MakeCastableTaskPanel")


def ribs_form():
    """The Reinforce shell task panel's form widget shown in the task view, or None."""
    return task_form("ReinforceShellTaskPanel")


def scene_nodes(name: str) -> int:
    """Coin nodes named ``name`` in the active 3D view's scene graph."""
    from pivy import coin

    search = coin.SoSearchAction()
    search.setName(coin.SbName(name))
    search.setInterest(coin.SoSearchAction.ALL)
    search.apply(FreeCADGui.ActiveDocument.ActiveView.getSceneGraph())
    return search.getPaths().getLength()


def fit_onto(name: str) -> None:
    """Zoom the active view onto the first Coin node named ``name`` (a preview is no document object)."""
    from pivy import coin

    search = coin.SoSearchAction()
    search.setName(coin.SbName(name))
    search.apply(FreeCADGui.ActiveDocument.ActiveView.getSceneGraph())
    path = search.getPath()
    require(path is not None, f"no node {name} to zoom onto")
    viewer = FreeCADGui.ActiveDocument.ActiveView.getViewer()
    viewer.getSoRenderManager().getCamera().viewAll(path, viewer.getSoRenderManager().getViewportRegion())
    process_events()


def mold_preview_nodes() -> int:
    """Coin nodes of the two-piece mold preview in the active 3D view's scene graph."""
    from fabkernel_freecad import mold_box_gui

    return scene_nodes(mold_box_gui.PREVIEW_NODE_NAME)


def click_on(document, obj, point) -> None:
    """Add to the selection what a click on the screen pixel of ``point`` (mm) picks, as a
    user's Ctrl+click does: ``obj`` with the picked sub-element and the surface point."""
    view = FreeCADGui.ActiveDocument.ActiveView
    x, y = view.getPointOnScreen(FreeCAD.Vector(*point))
    info = view.getObjectInfo((int(round(x)), int(round(y))))
    require(info is not None and info.get("Object") == obj.Name, f"a click at {point} picks {info}, not {obj.Name}")
    FreeCADGui.Selection.addSelection(document.Name, obj.Name, info.get("Component", ""), info["x"], info["y"], info["z"])


def click_task_button(form, which) -> None:
    """Click OK or Cancel (``QtGui.QDialogButtonBox.Ok`` / ``.Cancel``) of the task view holding ``form``."""
    widget = form.parentWidget()
    while widget is not None:
        for buttons in widget.findChildren(QtGui.QDialogButtonBox):
            button = buttons.button(which)
            if button is not None and button.isVisible():
                button.click()
                process_events()
                return
        widget = widget.parentWidget()
    raise AssertionError("no task view button box around the task panel")


def type_value(form, property_name: str, text: str) -> None:
    """Type ``text`` ("6 mm") into a panel field and finish editing, as a user would."""
    widget = form.findChild(QtGui.QAbstractSpinBox, property_name)
    require(widget is not None, f"no field {property_name} in the panel")
    widget.lineEdit().setText(text)
    widget.editingFinished.emit()
    process_events()


def command_active(command_name: str) -> bool:
    return FreeCADGui.Command.get(command_name).isActive()


def select(document, *picks) -> None:
    """Replace the selection by ``(object, subelement or "")`` picks, in order."""
    FreeCADGui.Selection.clearSelection()
    for obj, subelement in picks:
        FreeCADGui.Selection.addSelection(document.Name, obj.Name, subelement)


def input_values(obj) -> dict[str, object]:
    """Every input and switch value of a joint (mm, degrees, bool), its placement matrix
    and its shape volume (mm^3), as plain numbers for exact comparison."""
    spec = obj.Proxy.spec
    names = [name for name, _ in spec.inputs] + ([spec.limit_switch[0]] if spec.limit_switch else [])
    values = {name: getattr(getattr(obj, name), "Value", getattr(obj, name)) for name in names}
    values["Placement"] = tuple(obj.Placement.toMatrix().A)
    values["Volume"] = obj.Shape.Volume
    return values


def object_names(document) -> list[str]:
    return sorted(obj.Name for obj in document.Objects)


# --- the steps ---------------------------------------------------------------------------


class Smoke:
    """The steps, sharing one document."""

    def __init__(self):
        self.document = None
        self.joints = {}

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

    # --- castability ---------------------------------------------------------------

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

    # --- two-piece mold ------------------------------------------------------------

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
        from kernel.casting.mold.box import MoldBox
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

    # --- make castable ---------------------------------------------------------------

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

    # --- reinforce shell -------------------------------------------------------------

    def reinforce_shelf(self):
        from fabkernel_freecad import shell_ribs_feature, shell_ribs_gui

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
        form.findChild(QtGui.QComboBox, "LoadKind").setCurrentIndex(shell_ribs_feature.LOAD_KINDS.index(shell_ribs_feature.TOTAL_FORCE))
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


def _shown(value) -> str:
    return value.UserString if hasattr(value, "UserString") else str(value)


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


def steps(smoke: Smoke) -> list[tuple[str, object, str | None]]:
    """(name, function, the error it must log or None) in running order."""
    return [
        ("activate workbench", smoke.activate_workbench, None),
        ("new document", smoke.new_document, None),
        ("FabKernel_Hinge + OK", lambda: smoke.create_and_accept("hinge", "Radius", "6 mm"), None),
        ("FabKernel_BallSocket + OK", lambda: smoke.create_and_accept("ball_socket", "PinLength", "14 mm"), None),
        ("FabKernel_Slider + OK", lambda: smoke.create_and_accept("slider", "Length", "50 mm"), None),
        ("FabKernel_Slider + Cancel", smoke.create_and_cancel, None),
        ("edit hinge + Cancel", smoke.edit_and_cancel, None),
        ("edit ball socket + OK, undo, redo", smoke.edit_and_accept, None),
        ("kernel error shown in the panel", smoke.error_in_panel, "pin wall too thin"),
        ("place the joints apart", smoke.spread_joints, None),
        ("FabKernel_AttachHinge", lambda: smoke.attach("FabKernel_AttachHinge", INTERFACE_EDGE, 0.0), None),
        ("FabKernel_AttachSlider", lambda: smoke.attach("FabKernel_AttachSlider", INTERFACE_EDGE, 80.0), None),
        ("FabKernel_AttachBallSocket", lambda: smoke.attach("FabKernel_AttachBallSocket", INTERFACE_VERTEX, 160.0), None),
        ("FabKernel_AttachHinge on parts apart fails", smoke.attach_failure, "Attach hinge: "),
        ("edge axis of a circle and a line", smoke.circle_axis, None),
        ("FabKernel_SplitBodies", smoke.split_bodies, None),
        ("FabKernel_ExportForPrint", smoke.export_for_print, None),
        ("FabKernel_AnalyzeCastability on a box + Find optimal plane + OK", smoke.castability_box_plane, None),
        ("FabKernel_AnalyzeCastability on a mesh, live edit, optimal directions + Cancel", smoke.castability_mesh_cancel, None),
        ("FabKernel_AnalyzeCastability on a mesh, tilted d1 + OK", smoke.castability_mesh_accept, None),
        ("edit castability analysis + Cancel", smoke.castability_edit_cancel, None),
        ("delete a castability analysis", smoke.castability_delete, None),
        ("FabKernel_AnalyzeCastability on an open mesh fails", smoke.castability_open_mesh, "not closed"),
        ("FabKernel_TwoPieceMold on the figurine: Preview + OK, undo, redo", smoke.mold_preview_and_accept, None),
        ("FabKernel_TwoPieceMold on given planes: preview, refused, preview + Cancel", smoke.mold_refused_and_cancel, "not castable"),
        ("FabKernel_MakeCastable on the tilted bar: pins, weights, Run + OK, undo, redo", smoke.castable_bar_accept, None),
        ("FabKernel_MakeCastable on a chevron: Run, Stop after a run + Cancel", smoke.castable_stop_and_cancel, None),
        ("FabKernel_ReinforceShell on a shelf: supports, load, Run + OK, undo, redo", smoke.reinforce_shelf, None),
        ("preferences page", smoke.preferences_page, None),
        ("screenshot", smoke.screenshot, None),
        ("save, reopen, edit + Cancel", smoke.save_and_reopen, None),
        ("final state", smoke.final_state, None),
    ]


def close_open_panel() -> None:
    """Cancel a task panel a failed step left open, so that later steps can run."""
    for form in (task_form(), castability_form(), mold_form(), castable_form(), ribs_form()):
        if form is not None:
            click_task_button(form, QtGui.QDialogButtonBox.Cancel)


def run_step(watch: ErrorWatch, name: str, function, expected_error: str | None) -> dict:
    """Run one step; it fails if it raises, if it logs an error it does not expect,
    or if it expects an error (a text the logged errors must contain) and none shows."""
    record = {"step": name, "ok": True, "messages": [], "error": None}
    try:
        record["messages"] = function() or []
    except Exception as error:
        record["ok"] = False
        record["error"] = f"{type(error).__name__}: {error}"
        record["traceback"] = traceback.format_exc()
        close_open_panel()
    errors = watch.take()
    record["console_errors"], record["report_view_errors"] = errors["console"], errors["report_view"]
    logged = errors["console"] + errors["report_view"]
    if expected_error and not any(expected_error in line for line in logged):
        record["ok"], record["error"] = False, record["error"] or f"expected an error with {expected_error!r}, none was shown"
    if logged and not expected_error:
        record["ok"], record["error"] = False, record["error"] or "errors were logged"
    return record


def write_results(records: list[dict], failure: str | None, watch: ErrorWatch | None) -> bool:
    """Write report.json and status.txt; return whether every step passed."""
    passed = failure is None and bool(records) and all(record["ok"] for record in records)
    report = {
        "passed": passed,
        "freecad": ".".join(FreeCAD.Version()[:3]),
        "output": str(OUTPUT_DIR),
        "report_view_watched": watch is not None and watch.report_view is not None,
        "failure": failure,
        "steps": records,
    }
    (OUTPUT_DIR / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (OUTPUT_DIR / "status.txt").write_text("passed\n" if passed else "failed\n")
    return passed


def run() -> None:
    """Run every step, write the results and quit FreeCAD, whatever happens."""
    records, failure = [], None
    watch = None
    try:
        watch = ErrorWatch()
        watch.start()
        smoke = Smoke()
        for name, function, expected_error in steps(smoke):
            records.append(run_step(watch, name, function, expected_error))
            FreeCAD.Console.PrintMessage(f"gui_smoke: {name}: {'ok' if records[-1]['ok'] else 'FAILED'}\n")
    except Exception:
        failure = traceback.format_exc()
    finally:
        if watch is not None:
            watch.stop()
        passed = write_results(records, failure, watch)
        print(f"gui_smoke: {'passed' if passed else 'failed'}; report in {OUTPUT_DIR / 'report.json'}", flush=True)
        QtCore.QTimer.singleShot(0, QtGui.QApplication.instance().quit)


OUTPUT_DIR.mkdir(parents=True, exist_ok=True)
for stale in OUTPUT_FILES + tuple(f"panel_{joint_name}.png" for joint_name in CREATE_COMMANDS):
    (OUTPUT_DIR / stale).unlink(missing_ok=True)
QtCore.QTimer.singleShot(0, run)
