#!/usr/bin/env bash
# Set up kirigami_fab in ./.venv (idempotent). With --freecad also install Debian's FreeCAD and
# Xvfb for the workbench tests, librsvg2-bin (rsvg-convert) for the SVG read-back and Chromium for
# the report.html tests (needs root / apt-get).
set -euo pipefail
cd "$(dirname "$0")/.."
want_freecad=0
for arg in "$@"; do
  case "$arg" in
    --freecad) want_freecad=1 ;;
    *) echo "setup.sh: unknown option $arg" >&2; exit 2 ;;
  esac
done

# chromium renders report.html headless (WebGL in software); rsvg-convert (librsvg2-bin) reads
# the SVG output back in tests/io/test_second_readers.py
if [ "$want_freecad" = 1 ] && ! { command -v freecadcmd && command -v chromium && command -v rsvg-convert; } >/dev/null 2>&1; then
  echo "== installing FreeCAD, Xvfb, Chromium and rsvg-convert (Debian)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends freecad-python3 xvfb xauth chromium librsvg2-bin >/dev/null
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "== creating .venv"
  "$PY" -m venv .venv
fi
stamp=.venv/.kirigami_fab-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  echo "== installing kirigami_fab and its dependencies into .venv"
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[step,test]"
  touch "$stamp"
fi
echo "== ready: .venv/bin/kirigami-fab"
