#!/usr/bin/env bash
# Set up kirigami_fab in ./.venv (idempotent). With --freecad also install Debian's FreeCAD,
# Xvfb for the workbench tests and librsvg2-bin (rsvg-convert) for the SVG read-back (needs root / apt-get).
set -euo pipefail
cd "$(dirname "$0")/.."
want_freecad=0
for arg in "$@"; do
  case "$arg" in
    --freecad) want_freecad=1 ;;
    *) echo "setup.sh: unknown option $arg" >&2; exit 2 ;;
  esac
done

if [ "$want_freecad" = 1 ] && ! command -v freecadcmd >/dev/null 2>&1; then
  echo "== installing FreeCAD (Debian) and Xvfb"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends freecad-python3 xvfb xauth >/dev/null
fi

# librsvg's rsvg-convert renders the SVG output in tests/io/test_second_readers.py
if [ "$want_freecad" = 1 ] && ! command -v rsvg-convert >/dev/null 2>&1; then
  echo "== installing rsvg-convert (Debian librsvg2-bin)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends librsvg2-bin >/dev/null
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
  .venv/bin/python -m pip install -q -e ".[fast,step,test]"
  touch "$stamp"
fi
echo "== ready: .venv/bin/kirigami-fab"
