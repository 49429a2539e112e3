"""What every FabKernel command and panel shares on the Gui side: icons and resource
paths, error reporting, the wait cursor, progress, and the face-coloured mesh view.

Free of the kernel: InitGui and every command, whether or not its packages
are installed, import it. Errors go to the report view and, unless
``FABKERNEL_NO_DIALOGS=1`` (the GUI smoke test), to a message box. Progress
is the kernel's ``progress(done, total, message)`` callback shown either by
FreeCAD's status-bar indicator (:class:`ProgressBar`, which blocks mouse
presses while it runs) or by a panel that stays live (:class:`LiveProgress`).
"""

from __future__ import annotations

import contextlib
import os

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from fabkernel_freecad.stateless import StatelessProxy

RESOURCES_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "Resources")
"""The workbench's ``Resources`` folder, beside this package."""
NO_DIALOGS_VARIABLE = "FABKERNEL_NO_DIALOGS"
"""Environment variable: "1" sends errors to the report view only, never a modal message box."""
RUNNING_CURSOR = QtCore.Qt.BusyCursor
"""Arrow with an hourglass: busy, but the panel (Stop) can still be clicked."""


# --- resources ---------------------------------------------------------------------------


def resource_path(*parts: str) -> str:
    """Absolute path of a file under the workbench's ``Resources`` folder."""
    return os.path.join(RESOURCES_DIR, *parts)


def icon_path(name: str) -> str:
    """Path of ``Resources/icons/<name>.svg``."""
    return resource_path("icons", f"{name}.svg")


# --- errors and the wait cursor ---------------------------------------------------------


def dialogs_enabled() -> bool:
    """False when ``$FABKERNEL_NO_DIALOGS`` is "1": errors then go to the report view only."""
    return os.environ.get(NO_DIALOGS_VARIABLE) != "1"


def log_error(title: str, error: Exception | str) -> None:
    """Write ``title: error`` to the report view (a panel shows the error itself)."""
    FreeCAD.Console.PrintError(f"{title}: {error}\n")


def report_error(title: str, error: Exception | str) -> None:
    """Show ``error`` in the report view and, when dialogs are enabled, in a message box."""
    log_error(title, error)
    if dialogs_enabled():
        QtGui.QMessageBox.warning(FreeCADGui.getMainWindow(), title, str(error))


@contextlib.contextmanager
def wait_cursor(cursor=QtCore.Qt.WaitCursor):
    """Show ``cursor`` (the wait cursor) while the block runs."""
    QtGui.QApplication.setOverrideCursor(cursor)
    try:
        yield
    finally:
        QtGui.QApplication.restoreOverrideCursor()


# --- progress ----------------------------------------------------------------------------


class ProgressBar:
    """A kernel ``progress(done, total, message)`` callback driving FreeCAD's status-bar progress,
    and, with ``show_stage``, the stage in the status bar's message."""

    def __init__(self, title: str, show_stage: bool = False):
        self.title = title
        self.show_stage = show_stage
        self.indicator = None
        self.done = 0

    def __call__(self, done: int, total: int, message: str) -> None:
        if self.indicator is None:
            self.indicator = FreeCAD.Base.ProgressIndicator()
            self.indicator.start(f"{self.title}: {message}", total)
        for _ in range(done - self.done):
            self.indicator.next()
        self.done = done
        if self.show_stage:
            FreeCADGui.getMainWindow().statusBar().showMessage(f"{self.title}: {message}")

    def stop(self) -> None:
        if self.indicator is not None:
            self.indicator.stop()
            self.indicator = None
        if self.show_stage:
            FreeCADGui.getMainWindow().statusBar().clearMessage()


