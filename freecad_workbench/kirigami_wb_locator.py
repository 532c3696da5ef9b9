"""Where the workbench lives, and how FreeCAD's Python finds the kirigami_fab library.

FreeCAD's embedded Python (Debian: /usr/bin/python3.11 with its dist-packages first on
sys.path) does not see the project's virtual environment. :func:`setup_library_path` puts,
at the FRONT of sys.path,

1. the repository root (the folder holding ``kirigami_fab/``, the parent of this workbench
   folder), so ``import kirigami_fab`` works without an installed package, and
2. the site-packages of a virtual environment with the library's dependencies (numpy, scipy,
   shapely, ezdxf, ...): ``$KIRIGAMI_FAB_VENV`` if set (a venv folder or a site-packages
   folder), else ``<repository>/.venv``.

Front, not back: Debian's older numpy/pyparsing would otherwise shadow the venv's. The venv
must be made by the same Python minor version as FreeCAD's (3.11 on Debian bookworm);
a mismatched one is skipped with a warning.
"""
from __future__ import annotations

import os
import sys

WORKBENCH_DIR = os.path.dirname(os.path.abspath(__file__))
ICON_DIR = os.path.join(WORKBENCH_DIR, "icons")
REPO_DIR = os.path.dirname(WORKBENCH_DIR)
VENV_VARIABLE = "KIRIGAMI_FAB_VENV"


def icon(name: str) -> str:
    """Absolute path of icons/<name>.svg."""
    return os.path.join(ICON_DIR, name + ".svg")


def _site_packages(folder: str) -> tuple[str | None, str]:
    """(site-packages of a venv or the folder itself, a note when it cannot be used)."""
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    lib = os.path.join(folder, "lib")
    if os.path.isdir(lib):
        site = os.path.join(lib, version, "site-packages")
        if os.path.isdir(site):
            return site, ""
        others = sorted(d for d in os.listdir(lib) if d.startswith("python"))
        return None, (f"{folder} is a virtual environment for {', '.join(others) or 'another Python'}, "
                      f"FreeCAD runs {version}; not used")
    if os.path.isdir(folder):
        return folder, ""
    return None, f"{folder} does not exist"


def library_paths() -> tuple[list[str], list[str]]:
    """(folders to put in front of sys.path, notes about folders that were skipped)."""
    paths, notes = [], []
    if os.path.isdir(os.path.join(REPO_DIR, "kirigami_fab")):
        paths.append(REPO_DIR)
    venv = os.environ.get(VENV_VARIABLE)
    if venv:
        site, note = _site_packages(os.path.abspath(os.path.expanduser(venv)))
        if note:
            notes.append(f"{VENV_VARIABLE}: {note}")
    else:
        site, note = _site_packages(os.path.join(REPO_DIR, ".venv")) if os.path.isdir(
            os.path.join(REPO_DIR, ".venv")) else (None, "")
        if note:
            notes.append(note)
    if site:
        paths.append(site)
    return paths, notes


def setup_library_path() -> list[str]:
    """Put :func:`library_paths` at the front of sys.path (idempotent); return the notes."""
    paths, notes = library_paths()
    for path in reversed(paths):
        while path in sys.path:
            sys.path.remove(path)
        sys.path.insert(0, path)
    return notes


def check_library() -> str | None:
    """None when kirigami_fab and its dependencies import, else a one-line fix for the user."""
    try:
        import numpy  # noqa: F401
        import scipy.sparse  # noqa: F401
        import kirigami_fab.mesh.surfaces  # noqa: F401
        import kirigami_fab.fabrication  # noqa: F401
    except ImportError as exc:
        return (f"KirigamiFab cannot import {exc.name or exc}: run `bash scripts/setup.sh` in {REPO_DIR} "
                f"(makes .venv), or set {VENV_VARIABLE} to a Python {sys.version_info.major}."
                f"{sys.version_info.minor} venv with kirigami_fab's dependencies")
    return None
