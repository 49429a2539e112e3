"""What the GUI smoke steps share: the output folder, the error watch, and the GUI as a user
reaches it (task panels, clicks, typed values, the selection)."""

from __future__ import annotations

import os
from pathlib import Path

import FreeCAD
import FreeCADGui
from PySide import QtGui

OUTPUT_DIR = Path(os.environ.get("FABKERNEL_GUI_OUTPUT", "/tmp/fabkernel_gui"))
CREATE_COMMANDS = {"hinge": "FabKernel_Hinge", "ball_socket": "FabKernel_BallSocket", "slider": "FabKernel_Slider"}
INTERFACE_EDGE = "Edge6"
"""Part A's top edge on the face it shares with part B: (30, 0, 10)-(30, 40, 10) in A's frame."""
INTERFACE_VERTEX = "Vertex6"
"""Part A's corner (30, 0, 10) on the shared face."""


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
