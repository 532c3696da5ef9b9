#!/usr/bin/env bash
# The test command of the README: sets up (including FreeCAD and Chromium) and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --freecad
export MPLBACKEND=Agg
# the import contract of pyproject.toml (layers, docs/architecture.md)
.venv/bin/lint-imports
.venv/bin/python -m pytest "$@"
