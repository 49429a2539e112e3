#!/usr/bin/env bash
# Set everything up, then run the main job: `fabkernel demo` into ./fabkernel_demo (or $1).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
exec "$ROOT/.venv/bin/fabkernel" demo -o "${1:-fabkernel_demo}"
