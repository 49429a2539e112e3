#!/usr/bin/env bash
# Install the fabkernel workbench into the local FreeCAD (Debian 12's FreeCAD 0.20.2),
# as root or with sudo on PATH:
#   - Debian packages freecad and xvfb (for the GUI test), if missing;
#   - the kernel environment .venv (scripts/setup.sh), built on the system Python
#     FreeCAD runs on, never pip-installing into that Python;
#   - FreeCAD's user Mod folder gets a link FabKernel -> freecad_workbench/, and the
#     workbench is told where .venv is (freecad_workbench/kernel_environment.txt).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
as_root() { if [[ "$(id -u)" == 0 ]]; then "$@"; else sudo "$@"; fi; }

missing=()
command -v freecadcmd >/dev/null || missing+=(freecad)
command -v xvfb-run >/dev/null || missing+=(xvfb xauth)
if [[ ${#missing[@]} -gt 0 ]]; then
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# FreeCAD runs on Debian's /usr/bin/python3; the environment must be of the same Python minor.
freecad_python="$(freecadcmd -c 'import sys; print("PY=%d.%d" % sys.version_info[:2])' 2>/dev/null | sed -n 's/^PY=//p' | tail -1)"
PYTHON="${PYTHON:-python3}"
if [[ "$("$PYTHON" -c 'import sys; print("%d.%d" % sys.version_info[:2])')" != "$freecad_python" ]]; then
    PYTHON="/usr/bin/python$freecad_python"
fi
PYTHON="$PYTHON" bash "$ROOT/scripts/setup.sh"
env_python="$("$ROOT/.venv/bin/python" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
if [[ "$env_python" != "$freecad_python" ]]; then
    echo "install_freecad: .venv is Python $env_python but FreeCAD runs Python $freecad_python;" \
         "remove .venv and run this again" >&2
    exit 1
fi

mod_dir="${XDG_DATA_HOME:-$HOME/.local/share}/FreeCAD/Mod"
mkdir -p "$mod_dir"
ln -sfn "$ROOT/freecad_workbench" "$mod_dir/FabKernel"
echo "$ROOT/.venv" > "$ROOT/freecad_workbench/kernel_environment.txt"
echo "FabKernel workbench installed: $mod_dir/FabKernel -> $ROOT/freecad_workbench (Python $freecad_python)"
