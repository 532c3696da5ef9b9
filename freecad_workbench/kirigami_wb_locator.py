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
    """Put :func:`library_paths` at the front of sys.path (idempotent); return the notes.

    Also pins the venv's namespace packages (folders without ``__init__.py``, such as
    matplotlib's ``mpl_toolkits``) that a later folder on sys.path has as a regular package:
    Python's import rule would otherwise pick Debian's older copy (a regular package beats a
    namespace portion wherever it is on the path), and mix versions.
    """
    paths, notes = library_paths()
    for path in reversed(paths):
        while path in sys.path:
            sys.path.remove(path)
        sys.path.insert(0, path)
    for path in paths:
        _pin_namespace_packages(path)
    return notes


def _pin_namespace_packages(site: str) -> None:
    import importlib.machinery
    import importlib.util

    try:
        names = sorted(os.listdir(site))
    except OSError:
        return
    for name in names:
        portion = os.path.join(site, name)
        if (not name.isidentifier() or name in sys.modules or not os.path.isdir(portion)
                or os.path.isfile(os.path.join(portion, "__init__.py"))):
            continue
        later = sys.path[sys.path.index(site) + 1:] if site in sys.path else sys.path
        if not any(os.path.isfile(os.path.join(p, name, "__init__.py")) for p in later if isinstance(p, str)):
            continue
        spec = importlib.machinery.ModuleSpec(name, None, is_package=True)
        spec.submodule_search_locations = [portion]
        sys.modules[name] = importlib.util.module_from_spec(spec)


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
