"""Run by ``test_missing_packages.py`` in a fresh ``freecadcmd``: the workbench with some packages hidden.

The top-level modules in ``$FABKERNEL_HIDDEN_MODULES`` (comma-separated) are
hidden before anything of the workbench but Init.py's environment is imported:
a None in ``sys.modules``, so ``find_spec`` says "not installed" and ``import``
raises ModuleNotFoundError, as for a package that was never installed. Then it
imports the App modules, registers the commands (into a dict: headless FreeCAD
has no command registry), runs each command that can't work, builds what
``$FABKERNEL_PROBE_STEPS`` names (a hinge, a castability analysis, a castable
mesh, ribs) and writes what it saw as JSON
to ``$FABKERNEL_PROBE_REPORT``. Not a test module itself (no ``test_`` prefix).
"""

from __future__ import annotations

import json
import os
import sys
import traceback

import FreeCAD
import FreeCADGui

HIDDEN = tuple(name for name in os.environ.get("FABKERNEL_HIDDEN_MODULES", "").split(",") if name)
STEPS = tuple(name for name in os.environ.get("FABKERNEL_PROBE_STEPS", "").split(",") if name)
"""What to build after registering the commands: of "hinge", "analysis", "castable", "ribs"."""
REPORT_PATH = os.environ["FABKERNEL_PROBE_REPORT"]
APP_MODULES = (
    "joint_features",
    "joined_parts",
    "split_bodies",
    "print_export",
    "castability_analysis",
    "mold_box_feature",
    "castable_feature",
    "shell_ribs_feature",
)
"""The App-side modules a saved document's proxies name."""
SHELF = (80.0, 38.0)
"""mm: the Part::Plane shelf reinforced with ribs (thesis Fig. 3.24), supported on its short edges."""
BOX = (20.0, 10.0, 10.0)
"""mm: the box analysed and made castable."""


def preloaded() -> list[str]:
    """Modules already imported that would defeat the hiding: the hidden ones, the kernel's, the workbench's."""
    allowed = {"fabkernel_freecad", "fabkernel_freecad.environment", "kernel"}
    return sorted(
        name
        for name, module in sys.modules.items()
        if module is not None
        and name not in allowed
        and (name.partition(".")[0] in HIDDEN or name.startswith(("kernel.", "fabkernel_freecad.")))
    )


class ConsoleRecorder:
    """Records what the workbench prints as errors and warnings, and still prints it."""

    def __init__(self):
        self.errors: list[str] = []
        self.warnings: list[str] = []
        self._print_error, self._print_warning = FreeCAD.Console.PrintError, FreeCAD.Console.PrintWarning
        FreeCAD.Console.PrintError = self._recorder(self.errors, self._print_error)
        FreeCAD.Console.PrintWarning = self._recorder(self.warnings, self._print_warning)

    @staticmethod
    def _recorder(lines, printer):
        def record(text):
            lines.append(str(text))
            printer(text)

        return record

    def take(self) -> tuple[list[str], list[str]]:
        """The errors and warnings since the last call."""
        taken = (list(self.errors), list(self.warnings))
        self.errors.clear()
        self.warnings.clear()
        return taken


def step(report: dict, key: str, action) -> None:
    """``report[key] = action()``, or the exception's type, text and traceback."""
    try:
        report[key] = action()
    except Exception as error:  # the report says what failed; the test asserts on it
        report[key] = {"exception": f"{type(error).__name__}: {error}", "traceback": traceback.format_exc()}


def import_app_modules() -> dict[str, str]:
    results = {}
    for name in APP_MODULES:
        try:
            __import__(f"fabkernel_freecad.{name}")
            results[name] = "ok"
        except ImportError as error:
            results[name] = f"{type(error).__name__}: {error}"
    return results


def register_commands(console: ConsoleRecorder) -> dict:
    """Register the workbench's commands into a dict and run each one that says it can't work."""
    from fabkernel_freecad import capabilities, command_registry_gui

    registry = {}
    FreeCADGui.addCommand = registry.__setitem__  # headless FreeCAD has no command registry
    stand_ins = command_registry_gui.register_commands()
    errors, warnings = console.take()
    commands = {}
    for name, command in registry.items():
        entry = {
            "kind": type(command).__name__,
            "wraps": type(getattr(command, "command", None)).__name__,
            "missing": capabilities.missing_message(name),
            "tooltip": command.GetResources().get("ToolTip", ""),
        }
        if entry["missing"] is not None or name in stand_ins:
            command.Activated()
            entry["activated_errors"], _ = console.take()
        commands[name] = entry
    return {"stand_ins": stand_ins, "errors": errors, "warnings": warnings, "commands": commands}


def hinge(doc) -> dict:
    from fabkernel_freecad import joint_features

    joint = joint_features.make_hinge(doc)
    doc.recompute()
    return {"state": list(joint.State), "solids": len(joint.Shape.Solids), "valid": joint.Shape.isValid()}


def add_box(doc, name: str):
    box = doc.addObject("Part::Box", name)
    box.Length, box.Width, box.Height = BOX
    doc.recompute()
    return box


def analysis(doc) -> dict:
    from fabkernel_freecad import castability_analysis

    result = castability_analysis.make_castability_analysis(doc, add_box(doc, "AnalysedBox"))
    doc.recompute()
    return {"state": list(result.State), "energy": result.Energy, "castable": result.Castable}


def castable(doc) -> dict:
    from fabkernel_freecad import castable_feature

    try:
        castable_feature.castable_mesh(add_box(doc, "CastBox"), plane=(0.0, 0.0, 1.0, BOX[2] / 2))
    except Exception as error:
        return {"exception": type(error).__name__, "message": str(error)}
    return {"exception": None}


def ribs(doc, console: ConsoleRecorder) -> dict:
    from fabkernel_freecad import shell_ribs_feature

    plane = doc.addObject("Part::Plane", "Shelf")
    plane.Length, plane.Width = SHELF
    doc.recompute()
    console.take()
    feature = shell_ribs_feature.make_shell_ribs(
        doc, plane, ShellThickness=0.5, MeshSize=2.5, SupportElements=[(plane, ("Edge1", "Edge3"))]
    )
    doc.recompute()
    errors, _ = console.take()
    return {"state": list(feature.State), "status": feature.getStatusString(), "errors": errors}


def main() -> None:
    report = {"hidden": list(HIDDEN), "preloaded": preloaded()}
    for name in HIDDEN:
        sys.modules[name] = None
    console = ConsoleRecorder()
    report["imports"] = import_app_modules()
    step(report, "registration", lambda: register_commands(console))
    doc = FreeCAD.newDocument("MissingPackages")
    actions = {"hinge": lambda: hinge(doc), "analysis": lambda: analysis(doc), "castable": lambda: castable(doc), "ribs": lambda: ribs(doc, console)}
    for name in STEPS:
        step(report, name, actions[name])
    with open(REPORT_PATH, "w") as stream:
        json.dump(report, stream, indent=1)


try:
    main()
finally:
    sys.stdout.flush()
    os._exit(0)
