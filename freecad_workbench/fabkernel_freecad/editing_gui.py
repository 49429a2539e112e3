"""A base for view providers whose object is edited in a task panel (Gui side).

It gives the object an "Edit <label>" context-menu entry and double-click
editing, and closes the task panel when editing ends. Subclasses set
:attr:`edit_object` (the module's function that opens the panel in a
transaction) and implement ``setEdit`` and ``getIcon``.
"""

from __future__ import annotations

import FreeCADGui
from PySide import QtGui

from fabkernel_freecad.stateless import StatelessProxy


class EditableViewProvider(StatelessProxy):
    """View-provider proxy: context menu and double click open the object's task panel."""

    edit_object = None
    """``edit_object(obj)``: opens the task panel of ``obj`` (a staticmethod in subclasses)."""

    def setupContextMenu(self, view_object, menu):
        action = menu.addAction(QtGui.QIcon(self.getIcon()), f"Edit {view_object.Object.Label}")
        action.triggered.connect(lambda: self.edit_object(view_object.Object))
        return False

    def doubleClicked(self, view_object):
        self.edit_object(view_object.Object)
        return True

    def unsetEdit(self, view_object, mode=0):
        if mode != 0:
            return None
        FreeCADGui.Control.closeDialog()
        return True


def single_selection(accepts):
    """The one selected object if ``accepts(object)``, else None (commands on a selected mesh or solid)."""
    selection = FreeCADGui.Selection.getSelection()
    if len(selection) != 1 or not accepts(selection[0]):
        return None
    return selection[0]
