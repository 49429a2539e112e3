#!/usr/bin/env bash
# Run the FabKernel GUI smoke test (freecad_tests/gui_smoke.py) under Xvfb, print its report,
# and exit 0 only if it passed. FreeCAD's exit status does not carry the result: the test
# writes status.txt ("passed"/"failed") beside report.json and screenshot.png in
#   $FABKERNEL_GUI_OUTPUT (default: <checkout>/test-output/gui).
# Needs the workbench installed (scripts/install_freecad.sh) and xvfb-run.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export FABKERNEL_GUI_OUTPUT="${FABKERNEL_GUI_OUTPUT:-$ROOT/test-output/gui}"
export QTWEBENGINE_DISABLE_SANDBOX=1  # FreeCAD's web engine aborts as root without it
export FABKERNEL_NO_DIALOGS=1         # errors go to the report view, never a modal message box
mkdir -p "$FABKERNEL_GUI_OUTPUT"
rm -f "$FABKERNEL_GUI_OUTPUT/status.txt" "$FABKERNEL_GUI_OUTPUT/report.json"

log="$FABKERNEL_GUI_OUTPUT/freecad.log"
run_status=0
timeout --kill-after=10 300 xvfb-run -a -s "-screen 0 1280x1024x24" freecad "$ROOT/freecad_tests/gui_smoke.py" >"$log" 2>&1 || run_status=$?

if [[ -f "$FABKERNEL_GUI_OUTPUT/report.json" ]]; then
    python3 - "$FABKERNEL_GUI_OUTPUT/report.json" <<'EOF'
import json
import sys

report = json.load(open(sys.argv[1]))
for step in report["steps"]:
    print(f"  {'ok  ' if step['ok'] else 'FAIL'}  {step['step']}")
    for line in step["messages"] if step["ok"] else [step["error"], *step["console_errors"], *step["report_view_errors"]]:
        print(f"          {line}")
    if not step["ok"] and step.get("traceback"):
        print("          " + step["traceback"].replace("\n", "\n          "))
if report["failure"]:
    print(report["failure"])
EOF
else
    echo "gui smoke: no report (FreeCAD exit status $run_status); last lines of $log:" >&2
    tail -n 30 "$log" >&2
fi

if [[ "$(cat "$FABKERNEL_GUI_OUTPUT/status.txt" 2>/dev/null)" == "passed" ]]; then
    echo "gui smoke: passed (screenshot $FABKERNEL_GUI_OUTPUT/screenshot.png)"
    exit 0
fi
echo "gui smoke: FAILED (report $FABKERNEL_GUI_OUTPUT/report.json, log $log)" >&2
exit 1
