"""DXF writer (ezdxf): millimetres, one layer per operation, closed LWPOLYLINEs.

Each layer and entity carries its operation's LightBurn palette colour as true colour (group code
420) and the nearest AutoCAD colour index (:mod:`kirigami_fab.fabrication.operations`); the
reference layer is not plotted. The header holds the real drawing extents ($EXTMIN/$EXTMAX, the
bounding box of the entities) and the sheet as limits ($LIMMIN/$LIMMAX), so viewers that zoom to
the header show the sheet.

``version="R12"`` writes POLYLINE entities instead (for shops whose software wants R12); every
sub-path is its own entity. R12 has no units variable and no true colour: its first line is a
comment saying the units are millimetres, and colours are colour indices only. The one warning
about that is the exporter's (:func:`kirigami_fab.io.export.export_sheets`), once per export.
``reproducible=True`` fixes the header dates and GUIDs (``ezdxf.options.write_fixed_meta_data_for_testing``)
so the bytes depend only on the geometry.
"""
from __future__ import annotations

import contextlib
import io
import logging
from collections import OrderedDict

import ezdxf
import numpy as np
from ezdxf import units

from ..fabrication.operations import CUT_ORDER, OPERATIONS

#: the first line of an R12 file (group code 999 is a DXF comment)
R12_UNITS_COMMENT = "kirigami_fab: units millimetres (DXF R12 has no $INSUNITS)"


@contextlib.contextmanager
def _fixed_metadata(on: bool):
    old = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = bool(on) or old
    try:
        yield
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = old


@contextlib.contextmanager
def _quiet_ezdxf(on: bool):
    log = logging.getLogger("ezdxf")
    old = log.level
    if on:
        log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(old)


def render_dxf(sheet, *, reproducible: bool = False, version: str = "R2010") -> bytes:
    with _fixed_metadata(reproducible):   # also read when the document is created (its meta data)
        return _render(sheet, version)


def drawing_extents(sheet) -> tuple[tuple[float, float], tuple[float, float]]:
    """((xmin, ymin), (xmax, ymax)) of everything on the sheet, as the DXF writes it."""
    if not sheet.items:
        return (0.0, 0.0), (float(sheet.width), float(sheet.height))
    pts = np.vstack([np.round(it.points, 6) for it in sheet.items])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1]))


def _render(sheet, version: str) -> bytes:
    r12 = version.upper() == "R12"
    with _quiet_ezdxf(r12):   # ezdxf.new warns that R12 has no $INSUNITS: the exporter says so once
        doc = ezdxf.new(version, setup=False, units=units.MM)
    msp = doc.modelspace()
    lo, hi = drawing_extents(sheet)
    msp.reset_extents((lo[0], lo[1], 0.0), (hi[0], hi[1], 0.0))
    msp.reset_limits((0.0, 0.0), (float(sheet.width), float(sheet.height)))
    for op in CUT_ORDER:
        style = OPERATIONS[op]
        layer = doc.layers.add(style.layer, color=style.aci)
        if not r12:
            layer.dxf.true_color = style.true_color
        if not op.output:
            layer.dxf.plot = 0
    for item in sheet.items:
        style = item.op.style
        points = [(round(float(x), 6), round(float(y), 6)) for x, y in item.points]
        attribs = {"layer": style.layer, "color": style.aci}
        if r12:
            msp.add_polyline2d(points, close=item.closed, dxfattribs=attribs)
        else:
            attribs["true_color"] = style.true_color
            msp.add_lwpolyline(points, format="xy", close=item.closed, dxfattribs=attribs)
    if ezdxf.options.write_fixed_meta_data_for_testing and not r12:
        # ezdxf adds CLASS entries for the entity types in use in set order (varies with the hash
        # seed): add them now, sort them, and the write below adds nothing new
        doc.classes.add_required_classes(doc.dxfversion)
        doc.update_all()
        doc.classes.classes = OrderedDict(sorted(doc.classes.classes.items()))
    stream = io.StringIO()
    if r12:
        stream.write(f"999\n{R12_UNITS_COMMENT}\n")
    doc.write(stream)
    return stream.getvalue().encode("utf-8")