class LiveProgress:
    """A kernel ``progress(done, total, message)`` callback of a panel that runs the kernel
    itself, and the run: the panel's progress bar and status line, the main window's
    status bar; then Qt events are processed so the panel stays live (it repaints, and Stop
    can be clicked). FreeCAD's status-bar progress indicator is not used: while it runs,
    FreeCAD filters out mouse presses.

    ``panel`` has ``progress_bar``, ``show_status(text, error=False)`` and ``set_running(running)``;
    ``title`` (the command's) prefixes the status-bar and report-view messages.
    """

    def __init__(self, panel, title: str):
        self.panel = panel
        self.title = title

    def __call__(self, done: int, total: int, message: str) -> None:
        self.panel.progress_bar.setRange(0, total)
        self.panel.progress_bar.setValue(done)
        self.show_stage(message)
        FreeCADGui.getMainWindow().statusBar().showMessage(f"{self.title}: {message}")
        QtGui.QApplication.processEvents()

    def show_stage(self, message: str) -> None:
        """Show the stage ``message`` in the panel's status line."""
        self.panel.show_status(f"Running: {message}\u2026")

    def stop(self) -> None:
        """Clear the status-bar message."""
        FreeCADGui.getMainWindow().statusBar().clearMessage()

    def run(self, compute, errors: tuple):
        """``compute(self)`` with the panel set running and :data:`RUNNING_CURSOR`; its result, or
        None on one of ``errors``, whose message goes to the report view and the status line."""
        self.panel.set_running(True)
        try:
            with wait_cursor(RUNNING_CURSOR):
                return compute(self)
        except errors as error:
            log_error(self.title, error)
            self.panel.show_status(str(error), error=True)
            return None
        finally:
            self.stop()
            self.panel.set_running(False)


# --- the face-coloured mesh view -------------------------------------------------------


class FaceColoursViewProvider(StatelessProxy):
    """View provider proxy of a mesh drawn by FreeCAD's mesh view with per-face colouring
    from its ``FaceColors``; a double click opens the task panel of the object it shows.

    Subclasses set :attr:`owner_property` and :attr:`edit_owner` and implement ``getIcon``.
    """

    owner_property = None
    """Name of the mesh's link property to the object a double click edits."""
    edit_owner = None
    """``edit_owner(obj)``: opens the task panel of that object (a staticmethod in subclasses)."""

    def __init__(self, view_object):
        view_object.Proxy = self
        view_object.Coloring = True
        view_object.Lighting = "Two side"

    def attach(self, view_object):
        self.Object = view_object.Object
        # A reopened document restores Coloring before the mesh is drawn, so the
        # colours would not show: apply them once the restore is over.
        obj = view_object.Object
        QtCore.QTimer.singleShot(0, lambda: refresh_face_colours(obj.Document.Name, obj.Name))

    def getDisplayModes(self, view_object):
        return []  # the mesh view provider's own

    def getDefaultDisplayMode(self):
        return "Shaded"

    def updateData(self, obj, property_name):
        if property_name in ("FaceColors", "Mesh"):
            apply_face_colours(obj.ViewObject)

    def doubleClicked(self, view_object):
        owner = getattr(view_object.Object, self.owner_property)
        if owner is not None and owner.ViewObject is not None:
            self.edit_owner(owner)
        return True


def apply_face_colours(view_object) -> None:
    """Draw a colours mesh with its ``FaceColors`` (one per facet).

    FreeCAD's mesh view reads the colour list when ``Coloring`` turns on, not
    when the list changes, so it is switched off and on again.
    """
    obj = view_object.Object
    if len(obj.FaceColors) != obj.Mesh.CountFacets:
        return
    view_object.Coloring = False
    view_object.Coloring = True


def refresh_face_colours(document_name: str, object_name: str) -> None:
    """:func:`apply_face_colours` of a colours mesh, if it still exists."""
    document = FreeCAD.listDocuments().get(document_name)
    obj = document.getObject(object_name) if document is not None else None
    if obj is not None and obj.ViewObject is not None and hasattr(obj, "FaceColors"):
        apply_face_colours(obj.ViewObject)
