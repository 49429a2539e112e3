#!/usr/bin/env bash
# Set up everything fabkernel needs, on Debian 12 (run as root, or with sudo on PATH):
#   - Debian packages: python3-venv (when venv can't bootstrap pip) and openscad;
#   - .venv: fabkernel in editable mode with the test extra and all the capability extras
#     (all = deform + ribs: fTetWild with pyvista, Clarabel and adobe-lagrange);
#   - .venv-cadquery (only with --cadquery): the cadquery extra, for the interop test (joints
#     only: it needs none of the capability extras).
# Safe to run again: each environment is reinstalled only when pyproject.toml changed.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PYTHON="${PYTHON:-python3}"
WITH_CADQUERY=0
[[ "${1:-}" == "--cadquery" ]] && WITH_CADQUERY=1

as_root() { if [[ "$(id -u)" == 0 ]]; then "$@"; else sudo "$@"; fi; }

APT_UPDATED=0
apt_install() {
    if [[ "$APT_UPDATED" == 0 ]]; then
        as_root apt-get update -qq
        APT_UPDATED=1
    fi
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "$@" >/dev/null
}

command -v openscad >/dev/null || apt_install openscad
"$PYTHON" -c "import ensurepip, venv" 2>/dev/null || apt_install python3-venv

# make_env DIR EXTRAS: a virtual environment with fabkernel[EXTRAS] installed editable.
make_env() {
    local env_dir="$ROOT/$1" extras="$2"
    local stamp="$env_dir/.fabkernel-installed"
    local wanted
    wanted="$(sha256sum "$ROOT/pyproject.toml" | cut -d' ' -f1) $extras"
    if [[ -f "$stamp" && "$(cat "$stamp")" == "$wanted" ]]; then
        return
    fi
    echo "setting up $1 (fabkernel[$extras]) ..." >&2
    [[ -x "$env_dir/bin/python" ]] || "$PYTHON" -m venv "$env_dir"
    "$env_dir/bin/python" -m pip install -q --upgrade pip
    "$env_dir/bin/python" -m pip install -q -e "$ROOT[$extras]"
    echo "$wanted" > "$stamp"
}

make_env .venv test,all
[[ "$WITH_CADQUERY" == 1 ]] && make_env .venv-cadquery "test,cadquery"
exit 0
