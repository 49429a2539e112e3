"""How a command tells the user what went wrong, and that it is busy.

Gui side, free of the kernel (every command module imports it, including a
command whose packages are missing). Errors go to the report view and, unless
``FABKERNEL_NO_DIALOGS=1`` (the GUI smoke test), to a message box.
"""

from __future__ import annotations

import contextlib
import os

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

NO_DIALOGS_VARIABLE = "FABKERNEL_NO_DIALOGS"
"""Environment variable: "1" sends errors to the report view only, never a modal message box."""


def dialogs_enabled() -> bool:
    """False when ``$FABKERNEL_NO_DIALOGS`` is "1": errors then go to the report view only."""
    return os.environ.get(NO_DIALOGS_VARIABLE) != "1"


def report_error(title: str, error: Exception | str) -> None:
    """Show ``error`` in the report view and, when dialogs are enabled, in a message box."""
    FreeCAD.Console.PrintError(f"{title}: {error}\n")
    if dialogs_enabled():
        QtGui.QMessageBox.warning(FreeCADGui.getMainWindow(), title, str(error))


@contextlib.contextmanager
def wait_cursor():
    """Show the wait cursor while the block runs."""
    QtGui.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
    try:
        yield
    finally:
        QtGui.QApplication.restoreOverrideCursor()
