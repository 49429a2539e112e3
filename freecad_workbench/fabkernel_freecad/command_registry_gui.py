"""Registers the workbench's commands so that a missing package disables one command, not the workbench.

Each Gui module of :data:`capabilities.COMMANDS` is imported on its own: one
whose import fails (its kernel code needs a package that is not installed,
e.g. manifold3d or build123d) gets stand-in commands with the same names and
icons; the others register theirs through :func:`add_command`, which checks
the command's packages again when it runs (the extras' packages are imported
only then). Either way a command that can't run says, in the report view,
which package it needs and how to install it. Command names never change:
toolbars and macros refer to them.
"""

from __future__ import annotations

import importlib

import FreeCAD
import FreeCADGui

from fabkernel_freecad import capabilities
from fabkernel_freecad.common_gui import icon_path, log_error, report_error

UNAVAILABLE_TOOLTIP = "Not available"
"""Heads the tooltip of a command whose packages are missing, before the message."""


def _with_message(resources: dict, message: str | None) -> dict:
    """``resources`` with ``message`` appended to its tooltip (unchanged if None)."""
    if message is None:
        return resources
    return {**resources, "ToolTip": f"{resources.get('ToolTip', '')}\n\n{UNAVAILABLE_TOOLTIP}: {message}".strip()}


class GuardedCommand:
    """A command that checks its capability's packages before it runs.

    Its menu text, icon and when it is active are the wrapped command's; if
    a package is missing, running it reports :func:`capabilities.missing_message`
    instead (the wrapped command never starts) and its tooltip says so.
    """

    def __init__(self, name: str, command):
        self.name = name
        self.command = command

    def GetResources(self):
        return _with_message(self.command.GetResources(), capabilities.missing_message(self.name))

    def IsActive(self):
        return self.command.IsActive()

    def Activated(self, *arguments):
        message = capabilities.missing_message(self.name)
        if message is not None:
            report_error("FabKernel", message)
            return None
        return self.command.Activated(*arguments)


class UnavailableCommand:
    """Stands in for a command whose Gui module could not be imported; running it says why.

    Always active, so the user can click it and read what to install.
    """

    def __init__(self, name: str, reason: str):
        self.name = name
        self.reason = reason

    def GetResources(self):
        title = capabilities.COMMANDS[self.name].title
        return _with_message({"Pixmap": icon_path(self.name), "MenuText": title, "ToolTip": title}, self.reason)

    def IsActive(self):
        return True

    def Activated(self, *arguments):
        report_error("FabKernel", self.reason)


def add_command(name: str, command) -> None:
    """Register ``command`` as FreeCAD command ``name`` (a key of :data:`capabilities.COMMANDS`), guarded."""
    if name not in capabilities.COMMANDS:
        raise ValueError(f"name = {name!r}: must be one of {sorted(capabilities.COMMANDS)}; add it to capabilities.COMMANDS")
    FreeCADGui.addCommand(name, GuardedCommand(name, command))


def unavailable_reason(command_name: str, error: ImportError) -> str:
    """Why ``command_name``'s Gui module failed to import: the missing packages and how to get them.

    Falls back to the import error itself when no package of its capability
    is missing (a broken install or a package this table does not know).
    """
    message = capabilities.missing_message(command_name)
    if message is not None:
        return message
    if isinstance(error, ModuleNotFoundError) and error.name:
        module = error.name.partition(".")[0]
        title = capabilities.COMMANDS[command_name].title
        return f"{title} needs {capabilities.distribution_of(module)}, which is not installed. {capabilities.install_advice((module,))}"
    return f"{capabilities.COMMANDS[command_name].title} can't be loaded ({error}); {capabilities.INSTALL_SCRIPT_HINT}"


def register_commands() -> list[str]:
    """Register every command of :data:`capabilities.COMMANDS`, usable or stand-in; return the stand-ins' names."""
    stand_ins = []
    for module_name in dict.fromkeys(command.gui_module for command in capabilities.COMMANDS.values()):
        names = [name for name, command in capabilities.COMMANDS.items() if command.gui_module == module_name]
        try:
            module = importlib.import_module(f"fabkernel_freecad.{module_name}")
        except ImportError as error:
            for name in names:
                FreeCADGui.addCommand(name, UnavailableCommand(name, unavailable_reason(name, error)))
            stand_ins.extend(names)
            if capabilities.missing_message(names[0]) is None:  # not a missing package: a broken install or a bug
                log_error("FabKernel", unavailable_reason(names[0], error))
            continue
        module.register_commands()
    for line in capabilities.unavailable_summary():
        FreeCAD.Console.PrintWarning(f"FabKernel: {line}\n")
    return stand_ins
