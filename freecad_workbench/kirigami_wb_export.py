"""Exports of a Kirigami object (application side, headless): thin calls into kirigami_fab.

* :func:`export_sheets` -- what ``kirigami-fab export`` writes (sheet-NN.<fmt>, manifest.json,
  sheets.png), through the same library entry, :func:`kirigami_fab.fabrication.export_sheets`;
* :func:`export_step`   -- thick plates of the material: folded.step and flat.step, through
  :func:`kirigami_fab.io.step.write_step`.

Like the CLI, both refuse a kirigami that did not converge unless ``force`` is given.
"""
from __future__ import annotations

import os

SHEET_FORMATS = ("dxf", "svg", "lbrn2", "gcode")
DEFAULT_SHEET_FORMATS = SHEET_FORMATS


def _result(obj, force: bool):
    import kirigami_wb_feature
    from kirigami_fab.errors import ExportError

    if not kirigami_wb_feature.is_kirigami(obj):
        raise TypeError(f"{getattr(obj, 'Label', obj)!r} is not a Kirigami object")
    result = obj.Proxy.result(obj)
    if not result.converged and not force:
        failed = ", ".join(result.failed) or "unknown"
        raise ExportError(f"{obj.Label}: the kirigami did not converge ({failed}); fix it or export with force")
    return result


def _folder(out_dir: str) -> str:
    from kirigami_fab.errors import ExportError

    folder = os.path.abspath(os.path.expanduser(out_dir))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"{folder}: cannot create the output folder ({exc.strerror})") from None
    return folder


def export_sheets(obj, out_dir: str, formats=DEFAULT_SHEET_FORMATS, material=None, *,
                  reproducible: bool = False, force: bool = False) -> list[str]:
    """Write the sheets of a Kirigami object into ``out_dir`` for ``material`` (preset name or
    PATH.toml; default: the object's Material). Returns the paths written."""
    from kirigami_fab.fabrication import export_sheets as library_export

    result = _result(obj, force)
    folder = _folder(out_dir)
    manifest = library_export(result, material or obj.Material, folder, tuple(formats), reproducible=reproducible)
    return [os.path.join(folder, name) for name in manifest["files"]]


def export_step(obj, out_dir: str, material=None, *, fused: bool = False, reproducible: bool = False,
                force: bool = False) -> list[str]:
    """Write folded.step and flat.step (one solid per face; ``fused``: also fused.step) of a
    Kirigami object in its material's thickness. Returns the paths written."""
    from kirigami_fab.io.step import write_step

    result = _result(obj, force)
    folder = _folder(out_dir)
    entry = write_step(result, material or obj.Material, folder, fused=fused, reproducible=reproducible)
    files = entry["files"]                      # {"folded": "folded.step", "flat": ...}
    names = files.values() if isinstance(files, dict) else files
    return [os.path.join(folder, str(name)) for name in names]
