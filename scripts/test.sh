#!/usr/bin/env bash
# The test command of the README: sets up (including FreeCAD and Chromium) and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --freecad
export MPLBACKEND=Agg
# the import contract of pyproject.toml (layers, docs/architecture.md)
.venv/bin/lint-imports
# the lint of pyproject.toml [tool.ruff.lint]: pyflakes, bugbear, no print, numpy docstrings
.venv/bin/ruff check kirigami_fab freecad_workbench benchmarks tests
.venv/bin/python -m pytest "$@"
