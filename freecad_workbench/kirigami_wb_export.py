"""Exports of a Kirigami object (application side, headless): thin calls into kirigami_fab.

* :func:`export_sheets` -- what ``kirigami-fab export`` writes (sheet-NN.<fmt>, manifest.json,
  sheets.png), through the same library entry, :func:`kirigami_fab.io.export.export_sheets`;
* :func:`export_step`   -- thick plates of the material: folded.step and flat.step, through
  :func:`kirigami_fab.io.step.write_step`.

* :func:`write_report`  -- report.html (3D fold slider, metrics, faults, sheets, assembly guide),
  through :func:`kirigami_fab.io.report_html.write_report_html`.

Like the CLI, both exports refuse a kirigami that did not converge unless ``force`` is given; the
report does not (it is where a failed design shows where it failed).
"""
from __future__ import annotations

import os
import tempfile

from kirigami_fab.cli.report import sheets_for
from kirigami_fab.errors import ExportError, KirigamiError
from kirigami_fab.fabrication import load_material
from kirigami_fab.io.export import export_sheets as library_export
from kirigami_fab.io.registry import DEFAULT_FORMATS
from kirigami_fab.io.report_html import REPORT_HTML, write_report_html
from kirigami_fab.io.step import write_step


def _result(obj, force: bool):
    import kirigami_wb_feature

    if not kirigami_wb_feature.is_kirigami(obj):
        raise TypeError(f"{getattr(obj, 'Label', obj)!r} is not a Kirigami object")
    result = obj.Proxy.result(obj)
    if not result.converged and not force:
        failed = ", ".join(result.failed) or "unknown"
        raise ExportError(f"{obj.Label}: the kirigami did not converge ({failed}); fix it or export with force")
    return result


def _folder(out_dir: str) -> str:
    folder = os.path.abspath(os.path.expanduser(out_dir))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"{folder}: cannot create the output folder ({exc.strerror})") from None
    return folder


def export_sheets(obj, out_dir: str, formats=DEFAULT_FORMATS, material=None, *,
                  reproducible: bool = False, force: bool = False) -> list[str]:
    """Write the sheets of a Kirigami object into ``out_dir`` for ``material``; return the paths.

    ``formats``: names of the library's sheet writers (:data:`kirigami_fab.io.registry.WRITERS`).
    ``material`` is a preset name or PATH.toml (default: the object's Material).
    """
    result = _result(obj, force)
    folder = _folder(out_dir)
    manifest = library_export(result, material or obj.Material, folder, tuple(formats), reproducible=reproducible)
    return [os.path.join(folder, name) for name in manifest["files"]]


def export_step(obj, out_dir: str, material=None, *, fused: bool = False, reproducible: bool = False,
                force: bool = False) -> list[str]:
    """Write folded.step and flat.step of a Kirigami object in its material's thickness.

    One solid per face; with ``fused`` also fused.step. Returns the paths written.
    """
    result = _result(obj, force)
    folder = _folder(out_dir)
    entry = write_step(result, material or obj.Material, folder, fused=fused, reproducible=reproducible)
    files = entry["files"]                      # {"folded": "folded.step", "flat": ...}
    names = files.values() if isinstance(files, dict) else files
    return [os.path.join(folder, str(name)) for name in names]


def report_folder(obj) -> str:
    """Default folder of an object's report.

    ``<document name>-<Label>-report`` beside the saved document, in the temporary folder for an
    unsaved one.
    """
    doc = obj.Document
    parent = os.path.dirname(doc.FileName) if doc.FileName else tempfile.gettempdir()
    return os.path.join(parent, f"{doc.Name}-{obj.Label}-report")


def write_report(obj, out_dir: str | None = None, material=None, *, sheets: bool = True) -> str:
    """Write report.html of a Kirigami object into ``out_dir`` (default :func:`report_folder`).

    With its sheets laid out for ``material`` (default: the object's Material) unless
    ``sheets`` is False or they cannot be laid out. Returns the page's path.
    """
    import kirigami_wb_feature

    if not kirigami_wb_feature.is_kirigami(obj):
        raise TypeError(f"{getattr(obj, 'Label', obj)!r} is not a Kirigami object")
    result = obj.Proxy.result(obj)
    layout = manifest = None
    if sheets:
        try:
            layout, manifest = sheets_for(result, load_material(material or obj.Material))
        except KirigamiError as exc:   # e.g. a design that did not converge cannot be laid out
            import FreeCAD

            FreeCAD.Console.PrintWarning(f"{obj.Label}: report without sheets ({exc})\n")
    folder = _folder(out_dir or report_folder(obj))
    path = os.path.join(folder, REPORT_HTML)
    write_report_html(path, result, layout=layout, manifest=manifest, title=f"{obj.Label}: {result.kind} kirigami")
    return path
