"""GUI smoke test of the FabKernel workbench: every command, its task panel and its preferences.

Run under Xvfb by ``freecad_tests/run_gui_smoke.sh`` (``freecad freecad_tests/gui_smoke.py``).
This file runs the steps in order and writes the results; the steps live in the
``gui_smoke_*.py`` modules beside it, by what they check. Writes into
``$FABKERNEL_GUI_OUTPUT`` (default ``/tmp/fabkernel_gui``) ``report.json`` (each
step: ok, messages, errors), ``status.txt`` ("passed" or "failed": FreeCAD's exit
status does not carry the result), ``screenshot.png`` and the pictures and files
of :data:`OUTPUT_FILES`; then it quits FreeCAD. A step fails if it raises, or if
an error reaches FreeCAD's console or report view while it runs, unless the step
expects that error. At the end no object may be "Invalid". Message boxes are off
(``FABKERNEL_NO_DIALOGS=1``); the one modal dialog (Preferences) is driven and
closed by a timer.
"""

from __future__ import annotations

import json
import os
import sys
import traceback

import FreeCAD
from PySide import QtCore, QtGui

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the step modules beside this file

from gui_smoke_castability import CastabilitySteps  # noqa: E402
from gui_smoke_castable import CastableSteps  # noqa: E402
from gui_smoke_joints import JointSteps  # noqa: E402
from gui_smoke_mold import MoldSteps  # noqa: E402
from gui_smoke_ribs import RibsSteps  # noqa: E402
from gui_smoke_support import (  # noqa: E402
    CREATE_COMMANDS,
    INTERFACE_EDGE,
    INTERFACE_VERTEX,
    OUTPUT_DIR,
    ErrorWatch,
    castability_form,
    castable_form,
    click_task_button,
    mold_form,
    ribs_form,
    task_form,
)
from gui_smoke_workbench import WorkbenchSteps  # noqa: E402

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


class Smoke(WorkbenchSteps, JointSteps, CastabilitySteps, MoldSteps, CastableSteps, RibsSteps):
    """The steps, sharing one document."""

    def __init__(self):
        self.document = None
        self.joints = {}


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
