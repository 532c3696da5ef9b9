"""Sheet writers by format name: ``WRITERS[name] = Writer(extension, render)``.

``render(sheet, *, reproducible) -> bytes``; the caller writes the bytes (atomically). Imports of
heavy libraries happen inside the renderers. The ``step`` format is not a sheet writer: it is
handled by :func:`kirigami_fab.io.export.export_sheets`, which calls
:func:`kirigami_fab.io.step.write_step` (OpenCascade is imported only by its ``occ`` writer).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Writer:
    name: str
    extension: str
    render: Callable


def _dxf(sheet, *, reproducible=False):
    from .dxf import render_dxf
    return render_dxf(sheet, reproducible=reproducible)


def _dxf12(sheet, *, reproducible=False):
    from .dxf import render_dxf
    return render_dxf(sheet, reproducible=reproducible, version="R12")


def _svg(sheet, *, reproducible=False):
    from .svg import render_svg
    return render_svg(sheet, reproducible=reproducible)


def _lbrn2(sheet, *, reproducible=False):
    from .lightburn import render_lbrn2
    return render_lbrn2(sheet, reproducible=reproducible)


def _gcode(sheet, *, reproducible=False):
    from .gcode import render_gcode
    return render_gcode(sheet, reproducible=reproducible)


WRITERS: dict[str, Writer] = {
    "dxf": Writer("dxf", "dxf", _dxf),
    "dxf-r12": Writer("dxf-r12", "r12.dxf", _dxf12),
    "svg": Writer("svg", "svg", _svg),
    "lbrn2": Writer("lbrn2", "lbrn2", _lbrn2),
    "gcode": Writer("gcode", "gcode", _gcode),
}

#: formats that are not per-sheet writers
EXTRA_FORMATS = ("step",)
DEFAULT_FORMATS = ("dxf", "svg", "lbrn2", "gcode")
