#!/usr/bin/env bash
# Regenerate freecad_tests/data/saved_by_workbench.FCStd (freecad_tests/make_saved_document.py) in the
# FreeCAD GUI under Xvfb, so that the document keeps its view providers; exit 0 only if it was saved.
# Needs the workbench installed (scripts/install_freecad.sh) and xvfb-run.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export QTWEBENGINE_DISABLE_SANDBOX=1  # FreeCAD's web engine aborts as root without it
export FABKERNEL_NO_DIALOGS=1
export FABKERNEL_SAVED_STATUS="$(mktemp)"
trap 'rm -f "$FABKERNEL_SAVED_STATUS"' EXIT
log="$(mktemp)"
timeout --kill-after=10 300 xvfb-run -a -s "-screen 0 1280x1024x24" freecad "$ROOT/freecad_tests/make_saved_document.py" >"$log" 2>&1 || true
grep -E "^make_saved_document: |Traceback|Error" "$log" || true
if [[ "$(cat "$FABKERNEL_SAVED_STATUS")" == "passed" ]]; then
    rm -f "$log"
    exit 0
fi
echo "make_saved_document: FAILED; last lines of $log:" >&2
tail -n 30 "$log" >&2
exit 1
