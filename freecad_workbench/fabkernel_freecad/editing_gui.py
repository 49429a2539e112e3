"""Bases for objects edited in a task panel (Gui side): their view providers and panels.

:class:`EditableViewProvider` gives the object an "Edit <label>" context-menu
entry and double-click editing, and closes the task panel when editing ends.
Subclasses set :attr:`edit_object` (the module's function that opens the
panel in a transaction) and implement ``setEdit`` and ``getIcon``.
:class:`TransactionTaskPanel` is the panel that edits the object live inside
a document transaction, committed on OK and aborted on Cancel.
"""

from __future__ import annotations

import FreeCADGui
from PySide import QtGui

from fabkernel_freecad.panel_widgets_gui import kernel_error_label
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


class TransactionTaskPanel:
    """Base of a task panel editing ``obj`` live inside a document transaction.

    The panel runs in the document's pending transaction (a create command
    opens one) and opens "Edit <label>" if there is none, as when editing from
    the tree. Subclasses lay out :attr:`form`, add :attr:`error_label` (the
    kernel's message while the last recompute failed) to it and implement
    ``_show_state``. OK commits the transaction; Cancel aborts it, so a new
    object disappears and an edited one gets its old values back, and shows
    ``hidden_sources`` again.
    """

    def __init__(self, obj, hidden_sources=()):
        self.obj = obj
        self.document = obj.Document
        self.hidden_sources = list(hidden_sources)
        if not self.document.HasPendingTransaction:
            self.document.openTransaction(f"Edit {obj.Label}")
        self.error_label = kernel_error_label()

    def failed(self) -> bool:
        """True while the object's last recompute failed (it keeps its last good results)."""
        return "Invalid" in self.obj.State

    def _show_error(self) -> None:
        """Show the object's status message in :attr:`error_label` while it is failed, else hide the label."""
        self.error_label.setText(self.obj.getStatusString() if self.failed() else "")
        self.error_label.setVisible(self.failed())

    def accept(self):
        """Commit the transaction and close; refused (the panel stays) while the object is in error."""
        self.document.recompute()
        if self.failed():
            self._show_state()
            return False
        self.document.commitTransaction()
        FreeCADGui.getDocument(self.document.Name).resetEdit()
        return True

    def reject(self):
        """Abort the transaction (a new object disappears, an edited one gets its old values),
        show the hidden sources again and close."""
        object_name = self.obj.Name
        self.document.abortTransaction()
        for source in self.hidden_sources:
            if self.document.getObject(source.Name) is not None:
                source.Visibility = True
        restored = self.document.getObject(object_name)
        if restored is not None and "Invalid" in restored.State:
            restored.touch()
        self.document.recompute()
        FreeCADGui.getDocument(self.document.Name).resetEdit()
        return True


def single_selection(accepts):
    """The one selected object if ``accepts(object)``, else None (commands on a selected mesh or solid)."""
    selection = FreeCADGui.Selection.getSelection()
    if len(selection) != 1 or not accepts(selection[0]):
        return None
    return selection[0]
