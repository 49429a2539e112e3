#!/usr/bin/env bash
# Set everything up, then run the main job: `fabkernel demo` into ./fabkernel_demo (or $1).
# --force: a second run replaces the demo's own files there (fabkernel refuses to overwrite without it).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
exec "$ROOT/.venv/bin/fabkernel" demo --force -o "${1:-fabkernel_demo}"
