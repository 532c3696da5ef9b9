"""Exports of a Kirigami object (application side, headless): thin calls into kirigami_fab.

* :func:`export_sheets` -- the laser sheets ``kirigami-fab export`` writes (sheet-NN.<fmt>,
  manifest.json, sheets.png), through the same library entry the CLI uses;
* :func:`export_step`   -- thick plates of the material as STEP: folded.step and flat.step.
"""
from __future__ import annotations

import os

SHEET_FORMATS = ("dxf", "svg", "lbrn2", "gcode")
DEFAULT_SHEET_FORMATS = ("dxf", "svg")


def _result(obj):
    import kirigami_wb_feature

    if not kirigami_wb_feature.is_kirigami(obj):
        raise TypeError(f"{getattr(obj, 'Label', obj)!r} is not a Kirigami object")
    return obj.Proxy.result(obj)


def _material(obj, material):
    from kirigami_fab.fabrication.materials import load_material

    return load_material(material or obj.Material)


def _written(folder: str, before: set[str]) -> list[str]:
    return sorted(os.path.join(folder, n) for n in os.listdir(folder) if n not in before)


def _folder(out_dir: str) -> tuple[str, set[str]]:
    from kirigami_fab.errors import ExportError

    folder = os.path.abspath(os.path.expanduser(out_dir))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"{folder}: cannot create the output folder ({exc.strerror})") from None
    return folder, set(os.listdir(folder))


def export_sheets(obj, out_dir: str, formats=DEFAULT_SHEET_FORMATS, material=None) -> list[str]:
    """Write the sheets of a Kirigami object for ``material`` (preset name or PATH.toml;
    default the object's Material) into ``out_dir``; returns the files written."""
    from kirigami_fab.fabrication import export_sheets as library_export

    result = _result(obj)
    folder, before = _folder(out_dir)
    library_export(result, _material(obj, material), folder, tuple(formats))
    return _written(folder, before)


def export_step(obj, out_dir: str, material=None) -> list[str]:
    """Write folded.step and flat.step (one solid per face) of a Kirigami object."""
    from kirigami_fab.io.step import write_step

    result = _result(obj)
    folder, before = _folder(out_dir)
    write_step(result, _material(obj, material), folder)
    return _written(folder, before)
